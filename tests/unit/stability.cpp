// Fast stress tests of the explicit scheme: the blow-up guard (integrate/stability_guard.hpp) stops runs loudly, the
// measured stability limits match 2 / omega, and the kernels stay correct far outside the paper's parameters.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/stability_guard.hpp>
#include <agglo/integrate/stiffness_timestep.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/app/verification/stability.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace ver = agglo::verification;

agglo::particle_state<true> two_spheres() {
    agglo::sphere_packing s;
    s.push_back(agglo::vec3(0.0011, 0, 0), 0.001);
    s.push_back(agglo::vec3(-0.0011, 0, 0), 0.001);
    agglo::particle_state<true> state(s, 2500.0);
    state.velocities()[0] = agglo::vec3(-1.0, 0, 0);
    state.velocities()[1] = agglo::vec3(1.0, 0, 0);
    return state;
}

std::string guard_message(const agglo::stability_guard& guard, agglo::particle_state<true>& s, double budget) {
    try {
        guard.check(s, 1234, 1e-8, budget);
    } catch (const agglo::numerical_instability& e) {
        return e.what();
    }
    return {};
}

void require_all_pass(const ver::check_report& report) {
    REQUIRE_FALSE(report.records.empty());
    for (const ver::check_record& r : report.records) {
        INFO(r.name << ": expected " << r.expected << " (" << r.source << "), measured " << r.measured
                    << ", rel. error " << r.rel_error << ", tolerance " << r.tolerance << " (" << r.tolerance_reason
                    << ")");
        CHECK(r.pass);
    }
}

}  // namespace

TEST_CASE("the guard passes a healthy state and names every kind of non-finite value") {
    agglo::particle_state<true> s = two_spheres();
    const double energy = agglo::kinetic_energy(s);
    // Two spheres of 1 mm at 1 m/s: 2 x 1/2 m v^2.
    CHECK(energy == Approx(2500.0 * agglo::sphere_volume(0.001)).epsilon(1e-14));
    const agglo::stability_guard guard({.critical_step = 1e-7});
    CHECK_NOTHROW(guard.check(s, 0, 1e-8, energy));
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    struct injected {
        const char* cause;
        void (*poison)(agglo::particle_state<true>&, double);
    };
    const injected cases[] = {
        {"non-finite position of particle 1",
         [](agglo::particle_state<true>& st, double v) { st.positions()[1].y() = v; }},
        {"non-finite velocity of particle 1",
         [](agglo::particle_state<true>& st, double v) { st.velocities()[1].x() = v; }},
        {"non-finite force of particle 1", [](agglo::particle_state<true>& st, double v) { st.forces()[1].z() = v; }},
        {"non-finite angular velocity of particle 1",
         [](agglo::particle_state<true>& st, double v) { st.angular_velocities()[1].x() = v; }},
        {"non-finite torque of particle 1", [](agglo::particle_state<true>& st, double v) { st.torques()[1].x() = v; }},
    };
    for (const injected& c : cases) {
        for (const double bad : {nan, inf, -inf}) {
            agglo::particle_state<true> t = two_spheres();
            c.poison(t, bad);
            const std::string message = guard_message(guard, t, energy);
            INFO(message);
            CHECK(message.find(c.cause) != std::string::npos);
            CHECK(message.find("step 1234") != std::string::npos);
            // The suggestion is a fifth of the critical step estimate.
            CHECK(message.find("try dt = 2e-08 s") != std::string::npos);
        }
    }
    // The largest and the smallest finite values are finite.
    agglo::particle_state<true> extreme = two_spheres();
    extreme.positions()[1].y() = std::numeric_limits<double>::max();
    extreme.forces()[0].x() = -std::numeric_limits<double>::max();
    extreme.torques()[1].z() = std::numeric_limits<double>::denorm_min();
    CHECK_NOTHROW(guard.check(extreme, 0, 1e-8, energy));
}

TEST_CASE("the guard stops runaway kinetic energy and escaped particles, and checks its parameters") {
    agglo::particle_state<true> s = two_spheres();
    const double energy = agglo::kinetic_energy(s);
    const agglo::stability_guard guard;
    // 10 x the available energy is allowed, a little more is not.
    CHECK_NOTHROW(guard.check(s, 0, 1e-8, 0.1001 * energy));
    const std::string message = guard_message(guard, s, 0.0999 * energy);
    CHECK(message.find("kinetic energy") != std::string::npos);
    CHECK(message.find("try dt = 2.5e-09 s") != std::string::npos);  // no estimate: a quarter of dt
    const agglo::stability_guard fenced({.escape_radius = 0.0015});
    CHECK_NOTHROW(fenced.check(s, 0, 1e-8, energy));
    s.positions()[0].x() = 0.002;
    CHECK(guard_message(fenced, s, energy).find("particle 0 escaped") != std::string::npos);
    CHECK_THROWS_AS(agglo::stability_guard({.energy_growth_limit = 1.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::stability_guard({.energy_floor = -1.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::stability_guard({.escape_radius = 0.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(guard.check(s, 0, 0.0, energy), agglo::invalid_parameter);
}

// A binder 1e3 times softer than the paper's and a time step taken from its bonds alone: the stiff Hertz contact of
// a collision is then far past its limit (omega dt ~ 20), and the guard, checking every 10 steps, stops the run
// with finite values and a suggestion based on the contact's critical step.
TEST_CASE("a step chosen from a soft binder blows up at the first hard contact, and the guard stops it") {
    const agglo::material glass{6e10, 0.21, 2500.0};
    agglo::particle_state<true> s = two_spheres();
    const agglo::solid_bond soft({.youngs_modulus = 4e5, .tensile_strength = 1e30, .shear_strength = 1e30});
    const double m = 1.0 / s.inverse_masses()[0];
    const double dt = 0.2 * agglo::bond_time(m, soft.stiffness(0.4e-3, 2.2e-3).normal);
    const agglo::material_table table(glass, {});
    const double contact_step =
        agglo::impact_time_step(agglo::musen_hertz_mindlin{}, table(0, 0), 0.5e-3, 0.5 * m, 2.0);
    REQUIRE(dt > 10.0 * contact_step);
    agglo::pair_list<> pairs(1e-4);
    agglo::leapfrog integrator(dt);
    const agglo::stability_guard guard({.critical_step = contact_step});
    const double budget = agglo::kinetic_energy(s);
    std::string message;
    try {
        for (int n = 0; n < 100000; ++n) {
            integrator.step(
                s, [&](auto& st) { agglo::accumulate_contact_forces(st, agglo::hertz_elastic{}, pairs, table, {dt}); });
            if (n % 10 == 0) guard.check(s, integrator.steps(), dt, budget);
        }
    } catch (const agglo::numerical_instability& e) {
        message = e.what();
    }
    INFO(message);
    REQUIRE_FALSE(message.empty());
    for (std::size_t k = 0; k < 2; ++k) {
        CHECK(s.positions()[k].allFinite());
        CHECK(s.velocities()[k].allFinite());
    }
    CHECK(message.find("kinetic energy") != std::string::npos);
}

TEST_CASE("measured stability limits match 2 / omega, and the guard stops a run past the limit") {
    require_all_pass(ver::stability_limit_checks());
}

// The timing record of the escaped-particle case is left to agglo-verify (a wall-clock bound is no unit test on a
// shared CI machine); every correctness record is asserted.
TEST_CASE("stiffness contrasts, 1 um and 10 cm particles, initial overlaps and an escaped particle") {
    ver::check_report report = ver::stress_checks();
    std::erase_if(report.records, [](const ver::check_record& r) { return r.name.ends_with("_build_s"); });
    require_all_pass(report);
}

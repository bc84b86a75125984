// Leapfrog's order and stability, and the time-step helpers: second-order convergence on a harmonic oscillator
// (exact solution) and on an undamped Hertz impact (Richardson against a fine run), the stability limit
// dt < 2 sqrt(m/k), the Rayleigh time of the paper's glass spheres, and the AVX2 kick and drift against the scalar
// loop.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>

#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <vector>

namespace {
// x(T) of a unit-mass oscillator of stiffness k started at x = 1, v = 0, with `steps` steps over T.
double oscillator(double k, double period_fraction_dt, int steps) {
    agglo::sphere_packing one;
    one.push_back(agglo::vec3(1, 0, 0), 1.0);
    agglo::particle_state<false> s(one, 1.0);
    s.inverse_masses()[0] = 1.0;
    agglo::leapfrog integrator(period_fraction_dt);
    for (int n = 0; n < steps; ++n)
        integrator.step(s, [&](auto& st) { st.forces()[0] = -k * st.positions()[0]; });
    return s.positions()[0].x();
}

// Position of sphere 0 at time t_end after a head-on elastic Hertz impact, run with time step dt.
double hertz_position(double dt, double t_end) {
    const agglo::material glass{6e10, 0.21, 2500.0};
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(2.52e-4, 0, 0), 2.5e-4);
    spheres.push_back(agglo::vec3(-2.52e-4, 0, 0), 2.5e-4);
    agglo::particle_state<true> state(spheres, glass.density);
    state.velocities()[0] = agglo::vec3(-1.0, 0, 0);
    state.velocities()[1] = agglo::vec3(1.0, 0, 0);
    const agglo::material_table table(glass, {});
    agglo::pair_list<> pairs(2.5e-5);
    agglo::leapfrog integrator(dt);
    const auto steps = static_cast<long>(std::llround(t_end / dt));
    for (long n = 0; n < steps; ++n)
        integrator.step(state, [&](auto& s) {
            agglo::accumulate_contact_forces(s, agglo::hertz_elastic{}, pairs, table, {dt});
        });
    return state.positions()[0].x();
}
}  // namespace

// Leapfrog's global error is C dt^2 + O(dt^4), so halving dt divides it by 4 (1 + O(dt^2)); at 50 steps per period
// and finer the O(dt^2) correction to the ratio is below 1 %, so [3.8, 4.2] is generous yet excludes first order.
TEST_CASE("leapfrog converges at second order on a harmonic oscillator") {
    const double k = 4.0, omega = 2.0, t = 10.0;  // about 3.2 periods
    const double exact = std::cos(omega * t);
    double previous = 0.0;
    for (int steps : {1000, 2000, 4000, 8000}) {
        const double error = std::abs(oscillator(k, t / steps, steps) - exact);
        if (previous > 0.0) {
            INFO("steps " << steps << ", error ratio " << previous / error);
            CHECK(previous / error > 3.8);
            CHECK(previous / error < 4.2);
        }
        previous = error;
    }
}

// The same for an undamped Hertz impact of two glass spheres (T_c about 2.3e-6 s at 2 m/s relative speed), measured
// 1e-5 s after the start, well after separation. The force's d^2F/d delta^2 is singular at delta = 0, so the step
// in which contact begins adds a term that depends on where it falls between grid points; from T_c/dt ~ 900 on the
// ratios settle (measured 3.98 and 4.39; at T_c/dt ~ 230 the first was 5.3), and we accept [3.5, 4.5]
// (reference: dt / 32).
TEST_CASE("leapfrog converges at second order on an undamped Hertz impact") {
    const double t_end = 1.0e-5, dt = t_end / 4000;  // T_c / dt about 920 at the coarsest
    const double reference = hertz_position(dt / 32, t_end);
    const double e1 = std::abs(hertz_position(dt, t_end) - reference);
    const double e2 = std::abs(hertz_position(dt / 2, t_end) - reference);
    const double e3 = std::abs(hertz_position(dt / 4, t_end) - reference);
    INFO("errors " << e1 << " " << e2 << " " << e3);
    CHECK(e1 / e2 > 3.5);
    CHECK(e1 / e2 < 4.5);
    CHECK(e2 / e3 > 3.5);
    CHECK(e2 / e3 < 4.5);
}

TEST_CASE("leapfrog is stable just below 2 sqrt(m/k) and unstable just above") {
    const double k = 4.0, critical = agglo::critical_step(1.0, k);
    CHECK(critical == Approx(1.0).epsilon(1e-15));
    CHECK(std::abs(oscillator(k, 0.99 * critical, 2000)) < 10.0);
    CHECK(std::abs(oscillator(k, 1.01 * critical, 2000)) > 1e6);
}

TEST_CASE("time-step helpers: the paper's Rayleigh step, the bond time and the rotational limit") {
    const agglo::material glass{6e10, 0.21, 2500.0};
    // The peers' decks (LIGGGHTS, LAMMPS) use 0.1 T_R = 2.738070e-08 s for r = 0.25 mm; physics.md: 2.7e-8.
    CHECK(0.1 * agglo::rayleigh_time(glass, 2.5e-4) == Approx(2.738070e-8).epsilon(1e-6));
    const std::vector<double> radii{5e-4, 2.5e-4, 4e-4};
    CHECK(agglo::rayleigh_time(glass, radii) == agglo::rayleigh_time(glass, 2.5e-4));
    // Mindlin over Hertz: k_t / k_n = 4 G*/E* = 2 (1 - nu) / (2 - nu); physics.md: about 1.76 for glass.
    const agglo::material_table table(glass, {});
    const double ratio = 4.0 * table(0, 0).effective_shear_modulus / table(0, 0).effective_youngs_modulus;
    CHECK(ratio == Approx(2 * (1 - 0.21) / (2 - 0.21)).epsilon(1e-14));
    CHECK(agglo::tangential_rotational_ratio(ratio, 1.0) == Approx(1.7577).epsilon(1e-4));
    CHECK(agglo::bond_time(4.0, 1.0) == Approx(4.0).epsilon(1e-15));
    CHECK_THROWS_AS(agglo::rayleigh_time(glass, -1.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::critical_step(1.0, 0.0), agglo::invalid_parameter);
}

#if AGGLO_DETAIL_SIMD_DISPATCH && AGGLO_DETAIL_AVX2_VEC3
TEST_CASE("the AVX2 kick and drift give the scalar loop's bytes, with and without rotation") {
    if (agglo::detail::processor_simd_isa() == agglo::detail::simd_isa::build) {
        WARN("this processor lacks AVX2: the leapfrog's AVX2 kick and drift are not compared");
        return;
    }
    // 23 particles (five groups of four and a rest of three), one of them fixed, random forces and torques that
    // depend on the positions, and a change of step on the way.
    agglo::rng g(31);
    agglo::sphere_packing spheres;
    for (int k = 0; k < 23; ++k) spheres.push_back(1e-3 * g.in_unit_ball(), g.uniform(0.1e-3, 0.3e-3));
    const auto run = [&]<bool Rotation>(std::optional<agglo::detail::simd_isa> isa) {
        agglo::detail::pinned_simd_isa() = isa;
        agglo::particle_state<Rotation> state(spheres, 2500.0);
        for (auto& v : state.velocities()) v = 0.1 * g.in_unit_ball();
        state.inverse_masses()[5] = 0.0;
        agglo::leapfrog integrator(1e-6);
        for (int step = 0; step < 50; ++step) {
            if (step == 20) integrator.set_dt(0.7e-6);
            integrator.step(state, [&](auto& s) {
                for (std::size_t k = 0; k < s.size(); ++k) {
                    s.forces()[k] = -1e-2 * s.positions()[k].cwiseProduct(agglo::vec3(1.0, 2.0, 3.0));
                    if constexpr (Rotation) s.torques()[k] = 1e-9 * s.positions()[k].cross(agglo::vec3(0.3, -1.0, 2.0));
                }
            });
        }
        agglo::detail::pinned_simd_isa().reset();
        std::vector<agglo::vec3> out(state.positions().begin(), state.positions().end());
        out.insert(out.end(), state.velocities().begin(), state.velocities().end());
        if constexpr (Rotation) out.insert(out.end(), state.angular_velocities().begin(), state.angular_velocities().end());
        return out;
    };
    const auto same_bytes = [](const std::vector<agglo::vec3>& a, const std::vector<agglo::vec3>& b) {
        return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(agglo::vec3)) == 0;
    };
    // The same random velocities for both runs of each kind: the generator restarts.
    g = agglo::rng(32);
    const auto rotating_scalar = run.template operator()<true>(agglo::detail::simd_isa::build);
    g = agglo::rng(32);
    const auto rotating_wide = run.template operator()<true>(std::nullopt);
    CHECK(same_bytes(rotating_wide, rotating_scalar));
    g = agglo::rng(33);
    const auto sliding_scalar = run.template operator()<false>(agglo::detail::simd_isa::build);
    g = agglo::rng(33);
    const auto sliding_wide = run.template operator()<false>(std::nullopt);
    CHECK(same_bytes(sliding_wide, sliding_scalar));
    // The positions moved: the comparison is of a run, not of a state left alone.
    CHECK(rotating_scalar.front() != spheres.centres[0]);
}
#endif

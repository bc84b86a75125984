// Contact losses taken with mid-step velocities (forces/midpoint_work.hpp): in a cloud of spinning glass spheres
// squeezed between a fixed floor and a moving lid, kinetic + stored + dissipated energy equals the initial energy
// plus the lid's work up to leapfrog's second-order error; the losses a law books with half-step-old velocities
// leave a first-order residual.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/forces/midpoint_work.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/stability_guard.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <cmath>
#include <span>
#include <vector>

namespace {

const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};

struct squeeze_result {
    double residual_midpoint = 0.0;  // |energy balance residual| / energy put in, losses from midpoint_work
    double residual_booked = 0.0;    // the same with the losses the law booked
    double dissipated = 0.0;         // J, midpoint losses
    double rolling = 0.0;            // J, of which by rolling resistance
};

template <class Law>
squeeze_result squeeze(double dt_fraction) {
    const double r = 2.5e-4;
    agglo::rng g(11);
    agglo::sphere_packing spheres;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 3; ++k)
                spheres.push_back(agglo::vec3((2 * i + 1) * r + g.uniform(0, 5e-6), (2 * j + 1) * r + g.uniform(0, 5e-6),
                                              (2 * k + 1) * r * 0.999),
                                  r);
    agglo::particle_state<true> state(spheres, glass.density);
    for (std::size_t i = 0; i < state.size(); ++i) {
        state.velocities()[i] = 0.02 * g.in_unit_ball();
        state.angular_velocities()[i] = 200.0 * g.in_unit_ball();
    }
    agglo::material_table table(glass, {0.3, 0.1, 0.5});
    const auto plate = table.add(steel, {0.3, 0.1, 0.5});
    table.set_interaction(0, plate, {0.3, 0.1, 0.5});
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), plate),
        agglo::plane_wall(agglo::vec3(0, 0, 6 * r * 0.999), -agglo::vec3::UnitZ(), plate,
                          agglo::vec3(0, 0, -0.02))};
    const double dt = dt_fraction * agglo::rayleigh_time(glass, r);
    const int steps = static_cast<int>(std::lround(2000.0 / dt_fraction));  // the lid moves 4.4 % of r
    agglo::leapfrog integrator(dt);
    agglo::pair_list<agglo::history_of<Law>> pairs(0.2 * r);
    agglo::wall_contact_list<agglo::history_of<Law>> wall_contacts(0.2 * r);
    agglo::dissipative_contact_terms terms;
    const Law law;
    agglo::contact_energy_totals booked, exact;
    double initial = agglo::kinetic_energy(state), stored_before = 0.0, rolling_elastic_before = 0.0;
    for (int n = 0; n < steps; ++n) {
        terms.reset(state.size());
        agglo::contact_energy step;
        integrator.step(state, [&](auto& s) {
            agglo::contact_options options{dt};
            options.dissipative = &terms;
            step = agglo::accumulate_contact_forces(s, law, pairs, table, options).energy +
                   agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), wall_contacts, table,
                                                 options)
                       .energy;
        });
        for (auto& w : walls) w.advance(dt);
        if (n == 0) initial += step.stored();  // the initial overlaps' energy
        const double kick = n == 0 ? 0.5 * dt : dt;
        const agglo::midpoint_losses losses = agglo::contact_losses_midpoint(
            state, terms, dt, kick, step.rolling_elastic - rolling_elastic_before);
        booked.add_step(step);
        agglo::contact_energy mid = step;
        mid.damping_loss = losses.damping;
        mid.friction_loss = losses.slip;
        mid.rolling_loss = losses.rolling;
        exact.add_step(mid);
        rolling_elastic_before = step.rolling_elastic;
        stored_before = step.stored();
    }
    const double put_in = initial + walls[1].work() + walls[0].work();
    // Leapfrog keeps kinetic + potential energy with the velocity at the force's time, v(t) = v(t + dt/2) - F dt / 2m,
    // to O(dt^2); the half-step velocity would add a first-order boundary term F . v dt / 2.
    double kinetic = 0.0;
    for (std::size_t i = 0; i < state.size(); ++i) {
        const agglo::vec3 v = state.velocities()[i] - (0.5 * dt * state.inverse_masses()[i]) * state.forces()[i];
        const agglo::vec3 w =
            state.angular_velocities()[i] - (0.5 * dt * state.inverse_inertias()[i]) * state.torques()[i];
        kinetic += 0.5 * (v.squaredNorm() / state.inverse_masses()[i] + w.squaredNorm() / state.inverse_inertias()[i]);
    }
    squeeze_result out;
    out.residual_midpoint = std::abs(kinetic + stored_before + exact.dissipated() - put_in) / put_in;
    out.residual_booked = std::abs(kinetic + stored_before + booked.dissipated() - put_in) / put_in;
    out.dissipated = exact.dissipated();
    out.rolling = exact.rolling;
    return out;
}

}  // namespace

TEST_CASE("midpoint_work: the energy residual with mid-step losses falls as dt^2, the booked one does not") {
    // 48 spinning glass spheres with initial overlaps squeezed by a steel lid. With the losses of midpoint_work
    // only leapfrog's own O(dt^2) error is left: the residual falls by 4 when dt halves (measured 3.7 for MUSEN's
    // law, 4.0 without rolling resistance); 3 to 5 allows for the higher-order terms. The losses the laws book
    // with half-step-old velocities leave a first-order residual (measured ratio 2.1), and with MUSEN's constant
    // rolling torque, whose spins flip sign step after step, one of the order of the energy put in (3.1 at
    // 0.1 T_R, measured).
    const squeeze_result musen = squeeze<agglo::musen_hertz_mindlin>(0.1);
    const squeeze_result musen_fine = squeeze<agglo::musen_hertz_mindlin>(0.05);
    REQUIRE(musen.dissipated > 0.0);
    REQUIRE(musen.rolling > 0.0);
    const double order_musen = musen.residual_midpoint / musen_fine.residual_midpoint;
    CHECK(order_musen > 3.0);
    CHECK(order_musen < 5.0);
    CHECK(musen.residual_midpoint < 1e-3);
    CHECK(musen.residual_booked > 100 * musen.residual_midpoint);

    const squeeze_result mindlin = squeeze<agglo::hertz_mindlin>(0.1);
    const squeeze_result mindlin_fine = squeeze<agglo::hertz_mindlin>(0.05);
    REQUIRE(mindlin.dissipated > 0.0);
    CHECK(mindlin.rolling == 0.0);
    const double order_mindlin = mindlin.residual_midpoint / mindlin_fine.residual_midpoint;
    CHECK(order_mindlin > 3.0);
    CHECK(order_mindlin < 5.0);
    const double order_booked = mindlin.residual_booked / mindlin_fine.residual_booked;
    CHECK(order_booked < 2.5);
}

TEST_CASE("midpoint losses skip the particles no contact acted on, and give the bits of the full pass") {
    // 200 particles, of which one in five receives terms: the losses must equal, bit for bit, the formula summed
    // over every particle in index order (the untouched ones contribute exact zeros), and a reset must leave every
    // entry zero again, the touched ones included.
    agglo::rng g(3);
    agglo::sphere_packing spheres;
    for (int i = 0; i < 200; ++i) spheres.push_back(agglo::vec3(i * 1e-3, 0.0, 0.0), 2.5e-4);
    agglo::particle_state<true> state(spheres, glass.density);
    for (std::size_t i = 0; i < state.size(); ++i) {
        state.velocities()[i] = g.in_unit_ball();
        state.angular_velocities()[i] = 100.0 * g.in_unit_ball();
        state.forces()[i] = 1e-3 * g.in_unit_ball();
        state.torques()[i] = 1e-7 * g.in_unit_ball();
    }
    agglo::dissipative_contact_terms terms;
    for (int step = 0; step < 3; ++step) {  // each step a different fifth, so that a reset must clear the last one's
        terms.reset(state.size());
        for (std::size_t i = static_cast<std::size_t>(step); i < state.size(); i += 5) {
            agglo::contact_result r;
            r.tangential_force = 1e-3 * g.in_unit_ball();
            r.normal_damping_force = 1e-3 * g.in_unit_ball();
            r.rolling_torque_i = 1e-7 * g.in_unit_ball();
            r.rolling_torque_j = 1e-7 * g.in_unit_ball();
            r.sliding = i % 2 == 0;
            r.tangential_energy_change = 1e-10 * g.in_unit_ball().x();
            agglo::contact_kinematics k;
            k.normal = g.in_unit_ball().normalized();
            k.lever_i = k.lever_j = 2.4e-4;
            terms.add_pair(i, (i + 1) % state.size(), r, k);
        }
        const double dt = 1e-7, kick = 1e-7;
        const agglo::midpoint_losses sparse = agglo::contact_losses_midpoint(state, terms, dt, kick);
        double damping = 0.0, slip = 0.0, rolling = 0.0;
        agglo::contact_energy_terms sums;
        for (std::size_t i = 0; i < state.size(); ++i) {
            const agglo::vec3 v = state.velocities()[i] - (0.5 * kick * state.inverse_masses()[i]) * state.forces()[i];
            const agglo::vec3 w =
                state.angular_velocities()[i] - (0.5 * kick * state.inverse_inertias()[i]) * state.torques()[i];
            damping += terms.damping_force[i].dot(v) + terms.damping_torque[i].dot(w);
            slip += terms.slip_force[i].dot(v) + terms.slip_torque[i].dot(w);
            rolling += terms.rolling_torque[i].dot(w);
            sums.damping_spring_change += terms.energy[i].damping_spring_change;
            sums.slip_spring_change += terms.energy[i].slip_spring_change;
        }
        CHECK(sparse.damping == sums.damping_wall_power * dt - damping * kick - sums.damping_spring_change);
        CHECK(sparse.slip == sums.slip_wall_power * dt - slip * kick - sums.slip_spring_change);
        CHECK(sparse.rolling == -rolling * kick);
        CHECK(sparse.damping != 0.0);
        // Booked particle by particle, the same losses to rounding: the ledger's running sums (40 terms of 1e-10 J
        // whose sums keep at least a thousandth of their size, so 1e-12 leaves a factor 1000 over rounding).
        agglo::contact_energy_ledger ledger;
        agglo::book_contact_losses_midpoint(state, terms, dt, kick, ledger);
        double booked_damping = 0.0, booked_slip = 0.0, booked_rolling = 0.0;
        for (const auto& e : ledger.particles) {
            booked_damping += e.damping;
            booked_slip += e.slip;
            booked_rolling += e.rolling_work;
        }
        CHECK(booked_damping == Approx(sparse.damping).epsilon(1e-12));
        CHECK(booked_slip == Approx(sparse.slip).epsilon(1e-12));
        CHECK(booked_rolling == Approx(sparse.rolling).epsilon(1e-12));
    }
    terms.reset(state.size());
    for (std::size_t i = 0; i < state.size(); ++i) {
        REQUIRE(terms.acted[i] == 0);
        REQUIRE(terms.damping_force[i].isZero(0.0));
        REQUIRE(terms.slip_torque[i].isZero(0.0));
        REQUIRE(terms.rolling_torque[i].isZero(0.0));
    }
}

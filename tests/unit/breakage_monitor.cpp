// The breakage monitor on a chain of eight bonded spheres pulled apart, and the energy account's balance.
//
// The spheres have inverse mass and inertia zero, so the leapfrog keeps their prescribed velocities and a pulled
// bond stretches by exactly v dt per step until it breaks in tension: which bond breaks, and when, is known.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_set.hpp>
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/forces/energy_account.hpp>
#include <agglo/fragments/breakage_monitor.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/io/binary_archive.hpp>

#include <cstdint>
#include <vector>

namespace {

constexpr double radius = 0.5e-3;   // m
constexpr double spacing = 1.1e-3;  // m, centre to centre
constexpr double dt = 1e-7;         // s

struct chain {
    agglo::particle_state<true> state;
    agglo::bond_set generated;
    agglo::bond_state bonds;
    agglo::solid_bond law;
    agglo::breakage_monitor monitor;
    agglo::leapfrog integrator{dt};
    std::vector<std::uint64_t> steps_with_breaks;

    // The spheres from `pulled` on move along +x at 10 m/s; the bond before the first of them takes all the stretch.
    explicit chain(std::size_t pulled) {
        agglo::sphere_packing spheres;
        for (int k = 0; k < 8; ++k) spheres.push_back(agglo::vec3(k * spacing, 0.0, 0.0), radius);
        state = agglo::particle_state<true>(spheres, 2500.0);
        for (std::size_t k = 0; k < 8; ++k) {
            state.inverse_masses()[k] = 0.0;
            state.inverse_inertias()[k] = 0.0;
            if (k >= pulled) state.velocities()[k] = agglo::vec3(10.0, 0.0, 0.0);
        }
        for (std::uint32_t k = 0; k + 1 < 8; ++k)
            generated.push_back({k, k + 1, k == 0 ? 0.25e-3 : 0.2e-3, spacing - 2 * radius, 1e-12 * (k + 1)});
        bonds = agglo::bond_state(state, generated);
        double volume = 0.0;
        for (int k = 0; k < 8; ++k) volume += agglo::sphere_volume(radius);
        monitor = agglo::breakage_monitor(generated, volume, agglo::breakage_criterion{}, 0.22e-3);
    }

    // `steps` steps; the force handed to the monitor is the step number, so that its largest is known.
    void run(int steps) {
        for (int c = 0; c < steps; ++c) {
            const agglo::step_start start{integrator.time(), 2.0 * integrator.time(), 3.0 * integrator.time()};
            const std::size_t logged = bonds.breaks().size();
            integrator.step(state, [&](auto& s) {
                (void)agglo::accumulate_bond_forces(s, bonds, law, integrator.time(), integrator.dt());
            });
            if (bonds.breaks().size() != logged) steps_with_breaks.push_back(integrator.steps());
            const double force = monitor.breakage().detected ? 1e9 : static_cast<double>(integrator.steps());
            monitor.after_step(state, bonds, force, start, integrator.steps());
        }
    }
};

}  // namespace

TEST_CASE("breakage_monitor: a chain pulled apart in the middle breaks on the step its bond breaks") {
    chain c(4);
    c.run(400);
    REQUIRE(c.steps_with_breaks.size() == 1);
    const std::uint64_t step = c.steps_with_breaks.front();
    const agglo::primary_breakage& b = c.monitor.breakage();
    REQUIRE(b.detected);
    CHECK(b.step == step);
    // Dated by the start of the step it broke in; the largest force is the last step's before the forces of 1e9.
    const double start = static_cast<double>(step - 1) * dt;
    CHECK(b.time == Approx(start).epsilon(1e-12));
    CHECK(b.displacement == Approx(2.0 * start).epsilon(1e-12));
    CHECK(b.wall_work == Approx(3.0 * start).epsilon(1e-12));
    CHECK(b.max_force_before == static_cast<double>(step));
    CHECK(b.force_at_break == static_cast<double>(step));
    CHECK(b.fragments.n_fragments == 2);
    CHECK(b.fragments.largest_fragment_volume_fraction == Approx(0.5).epsilon(1e-12));
    CHECK(b.fragments.second_fragment_volume_fraction == Approx(0.5).epsilon(1e-12));
    // Bond 3 of 7 broke: one of seven by number, 4 of 28 parts by volume, thin (0.2 mm < 0.22 mm).
    CHECK(b.damage.n_broken == 1);
    CHECK(b.damage.damage_ratio == Approx(1.0 / 7.0).epsilon(1e-12));
    CHECK(b.damage.damage_ratio_volume == Approx(4.0 / 28.0).epsilon(1e-12));
    CHECK(b.damage.thin_broken_volume_fraction == Approx(4.0 / 28.0).epsilon(1e-12));
    CHECK(b.damage.thick_broken_volume_fraction == 0.0);
    CHECK(c.monitor.broken_bonds() == 1);
    CHECK(c.monitor.initial_bonds() == 7);
    CHECK(c.bonds.breaks().front().bond == 3);
}

TEST_CASE("breakage_monitor: a sphere shed from the end is debris, not breakage") {
    chain c(7);
    c.run(400);
    REQUIRE(c.steps_with_breaks.size() == 1);
    CHECK(c.monitor.broken_bonds() == 1);
    CHECK_FALSE(c.monitor.breakage().detected);
    CHECK(c.bonds.breaks().front().bond == 6);
}

TEST_CASE("breakage_monitor: a monitor restored from its checkpoint goes on as the one that wrote it") {
    chain whole(4), resumed(4);
    whole.run(400);
    resumed.run(20);
    agglo::io::binary_writer w;
    w(resumed.monitor);
    agglo::breakage_monitor copy;
    agglo::io::binary_reader r(w.bytes());
    r(copy);
    REQUIRE(r.at_end());
    // The monitor's bonds (radii, volumes) and criterion come from its construction, the rest from the archive.
    resumed.monitor = agglo::breakage_monitor(resumed.generated, 8 * agglo::sphere_volume(radius),
                                              agglo::breakage_criterion{}, 0.22e-3);
    agglo::io::binary_reader again(w.bytes());
    again(resumed.monitor);
    resumed.run(380);
    CHECK(resumed.monitor.breakage().step == whole.monitor.breakage().step);
    CHECK(resumed.monitor.breakage().damage.damage_ratio_volume == whole.monitor.breakage().damage.damage_ratio_volume);
    CHECK(resumed.monitor.broken_bonds() == whole.monitor.broken_bonds());
}

TEST_CASE("energy_account: the residual is what entered less what is there, term by term") {
    agglo::energy_account account;
    agglo::contact_energy first;
    first.normal_elastic = 2.0;
    first.damping_loss = 0.5;
    account.add_step(first, 1);  // the packing's overlaps: the opening balance
    CHECK(account.opening_balance() == 2.0);
    agglo::contact_energy second;
    second.normal_elastic = 3.0;
    second.tangential_elastic = 1.0;
    second.friction_loss = 0.25;
    second.rolling_loss = 0.125;
    account.add_step(second, 2);
    account.add_activation(0.75);
    CHECK(account.opening_balance() == 2.0);  // only the first step opens the account
    CHECK(account.contacts().stored() == 4.0);
    CHECK(account.contacts().dissipated() == 0.875);
    CHECK(account.entered(10.0) == 12.75);
    const agglo::bond_state no_bonds;
    const std::vector<agglo::vec3> positions;
    // kinetic 7 + stored 4 + dissipated 0.875 - (wall work 10 + opening 2 + activation 0.75)
    CHECK(account.residual(7.0, positions, no_bonds, agglo::solid_bond{}, 10.0) == Approx(-0.875).epsilon(1e-15));
}

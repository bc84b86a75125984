// A bond law with history of its own (bond_chunk_state::law_state, declared by state_columns): a fatigue bond, the
// solid bond that also breaks after a given number of evaluations in tension. Its columns must stay with their bonds
// through the compaction after breaks and through a checkpoint, and its decisions must reach the break log.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/experiments/bonded_dem.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/io/binary_archive.hpp>

#include "small_agglomerate.hpp"

#include <algorithm>
#include <vector>

namespace {

// Column 0: the evaluations the bond has spent in tension; column 1: its reference length, written at its first
// evaluation, by which a test tells whether the columns moved with their bonds.
struct fatigue_bond {
    static constexpr std::size_t state_columns = 2;
    agglo::solid_bond inner;
    double tension_evaluations_to_break;

    double evaluate(const agglo::bond_chunk_state& s, std::size_t m, agglo::bond_chunk& c, double spin_dt, double dt,
                    bool& any_break) const {
        const double dissipated = inner.evaluate(s, m, c, spin_dt, dt, any_break);
        for (std::size_t k = 0; k < m; ++k) {
            if (s.law_state[1][k] == 0.0) s.law_state[1][k] = s.length0[k];
            // The force on i is -k_n (L - L0) n plus shear normal to n: in tension it points from i towards j,
            // against d = x_i - x_j, which the law has just stored as the bond's previous axis.
            const double along = c.v[0][k] * s.previous[0][k] + c.v[1][k] * s.previous[1][k] +
                                 c.v[2][k] * s.previous[2][k];
            if (along < 0.0) s.law_state[0][k] += 1.0;
            if (s.law_state[0][k] >= tension_evaluations_to_break) {
                s.break_code[k] = static_cast<double>(static_cast<int>(s.break_code[k]) | 1);
                any_break = true;
            }
        }
        return dissipated;
    }
    [[nodiscard]] double elastic_energy(double radius, double length, double stretch, double shear_sq, double bend_sq,
                                        double twist) const {
        return inner.elastic_energy(radius, length, stretch, shear_sq, bend_sq, twist);
    }
};
static_assert(agglo::chunked_bond_law<fatigue_bond>);

// The small agglomerate thrown at a floor at 8 m/s, its bonds fatigue bonds.
agglo::bonded_dem<agglo::musen_hertz_mindlin, fatigue_bond> thrown(double tension_evaluations_to_break) {
    const auto& agg = agglo_test::small_agglomerate();
    const agglo::material glass{6e10, 0.21, 2500.0};
    const agglo::interaction contact{0.2, 0.05, 0.5};
    double r_min = 1.0, z_lo = 1.0;
    for (std::size_t i = 0; i < agg.spheres.size(); ++i) {
        r_min = std::min(r_min, agg.spheres.radii[i]);
        z_lo = std::min(z_lo, agg.spheres.centres[i].z() - agg.spheres.radii[i]);
    }
    agglo::particle_state<true> particles(agg.spheres, glass.density);
    for (auto& v : particles.velocities()) v = agglo::vec3(0, 0, -8.0);
    agglo::bonded_dem_options options;
    options.dt = 0.1 * agglo::rayleigh_time(glass, r_min);
    options.skin = 0.15 * r_min;
    return {std::move(particles),
            agglo::material_table(glass, contact),
            {agglo::plane_wall(agglo::vec3(0, 0, z_lo - 0.1 * r_min), agglo::vec3::UnitZ())},
            agglo::bond_state(agg.spheres, agg.bonds),
            options,
            agglo::musen_hertz_mindlin{},
            fatigue_bond{agglo::solid_bond(), tension_evaluations_to_break}};
}

bool columns_follow_their_bonds(const agglo::bond_state& bonds) {
    for (std::size_t k = 0; k < bonds.size(); ++k)
        if (bonds.law_state(1, k) != bonds.reference_length(k)) return false;
    return true;
}

}  // namespace

TEST_CASE("bond law state: a bond in tension breaks on the evaluation its own count reaches the limit") {
    // Two spheres moving apart at 1 mm/s: the bond stays in tension far longer than 40 steps (its stretch grows by
    // 1e-3 x dt a step, and the quarter period of the pair's vibration is some 1e4 steps), so the fatigue limit,
    // not the strength, breaks it. The first evaluation, at t = 0, finds it unstretched, so the count reaches 40 at
    // the 41st, whose positions are those of t = 40 dt.
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0.5e-3, 0, 0), 0.5e-3);
    spheres.push_back(agglo::vec3(-0.5e-3, 0, 0), 0.5e-3);
    agglo::particle_state<true> state(spheres, 2500.0);
    state.velocities()[0] = agglo::vec3(0.5e-3, 0, 0);
    state.velocities()[1] = agglo::vec3(-0.5e-3, 0, 0);
    const std::vector<std::pair<int, int>> pair{{0, 1}};
    agglo::bond_state bonds(spheres, pair, 0.4);
    const fatigue_bond law{agglo::solid_bond(), 40.0};
    const double dt = 1e-8;
    agglo::leapfrog integrator(dt);
    std::size_t steps_with_the_bond = 0;
    while (integrator.steps() < 100) {
        integrator.step(state, [&](agglo::particle_state<true>& s) {
            (void)agglo::accumulate_bond_forces(s, bonds, law, integrator.time(), dt);
        });
        if (bonds.size() == 1) {
            ++steps_with_the_bond;
            CHECK(bonds.law_state(0, 0) == static_cast<double>(integrator.steps() - 1));
        }
    }
    REQUIRE(bonds.breaks().size() == 1);
    CHECK(steps_with_the_bond == 40);
    CHECK(bonds.breaks()[0].time == Approx(40 * dt).epsilon(1e-12));
    CHECK(bonds.breaks()[0].criterion == agglo::bond_break_criterion::tensile);
}

TEST_CASE("bond law state: the columns stay with their bonds through breaks and a checkpoint") {
    auto scene = thrown(2500.0);
    std::size_t broken_before_checkpoint = 0;
    bool aligned = true;
    for (int k = 0; k < 3000; ++k) {
        (void)scene.step();
        aligned = aligned && columns_follow_their_bonds(scene.bonds());
    }
    broken_before_checkpoint = scene.bonds().breaks().size();
    CHECK(aligned);
    CHECK(scene.bonds().law_state_columns() == 2);
    // Some bonds broke (by fatigue: the same throw breaks none without the limit, below).
    CHECK(broken_before_checkpoint > 0);

    agglo::io::binary_writer out;
    scene.archive(out);
    for (int k = 0; k < 3000; ++k) (void)scene.step();
    auto resumed = thrown(2500.0);
    agglo::io::binary_reader in(out.bytes());
    resumed.archive(in);
    for (int k = 0; k < 3000; ++k) (void)resumed.step();
    REQUIRE(resumed.bonds().size() == scene.bonds().size());
    CHECK(scene.bonds().breaks().size() > broken_before_checkpoint);  // more broke after the checkpoint,
    CHECK(scene.bonds().size() > 0);                                   // and some are left to compare
    bool same = true;
    for (std::size_t k = 0; k < scene.bonds().size(); ++k)
        same = same && resumed.bonds().law_state(0, k) == scene.bonds().law_state(0, k) &&
               resumed.bonds().law_state(1, k) == scene.bonds().law_state(1, k);
    CHECK(same);
    CHECK(columns_follow_their_bonds(resumed.bonds()));
    CHECK(resumed.bonds().breaks().size() == scene.bonds().breaks().size());
}

TEST_CASE("bond law state: the law's limit decides, against the same law without it") {
    // With no limit the fatigue bond is the solid bond, whose strength this throw does not reach; with a limit of
    // 2500 evaluations in tension bonds break over the same 6000 steps.
    auto unlimited = thrown(1e300);
    auto limited = thrown(2500.0);
    for (int k = 0; k < 6000; ++k) {
        (void)unlimited.step();
        (void)limited.step();
    }
    CHECK(unlimited.bonds().breaks().empty());
    CHECK(limited.bonds().breaks().size() > 0);
}

TEST_CASE("bond law state: more columns than a bond state holds are refused by name") {
    agglo::bond_state bonds;
    CHECK_THROWS_WITH(bonds.reserve_law_state(agglo::max_law_state_columns + 1), Catch::Contains("state_columns"));
    CHECK_NOTHROW(bonds.reserve_law_state(agglo::max_law_state_columns));
}

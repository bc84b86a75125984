#include <catch2/catch.hpp>

#include <agglo/fragments/breakage_criterion.hpp>
#include <agglo/fragments/breakage_measures.hpp>
#include <agglo/fragments/fragments.hpp>

#include <cmath>
#include <numbers>
#include <vector>

namespace {
struct pair_bond {
    std::size_t i, j;
};

agglo::sphere_packing chain(std::size_t n, double r) {
    agglo::sphere_packing p;
    for (std::size_t k = 0; k < n; ++k) p.push_back(agglo::vec3(2.0 * r * static_cast<double>(k), 0, 0), r);
    return p;
}
std::vector<pair_bond> chain_bonds(std::size_t n) {
    std::vector<pair_bond> b;
    for (std::size_t k = 0; k + 1 < n; ++k) b.push_back({k, k + 1});
    return b;
}
}  // namespace

TEST_CASE("a chain cut in two: two fragments, labelled by volume, and broken") {
    const auto spheres = chain(10, 1.0);
    const auto bonds = chain_bonds(10);
    // Cut the bond between particles 5 and 6: fragments of 6 and 4 particles.
    const auto f = agglo::find_fragments(spheres, bonds, [](std::size_t k, const pair_bond&) { return k != 5; });
    REQUIRE(f.size() == 2);
    CHECK(f.particle_count[0] == 6);
    CHECK(f.particle_count[1] == 4);
    for (std::size_t i = 0; i < 10; ++i) CHECK(f.label[i] == (i <= 5 ? 0u : 1u));
    const auto s = agglo::evaluate_breakage(f, spheres.total_volume());
    CHECK(s.broken);
    CHECK(s.largest_fragment_volume_fraction == Approx(0.6).epsilon(1e-14));
    CHECK(s.second_fragment_volume_fraction == Approx(0.4).epsilon(1e-14));
    CHECK(s.rest_volume_fraction == Approx(0.0).margin(1e-14));
}

TEST_CASE("intact agglomerate is one fragment and not broken") {
    const auto spheres = chain(8, 1.0);
    const auto f = agglo::find_fragments(spheres, chain_bonds(8));
    REQUIRE(f.size() == 1);
    const auto s = agglo::evaluate_breakage(f, spheres.total_volume());
    CHECK_FALSE(s.broken);
    CHECK(s.largest_fragment_volume_fraction == Approx(1.0));
}

TEST_CASE("shedding debris only is not breakage, however much is shed") {
    // 20 particles in a chain; cut off three single particles and a pair at the end: 5 particles (25 %) of debris.
    const auto spheres = chain(20, 1.0);
    const auto bonds = chain_bonds(20);
    const auto f = agglo::find_fragments(spheres, bonds, [](std::size_t k, const pair_bond&) {
        return !(k == 14 || k == 15 || k == 16 || k == 18);
    });
    const auto s = agglo::evaluate_breakage(f, spheres.total_volume());
    CHECK(s.n_fragments == 1);
    CHECK(s.n_debris == 4);
    CHECK(s.largest_fragment_volume_fraction == Approx(15.0 / 20.0));
    CHECK_FALSE(s.broken);
    CHECK(s.debris_volume_fraction == Approx(5.0 / 20.0));
}

TEST_CASE("a split that keeps 90 % in the largest part is below the criterion") {
    // 10 + 4 + ... : largest 36 of 40 particles = 90 %, not below 90 %: not broken; 35 of 40 is.
    const auto spheres = chain(40, 1.0);
    const auto bonds = chain_bonds(40);
    auto cut_at = [&](std::size_t k_cut) {
        return agglo::evaluate_breakage(
            agglo::find_fragments(spheres, bonds, [k_cut](std::size_t k, const pair_bond&) { return k != k_cut; }),
            spheres.total_volume());
    };
    CHECK_FALSE(cut_at(35).broken);  // 36 + 4
    CHECK(cut_at(34).broken);        // 35 + 5
    agglo::breakage_criterion strict{0.95, 4};
    CHECK(agglo::evaluate_breakage(agglo::find_fragments(spheres, bonds,
                                                         [](std::size_t k, const pair_bond&) { return k != 35; }),
                                   spheres.total_volume(), strict)
              .broken);
    CHECK_THROWS_AS(agglo::evaluate_breakage(agglo::fragment_set{}, 1.0, {1.5, 4}), agglo::invalid_parameter);
}

TEST_CASE("with the volume outside debris as basis, debris no longer counts towards the loss") {
    // A chain of 40 equal particles cut into parts; cutting bond k separates particle k from k + 1.
    const auto spheres = chain(40, 1.0);
    const auto bonds = chain_bonds(40);
    const auto split = [&](std::vector<std::size_t> cuts, const agglo::breakage_criterion& c) {
        return agglo::evaluate_breakage(
            agglo::find_fragments(spheres, bonds,
                                  [&](std::size_t k, const pair_bond&) {
                                      return std::find(cuts.begin(), cuts.end(), k) == cuts.end();
                                  }),
            spheres.total_volume(), c);
    };
    agglo::breakage_criterion initial{0.9, 4, agglo::breakage_volume_basis::initial};
    agglo::breakage_criterion outside{0.9, 4, agglo::breakage_volume_basis::non_debris};
    // 35 + 1 + 4: the single particle (index 35) is debris; largest 35/40 = 87.5 % of all, 35/39 = 89.7 % of the rest.
    CHECK(split({34, 35}, initial).broken);
    CHECK(split({34, 35}, outside).broken);
    // 36 + 1 + 1 + 1 + 1 and no second part: never broken, however much debris.
    CHECK_FALSE(split({35, 36, 37, 38}, initial).broken);
    CHECK_FALSE(split({35, 36, 37, 38}, outside).broken);
    // 32 + 4 + 4 single particles of debris: 80 % of all, 32/36 = 88.9 % of the rest; at a threshold of 0.85 only
    // the initial basis calls it broken, since the debris no longer counts as lost.
    initial.largest_fraction = outside.largest_fraction = 0.85;
    const std::vector<std::size_t> cuts{31, 35, 36, 37, 38};
    CHECK(split(cuts, initial).broken);
    CHECK_FALSE(split(cuts, outside).broken);
    CHECK(split(cuts, outside).largest_fragment_volume_fraction == Approx(32.0 / 40.0));
}

TEST_CASE("work from a constructed force curve matches hand integration") {
    // F = k x on [0, 1] mm sampled coarsely: trapezoids are exact for a linear force, W(x) = k x^2 / 2.
    const double k = 2.0e4;
    std::vector<double> x, f;
    for (int i = 0; i <= 10; ++i) {
        x.push_back(1e-4 * i);
        f.push_back(k * x.back());
    }
    CHECK(agglo::integrate_work(x, f) == Approx(0.5 * k * 1e-6).epsilon(1e-12));
    CHECK(agglo::integrate_work(x, f, 0.55e-3) == Approx(0.5 * k * 0.55e-3 * 0.55e-3).epsilon(1e-12));
    // A triangle pulse F = 1 N peaking at x = 0.5: area 0.5 J.
    CHECK(agglo::integrate_work(std::vector<double>{0, 0.5, 1}, std::vector<double>{0, 1, 0}) == Approx(0.5));
    std::vector<double> t{0, 1, 2, 3}, force{1, 5, 2, 9};
    CHECK(agglo::max_force_until(t, force, 2.5) == 5.0);
    CHECK_THROWS_AS(agglo::integrate_work(std::vector<double>{0, 1}, std::vector<double>{0}), agglo::invalid_parameter);
}

TEST_CASE("damage ratios by number and volume, split into thin and thick bonds") {
    const std::vector<double> radius{0.1, 0.1, 0.2, 0.2}, volume{1, 1, 8, 8};
    const std::vector<bool> broken{true, false, true, false};
    const auto d = agglo::compute_bond_damage(radius, volume, broken, 0.15);
    CHECK(d.damage_ratio == 0.5);
    CHECK(d.damage_ratio_volume == Approx(9.0 / 18.0));
    CHECK(d.thin_broken_volume_fraction == Approx(1.0 / 18.0));
    CHECK(d.thick_broken_volume_fraction == Approx(8.0 / 18.0));
}

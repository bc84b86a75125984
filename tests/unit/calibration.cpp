#include <catch2/catch.hpp>

#include <agglo/bonds/bond_set.hpp>
#include <agglo/bonds/volume_calibration.hpp>
#include <agglo/core/error.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/geometry/bond_volume.hpp>
#include <agglo/graph/minimum_spanning_tree.hpp>
#include <agglo/graph/union_find.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

namespace {

constexpr double r_large = 5e-4, r_small = 2.5e-4;  // m

// Two radii in a ball of the given volume fraction; without overlap by random sequential addition, which jams near
// 0.3 in a small ball, so callers stay at or below 0.2 and a jammed draw fails the test instead of hanging it.
agglo::sphere_packing random_spheres(std::size_t n, std::uint64_t seed, bool overlap, double fraction) {
    agglo::rng g(seed);
    std::vector<double> radii(n);
    double volume = 0.0;
    for (double& r : radii) {
        r = g.uniform() < 0.3 ? r_large : r_small;
        volume += agglo::sphere_volume(r);
    }
    const double ball = std::cbrt(volume / fraction / (4.0 / 3.0 * std::numbers::pi));
    agglo::sphere_packing s;
    for (double r : radii) {
        for (int attempt = 0;; ++attempt) {
            REQUIRE(attempt < 100000);
            const agglo::vec3 x = (ball - r) * g.in_unit_ball();
            bool free = true;
            if (!overlap)
                for (std::size_t k = 0; k < s.size() && free; ++k) free = (x - s.centres[k]).norm() > r + s.radii[k];
            if (free) {
                s.push_back(x, r);
                break;
            }
        }
    }
    return s;
}

using edge_key = std::pair<std::uint32_t, std::uint32_t>;

// Brute force over all pairs, independent of the sweep: the volume of G(l) = MST(g) union {g <= l} summed anew
// for each l, with the public bond_volume.
struct brute_force_network {
    std::vector<agglo::weighted_edge> pairs;
    std::vector<double> volume;
    std::vector<char> in_tree;

    brute_force_network(const agglo::sphere_packing& s, double k_b) {
        for (std::uint32_t i = 0; i < s.size(); ++i)
            for (std::uint32_t j = i + 1; j < s.size(); ++j) {
                const double D = (s.centres[i] - s.centres[j]).norm();
                pairs.push_back({i, j, agglo::surface_gap(s.centres[i], s.radii[i], s.centres[j], s.radii[j])});
                volume.push_back(agglo::bond_volume(D, s.radii[i], s.radii[j],
                                                    agglo::bond_radius(s.radii[i], s.radii[j], k_b)));
            }
        in_tree.assign(pairs.size(), 0);
        for (std::size_t k : agglo::minimum_spanning_tree(s.size(), pairs).edges) in_tree[k] = 1;
    }
    [[nodiscard]] double volume_at(double l) const {
        double v = 0.0;
        for (std::size_t k = 0; k < pairs.size(); ++k)
            if (in_tree[k] || pairs[k].weight <= l) v += volume[k];
        return v;
    }
    [[nodiscard]] std::set<edge_key> edges_at(double l) const {
        std::set<edge_key> out;
        for (std::size_t k = 0; k < pairs.size(); ++k)
            if (in_tree[k] || pairs[k].weight <= l) out.emplace(pairs[k].i, pairs[k].j);
        return out;
    }
};

std::set<edge_key> keys(const agglo::bond_set& bonds) {
    std::set<edge_key> out;
    for (const auto& b : bonds) out.emplace(b.i, b.j);
    return out;
}

bool connected(std::size_t n, const agglo::bond_set& bonds) {
    agglo::union_find sets(n);
    for (const auto& b : bonds) sets.unite(b.i, b.j);
    return sets.count() <= 1;
}

}  // namespace

TEST_CASE("calibration is exact: no swept threshold comes closer to b_abs") {
    for (std::uint64_t seed : {71u, 72u, 73u, 74u}) {
        const bool overlap = seed % 2 == 0;
        const auto s = random_spheres(300, seed, overlap, overlap ? 0.5 : 0.2);
        for (double b : {0.02, 0.1, 0.3}) {
            INFO("seed " << seed << ", b = " << b);
            const agglo::bond_calibration_params params{b, 0.4};
            const auto result = agglo::calibrate_bonds(s, params);
            const auto& report = result.report;
            const brute_force_network brute(s, params.radius_factor);
            const double target = b * s.total_volume();
            // Sparse sets may need more binder for their spanning tree than b asks: then l* = 0 and the flag says so.
            CHECK(report.target_reached == (brute.volume_at(0.0) <= target));
            CHECK(report.target_volume == Approx(target).epsilon(1e-14));
            // Prefix sums in gap order against sums in pair order: ~1e4 terms, rounding below 1e-12 relative.
            CHECK(report.bond_volume == Approx(brute.volume_at(report.threshold_l)).epsilon(1e-12));
            CHECK(keys(result.bonds) == brute.edges_at(report.threshold_l));

            // Sweep: a grid over [0, 3 l*] and every distinct gap near l* (where the steps are).
            std::vector<double> sweep;
            for (int k = 0; k <= 300; ++k) sweep.push_back(3.0 * report.threshold_l * k / 300.0 + 1e-3 * r_small * k);
            for (const auto& e : brute.pairs)
                if (e.weight > 0.0 && std::abs(e.weight - report.threshold_l) < 0.2 * r_small) {
                    sweep.push_back(e.weight);
                    sweep.push_back(std::nextafter(e.weight, 0.0));
                }
            const double best = std::abs(report.bond_volume - target);
            for (double l : sweep) REQUIRE(best <= std::abs(brute.volume_at(l) - target) + 1e-12 * target);

            // No smaller threshold gives the same graph: l* is a gap of a bond (or 0).
            if (report.threshold_l > 0.0)
                CHECK(brute.edges_at(std::nextafter(report.threshold_l, 0.0)) != keys(result.bonds));
        }
    }
}

TEST_CASE("calibrated bonds: connected, consistent records and report") {
    const auto s = random_spheres(400, 81, true, 0.5);
    const agglo::bond_calibration_params params{};  // the paper's b = 0.1, k_b = 0.4
    CHECK(params.binder_ratio == 0.1);
    CHECK(params.radius_factor == 0.4);
    const auto result = agglo::calibrate_bonds(s, params);
    const auto& report = result.report;
    CHECK(report.connected);
    CHECK(connected(s.size(), result.bonds));
    CHECK(report.n_bonds == result.bonds.size());
    CHECK(report.n_spanning_tree_bonds == s.size() - 1);
    CHECK(report.n_candidates >= report.n_bonds);
    CHECK(report.candidate_gap >= report.threshold_l);
    CHECK(report.binder_ratio == Approx(report.bond_volume / s.total_volume()).epsilon(1e-14));
    CHECK(report.bond_volume == Approx(result.bonds.total_volume()).epsilon(1e-14));
    std::size_t beyond_threshold = 0;
    for (std::size_t k = 0; k < result.bonds.size(); ++k) {
        const auto& b = result.bonds[k];
        REQUIRE(b.i < b.j);
        if (k > 0) REQUIRE(std::make_pair(result.bonds[k - 1].i, result.bonds[k - 1].j) < std::make_pair(b.i, b.j));
        const double ri = s.radii[b.i], rj = s.radii[b.j];
        CHECK(b.radius == 0.4 * std::min(ri, rj));
        CHECK(b.gap == agglo::surface_gap(s.centres[b.i], ri, s.centres[b.j], rj));
        CHECK(b.volume == agglo::bond_volume((s.centres[b.i] - s.centres[b.j]).norm(), ri, rj, b.radius));
        beyond_threshold += b.gap > report.threshold_l ? 1 : 0;
    }
    CHECK(report.n_connectivity_bonds == beyond_threshold);
    const auto z = result.bonds.coordination_numbers(s.size());
    for (auto zi : z) CHECK(zi >= 1);

    // Deterministic: the same input gives the same bonds.
    const auto again = agglo::calibrate_bonds(s, params);
    REQUIRE(again.bonds.size() == result.bonds.size());
    for (std::size_t k = 0; k < result.bonds.size(); ++k) {
        CHECK(again.bonds[k].i == result.bonds[k].i);
        CHECK(again.bonds[k].j == result.bonds[k].j);
        CHECK(again.bonds[k].volume == result.bonds[k].volume);
    }
    CHECK(again.report.threshold_l == report.threshold_l);
}

TEST_CASE("equal gaps enter together: a cubic lattice has only whole shells of bonds") {
    // 5 x 5 x 5 spheres of radius 0.5 on a lattice of spacing 1.25 (both exact in binary, so every nearest-neighbour
    // gap is exactly 0.25): 124 tree bonds, 300 nearest-neighbour pairs, next shell at gap 1.25 sqrt 2 - 1.
    agglo::sphere_packing s;
    for (int x = 0; x < 5; ++x)
        for (int y = 0; y < 5; ++y)
            for (int z = 0; z < 5; ++z) s.push_back(agglo::vec3(1.25 * x, 1.25 * y, 1.25 * z), 0.5);
    const double v = agglo::bond_volume(1.25, 0.5, 0.5, 0.2);
    const auto ratio = [&](double bonds) { return bonds * v / s.total_volume(); };

    const auto closer_to_all = agglo::calibrate_bonds(s, {ratio(290.0), 0.4});
    CHECK(closer_to_all.report.n_bonds == 300);
    CHECK(closer_to_all.report.threshold_l == 0.25);
    CHECK(closer_to_all.report.n_connectivity_bonds == 0);
    CHECK(closer_to_all.report.target_reached);

    const auto closer_to_tree = agglo::calibrate_bonds(s, {ratio(200.0), 0.4});
    CHECK(closer_to_tree.report.n_bonds == 124);
    CHECK(closer_to_tree.report.threshold_l == 0.0);
    CHECK(closer_to_tree.report.n_connectivity_bonds == 124);
    CHECK(connected(s.size(), closer_to_tree.bonds));
}

TEST_CASE("unreachable targets are reported with the ratio achieved") {
    // A chain of spheres 2 radii apart: the spanning tree alone holds about 22 % binder, above b = 0.1.
    agglo::sphere_packing chain;
    for (int k = 0; k < 10; ++k) chain.push_back(agglo::vec3(4e-3 * k, 0, 0), 1e-3);
    const auto sparse = agglo::calibrate_bonds(chain, {});
    CHECK_FALSE(sparse.report.target_reached);
    CHECK(sparse.report.threshold_l == 0.0);
    CHECK(sparse.report.n_bonds == 9);
    CHECK(sparse.report.connected);
    const double tree_volume = 9 * agglo::bond_volume(4e-3, 1e-3, 1e-3, 0.4e-3);
    CHECK(sparse.report.binder_ratio == Approx(tree_volume / chain.total_volume()).epsilon(1e-13));
    CHECK(sparse.report.binder_ratio > 0.1);

    // Far too much binder asked for: every pair is bonded and the target is still not met.
    const auto s = random_spheres(60, 91, true, 0.4);
    const auto greedy = agglo::calibrate_bonds(s, {1000.0, 0.4});
    CHECK_FALSE(greedy.report.target_reached);
    CHECK(greedy.report.n_bonds == 60 * 59 / 2);
    CHECK(greedy.report.binder_ratio < 1000.0);
}

TEST_CASE("calibration: degenerate sets and invalid parameters") {
    const agglo::sphere_packing none;
    const auto empty = agglo::calibrate_bonds(none, {});
    CHECK(empty.bonds.empty());
    CHECK(empty.report.connected);
    CHECK(empty.report.target_reached);

    agglo::sphere_packing one;
    one.push_back(agglo::vec3::Zero(), 1e-3);
    const auto single = agglo::calibrate_bonds(one, {});
    CHECK(single.bonds.empty());
    CHECK(single.report.connected);
    CHECK_FALSE(single.report.target_reached);

    const auto s = random_spheres(20, 3, true, 0.4);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(agglo::calibrate_bonds(s, {0.0, 0.4}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::calibrate_bonds(s, {-0.1, 0.4}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::calibrate_bonds(s, {nan, 0.4}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::calibrate_bonds(s, {0.1, 0.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::calibrate_bonds(s, {0.1, 1.5}), agglo::invalid_parameter);
    CHECK_NOTHROW(agglo::calibrate_bonds(s, {0.1, 1.0}));
    auto bad = s;
    bad.radii[4] = -1e-3;
    CHECK_THROWS_AS(agglo::calibrate_bonds(bad, {}), agglo::invalid_parameter);
    bad = s;
    bad.centres[2].x() = nan;
    CHECK_THROWS_AS(agglo::calibrate_bonds(bad, {}), agglo::invalid_parameter);
}

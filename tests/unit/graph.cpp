#include <catch2/catch.hpp>

#include <agglo/core/error.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/geometry/bond_volume.hpp>
#include <agglo/graph/bond_network.hpp>
#include <agglo/graph/minimum_spanning_tree.hpp>
#include <agglo/graph/relative_neighborhood.hpp>
#include <agglo/spatial/kdtree.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>
#include <vector>

namespace {

constexpr double r_large = 5e-4, r_small = 2.5e-4;  // the paper's primary radii, m

// Spheres of two radii in a ball sized for the given volume fraction. Without overlap they are placed by random
// sequential addition (a new sphere is redrawn until it touches none); in a small ball that jams near 0.3, so
// callers stay at or below 0.2, and a jammed draw fails the test instead of hanging it.
agglo::sphere_packing random_spheres(std::size_t n, std::uint64_t seed, bool overlap, double fraction) {
    agglo::rng g(seed);
    std::vector<double> radii(n);
    double volume = 0.0;
    for (double& r : radii) {
        r = g.uniform() < 0.3 ? r_large : r_small;
        volume += agglo::sphere_volume(r);
    }
    const double ball = std::cbrt(volume / fraction / (4.0 / 3.0 * 3.141592653589793));
    agglo::sphere_packing s;
    for (double r : radii) {
        for (int attempt = 0;; ++attempt) {
            REQUIRE(attempt < 100000);
            const agglo::vec3 x = (ball - r) * g.in_unit_ball();
            bool free = true;
            if (!overlap)
                for (std::size_t k = 0; k < s.size() && free; ++k)
                    free = (x - s.centres[k]).norm() > r + s.radii[k];
            if (free) {
                s.push_back(x, r);
                break;
            }
        }
    }
    return s;
}

double gap(const agglo::sphere_packing& s, std::size_t i, std::size_t j) {
    return agglo::surface_gap(s.centres[i], s.radii[i], s.centres[j], s.radii[j]);
}

std::vector<agglo::weighted_edge> all_pairs(const agglo::sphere_packing& s) {
    std::vector<agglo::weighted_edge> e;
    for (std::uint32_t i = 0; i < s.size(); ++i)
        for (std::uint32_t j = i + 1; j < s.size(); ++j) e.push_back({i, j, gap(s, i, j)});
    return e;
}

using edge_key = std::pair<std::uint32_t, std::uint32_t>;

template <class Edges>
std::set<edge_key> keys(const Edges& edges, const std::vector<std::size_t>& indices) {
    std::set<edge_key> out;
    for (std::size_t k : indices) out.emplace(std::min(edges[k].i, edges[k].j), std::max(edges[k].i, edges[k].j));
    return out;
}

// O(n^3) oracle: the RNG of the complete graph under d.
template <class Distance>
std::set<edge_key> brute_force_rng(std::size_t n, Distance d) {
    std::set<edge_key> out;
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = i + 1; j < n; ++j) {
            const double dij = d(i, j);
            bool empty_lune = true;
            for (std::size_t k = 0; k < n && empty_lune; ++k)
                if (k != i && k != j && std::max(d(i, k), d(j, k)) < dij) empty_lune = false;
            if (empty_lune) out.emplace(i, j);
        }
    return out;
}

// O(n^2) oracle independent of Kruskal: Prim's algorithm on the complete graph weighted by the gap.
double prim_total_gap(const agglo::sphere_packing& s) {
    const std::size_t n = s.size();
    std::vector<double> best(n, std::numeric_limits<double>::infinity());
    std::vector<char> done(n, 0);
    best[0] = 0.0;
    double total = 0.0;
    for (std::size_t step = 0; step < n; ++step) {
        std::size_t v = n;
        for (std::size_t k = 0; k < n; ++k)
            if (!done[k] && (v == n || best[k] < best[v])) v = k;
        done[v] = 1;
        total += best[v];
        for (std::size_t k = 0; k < n; ++k)
            if (!done[k]) best[k] = std::min(best[k], gap(s, v, k));
    }
    return total;
}

// Smallest g_c, among doublings of r_small / 4, for which the candidate graph is connected.
double connecting_gap(const agglo::sphere_packing& s) {
    double g_c = r_small / 4;
    while (!agglo::minimum_spanning_tree(s.size(), agglo::sphere_pairs_within_gap(s, g_c)).connected()) g_c *= 2;
    return g_c;
}

}  // namespace

TEST_CASE("kdtree radius search equals a brute-force scan, the ball is closed") {
    const auto s = random_spheres(500, 11, true, 0.4);
    const agglo::kdtree<agglo::sphere_packing> tree(s);
    CHECK(tree.size() == 500);
    agglo::rng g(5);
    for (int q = 0; q < 50; ++q) {
        const agglo::vec3 centre = 3e-3 * g.in_unit_ball();
        const double radius = g.uniform(0.0, 2e-3);
        std::vector<std::pair<std::size_t, double>> expected;
        for (std::size_t j = 0; j < s.size(); ++j) {
            const double d2 = (s.centres[j] - centre).squaredNorm();
            if (d2 <= radius * radius) expected.emplace_back(j, d2);
        }
        const auto found = tree.radius_search(centre, radius);
        REQUIRE(found.size() == expected.size());
        for (std::size_t k = 0; k < found.size(); ++k) {
            CHECK(found[k].first == expected[k].first);
            // nanoflann sums the same three squares; allow a few ulps for a different summation order.
            CHECK(found[k].second == Approx(expected[k].second).epsilon(1e-14).margin(1e-30));
        }
    }
    // A point exactly on the sphere of the query radius is found (closed ball), distance 1.25 exact in binary.
    agglo::sphere_packing two;
    two.push_back(agglo::vec3(0, 0, 0), 1.0);
    two.push_back(agglo::vec3(1.25, 0, 0), 1.0);
    const agglo::kdtree<agglo::sphere_packing> small(two);
    CHECK(small.radius_search(agglo::vec3::Zero(), 1.25).size() == 2);
    CHECK(small.radius_search(agglo::vec3::Zero(), 1.2).size() == 1);
    const agglo::sphere_packing none;
    CHECK(agglo::kdtree<agglo::sphere_packing>(none).radius_search(agglo::vec3::Zero(), 1.0).empty());
    CHECK_THROWS_AS(small.radius_search(agglo::vec3::Zero(), -1.0), agglo::invalid_parameter);
}

TEST_CASE("candidate pairs are exactly the pairs with gap <= g_c") {
    for (bool overlap : {false, true}) {
        const auto s = random_spheres(400, overlap ? 21 : 22, overlap, overlap ? 0.5 : 0.2);
        for (double g_c : {0.0, 0.3 * r_small, 2.0 * r_large}) {
            const auto candidates = agglo::sphere_pairs_within_gap(s, g_c);
            std::set<edge_key> expected, found;
            for (const auto& e : all_pairs(s))
                if (e.weight <= g_c) expected.emplace(e.i, e.j);
            for (const auto& e : candidates) {
                CHECK(e.i < e.j);
                CHECK(e.weight == gap(s, e.i, e.j));
                found.emplace(e.i, e.j);
            }
            CHECK(found.size() == candidates.size());  // no duplicates
            CHECK(found == expected);
        }
    }
    const auto s = random_spheres(10, 1, true, 0.3);
    CHECK_THROWS_AS(agglo::sphere_pairs_within_gap(s, -1.0), agglo::invalid_parameter);
    auto bad = s;
    bad.radii[3] = 0.0;
    CHECK_THROWS_AS(agglo::sphere_pairs_within_gap(bad, 1e-4), agglo::invalid_parameter);
}

TEST_CASE("RNG under the paper's d_l equals an O(n^3) brute force over all pairs") {
    for (std::uint64_t seed : {31u, 32u, 33u}) {
        const bool overlap = seed != 32;
        const auto s = random_spheres(120, seed, overlap, overlap ? 0.45 : 0.2);
        const auto complete = all_pairs(s);
        for (double l : {0.0, 0.1 * r_small, 0.5 * r_small, 2.0 * r_large}) {
            const agglo::threshold_gap_distance<agglo::sphere_packing> d(s, l);
            const auto oracle = brute_force_rng(s.size(), d);

            // Over the complete graph the restricted RNG is the RNG.
            CHECK(keys(complete, agglo::relative_neighborhood_graph(s.size(), complete, d)) == oracle);

            // Over the candidates {g <= g_c}, g_c >= l, it is exactly the RNG edges with g <= g_c (header's claim).
            const double g_c = l + 0.6 * r_small;
            const auto candidates = agglo::sphere_pairs_within_gap(s, g_c);
            std::set<edge_key> oracle_within;
            for (const auto& k : oracle)
                if (gap(s, k.first, k.second) <= g_c) oracle_within.insert(k);
            CHECK(keys(candidates, agglo::relative_neighborhood_graph(s.size(), candidates, d)) == oracle_within);
        }
    }
}

TEST_CASE("RNG under a general distance: Euclidean centre distance on points") {
    const auto s = random_spheres(150, 41, true, 0.4);
    const auto centre_distance = [&](std::size_t i, std::size_t j) { return (s.centres[i] - s.centres[j]).norm(); };
    const auto complete = all_pairs(s);
    CHECK(keys(complete, agglo::relative_neighborhood_graph(s.size(), complete, centre_distance)) ==
          brute_force_rng(s.size(), centre_distance));
    // Self-loops are dropped; endpoints out of range throw.
    const std::vector<agglo::weighted_edge> loop{{2, 2, 0.0}, {0, 1, 0.0}};
    CHECK(agglo::relative_neighborhood_graph(3, loop, centre_distance) == std::vector<std::size_t>{1});
    const std::vector<agglo::weighted_edge> outside{{0, 9, 0.0}};
    CHECK_THROWS_AS(agglo::relative_neighborhood_graph(3, outside, centre_distance), agglo::invalid_parameter);
}

TEST_CASE("MST over connected candidates has the weight of Prim's tree over the complete graph") {
    for (std::uint64_t seed : {51u, 52u, 53u, 54u}) {
        const bool overlap = seed % 2 == 0;
        const auto s = random_spheres(300, seed, overlap, overlap ? 0.45 : 0.2);
        const double g_c = connecting_gap(s);
        const auto candidates = agglo::sphere_pairs_within_gap(s, g_c);
        const auto forest = agglo::minimum_spanning_tree(s.size(), candidates);
        REQUIRE(forest.connected());
        CHECK(forest.components == 1);
        CHECK(forest.edges.size() == s.size() - 1);
        // Sums of ~300 gaps of either sign taken in different orders: rounding 300 * 2^-53 relative to the sum of
        // |g| (bounded by 300 * 1 mm) stays below 1e-15 m; 1e-12 m is far below any gap difference that matters.
        CHECK(forest.total_weight == Approx(prim_total_gap(s)).margin(1e-12));

        // Kruskal over the candidates equals Kruskal over every pair (the candidates hold the whole MST).
        const auto complete = all_pairs(s);
        const auto full = agglo::minimum_spanning_tree(s.size(), complete);
        CHECK(keys(candidates, forest.edges) == keys(complete, full.edges));

        // The MST lies in the RNG of the same weights (Toussaint), here the signed gap itself.
        const auto gap_distance = [&](std::size_t i, std::size_t j) { return gap(s, i, j); };
        const auto rng = keys(candidates, agglo::relative_neighborhood_graph(s.size(), candidates, gap_distance));
        for (const auto& k : keys(candidates, forest.edges)) CHECK(rng.count(k) == 1);
    }
}

TEST_CASE("MST reports components and breaks ties deterministically") {
    // Two triangles and an isolated vertex: 3 components, 4 tree edges.
    const std::vector<agglo::weighted_edge> edges{{0, 1, 1.0}, {1, 2, 2.0}, {0, 2, 3.0},
                                                  {3, 4, 1.0}, {4, 5, 1.0}, {3, 5, 1.0}};
    const auto forest = agglo::minimum_spanning_tree(7, edges);
    CHECK(forest.components == 3);
    CHECK_FALSE(forest.connected());
    CHECK(forest.edges.size() == 4);
    CHECK(forest.total_weight == 5.0);
    // Equal weights go by (min endpoint, max endpoint): (3,4) then (3,5); (4,5) closes a cycle.
    CHECK(std::set<std::size_t>(forest.edges.begin(), forest.edges.end()) == std::set<std::size_t>{0, 1, 3, 5});
    CHECK(agglo::minimum_spanning_tree(0, {}).components == 0);
    CHECK(agglo::minimum_spanning_tree(1, {}).connected());
    const std::vector<agglo::weighted_edge> nan_edge{{0, 1, std::numeric_limits<double>::quiet_NaN()}};
    CHECK_THROWS_AS(agglo::minimum_spanning_tree(2, nan_edge), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::minimum_spanning_tree(1, nan_edge), agglo::invalid_parameter);
}

TEST_CASE("bond network: the paper's RNG construction equals MST(g) union {g <= l}") {
    for (std::uint64_t seed : {61u, 62u, 63u, 64u}) {
        const bool overlap = seed % 2 == 1;
        const auto s = random_spheres(400, seed, overlap, overlap ? 0.5 : 0.2);
        const double g_c = std::max(connecting_gap(s), r_large);
        const auto candidates = agglo::sphere_pairs_within_gap(s, g_c);
        for (double l : {0.0, 0.05 * r_small, 0.2 * r_small, 0.5 * r_small, r_large}) {
            const auto fast = agglo::bond_network(s.size(), candidates, l);
            const auto paper = agglo::bond_network_via_rng(s, candidates, l);
            CHECK(fast.edges == paper.edges);
            CHECK(fast.connected());
            CHECK(paper.connected());
            CHECK(fast.spanning_tree_edges == s.size() - 1);
            CHECK(fast.connectivity_edges == paper.connectivity_edges);

            // And both equal the definition evaluated on all pairs: MST of the complete graph plus {g <= l}.
            const auto complete = all_pairs(s);
            std::set<edge_key> expected = keys(complete, agglo::minimum_spanning_tree(s.size(), complete).edges);
            std::size_t connectivity = 0;
            for (const auto& k : expected) connectivity += gap(s, k.first, k.second) > l ? 1 : 0;
            for (const auto& e : complete)
                if (e.weight <= l) expected.emplace(e.i, e.j);
            CHECK(keys(candidates, fast.edges) == expected);
            CHECK(fast.connectivity_edges == connectivity);
        }
    }
    const std::vector<agglo::weighted_edge> none;
    CHECK_THROWS_AS(agglo::bond_network(3, none, -1.0), agglo::invalid_parameter);
}

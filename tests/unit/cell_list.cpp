#include <catch2/catch.hpp>

#include <agglo/core/error.hpp>
#include <agglo/core/random.hpp>
#include <agglo/spatial/cell_list.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>
#include <vector>

namespace {

using agglo::vec3;
using pair_key = std::pair<std::uint32_t, std::uint32_t>;

std::map<pair_key, int> visited_pairs(const agglo::cell_list& cells) {
    std::map<pair_key, int> seen;
    cells.for_each_candidate_pair([&](std::uint32_t i, std::uint32_t j) { ++seen[{std::min(i, j), std::max(i, j)}]; });
    return seen;
}

// Brute-force oracle: every pair closer than h must be visited, and every visited pair exactly once, never (i, i).
void check_against_brute_force(const std::vector<vec3>& points, double h) {
    agglo::cell_list cells;
    cells.build(points, h);
    const auto seen = visited_pairs(cells);
    for (const auto& [key, count] : seen) {
        INFO("pair " << key.first << ", " << key.second);
        CHECK(key.first != key.second);
        CHECK(count == 1);
        CHECK(key.second < points.size());
    }
    std::size_t close = 0;
    for (std::size_t i = 0; i < points.size(); ++i)
        for (std::size_t j = i + 1; j < points.size(); ++j) {
            if ((points[i] - points[j]).norm() >= h) continue;
            ++close;
            INFO("close pair " << i << ", " << j << " at distance " << (points[i] - points[j]).norm());
            CHECK(seen.count({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)}) == 1);
        }
    // The test would prove nothing if the points were too sparse to have close pairs.
    if (points.size() > 50) CHECK(close > 0);

    // for_each_near from a few probe points, some of them far outside the points' bounding box.
    agglo::rng g(99);
    for (int probe = 0; probe < 20; ++probe) {
        const vec3 base = points.empty() ? vec3::Zero() : points[g.below(points.size())];
        const vec3 p = base + 2.0 * h * g.in_unit_ball();
        std::vector<int> hits(points.size(), 0);
        cells.for_each_near(p, [&](std::uint32_t j) { ++hits[j]; });
        for (std::size_t j = 0; j < points.size(); ++j) {
            CHECK(hits[j] <= 1);
            if ((points[j] - p).norm() < h) CHECK(hits[j] == 1);
        }
    }
}

std::vector<vec3> uniform_points(std::uint64_t seed, std::size_t n, double box) {
    agglo::rng g(seed);
    std::vector<vec3> points(n);
    for (vec3& p : points) p = vec3(g.uniform(0.0, box), g.uniform(0.0, box), g.uniform(0.0, box));
    return points;
}

}  // namespace

TEST_CASE("cell_list visits every close pair exactly once on uniform random points (vs brute force)") {
    for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
        INFO("seed " << seed);
        check_against_brute_force(uniform_points(seed, 600, 1.0), 0.09);
    }
    // A cell size larger than the box: one cell holds everything.
    check_against_brute_force(uniform_points(6, 200, 1.0), 3.0);
    // Negative coordinates and an offset box.
    auto shifted = uniform_points(7, 500, 2.0);
    for (vec3& p : shifted) p -= vec3(5.0, -3.0, 1.0);
    check_against_brute_force(shifted, 0.17);
}

TEST_CASE("cell_list handles clustered points and far outliers") {
    agglo::rng g(11);
    std::vector<vec3> points;
    // Three tight clusters (many points per cell) plus outliers far from them, which stretch the grid.
    for (const vec3& centre : {vec3(0, 0, 0), vec3(0.3, 0.0, 0.0), vec3(5.0, 5.0, 5.0)})
        for (int k = 0; k < 150; ++k) points.push_back(centre + 0.05 * g.in_unit_ball());
    points.push_back(vec3(-40.0, 3.0, 2.0));
    points.push_back(vec3(60.0, -70.0, 80.0));
    check_against_brute_force(points, 0.02);
    check_against_brute_force(points, 0.3);
}

TEST_CASE("cell_list enlarges the cells instead of exceeding max_cells, and still finds close pairs") {
    // Extent 1e6 with h = 1e-3 would need 1e27 cells.
    std::vector<vec3> points = uniform_points(21, 300, 1.0);
    points.push_back(vec3(1e6, 1e6, 1e6));
    points.push_back(vec3(1e6, 1e6, 1e6 + 5e-4));
    agglo::cell_list cells;
    cells.build(points, 1e-3);
    const auto dims = cells.dims();
    CHECK(static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * static_cast<double>(dims[2]) <=
          static_cast<double>(agglo::cell_list::max_cells));
    CHECK(cells.cell_size() > 1e-3);
    check_against_brute_force(points, 1e-3);
    CHECK(visited_pairs(cells).count({300u, 301u}) == 1);
}

TEST_CASE("cell_list: a single point, coincident points and empty input") {
    agglo::cell_list cells;
    cells.build(std::vector<vec3>{}, 1.0);
    CHECK(visited_pairs(cells).empty());
    int near = 0;
    cells.for_each_near(vec3(1, 2, 3), [&](std::uint32_t) { ++near; });
    CHECK(near == 0);
    CHECK(cells.cell_order().empty());

    const std::vector<vec3> one{vec3(0.5, -2.0, 7.0)};
    cells.build(one, 0.1);
    CHECK(visited_pairs(cells).empty());
    cells.for_each_near(vec3(0.52, -2.0, 7.0), [&](std::uint32_t j) { near += j == 0 ? 1 : 100; });
    CHECK(near == 1);
    // A probe far away is clamped to the boundary cell: it may see the point but must not crash or miss close ones.
    cells.for_each_near(vec3(1e9, -1e9, 0.0), [&](std::uint32_t) {});

    const std::vector<vec3> same(5, vec3(1.0, 1.0, 1.0));
    check_against_brute_force(same, 0.5);
    cells.build(same, 0.5);
    CHECK(visited_pairs(cells).size() == 10);
}

TEST_CASE("cell_list: cell_order is a permutation grouped by cell") {
    const auto points = uniform_points(31, 400, 1.0);
    agglo::cell_list cells;
    cells.build(points, 0.1);
    std::vector<std::uint32_t> order(cells.cell_order().begin(), cells.cell_order().end());
    std::sort(order.begin(), order.end());
    for (std::size_t k = 0; k < order.size(); ++k) CHECK(order[k] == k);
}

TEST_CASE("cell_list rejects bad input") {
    agglo::cell_list cells;
    const std::vector<vec3> points{vec3::Zero(), vec3::Ones()};
    CHECK_THROWS_AS(cells.build(points, 0.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(cells.build(points, -1.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(cells.build(points, std::numeric_limits<double>::quiet_NaN()), agglo::invalid_parameter);
    const std::vector<vec3> bad{vec3::Zero(), vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)};
    CHECK_THROWS_AS(cells.build(bad, 1.0), agglo::numerical_instability);
    const std::vector<vec3> huge{vec3(-1e308, 0.0, 0.0), vec3(1e308, 0.0, 0.0)};
    CHECK_THROWS_AS(cells.build(huge, 1.0), agglo::numerical_instability);
}

TEST_CASE("cell_list shells visit every point once, outwards, each no nearer than the shell's bound") {
    // A dense cluster and far outliers, which the grid box leaves out and clamps into its boundary cells; probes
    // inside the cluster, at its edge and among the outliers.
    agglo::rng g(21);
    std::vector<vec3> points;
    for (int k = 0; k < 3000; ++k) points.push_back(g.in_unit_ball());
    for (int k = 0; k < 12; ++k) points.push_back(40.0 * g.in_unit_ball().normalized());
    agglo::cell_list cells;
    const double h = 0.1;
    cells.build(points, h);
    for (const vec3& probe : {vec3(0.0, 0.0, 0.0), vec3(0.95, 0.1, -0.2), points[3003], vec3(-60.0, 5.0, 1.0)}) {
        std::vector<int> shell_of(points.size(), -1);
        std::int64_t shell = 0;
        for (; cells.for_each_in_shell(probe, shell, [&](std::uint32_t j) {
                 CHECK(shell_of[j] == -1);
                 shell_of[j] = static_cast<int>(shell);
             });
             ++shell) {
        }
        for (std::size_t j = 0; j < points.size(); ++j) {
            REQUIRE(shell_of[j] >= 0);
            // Outside shells 0 .. s - 1 lies at least (s - 1) h away.
            CHECK((points[j] - probe).norm() >= static_cast<double>(shell_of[j] - 1) * h * (1.0 - 1e-12));
        }
        CHECK(!cells.for_each_in_shell(probe, shell + 1, [](std::uint32_t) { FAIL("a point beyond the last shell"); }));
    }
}

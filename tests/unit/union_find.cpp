#include <catch2/catch.hpp>

#include <agglo/core/error.hpp>
#include <agglo/core/random.hpp>
#include <agglo/graph/union_find.hpp>

#include <cstdint>
#include <queue>
#include <utility>
#include <vector>

TEST_CASE("union_find: singletons, unions, set sizes and labels") {
    agglo::union_find sets(6);
    CHECK(sets.size() == 6);
    CHECK(sets.count() == 6);
    for (std::size_t i = 0; i < 6; ++i) {
        CHECK(sets.find(i) == i);
        CHECK(sets.set_size(i) == 1);
    }
    CHECK(sets.unite(0, 3));
    CHECK(sets.unite(4, 3));
    CHECK_FALSE(sets.unite(0, 4));  // already one set
    CHECK(sets.unite(1, 5));
    CHECK(sets.count() == 3);
    CHECK(sets.same(0, 4));
    CHECK(sets.same(1, 5));
    CHECK_FALSE(sets.same(0, 1));
    CHECK(sets.set_size(4) == 3);
    CHECK(sets.set_size(5) == 2);
    CHECK(sets.set_size(2) == 1);
    // Labels number the sets by their smallest element: {0,3,4} -> 0, {1,5} -> 1, {2} -> 2.
    CHECK(sets.labels() == std::vector<std::uint32_t>{0, 1, 2, 0, 0, 1});

    sets.reset(2);
    CHECK(sets.size() == 2);
    CHECK(sets.count() == 2);
    CHECK_FALSE(sets.same(0, 1));
}

TEST_CASE("union_find: out-of-range elements throw instead of reading outside") {
    agglo::union_find sets(3);
    CHECK_THROWS_AS(sets.find(3), agglo::invalid_parameter);
    CHECK_THROWS_AS(sets.unite(0, 7), agglo::invalid_parameter);
    agglo::union_find empty;
    CHECK(empty.count() == 0);
    CHECK(empty.labels().empty());
    CHECK_THROWS_AS(empty.find(0), agglo::invalid_parameter);
}

TEST_CASE("union_find: components equal a breadth-first labelling of random graphs") {
    for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
        agglo::rng g(seed);
        const std::size_t n = 3000;
        // Below, at and above the giant-component threshold of a random graph (m = n/2).
        const std::size_t m = n * (seed % 3 + 1) / 3;
        std::vector<std::pair<std::size_t, std::size_t>> edges;
        std::vector<std::vector<std::size_t>> adjacency(n);
        for (std::size_t k = 0; k < m; ++k) {
            const std::size_t a = g.below(n), b = g.below(n);
            edges.emplace_back(a, b);
            adjacency[a].push_back(b);
            adjacency[b].push_back(a);
        }
        agglo::union_find sets(n);
        for (const auto& [a, b] : edges) sets.unite(a, b);

        // Oracle: BFS from each unlabelled vertex in index order gives the same first-appearance numbering.
        constexpr std::uint32_t unset = UINT32_MAX;
        std::vector<std::uint32_t> bfs(n, unset);
        std::vector<std::size_t> component_size;
        std::uint32_t next = 0;
        for (std::size_t s = 0; s < n; ++s) {
            if (bfs[s] != unset) continue;
            std::queue<std::size_t> q;
            q.push(s);
            bfs[s] = next;
            std::size_t size = 0;
            while (!q.empty()) {
                const std::size_t v = q.front();
                q.pop();
                ++size;
                for (std::size_t w : adjacency[v])
                    if (bfs[w] == unset) {
                        bfs[w] = next;
                        q.push(w);
                    }
            }
            component_size.push_back(size);
            ++next;
        }
        CHECK(sets.count() == next);
        CHECK(sets.labels() == bfs);
        for (std::size_t v = 0; v < n; ++v) REQUIRE(sets.set_size(v) == component_size[bfs[v]]);
    }
}

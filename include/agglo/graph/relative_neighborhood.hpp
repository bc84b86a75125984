// Relative neighbourhood graph (Toussaint 1980, "The relative neighbourhood graph of a finite planar set", Pattern
// Recognition 12:261; the paper's ref. [30], step 1 of section 2.1.3) under a general symmetric distance d(i, j),
// restricted to a candidate edge set: candidate (i, j) is kept iff there is no vertex k with
//     max(d(i, k), d(j, k)) < d(i, j)
// (no k in the "lune" of i and j). The RNG contains a minimum spanning tree of the complete graph under d.
//
// Exactness. Only common candidate neighbours k of i and j are tested. That is exact whenever the candidates are
// all pairs with d <= c for some cutoff c: a k in the lune of a candidate (i, j) has d(i, k) < d(i, j) <= c and
// d(j, k) < c, so both (i, k) and (j, k) are candidates. The result is then exactly the set of RNG edges with
// d <= c. For the paper's d_l = max(0, g - l) over candidates {g <= g_c} with g_c >= l this holds with
// c = g_c - l. With fewer candidates (a k-nearest list, say) the result is a superset of the RNG's edges among them.
//
// Cost: one d call per candidate edge; O(V + E log deg) to build sorted adjacency lists (CSR); one merge of two
// sorted lists per edge, O(sum over edges of deg(i) + deg(j)).
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <string>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/geometry/bond_volume.hpp"

namespace agglo {

// The paper's distance d_l(i, j) = max(0, g_ij - l) with g_ij the signed surface gap (m) and threshold l >= 0 (m).
template <SphereSet Spheres>
class threshold_gap_distance {
public:
    threshold_gap_distance(const Spheres& spheres, double threshold) : spheres_(&spheres), l_(threshold) {
        require_non_negative("threshold", threshold);
    }
    [[nodiscard]] double operator()(std::size_t i, std::size_t j) const {
        const double g = surface_gap(sphere_position(*spheres_, i), sphere_radius(*spheres_, i),
                                     sphere_position(*spheres_, j), sphere_radius(*spheres_, j));
        return std::max(0.0, g - l_);
    }

private:
    const Spheres* spheres_;
    double l_;
};

namespace detail {
struct rng_neighbour {
    std::uint32_t vertex;
    double distance;
};
}  // namespace detail

// Indices (ascending) of the candidate edges that belong to the RNG. `candidates` is a random-access range of
// edges with members i and j (vertex indices < vertex_count); `distance(i, j)` returns a double and must be
// symmetric. Self-loops are never RNG edges and are dropped. Throws invalid_parameter for an endpoint out of range
// or a NaN distance.
template <std::ranges::random_access_range Edges, class Distance>
    requires requires(const std::ranges::range_value_t<Edges>& e, Distance& d) {
        { e.i } -> std::convertible_to<std::size_t>;
        { e.j } -> std::convertible_to<std::size_t>;
        { d(std::size_t{}, std::size_t{}) } -> std::convertible_to<double>;
    }
[[nodiscard]] std::vector<std::size_t> relative_neighborhood_graph(std::size_t vertex_count, const Edges& candidates,
                                                                   Distance&& distance) {
    const std::size_t m = std::ranges::size(candidates);
    if (vertex_count >= std::numeric_limits<std::uint32_t>::max() || m >= std::numeric_limits<std::uint32_t>::max() / 2)
        throw invalid_parameter("candidates", "at most 2^32 - 1 vertices and 2^31 - 1 edges");
    std::vector<double> edge_distance(m);
    std::vector<std::uint32_t> row_start(vertex_count + 1, 0);
    for (std::size_t e = 0; e < m; ++e) {
        const auto& edge = candidates[e];
        const auto i = static_cast<std::size_t>(edge.i), j = static_cast<std::size_t>(edge.j);
        if (i >= vertex_count || j >= vertex_count)
            throw invalid_parameter("candidate edge", "endpoint (" + std::to_string(i) + ", " + std::to_string(j) +
                                                          ") outside [0, " + std::to_string(vertex_count) + ")");
        if (i == j) continue;
        edge_distance[e] = static_cast<double>(distance(i, j));
        if (std::isnan(edge_distance[e])) throw invalid_parameter("distance", edge_distance[e], "not NaN");
        ++row_start[i + 1];
        ++row_start[j + 1];
    }
    for (std::size_t v = 0; v < vertex_count; ++v) row_start[v + 1] += row_start[v];

    std::vector<detail::rng_neighbour> adjacency(row_start[vertex_count]);
    {
        std::vector<std::uint32_t> fill(row_start.begin(), row_start.end() - 1);
        for (std::size_t e = 0; e < m; ++e) {
            const auto i = static_cast<std::uint32_t>(candidates[e].i), j = static_cast<std::uint32_t>(candidates[e].j);
            if (i == j) continue;
            adjacency[fill[i]++] = {j, edge_distance[e]};
            adjacency[fill[j]++] = {i, edge_distance[e]};
        }
    }
    for (std::size_t v = 0; v < vertex_count; ++v)
        std::sort(adjacency.begin() + row_start[v], adjacency.begin() + row_start[v + 1],
                  [](const detail::rng_neighbour& a, const detail::rng_neighbour& b) {
                      return a.vertex != b.vertex ? a.vertex < b.vertex : a.distance < b.distance;
                  });

    std::vector<std::size_t> kept;
    for (std::size_t e = 0; e < m; ++e) {
        const auto i = static_cast<std::size_t>(candidates[e].i), j = static_cast<std::size_t>(candidates[e].j);
        if (i == j) continue;
        const double dij = edge_distance[e];
        const detail::rng_neighbour* a = adjacency.data() + row_start[i];
        const detail::rng_neighbour* const a_end = adjacency.data() + row_start[i + 1];
        const detail::rng_neighbour* b = adjacency.data() + row_start[j];
        const detail::rng_neighbour* const b_end = adjacency.data() + row_start[j + 1];
        bool in_lune = false;
        while (a != a_end && b != b_end) {
            if (a->vertex < b->vertex) {
                ++a;
            } else if (b->vertex < a->vertex) {
                ++b;
            } else {
                if (std::max(a->distance, b->distance) < dij) {
                    in_lune = true;
                    break;
                }
                ++a;
                ++b;
            }
        }
        if (!in_lune) kept.push_back(e);
    }
    return kept;
}

}  // namespace agglo

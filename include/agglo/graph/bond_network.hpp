// The bond network G(l) of the paper (section 2.1.3): every pair of particles whose surfaces are at most l apart,
// plus the bonds a minimum spanning tree needs for connectivity.
//
//   sphere_pairs_within_gap   candidate pairs: all pairs with surface gap g_ij = |x_i - x_j| - r_i - r_j <= g_c,
//                             from a cell list of edge 2 r_max + g_c. Cost O(N + N rho (2 r_max + g_c)^3).
//   bond_network_via_rng      the paper's steps 1-3 literally, with d_l = max(0, g - l): the RNG of the candidates,
//                             its MST under d_l, and every RNG edge of length 0. Cost: the RNG's plus O(E log E).
//   bond_network              the equivalent G(l) = MST(g) union {pairs with g <= l} (physics.md section 2), which
//                             needs no RNG. Cost: O(E log E) for Kruskal's sort.
//
// Why the two agree. Under d_l every pair with g <= l has length 0, so no vertex lies in its lune and the RNG keeps
// it; step 3 re-adds all of them, so which zero-length edges the MST happened to pick does not matter (the paper's
// own remark). Kruskal under d_l first merges the components of {g <= l} and then takes the remaining edges in the
// order of g - l, i.e. of g: exactly the edges of MST(g) with g > l. The RNG contains an MST of the complete graph,
// so restricting the MST to it changes nothing. The RNG is therefore only a way to thin the candidates for the MST.
//
// Both take the candidates as weighted edges whose weight is the gap (m), as sphere_pairs_within_gap returns them,
// and both are exact when the candidates contain every pair with g <= max(l, largest MST gap): that holds once
// {g <= g_c} is connected (it then contains the whole MST) and g_c >= l. The result lists candidate indices.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/geometry/bond_volume.hpp"
#include "agglo/graph/minimum_spanning_tree.hpp"
#include "agglo/graph/relative_neighborhood.hpp"
#include "agglo/spatial/cell_list.hpp"

namespace agglo {

struct bond_graph {
    std::vector<std::size_t> edges;        // indices into the candidate list, ascending
    std::size_t spanning_tree_edges = 0;   // edges of the spanning tree (vertex count - components)
    std::size_t connectivity_edges = 0;    // spanning tree edges with gap > l: bonds there only for connectivity
    std::size_t components = 0;            // of the candidate graph; 1 when G(l) is connected

    [[nodiscard]] bool connected() const noexcept { return components <= 1; }
};

namespace detail {

// Throws unless every radius is positive and finite and every centre finite; returns the largest radius.
template <SphereSet Spheres>
double check_spheres(const Spheres& spheres) {
    const std::size_t n = sphere_count(spheres);
    if (n >= std::numeric_limits<std::uint32_t>::max())
        throw invalid_parameter("sphere_count", static_cast<double>(n), "[0, 4294967295)");
    double r_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double r = sphere_radius(spheres, i);
        if (!(r > 0.0) || !std::isfinite(r))
            throw invalid_parameter("radius", r, "(0, inf) (sphere " + std::to_string(i) + ")");
        if (!sphere_position(spheres, i).allFinite())
            throw invalid_parameter("position", "centre of sphere " + std::to_string(i) + " is not finite");
        r_max = std::max(r_max, r);
    }
    return r_max;
}

// sphere_pairs_within_gap on centres and radii copied out once, into `pairs` (cleared first, its storage reused
// across the gap doublings of the calibration).
inline void pairs_within_gap(std::span<const vec3> centres, std::span<const double> radii, double r_max,
                             double max_gap, std::vector<weighted_edge>& pairs) {
    pairs.clear();
    if (centres.size() < 2) return;
    cell_list cells;
    cells.build(centres, 2.0 * r_max + max_gap);
    cells.for_each_candidate_pair([&](std::uint32_t a, std::uint32_t b) {
        const double reach = radii[a] + radii[b] + max_gap;
        const double d2 = (centres[a] - centres[b]).squaredNorm();
        // Cheap rejection with a relative margin; the gap itself decides.
        if (d2 > reach * reach * (1.0 + 1e-12)) return;
        const double g = surface_gap(centres[a], radii[a], centres[b], radii[b]);
        if (g <= max_gap) pairs.push_back({std::min(a, b), std::max(a, b), g});
    });
}

inline void check_threshold(double threshold) { require_non_negative("threshold", threshold); }

}  // namespace detail

// All pairs i < j of spheres whose surface gap is at most max_gap (m, >= 0), as edges weighted by the gap (m),
// in a deterministic order (cell by cell). Overlapping pairs (g < 0) are included.
template <SphereSet Spheres>
[[nodiscard]] std::vector<weighted_edge> sphere_pairs_within_gap(const Spheres& spheres, double max_gap) {
    require_non_negative("max_gap", max_gap);
    const double r_max = detail::check_spheres(spheres);
    const std::size_t n = sphere_count(spheres);
    std::vector<vec3> centres(n);
    std::vector<double> radii(n);
    for (std::size_t i = 0; i < n; ++i) {
        centres[i] = sphere_position(spheres, i);
        radii[i] = sphere_radius(spheres, i);
    }
    std::vector<weighted_edge> pairs;
    detail::pairs_within_gap(centres, radii, r_max, max_gap, pairs);
    return pairs;
}

// G(l) = MST(g) union {g <= l} over `candidates` (weights = gaps, m) on `vertex_count` vertices; threshold l >= 0 (m).
[[nodiscard]] inline bond_graph bond_network(std::size_t vertex_count, std::span<const weighted_edge> candidates,
                                             double threshold) {
    detail::check_threshold(threshold);
    detail::check_edges(vertex_count, candidates);
    const std::vector<std::size_t> order = detail::kruskal_sorted(candidates);
    const spanning_forest forest = detail::kruskal_in_order(vertex_count, candidates, order);
    std::vector<char> in_graph(candidates.size(), 0);
    bond_graph out;
    for (std::size_t k : forest.edges) {
        in_graph[k] = 1;
        if (candidates[k].weight > threshold) ++out.connectivity_edges;
    }
    for (std::size_t k = 0; k < candidates.size(); ++k)
        if (candidates[k].weight <= threshold && candidates[k].i != candidates[k].j) in_graph[k] = 1;
    for (std::size_t k = 0; k < candidates.size(); ++k)
        if (in_graph[k]) out.edges.push_back(k);
    out.spanning_tree_edges = forest.edges.size();
    out.components = forest.components;
    return out;
}

// The paper's construction, steps 1-3: RNG of the candidates under d_l, its MST under d_l, plus every RNG edge
// with d_l = 0. The distances come from `spheres`, so the candidates' weights are not read.
template <SphereSet Spheres>
[[nodiscard]] bond_graph bond_network_via_rng(const Spheres& spheres, std::span<const weighted_edge> candidates,
                                              double threshold) {
    detail::check_threshold(threshold);
    const std::size_t n = sphere_count(spheres);
    const threshold_gap_distance<Spheres> d(spheres, threshold);
    const std::vector<std::size_t> rng_edges = relative_neighborhood_graph(n, candidates, d);

    std::vector<weighted_edge> rng_weighted(rng_edges.size());
    for (std::size_t k = 0; k < rng_edges.size(); ++k) {
        const weighted_edge& e = candidates[rng_edges[k]];
        rng_weighted[k] = {e.i, e.j, d(e.i, e.j)};
    }
    const spanning_forest forest = minimum_spanning_tree(n, rng_weighted);

    std::vector<char> in_graph(rng_edges.size(), 0);
    bond_graph out;
    for (std::size_t k : forest.edges) {
        in_graph[k] = 1;
        if (rng_weighted[k].weight > 0.0) ++out.connectivity_edges;
    }
    for (std::size_t k = 0; k < rng_edges.size(); ++k)
        if (rng_weighted[k].weight == 0.0) in_graph[k] = 1;
    for (std::size_t k = 0; k < rng_edges.size(); ++k)
        if (in_graph[k]) out.edges.push_back(rng_edges[k]);
    out.spanning_tree_edges = forest.edges.size();
    out.components = forest.components;
    return out;
}

}  // namespace agglo

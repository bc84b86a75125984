// Minimum spanning tree (forest, if the graph is not connected) by Kruskal's algorithm (Kruskal 1956, "On the
// shortest spanning subtree of a graph", Proc. AMS 7:48): edges in increasing weight, each kept when it joins two
// components (union-find). The paper (section 2.1.3, its ref. [31]) takes the MST of the relative neighbourhood graph.
// Cost: O(E log E) for the sort plus O(E alpha(V)).
//
// Equal weights are ordered by (smaller endpoint, larger endpoint, position in the input), so the tree is
// deterministic even when it is not unique (the bond network has many zero-length edges).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/graph/union_find.hpp"

namespace agglo {

// An undirected edge between vertices i and j with a weight (any unit; for bonds the surface gap in m).
struct weighted_edge {
    std::uint32_t i = 0;
    std::uint32_t j = 0;
    double weight = 0.0;
};

struct spanning_forest {
    std::vector<std::size_t> edges;  // indices into the input edge list, in the order Kruskal took them
    std::size_t components = 0;      // connected components of the input graph (isolated vertices count)
    double total_weight = 0.0;

    [[nodiscard]] bool connected() const noexcept { return components <= 1; }
};

namespace detail {

// Sort key of an edge: (weight, min endpoint, max endpoint, input position), a strict total order. Sorting these
// keys by value is several times faster than sorting positions through a comparator that reads the edges.
struct kruskal_key {
    double weight;
    std::uint32_t lo, hi;
    std::size_t position;
    friend bool operator<(const kruskal_key& a, const kruskal_key& b) noexcept {
        if (a.weight != b.weight) return a.weight < b.weight;
        if (a.lo != b.lo) return a.lo < b.lo;
        if (a.hi != b.hi) return a.hi < b.hi;
        return a.position < b.position;
    }
};

inline void check_edges(std::size_t vertex_count, std::span<const weighted_edge> edges) {
    for (const weighted_edge& e : edges) {
        if (e.i >= vertex_count || e.j >= vertex_count)
            throw invalid_parameter("edge", "endpoint (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                                                ") outside [0, " + std::to_string(vertex_count) + ")");
        if (std::isnan(e.weight)) throw invalid_parameter("edge weight", e.weight, "not NaN");
    }
}

// The edge positions in Kruskal's order (kruskal_key).
[[nodiscard]] inline std::vector<std::size_t> kruskal_sorted(std::span<const weighted_edge> edges) {
    std::vector<kruskal_key> keys(edges.size());
    for (std::size_t k = 0; k < edges.size(); ++k)
        keys[k] = {edges[k].weight, std::min(edges[k].i, edges[k].j), std::max(edges[k].i, edges[k].j), k};
    std::sort(keys.begin(), keys.end());
    std::vector<std::size_t> order(edges.size());
    for (std::size_t k = 0; k < edges.size(); ++k) order[k] = keys[k].position;
    return order;
}

// Kruskal's loop over the edge positions `order` (a range, already in Kruskal's order); stops once the tree is
// complete.
template <class Order>
[[nodiscard]] spanning_forest kruskal_in_order(std::size_t vertex_count, std::span<const weighted_edge> edges,
                                               const Order& order) {
    union_find sets(vertex_count);
    spanning_forest forest;
    forest.edges.reserve(vertex_count > 0 ? vertex_count - 1 : 0);
    for (const std::size_t k : order) {
        if (sets.count() <= 1) break;
        const weighted_edge& e = edges[k];
        if (sets.unite(e.i, e.j)) {
            forest.edges.push_back(k);
            forest.total_weight += e.weight;
        }
    }
    forest.components = sets.count();
    return forest;
}

}  // namespace detail

// The minimum spanning forest of the graph on `vertex_count` vertices with the given edges. Self-loops and
// parallel edges are allowed (never taken twice). Throws invalid_parameter for an endpoint >= vertex_count or a
// NaN weight.
[[nodiscard]] inline spanning_forest minimum_spanning_tree(std::size_t vertex_count,
                                                           std::span<const weighted_edge> edges) {
    detail::check_edges(vertex_count, edges);
    const std::vector<std::size_t> order = detail::kruskal_sorted(edges);
    return detail::kruskal_in_order(vertex_count, edges, order);
}

}  // namespace agglo

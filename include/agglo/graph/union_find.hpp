// Disjoint-set forest (union-find) over the elements 0 .. n-1: union by size and path halving (Tarjan & van Leeuwen
// 1984, "Worst-case analysis of set union algorithms", J. ACM 31:245). Any sequence of m operations costs
// O(m alpha(n)), alpha the inverse Ackermann function: constant in practice. Used by Kruskal's spanning tree, by the
// bond network's connectivity checks and by fragment detection (connected components over intact bonds).
//
// Elements are stored as 32-bit indices (half the memory traffic of size_t); at most 2^32 - 1 elements.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo {

class union_find {
public:
    explicit union_find(std::size_t n = 0) { reset(n); }

    // n singletons again, reusing the storage.
    void reset(std::size_t n) {
        if (n >= std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("element_count", static_cast<double>(n), "[0, 4294967295)");
        parent_.resize(n);
        std::iota(parent_.begin(), parent_.end(), std::uint32_t{0});
        set_size_.assign(n, 1);
        sets_ = n;
    }

    [[nodiscard]] std::size_t size() const noexcept { return parent_.size(); }
    // Number of disjoint sets.
    [[nodiscard]] std::size_t count() const noexcept { return sets_; }

    // The representative of x's set. Path halving points every other node on the way at its grandparent, which
    // flattens the tree as fast as full compression without a second pass or recursion.
    [[nodiscard]] std::size_t find(std::size_t x) {
        check(x);
        auto v = static_cast<std::uint32_t>(x);
        while (parent_[v] != v) {
            parent_[v] = parent_[parent_[v]];
            v = parent_[v];
        }
        return v;
    }

    // Merges the sets of a and b; false if they were already one set. The smaller tree goes under the larger
    // (ties: b's root under a's), so the result is deterministic and trees stay O(log n) deep.
    bool unite(std::size_t a, std::size_t b) {
        auto ra = static_cast<std::uint32_t>(find(a));
        auto rb = static_cast<std::uint32_t>(find(b));
        if (ra == rb) return false;
        if (set_size_[ra] < set_size_[rb]) std::swap(ra, rb);
        parent_[rb] = ra;
        set_size_[ra] += set_size_[rb];
        --sets_;
        return true;
    }

    [[nodiscard]] bool same(std::size_t a, std::size_t b) { return find(a) == find(b); }

    // Number of elements in x's set.
    [[nodiscard]] std::size_t set_size(std::size_t x) { return set_size_[find(x)]; }

    // A label per element, 0 .. count()-1, numbering the sets in the order of their smallest element.
    [[nodiscard]] std::vector<std::uint32_t> labels() {
        constexpr std::uint32_t unset = std::numeric_limits<std::uint32_t>::max();
        std::vector<std::uint32_t> label_of_root(parent_.size(), unset);
        std::vector<std::uint32_t> out(parent_.size());
        std::uint32_t next = 0;
        for (std::size_t i = 0; i < parent_.size(); ++i) {
            const std::size_t root = find(i);
            if (label_of_root[root] == unset) label_of_root[root] = next++;
            out[i] = label_of_root[root];
        }
        return out;
    }

private:
    void check(std::size_t x) const {
        if (x >= parent_.size())
            throw invalid_parameter("element", static_cast<double>(x),
                                    "[0, " + detail::format_number(static_cast<double>(parent_.size())) + ")");
    }

    std::vector<std::uint32_t> parent_;
    std::vector<std::uint32_t> set_size_;
    std::size_t sets_ = 0;
};

}  // namespace agglo

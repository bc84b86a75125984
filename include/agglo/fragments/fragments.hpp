// Fragments of an agglomerate: the connected components of its particles over the intact bonds (paper section 2.3),
// found with union-find. Fragments are numbered by decreasing volume (ties: by smallest particle index), so label 0
// is the largest fragment. Works on any SphereSet and any range of bonds with members i and j (the caller passes
// only the intact ones, or a predicate). Cost: O(N + B alpha(N)) plus O(F log F) to sort F fragments.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/graph/union_find.hpp"

namespace agglo {

struct fragment_set {
    std::vector<std::uint32_t> label;           // per particle: its fragment, 0 = largest
    std::vector<double> volume;                 // per fragment, m^3, decreasing
    std::vector<std::uint32_t> particle_count;  // per fragment

    [[nodiscard]] std::size_t size() const noexcept { return volume.size(); }
};

namespace detail {
struct always_intact {
    template <class Bond>
    constexpr bool operator()(std::size_t, const Bond&) const noexcept {
        return true;
    }
};
}  // namespace detail

// `is_intact(k, bond)` selects the bonds that still hold; by default all of `bonds` do.
template <SphereSet Spheres, std::ranges::range Bonds, class IsIntact = detail::always_intact>
[[nodiscard]] fragment_set find_fragments(const Spheres& spheres, const Bonds& bonds, IsIntact&& is_intact = {}) {
    const std::size_t n = sphere_count(spheres);
    union_find sets(n);
    std::size_t k = 0;
    for (const auto& b : bonds) {
        if (is_intact(k, b)) sets.unite(static_cast<std::size_t>(b.i), static_cast<std::size_t>(b.j));
        ++k;
    }
    std::vector<std::uint32_t> root_slot(n, UINT32_MAX);
    std::vector<double> volume;
    std::vector<std::uint32_t> count, first_particle;
    std::vector<std::uint32_t> provisional(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t root = sets.find(i);
        if (root_slot[root] == UINT32_MAX) {
            root_slot[root] = static_cast<std::uint32_t>(volume.size());
            volume.push_back(0.0);
            count.push_back(0);
            first_particle.push_back(static_cast<std::uint32_t>(i));
        }
        const std::uint32_t f = root_slot[root];
        provisional[i] = f;
        volume[f] += sphere_volume(sphere_radius(spheres, i));
        ++count[f];
    }
    std::vector<std::uint32_t> order(volume.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        return volume[a] != volume[b] ? volume[a] > volume[b] : first_particle[a] < first_particle[b];
    });
    std::vector<std::uint32_t> rank(order.size());
    for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<std::uint32_t>(r);

    fragment_set out;
    out.label.resize(n);
    for (std::size_t i = 0; i < n; ++i) out.label[i] = rank[provisional[i]];
    out.volume.resize(order.size());
    out.particle_count.resize(order.size());
    for (std::size_t r = 0; r < order.size(); ++r) {
        out.volume[r] = volume[order[r]];
        out.particle_count[r] = count[order[r]];
    }
    return out;
}

}  // namespace agglo

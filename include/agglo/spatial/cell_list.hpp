// Uniform-grid cell list: bins points into cubic cells of edge h (counting sort, O(N + cells)) and visits every
// unordered pair of points in the same or face/edge/corner-adjacent cells exactly once (a half stencil of 13
// neighbour cells plus the cell itself). Every pair closer than h is visited; pairs up to 2 sqrt(3) h apart may be
// visited too, so callers filter by distance. Cost per sweep: O(N rho h^3) pairs for number density rho.
//
// Points outside the grid box are clamped into the boundary cells, so none is ever lost (they only cost extra
// pair tests). The box grows with the points it is built for; the cell count is capped (max_cells) by enlarging h.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

class cell_list {
public:
    static constexpr std::size_t max_cells = std::size_t{1} << 24;

    // Bins `points` into cells of edge at least `cell_size` (m) covering their bounding box.
    void build(std::span<const vec3> points, double cell_size) {
        require_positive("cell_size", cell_size);
        const std::size_t n = points.size();
        lo_ = vec3::Constant(0.0);
        vec3 hi = vec3::Constant(0.0);
        if (n > 0) {
            lo_ = points[0];
            hi = points[0];
            for (const vec3& p : points) {
                lo_ = lo_.cwiseMin(p);
                hi = hi.cwiseMax(p);
            }
        }
        if (!lo_.allFinite() || !hi.allFinite()) throw numerical_instability("cell_list: non-finite particle position");
        h_ = cell_size;
        for (;;) {
            for (int d = 0; d < 3; ++d) dims_[d] = static_cast<std::int64_t>(std::floor((hi[d] - lo_[d]) / h_)) + 1;
            if (static_cast<double>(dims_[0]) * static_cast<double>(dims_[1]) * static_cast<double>(dims_[2]) <=
                static_cast<double>(max_cells))
                break;
            h_ *= 1.5;
        }
        inv_h_ = 1.0 / h_;
        const std::size_t cells = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
        cell_of_.resize(n);
        start_.assign(cells + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            cell_of_[i] = cell_index(points[i]);
            ++start_[cell_of_[i] + 1];
        }
        for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
        order_.resize(n);
        fill_.assign(start_.begin(), start_.end() - 1);
        for (std::size_t i = 0; i < n; ++i) order_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    }

    // Calls visit(i, j) once for every candidate pair (i != j, unordered). Points within one cell come in index
    // order, so the sweep is deterministic.
    template <class Visit>
    void for_each_candidate_pair(Visit&& visit) const {
        static constexpr std::array<std::array<int, 3>, 13> half_stencil{{{1, 0, 0}, {-1, 1, 0}, {0, 1, 0}, {1, 1, 0},
                                                                          {-1, -1, 1}, {0, -1, 1}, {1, -1, 1},
                                                                          {-1, 0, 1}, {0, 0, 1}, {1, 0, 1},
                                                                          {-1, 1, 1}, {0, 1, 1}, {1, 1, 1}}};
        for (std::int64_t cz = 0; cz < dims_[2]; ++cz)
            for (std::int64_t cy = 0; cy < dims_[1]; ++cy)
                for (std::int64_t cx = 0; cx < dims_[0]; ++cx) {
                    const std::size_t c = flat(cx, cy, cz);
                    const std::uint32_t b = start_[c], e = start_[c + 1];
                    if (b == e) continue;
                    for (std::uint32_t a = b; a < e; ++a)
                        for (std::uint32_t k = a + 1; k < e; ++k) visit(order_[a], order_[k]);
                    for (const auto& s : half_stencil) {
                        const std::int64_t nx = cx + s[0], ny = cy + s[1], nz = cz + s[2];
                        if (nx < 0 || ny < 0 || nz < 0 || nx >= dims_[0] || ny >= dims_[1] || nz >= dims_[2]) continue;
                        const std::size_t o = flat(nx, ny, nz);
                        const std::uint32_t ob = start_[o], oe = start_[o + 1];
                        for (std::uint32_t a = b; a < e; ++a)
                            for (std::uint32_t k = ob; k < oe; ++k) visit(order_[a], order_[k]);
                    }
                }
    }

    // Calls visit(j) for every point j in the 27 cells around `p` (including any at p itself).
    template <class Visit>
    void for_each_near(const vec3& p, Visit&& visit) const {
        const auto c = cell_coords(p);
        for (std::int64_t dz = -1; dz <= 1; ++dz)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dx = -1; dx <= 1; ++dx) {
                    const std::int64_t nx = c[0] + dx, ny = c[1] + dy, nz = c[2] + dz;
                    if (nx < 0 || ny < 0 || nz < 0 || nx >= dims_[0] || ny >= dims_[1] || nz >= dims_[2]) continue;
                    const std::size_t o = flat(nx, ny, nz);
                    for (std::uint32_t k = start_[o]; k < start_[o + 1]; ++k) visit(order_[k]);
                }
    }

    [[nodiscard]] double cell_size() const noexcept { return h_; }
    [[nodiscard]] std::array<std::int64_t, 3> dims() const noexcept { return dims_; }
    // Point indices sorted by cell: iterating particles in this order keeps neighbours close in memory.
    [[nodiscard]] std::span<const std::uint32_t> cell_order() const noexcept { return order_; }

private:
    [[nodiscard]] std::array<std::int64_t, 3> cell_coords(const vec3& p) const noexcept {
        std::array<std::int64_t, 3> c{};
        for (int d = 0; d < 3; ++d) {
            const double t = std::floor((p[d] - lo_[d]) * inv_h_);
            c[d] = std::clamp(static_cast<std::int64_t>(std::clamp(t, -1.0, static_cast<double>(dims_[d]))),
                              std::int64_t{0}, dims_[d] - 1);
        }
        return c;
    }
    [[nodiscard]] std::size_t cell_index(const vec3& p) const noexcept {
        const auto c = cell_coords(p);
        return flat(c[0], c[1], c[2]);
    }
    [[nodiscard]] std::size_t flat(std::int64_t x, std::int64_t y, std::int64_t z) const noexcept {
        return static_cast<std::size_t>((z * dims_[1] + y) * dims_[0] + x);
    }

    vec3 lo_ = vec3::Zero();
    double h_ = 1.0, inv_h_ = 1.0;
    std::array<std::int64_t, 3> dims_{1, 1, 1};
    std::vector<std::size_t> cell_of_;
    std::vector<std::uint32_t> start_, fill_, order_;
};

}  // namespace agglo

// Uniform-grid cell list: bins points into cubic cells of edge h (counting sort, O(N + cells)) and visits every
// unordered pair of points in the same or face/edge/corner-adjacent cells exactly once (a half stencil of 13
// neighbour cells plus the cell itself). Every pair closer than h is visited; pairs up to 2 sqrt(3) h apart may be
// visited too, so callers filter by distance. Cost per sweep: O(N rho h^3) pairs for number density rho, plus O(1)
// per cell that holds a point (the build is O(N + cells)).
//
// Cells are numbered x fastest, so the three cells (x-1..x+1, y', z') of a neighbouring row hold consecutive points
// of the sorted order: the half stencil is swept as 5 contiguous ranges per cell (the cell itself, its +x neighbour
// and 4 rows of 3 cells) rather than 14 separate cells, which matters when cells hold about one point each.
//
// Points outside the grid box are clamped into the boundary cells, so none is ever lost (clamping moves two points
// no further apart, so every pair closer than h still meets in neighbouring cells; outliers only cost extra pair
// tests). The box covers the points it is built for, except that when a few far-flung points (a particle escaping
// the scene) would need more than cell_budget(N) cells, it covers the central 99 % of each coordinate instead and the
// outliers go to the boundary cells: a rebuild stays O(N) however far a particle flies. Beyond that the cell count is
// capped (max_cells) by enlarging h.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

class cell_list {
public:
    static constexpr std::size_t max_cells = std::size_t{1} << 24;

    // Bins `points` into cells of edge at least `cell_size` (m) covering their bounding box. Fewer than 2^32 points.
    void build(std::span<const vec3> points, double cell_size) {
        require_positive("cell_size", cell_size);
        const std::size_t n = points.size();
        if (n >= std::size_t{UINT32_MAX})
            throw invalid_parameter("point count", static_cast<double>(n), "[0, 2^32 - 1)");
        lo_ = vec3::Constant(0.0);
        vec3 hi = vec3::Constant(0.0);
        bool finite = true;
        if (n > 0) {
            lo_ = points[0];
            hi = points[0];
            for (const vec3& p : points) {
                lo_ = lo_.cwiseMin(p);
                hi = hi.cwiseMax(p);
                finite = finite && p.allFinite();
            }
        }
        vec3 extent = hi - lo_;
        if (!finite || !extent.allFinite())
            throw numerical_instability("cell_list: non-finite particle position, or positions too far apart");
        h_ = cell_size;
        auto cells_for = [&](const vec3& e) {
            double c = 1.0;
            for (int d = 0; d < 3; ++d) c *= std::floor(e[d] / h_) + 1.0;
            return c;
        };
        if (cells_for(hi - lo_) > cell_budget(n)) {
            robust_box(points, hi);
            extent = hi - lo_;
        }
        // Count cells in double first: a tiny cell size over a wide box must enlarge h, not overflow an integer.
        std::array<double, 3> cells_along{};
        for (;;) {
            for (int d = 0; d < 3; ++d) cells_along[d] = std::floor(extent[d] / h_) + 1.0;
            if (cells_along[0] * cells_along[1] * cells_along[2] <= static_cast<double>(max_cells)) break;
            h_ *= 1.5;
        }
        for (int d = 0; d < 3; ++d) dims_[d] = static_cast<std::int64_t>(cells_along[d]);
        inv_h_ = 1.0 / h_;
        const std::size_t cells = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
        cell_of_.resize(n);
        start_.assign(cells + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            cell_of_[i] = static_cast<std::uint32_t>(cell_index(points[i]));
            ++start_[cell_of_[i] + 1];
        }
        for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
        order_.resize(n);
        fill_.assign(start_.begin(), start_.end() - 1);
        for (std::size_t i = 0; i < n; ++i) order_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
        occupied_.clear();
        for (const std::uint32_t i : order_)
            if (occupied_.empty() || occupied_.back() != cell_of_[i]) occupied_.push_back(cell_of_[i]);
    }

    // Calls visit(i, j) once for every candidate pair (i != j, unordered). Points within one cell come in index
    // order and cells in a fixed order, so the sweep is deterministic.
    template <class Visit>
    void for_each_candidate_pair(Visit&& visit) const {
        sweep_pairs([this](std::uint32_t slot) { return order_[slot]; }, visit);
    }

    // The same pairs in the same order, named by their slots in cell_order() rather than by point index: a caller
    // that keeps its data in cell order reads it contiguously.
    template <class Visit>
    void for_each_candidate_slot_pair(Visit&& visit) const {
        sweep_pairs([](std::uint32_t slot) { return slot; }, visit);
    }

    // Calls visit(j) for every point j in the 27 cells around `p` (including any at p itself).
    template <class Visit>
    void for_each_near(const vec3& p, Visit&& visit) const {
        const auto c = cell_coords(p);
        const std::int64_t x_lo = std::max<std::int64_t>(c[0] - 1, 0), x_hi = std::min(c[0] + 1, dims_[0] - 1);
        for (std::int64_t dz = -1; dz <= 1; ++dz)
            for (std::int64_t dy = -1; dy <= 1; ++dy) {
                const std::int64_t oy = c[1] + dy, oz = c[2] + dz;
                if (oy < 0 || oz < 0 || oy >= dims_[1] || oz >= dims_[2]) continue;
                const std::uint32_t ob = start_[flat(x_lo, oy, oz)], oe = start_[flat(x_hi, oy, oz) + 1];
                for (std::uint32_t k = ob; k < oe; ++k) visit(order_[k]);
            }
    }

    // Calls visit(j) for every point j in the cells at Chebyshev distance `shell` (in cells) from the cell of `p`:
    // shell 0 is that cell, shell 1 the 26 around it. Returns false when the shell has no cell in the grid, and then
    // neither has any larger one. A point in no shell up to s lies at least s h from p: p is in its cell, and the
    // clamping of outliers into the boundary cells is the projection onto the box, which brings no two points
    // further apart.
    template <class Visit>
    bool for_each_in_shell(const vec3& p, std::int64_t shell, Visit&& visit) const {
        const auto c = cell_coords(p);
        const auto low = [&](int d) { return std::max<std::int64_t>(c[d] - shell, 0); };
        const auto high = [&](int d) { return std::min<std::int64_t>(c[d] + shell, dims_[d] - 1); };
        const auto visit_row = [&](std::int64_t x_lo, std::int64_t x_hi, std::int64_t y, std::int64_t z) {
            for (std::uint32_t k = start_[flat(x_lo, y, z)], e = start_[flat(x_hi, y, z) + 1]; k < e; ++k)
                visit(order_[k]);
        };
        bool any = false;
        for (std::int64_t z = low(2); z <= high(2); ++z)
            for (std::int64_t y = low(1); y <= high(1); ++y) {
                if (std::abs(z - c[2]) == shell || std::abs(y - c[1]) == shell) {
                    visit_row(low(0), high(0), y, z);
                    any = true;
                    continue;
                }
                if (c[0] - shell >= 0) {
                    visit_row(c[0] - shell, c[0] - shell, y, z);
                    any = true;
                }
                if (shell > 0 && c[0] + shell < dims_[0]) {
                    visit_row(c[0] + shell, c[0] + shell, y, z);
                    any = true;
                }
            }
        return any;
    }

    [[nodiscard]] double cell_size() const noexcept { return h_; }
    [[nodiscard]] std::array<std::int64_t, 3> dims() const noexcept { return dims_; }
    // Point indices sorted by cell: iterating particles in this order keeps neighbours close in memory.
    [[nodiscard]] std::span<const std::uint32_t> cell_order() const noexcept { return order_; }

    // Cells a build may use before outliers are clamped into the boundary: a few per point, never fewer than 4096.
    [[nodiscard]] static double cell_budget(std::size_t n) noexcept { return std::max(4096.0, 27.0 * static_cast<double>(n)); }

private:
    // The box of the central 99 % of each coordinate (at least the extreme point on each side left out), widened by
    // one cell, clipped to the full box.
    void robust_box(std::span<const vec3> points, vec3& hi) {
        const std::size_t n = points.size();
        std::vector<double> coordinate(n);
        const std::size_t cut = n > 2 ? std::max<std::size_t>(1, n / 200) : 0;
        for (int d = 0; d < 3; ++d) {
            for (std::size_t i = 0; i < n; ++i) coordinate[i] = points[i][d];
            std::nth_element(coordinate.begin(), coordinate.begin() + static_cast<std::ptrdiff_t>(cut), coordinate.end());
            const double q_lo = coordinate[cut];
            std::nth_element(coordinate.begin(), coordinate.begin() + static_cast<std::ptrdiff_t>(n - 1 - cut),
                             coordinate.end());
            const double q_hi = coordinate[n - 1 - cut];
            lo_[d] = std::max(lo_[d], q_lo - h_);
            hi[d] = std::min(hi[d], q_hi + h_);
        }
    }
    template <class Name, class Visit>
    void sweep_pairs(Name&& name, Visit& visit) const {
        // The rows (dy, dz) of the half stencil besides the cell's own row.
        static constexpr std::array<std::array<int, 2>, 4> rows{{{1, 0}, {-1, 1}, {0, 1}, {1, 1}}};
        const std::int64_t nx = dims_[0], ny = dims_[1], nz = dims_[2];
        for (const std::uint32_t c : occupied_) {
            const std::int64_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
            const std::uint32_t b = start_[c], e = start_[c + 1];
            // The cell itself and its +x neighbour are one contiguous range.
            const std::uint32_t row_end = start_[cx + 1 < nx ? c + 2 : c + 1];
            for (std::uint32_t a = b; a < e; ++a)
                for (std::uint32_t k = a + 1; k < row_end; ++k) visit(name(a), name(k));
            const std::int64_t x_lo = std::max<std::int64_t>(cx - 1, 0), x_hi = std::min(cx + 1, nx - 1);
            for (const auto& r : rows) {
                const std::int64_t oy = cy + r[0], oz = cz + r[1];
                if (oy < 0 || oy >= ny || oz >= nz) continue;
                const std::uint32_t ob = start_[flat(x_lo, oy, oz)], oe = start_[flat(x_hi, oy, oz) + 1];
                for (std::uint32_t a = b; a < e; ++a)
                    for (std::uint32_t k = ob; k < oe; ++k) visit(name(a), name(k));
            }
        }
    }

    [[nodiscard]] std::array<std::int64_t, 3> cell_coords(const vec3& p) const noexcept {
        std::array<std::int64_t, 3> c{};
        for (int d = 0; d < 3; ++d) {
            // Clamping in double first keeps the conversion defined for points far outside the box (and NaN at 0).
            const double t = std::floor((p[d] - lo_[d]) * inv_h_);
            const double clamped = t >= 0.0 ? std::min(t, static_cast<double>(dims_[d] - 1)) : 0.0;
            c[d] = static_cast<std::int64_t>(clamped);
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
    std::vector<std::uint32_t> cell_of_, start_, fill_, order_;
    // The cells that hold a point, ascending: a sweep visits them alone, so that after a breakage a grid stretched
    // by debris over tens of thousands of empty cells costs no more to sweep than the agglomerate's own.
    std::vector<std::uint32_t> occupied_;
};

}  // namespace agglo

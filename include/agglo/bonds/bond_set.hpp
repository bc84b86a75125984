// The bonds of an agglomerate as generated (paper section 2.1.3): which two particles each bond joins and its
// geometry. The DEM bond law takes its cross-section radius from here and its reference length from the particle
// positions when the simulation starts. A bond_set is a range of bonds (begin/end), so anything that reads bonds
// through members i and j (fragment detection, statistics) takes it directly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo {

struct bond {
    std::uint32_t i = 0;  // particle indices, i < j
    std::uint32_t j = 0;
    double radius = 0.0;  // r_b = k_b min(r_i, r_j), m
    double gap = 0.0;     // surface distance along the centre line, |x_i - x_j| - r_i - r_j, m (negative: overlap)
    double volume = 0.0;  // binder volume: the cylinder of radius r_b outside both spheres, m^3
};

struct bond_set {
    std::vector<bond> bonds;

    [[nodiscard]] std::size_t size() const noexcept { return bonds.size(); }
    [[nodiscard]] bool empty() const noexcept { return bonds.empty(); }
    [[nodiscard]] const bond& operator[](std::size_t k) const { return bonds[k]; }
    [[nodiscard]] bond& operator[](std::size_t k) { return bonds[k]; }
    [[nodiscard]] auto begin() const noexcept { return bonds.begin(); }
    [[nodiscard]] auto end() const noexcept { return bonds.end(); }
    [[nodiscard]] auto begin() noexcept { return bonds.begin(); }
    [[nodiscard]] auto end() noexcept { return bonds.end(); }
    void push_back(const bond& b) { bonds.push_back(b); }
    void reserve(std::size_t n) { bonds.reserve(n); }

    // Sum of the bond volumes, m^3.
    [[nodiscard]] double total_volume() const noexcept {
        double v = 0.0;
        for (const bond& b : bonds) v += b.volume;
        return v;
    }

    // Bonds per particle for `particle_count` particles (the coordination numbers of paper Figure 5).
    [[nodiscard]] std::vector<std::uint32_t> coordination_numbers(std::size_t particle_count) const {
        std::vector<std::uint32_t> z(particle_count, 0);
        for (const bond& b : bonds) {
            if (b.i >= particle_count || b.j >= particle_count)
                throw invalid_parameter("particle_count", static_cast<double>(particle_count),
                                        "larger than every bonded particle index");
            ++z[b.i];
            ++z[b.j];
        }
        return z;
    }
};

}  // namespace agglo

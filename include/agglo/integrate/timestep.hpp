// Time-step limits for DEM with contacts and bonds (physics.md section 5). Each function returns a critical
// or characteristic time; the user takes a fraction of it (the paper: dt = 0.1 x the minimum Rayleigh time).
//
//   rayleigh_time(material, r)          T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766), the time a Rayleigh wave
//                                       takes to cross a sphere (Li, Xu & Thornton 2005); min over particles =
//                                       the value at the smallest radius
//   critical_step(m, k)                 2 sqrt(m / k): leapfrog is stable for an oscillator iff dt < 2 / omega
//   bond_time(m_min, k_b)               2 sqrt(m_min / k_b) with the bond's axial stiffness k_b = E_b A / L
//   tangential_rotational_ratio(kt,kn)  sqrt(3.5 k_t / k_n): how much faster the coupled sliding-rolling mode of a
//                                       solid sphere (effective mass m / (1 + m r^2 / I) = m / 3.5) oscillates
//                                       than the normal mode; for Mindlin over Hertz k_t/k_n = 4 G*/E*
// The step of an impact under a given contact law, from that law's springs, is impact_time_step
// (stiffness_timestep.hpp).
// Cost: O(1) each (O(N) for the minimum over radii).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <ranges>

#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"

namespace agglo {

[[nodiscard]] inline double rayleigh_time(const material& m, double radius) {
    validate(m);
    require_positive("radius", radius);
    const double g = shear_modulus(m);
    if (!std::isfinite(g)) throw invalid_parameter("youngs_modulus", m.youngs_modulus, "(0, inf) for a particle");
    return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

// Minimum over a range of radii (m) of one material.
template <std::ranges::input_range Radii>
[[nodiscard]] double rayleigh_time(const material& m, const Radii& radii) {
    double smallest = std::numeric_limits<double>::infinity();
    for (const auto& r : radii) smallest = std::min(smallest, static_cast<double>(r));
    if (!std::isfinite(smallest)) throw invalid_parameter("radii", "empty range");
    return rayleigh_time(m, smallest);
}

[[nodiscard]] inline double critical_step(double mass, double stiffness) {
    require_positive("mass", mass);
    require_positive("stiffness", stiffness);
    return 2.0 * std::sqrt(mass / stiffness);
}

// axial_stiffness = E_b A / L (N/m) of the stiffest bond; minimum_mass of the lightest bonded particle (kg).
[[nodiscard]] inline double bond_time(double minimum_mass, double axial_stiffness) {
    return critical_step(minimum_mass, axial_stiffness);
}

[[nodiscard]] inline double tangential_rotational_ratio(double tangential_stiffness, double normal_stiffness) {
    require_non_negative("tangential_stiffness", tangential_stiffness);
    require_positive("normal_stiffness", normal_stiffness);
    return std::sqrt(3.5 * tangential_stiffness / normal_stiffness);
}

}  // namespace agglo

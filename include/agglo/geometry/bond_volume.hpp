// Geometry of a cylindrical bond between two spheres (paper section 2.1.3; physics.md section 2).
//
//   surface_gap          g = D - (r1 + r2), the signed distance between the surfaces along the centre line (m);
//                        negative when the spheres overlap. D is the centre distance.
//   bond_radius          r_b = k_b min(r1, r2), the paper's bond radius with radius factor k_b.
//   bond_volume          the part of the cylinder of radius r_b around the centre line, between the two centres,
//                        that lies outside both spheres (closed form below).
//   centre_to_centre_bond_volume   pi r_b^2 D, the whole cylinder between the centres, for comparison: measured that
//                        way the spanning tree alone already exceeds the paper's 10 % binder (physics.md section 2).
// Cost: O(1), a few square roots.
//
// Derivation. Put sphere 1 at t = 0 and sphere 2 at t = D on the axis. At distance rho < min(r1, r2) from the axis,
// sphere 1 covers t <= s1(rho) = sqrt(r1^2 - rho^2) and sphere 2 covers t >= D - s2(rho), so the bond there is
// h(rho) = D - s1 - s2 long where that is positive, and
//     V = integral over rho in [0, r_b] of 2 pi rho max(0, h(rho)) d rho.
// h increases with rho, so it is positive on [rho0, r_b] and V = 0 when rho0 >= r_b:
//   - separated or touching spheres (g >= 0): rho0 = 0;
//   - overlapping spheres: h(rho0) = 0 means s1 + s2 = D, and with s1^2 - s2^2 = r1^2 - r2^2 this gives
//     s1 = x = (D^2 + r1^2 - r2^2) / (2 D), s2 = D - x, rho0^2 = r1^2 - x^2: rho0 is the radius of the lens circle
//     where the two surfaces meet. If that circle does not lie between the centres (x outside [0, D], which
//     includes one sphere inside the other, D <= |r1 - r2|), h < 0 for every rho <= min(r1, r2) and V = 0.
// With the antiderivative of 2 pi rho sqrt(r^2 - rho^2), namely -(2 pi / 3) (r^2 - rho^2)^(3/2),
//     V = pi (r_b^2 - rho0^2) D - (2 pi / 3) sum_k [ a_k^3 - b_k^3 ],   a_k = sqrt(r_k^2 - rho0^2), b_k = sqrt(r_k^2 - r_b^2),
// and since a^3 - b^3 = (a^2 - b^2)(a^2 + a b + b^2)/(a + b) with a_k^2 - b_k^2 = r_b^2 - rho0^2,
//     V = pi (r_b^2 - rho0^2) [ D - (2/3) sum_k (a_k^2 + a_k b_k + b_k^2) / (a_k + b_k) ],
// which avoids subtracting two nearly equal cubes when r_b << r_k. As r_b -> rho0 each fraction tends to
// (3/2) a_k, so the bracket tends to h(rho0): V is continuous, also across touching (g = 0).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

// Signed surface gap (m). Written as D - (r1 + r2) so that it is the same double for (i, j) and (j, i).
[[nodiscard]] inline double surface_gap(const vec3& x1, double r1, const vec3& x2, double r2) noexcept {
    return (x1 - x2).norm() - (r1 + r2);
}

// The paper's bond radius r_b = k_b min(r1, r2) (m) for radius factor k_b in (0, 1].
[[nodiscard]] inline double bond_radius(double r1, double r2, double radius_factor) {
    require_positive("r1", r1);
    require_positive("r2", r2);
    require_left_open("radius_factor", radius_factor, 0.0, 1.0);
    return radius_factor * std::min(r1, r2);
}

namespace detail {

// bond_volume without argument checks, for inputs the caller has validated.
[[nodiscard]] inline double bond_volume_unchecked(double centre_distance, double r1, double r2,
                                                  double bond_radius) noexcept {
    const double D = centre_distance;
    const double rb2 = bond_radius * bond_radius;
    double rho0_sq = 0.0;
    if (D < r1 + r2) {
        if (D <= std::abs(r1 - r2)) return 0.0;
        const double x = (D * D + r1 * r1 - r2 * r2) / (2.0 * D);
        if (x < 0.0 || x > D) return 0.0;
        rho0_sq = std::max(0.0, r1 * r1 - x * x);
        if (rho0_sq >= rb2) return 0.0;
    }
    const auto cap_term = [&](double r) {
        const double a = std::sqrt(r * r - rho0_sq);
        const double b = std::sqrt(std::max(0.0, r * r - rb2));
        return (a * a + a * b + b * b) / (a + b);
    };
    const double length = D - (2.0 / 3.0) * (cap_term(r1) + cap_term(r2));
    return std::numbers::pi * (rb2 - rho0_sq) * std::max(0.0, length);
}

}  // namespace detail

// Volume (m^3) of the bond of radius bond_radius (m, in [0, min(r1, r2)]) between spheres of radii r1, r2 (m)
// whose centres are centre_distance (m) apart: the cylinder part outside both spheres.
[[nodiscard]] inline double bond_volume(double centre_distance, double r1, double r2, double bond_radius) {
    require_non_negative("centre_distance", centre_distance);
    require_positive("r1", r1);
    require_positive("r2", r2);
    require_closed("bond_radius", bond_radius, 0.0, std::min(r1, r2));
    return detail::bond_volume_unchecked(centre_distance, r1, r2, bond_radius);
}

// The whole cylinder between the centres, pi r_b^2 D (m^3).
[[nodiscard]] inline double centre_to_centre_bond_volume(double centre_distance, double bond_radius) {
    require_non_negative("centre_distance", centre_distance);
    require_non_negative("bond_radius", bond_radius);
    return std::numbers::pi * bond_radius * bond_radius * centre_distance;
}

}  // namespace agglo

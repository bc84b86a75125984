// The measures of paper section 3, from a compression run's record up to the primary breakage:
//   max force before the break (N), breakage energy = wall work up to the break per agglomerate mass (J/kg),
//   deformation at the break = wall displacement / initial diameter, damage ratio = broken / initial bonds by number
//   and by volume, the volume fractions of broken thin and thick bonds (each relative to the initial total bond
//   volume, so that they add up to the volumetric damage ratio), and the fragment volume fractions (from
//   breakage_criterion.hpp).
// A bond is thick when its radius exceeds `thick_bond_radius` (for the two-point model any value between
// k_b r2 and k_b r1). Also trapezoidal work integration of a sampled force-displacement curve.
// Cost: O(samples + bonds).
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <span>

#include "agglo/core/error.hpp"

namespace agglo {

// Work of a force along a displacement path, trapezoidal, up to `up_to` (linear interpolation inside the last
// interval). displacement must be non-decreasing.
[[nodiscard]] inline double integrate_work(std::span<const double> displacement, std::span<const double> force,
                                           double up_to = std::numeric_limits<double>::infinity()) {
    if (displacement.size() != force.size())
        throw invalid_parameter("force", "needs as many samples as displacement");
    double work = 0.0;
    for (std::size_t k = 1; k < displacement.size(); ++k) {
        const double x0 = displacement[k - 1], x1 = displacement[k];
        if (x1 < x0) throw invalid_parameter("displacement", "must be non-decreasing");
        if (x0 >= up_to) break;
        if (x1 <= up_to) {
            work += 0.5 * (force[k - 1] + force[k]) * (x1 - x0);
        } else {
            const double t = (up_to - x0) / (x1 - x0);
            const double f_end = force[k - 1] + t * (force[k] - force[k - 1]);
            work += 0.5 * (force[k - 1] + f_end) * (up_to - x0);
            break;
        }
    }
    return work;
}

struct bond_damage {
    double damage_ratio = 0.0;                 // broken / initial bonds, by number
    double damage_ratio_volume = 0.0;          // broken / initial bond volume
    double thin_broken_volume_fraction = 0.0;  // broken thin bond volume / initial bond volume
    double thick_broken_volume_fraction = 0.0;
    std::size_t n_broken = 0, n_bonds = 0;
};

// `radius`, `volume` per bond and `broken` flags (true when broken by the time of interest).
template <class BrokenFlags>
[[nodiscard]] bond_damage compute_bond_damage(std::span<const double> radius, std::span<const double> volume,
                                              const BrokenFlags& broken, double thick_bond_radius) {
    if (radius.size() != volume.size()) throw invalid_parameter("volume", "needs one value per bond");
    bond_damage d;
    d.n_bonds = radius.size();
    double total = 0.0, thin = 0.0, thick = 0.0;
    for (std::size_t k = 0; k < radius.size(); ++k) {
        total += volume[k];
        if (!broken[k]) continue;
        ++d.n_broken;
        (radius[k] > thick_bond_radius ? thick : thin) += volume[k];
    }
    if (d.n_bonds > 0) d.damage_ratio = static_cast<double>(d.n_broken) / static_cast<double>(d.n_bonds);
    if (total > 0.0) {
        d.damage_ratio_volume = (thin + thick) / total;
        d.thin_broken_volume_fraction = thin / total;
        d.thick_broken_volume_fraction = thick / total;
    }
    return d;
}

// Largest force among samples taken at or before time t (the primary breakage).
[[nodiscard]] inline double max_force_until(std::span<const double> time, std::span<const double> force, double t) {
    if (time.size() != force.size()) throw invalid_parameter("force", "needs as many samples as time");
    double m = 0.0;
    for (std::size_t k = 0; k < time.size() && time[k] <= t; ++k) m = std::max(m, force[k]);
    return m;
}

}  // namespace agglo

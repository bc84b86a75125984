// Statistics of one agglomerate's microstructure (paper section 2.1.4, Figures 4 and 5): particle counts by size
// class, mean and SD of particle radii, bond radii and coordination numbers (bonds per particle), packing density
// (particle volume / domain volume) and binder ratio (bond volume / particle volume).
//
// Size classes: a particle counts as large when its radius exceeds `large_radius_threshold` (for the two-point
// model, any value between r2 and r1). Bonds are any range of records with members i, j, radius and volume.
// Cost: O(N + bonds).
#pragma once

#include <cstddef>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/stats/summary_statistics.hpp"

namespace agglo {

struct microstructure_statistics {
    std::size_t n_particles = 0, n_large = 0, n_small = 0, n_bonds = 0;
    summary_statistics particle_radius;    // m
    summary_statistics bond_radius;        // m
    summary_statistics coordination;       // bonds per particle
    double particle_volume = 0.0;          // m^3
    double bond_volume = 0.0;              // m^3
    double packing_density = 0.0;          // particle volume / domain volume
    double binder_ratio = 0.0;             // bond volume / particle volume
};

template <SphereSet Spheres, std::ranges::range Bonds>
[[nodiscard]] microstructure_statistics compute_microstructure_statistics(const Spheres& spheres, const Bonds& bonds,
                                                                          double domain_volume,
                                                                          double large_radius_threshold) {
    microstructure_statistics s;
    s.n_particles = sphere_count(spheres);
    std::vector<unsigned> degree(s.n_particles, 0);
    for (std::size_t i = 0; i < s.n_particles; ++i) {
        const double r = sphere_radius(spheres, i);
        s.particle_radius.add(r);
        s.particle_volume += sphere_volume(r);
        (r > large_radius_threshold ? s.n_large : s.n_small) += 1;
    }
    for (const auto& b : bonds) {
        ++s.n_bonds;
        ++degree[b.i];
        ++degree[b.j];
        s.bond_radius.add(b.radius);
        s.bond_volume += b.volume;
    }
    for (unsigned d : degree) s.coordination.add(static_cast<double>(d));
    s.packing_density = domain_volume > 0.0 ? s.particle_volume / domain_volume : 0.0;
    s.binder_ratio = s.particle_volume > 0.0 ? s.bond_volume / s.particle_volume : 0.0;
    return s;
}

}  // namespace agglo

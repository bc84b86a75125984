// The paper's stochastic microstructure model end to end (section 2.1): radii from the two-point distribution of
// mixing ratio a (Eq. (1)), initial placement in W = B(o, r) up to packing density eta (2.1.2, steps 1-3), the
// force-biased algorithm (step 4), the bond network G(l) = MST + near pairs and the calibration of l* to the binder
// ratio b (2.1.3), and the statistics of 2.1.4. One engine seeded by `seed` drives every random choice, so the same
// parameters and seed give the same agglomerate.
// Cost: O(N) placement, O(N) per force-biased iteration, O(N log N) bond network and calibration.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/bonds/volume_calibration.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/random.hpp"
#include "agglo/geometry/ball_domain.hpp"
#include "agglo/packing/force_biased.hpp"
#include "agglo/packing/initial_placement.hpp"
#include "agglo/sampling/size_distribution.hpp"
#include "agglo/stats/microstructure_statistics.hpp"

namespace agglo {

// Defaults: the paper's Table 2 and section 2 (eta = 0.56).
struct agglomerate_params {
    double agglomerate_radius = 4e-3;   // r, m
    double large_radius = 0.5e-3;       // r1, m
    double small_radius = 0.25e-3;      // r2, m (< r1)
    double mixing_ratio = 0.5;          // a, volume fraction of r1 particles, [0, 1]
    double packing_density = 0.56;      // eta, (0, 0.74)
    double binder_ratio = 0.1;          // b, bond volume / particle volume, > 0
    double bond_radius_factor = 0.4;    // k_b, (0, 1]
    force_biased_params packing{};      // overlap tolerance, iteration limit, ...

    // Particle indices are 32-bit (cell lists, bonds, contacts); 2^31 keeps a margin for the pairs' arithmetic.
    static constexpr double max_particles = 2147483648.0;

    // The mean number of particles the placement reaches, eta vol W / E[v]: by Eq. (1) the number-weighted mean
    // particle volume is 1 / (a / v1 + (1 - a) / v2).
    [[nodiscard]] double expected_particle_count() const noexcept {
        const double v1 = sphere_volume(large_radius), v2 = sphere_volume(small_radius);
        return packing_density * sphere_volume(agglomerate_radius) * (mixing_ratio / v1 + (1.0 - mixing_ratio) / v2);
    }

    void validate() const {
        require_positive("agglomerate_radius", agglomerate_radius);
        require_positive("small_radius", small_radius);
        if (!(large_radius > small_radius) || !std::isfinite(large_radius))
            throw invalid_parameter("large_radius", large_radius,
                                    "(small_radius, inf) with small_radius = " + detail::format_number(small_radius));
        if (!(large_radius < agglomerate_radius))
            throw invalid_parameter("large_radius", large_radius,
                                    "(small_radius, agglomerate_radius) with agglomerate_radius = " +
                                        detail::format_number(agglomerate_radius));
        require_closed("mixing_ratio", mixing_ratio, 0.0, 1.0);
        require_open("packing_density", packing_density, 0.0, 0.74);
        require_positive("binder_ratio", binder_ratio);
        require_left_open("bond_radius_factor", bond_radius_factor, 0.0, 1.0);
        agglo::validate(packing);
        // Refused before anything is allocated: such a request would otherwise grow memory until the machine ends it.
        if (!(expected_particle_count() <= max_particles)) {
            // Rounded down to three digits, so that the bound shown is itself accepted.
            const double exact = agglomerate_radius * std::cbrt(max_particles / expected_particle_count());
            const double unit = std::pow(10.0, std::floor(std::log10(exact)) - 2.0);
            const double largest = std::floor(exact / unit) * unit;
            throw invalid_parameter("agglomerate_radius", agglomerate_radius,
                                    "(large_radius, " + detail::format_number(largest) + "]: it asks for about " +
                                        detail::format_number(std::round(expected_particle_count())) +
                                        " particles at these radii, mixing ratio and density, more than the 2^31 an "
                                        "agglomerate may hold");
        }
        // The placement stops just below eta, so the first outer spheres must start above eta itself.
        if (packing.scheme == force_biased_scheme::contracting && !(packing.initial_nominal_density > packing_density))
            throw invalid_parameter("initial_nominal_density", packing.initial_nominal_density,
                                    "(" + detail::format_number(packing_density) +
                                        ", 8]: above packing_density (the outer spheres start larger)");
    }
};

struct stochastic_agglomerate {
    sphere_packing spheres;                  // centres (m, W centred at the origin) and radii (m)
    bond_set bonds;                          // calibrated bonds, sorted by (i, j)
    force_biased_result packing_report;      // its .packing is left empty: the spheres are above
    bond_calibration_report bond_report;
    microstructure_statistics statistics;
    double domain_volume = 0.0;              // vol W, m^3
    double runtime_s = 0.0;                  // wall time of the whole generation
};

// Bonds an existing packing (from any tool) with the paper's network and calibration, and computes its statistics.
[[nodiscard]] inline stochastic_agglomerate bond_agglomerate(sphere_packing spheres, double domain_volume,
                                                             const agglomerate_params& params) {
    require_positive("domain_volume", domain_volume);
    require_positive("binder_ratio", params.binder_ratio);
    require_left_open("bond_radius_factor", params.bond_radius_factor, 0.0, 1.0);
    const auto start = std::chrono::steady_clock::now();
    stochastic_agglomerate out;
    out.spheres = std::move(spheres);
    auto calibration = calibrate_bonds(out.spheres, bond_calibration_params{params.binder_ratio, params.bond_radius_factor});
    out.bonds = std::move(calibration.bonds);
    out.bond_report = calibration.report;
    out.domain_volume = domain_volume;
    out.statistics = compute_microstructure_statistics(out.spheres, out.bonds, domain_volume,
                                                       0.5 * (params.large_radius + params.small_radius));
    out.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

[[nodiscard]] inline stochastic_agglomerate generate_agglomerate(const agglomerate_params& params, std::uint64_t seed) {
    params.validate();
    const auto start = std::chrono::steady_clock::now();
    rng engine(seed);
    const ball_domain domain(vec3::Zero(), params.agglomerate_radius);
    const two_point_radius_distribution radii(params.large_radius, params.small_radius, params.mixing_ratio);
    const sphere_packing initial =
        initial_placement(domain, radii, engine, initial_placement_params{params.packing_density});
    force_biased_result packed = force_biased(initial, domain, params.packing);
    stochastic_agglomerate out = bond_agglomerate(std::move(packed.packing), domain.volume(), params);
    packed.packing = {};
    out.packing_report = std::move(packed);
    out.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

}  // namespace agglo

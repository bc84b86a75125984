// Initial placement of primary particles, steps 1-3 of the random packing in paper section 2.1.2: starting from an
// empty set, draw a candidate centre uniformly in the sampling domain W and a radius from R_p, and accept it while
//     (sum of accepted sphere volumes + candidate volume) / vol W <= eta;
// the first candidate that would exceed eta ends the placement. The spheres overlap freely; the force-biased
// algorithm (force_biased.hpp, step 4) then removes the overlaps. Centres lie in W (see domain.hpp), so eta is
// particle volume / vol W exactly as the paper defines it.
// Each candidate draws its centre first, then its radius, from the one engine. Cost: O(N) for N spheres.
#pragma once

#include <cstddef>
#include <string>

#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/random.hpp"
#include "agglo/geometry/domain.hpp"
#include "agglo/sampling/size_distribution.hpp"

namespace agglo {

struct initial_placement_params {
    // eta: target volume fraction of the particles in W, in (0, 0.74) (0.74 is the densest packing of equal spheres).
    double packing_density = 0.56;
    // Guard against a radius distribution far too fine for W (which would exhaust memory rather than finish):
    // needing more spheres than this throws invalid_parameter. At least 1.
    std::size_t max_spheres = 100'000'000;
};

// Returns the accepted spheres in the order they were drawn. Radii drawn must be positive and finite.
template <Domain D, RadiusSampler S>
[[nodiscard]] sphere_packing initial_placement(const D& domain, const S& radius_sampler, rng& g,
                                               const initial_placement_params& params = {}) {
    require_open("packing_density", params.packing_density, 0.0, 0.74);
    if (params.max_spheres < 1) throw invalid_parameter("max_spheres", 0.0, "[1, inf)");
    const double domain_volume = domain.volume();
    require_positive("domain volume", domain_volume);

    sphere_packing packing;
    double accepted_volume = 0.0;
    for (;;) {
        const vec3 centre = domain.sample(g);
        const double radius = static_cast<double>(radius_sampler(g));
        require_positive("sampled radius", radius);
        const double volume = sphere_volume(radius);
        if (!((accepted_volume + volume) / domain_volume <= params.packing_density)) break;
        if (packing.size() == params.max_spheres)
            throw invalid_parameter("max_spheres", "= " + std::to_string(params.max_spheres) +
                                                       " is too few spheres to reach packing_density: raise it");
        packing.push_back(centre, radius);
        accepted_volume += volume;
    }
    return packing;
}

}  // namespace agglo

// The paper's primary-breakage criterion (section 2.3): the agglomerate counts as broken when it has split into two
// or more parts and the largest part holds less than 90 % of the initial volume, where fragments of fewer than
// four primary particles are debris and take no part (they are neither "parts" nor the largest part). Both
// thresholds are parameters. Shedding debris alone therefore never counts as breakage, however much is shed.
// The volume fractions of the largest and second largest fragments are taken relative to the initial agglomerate
// volume; everything else (further fragments and debris) is the rest. Cost: O(F) for F fragments.
#pragma once

#include <cstddef>

#include "agglo/core/error.hpp"
#include "agglo/fragments/fragments.hpp"

namespace agglo {

struct breakage_criterion {
    double largest_fraction = 0.9;         // broken when the largest non-debris fragment is below this share
    std::size_t min_fragment_particles = 4;  // fragments with fewer particles are debris

    void validate() const {
        require_left_open("largest_fraction", largest_fraction, 0.0, 1.0);
        if (min_fragment_particles < 1)
            throw invalid_parameter("min_fragment_particles", static_cast<double>(min_fragment_particles), "[1, inf)");
    }
};

struct breakage_state {
    bool broken = false;
    std::size_t n_fragments = 0;                 // non-debris fragments
    std::size_t n_debris = 0;                    // debris fragments
    double largest_fragment_volume_fraction = 0;  // of the initial volume
    double second_fragment_volume_fraction = 0;
    double rest_volume_fraction = 0;             // further fragments and all debris
    double debris_volume_fraction = 0;
};

[[nodiscard]] inline breakage_state evaluate_breakage(const fragment_set& fragments, double initial_volume,
                                                      const breakage_criterion& criterion = {}) {
    criterion.validate();
    require_positive("initial_volume", initial_volume);
    breakage_state s;
    double largest = 0.0, second = 0.0, debris = 0.0;
    // fragments are sorted by decreasing volume, but a large debris particle can outweigh a fragment of small ones.
    for (std::size_t f = 0; f < fragments.size(); ++f) {
        if (fragments.particle_count[f] < criterion.min_fragment_particles) {
            ++s.n_debris;
            debris += fragments.volume[f];
            continue;
        }
        ++s.n_fragments;
        if (fragments.volume[f] > largest) {
            second = largest;
            largest = fragments.volume[f];
        } else if (fragments.volume[f] > second) {
            second = fragments.volume[f];
        }
    }
    s.largest_fragment_volume_fraction = largest / initial_volume;
    s.second_fragment_volume_fraction = second / initial_volume;
    s.rest_volume_fraction = 1.0 - s.largest_fragment_volume_fraction - s.second_fragment_volume_fraction;
    s.debris_volume_fraction = debris / initial_volume;
    s.broken = s.n_fragments >= 2 && s.largest_fragment_volume_fraction < criterion.largest_fraction;
    return s;
}

}  // namespace agglo

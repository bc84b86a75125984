// The paper's primary-breakage criterion (section 2.3): the agglomerate counts as broken when it has split into two
// or more parts and the largest part holds less than 90 % of the volume, where fragments of fewer than four primary
// particles are debris: they are neither parts nor the largest part. Both thresholds are parameters. Shedding debris
// alone therefore never counts as breakage, however much is shed.
// Of which volume the 90 % are is a choice (basis). The default takes the initial volume, so that shed debris counts
// towards the largest part's loss. The paper's words ("excluded from the volume-ratio analysis"; Figure 8: "at least
// 10 % loss of volume excluding debris") read as the volume outside debris (basis = non_debris), but under that
// reading the default agglomerate (a = 0.5, seed 1) shows no breakage by 35 % deformation (wall at 0.5 m/s): our
// agglomerates shed debris and small fragments, and at the breakage of the initial-volume reading the largest part
// holds 0.87 of the volume and the second 0.04, where the paper's Figure 11 has 0.48 and 0.34 on average. The
// volume fractions reported are of the initial volume either way. Cost: O(F) for F fragments.
#pragma once

#include <cstddef>

#include "agglo/core/error.hpp"
#include "agglo/fragments/fragments.hpp"

namespace agglo {

// What the largest fragment's share is taken of: the initial volume (the default), or the volume outside debris.
enum class breakage_volume_basis { initial, non_debris };
// The basis's name in options and output files.
[[nodiscard]] constexpr const char* name_of(breakage_volume_basis b) noexcept {
    return b == breakage_volume_basis::non_debris ? "non-debris" : "initial";
}

struct breakage_criterion {
    double largest_fraction = 0.9;         // broken when the largest non-debris fragment is below this share
    std::size_t min_fragment_particles = 4;  // fragments with fewer particles are debris
    breakage_volume_basis basis = breakage_volume_basis::initial;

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
    const double basis = criterion.basis == breakage_volume_basis::initial ? initial_volume : initial_volume - debris;
    s.broken = s.n_fragments >= 2 && largest < criterion.largest_fraction * basis;
    return s;
}

}  // namespace agglo

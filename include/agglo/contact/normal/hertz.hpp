// Hertz's elastic normal force between spheres (Hertz 1882; Johnson 1985, ch. 4; physics.md section 3), the normal
// sub-law MUSEN uses:
//     a = sqrt(R* delta),   S_n = 2 E* a,   F = (4/3) E* sqrt(R*) delta^(3/2) = (4/3) E* a delta,
//     stored energy U = (8/15) E* sqrt(R*) delta^(5/2) = (2/5) F delta;
// a head-on impact at speed v between bodies of effective mass m* stops at 1/2 m* v^2 = U(delta_max), so
//     delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)    (impact_overlap: the time-step rules' worst new contact).
// It is also the template for writing a sub-law: a small value type with the three static traits and one const
// evaluate(). Cost: one square root.
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/core/materials.hpp"

namespace agglo {

struct hertz_normal {
    static constexpr bool needs_rotation = false;
    using history_type = no_history;
    static constexpr double range_extension = 0.0;  // m: acts only while the spheres overlap

    // Requires k.overlap > 0.
    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE normal_response evaluate(const contact_kinematics& k, const pair_properties& p) const noexcept {
        normal_response r;
        r.contact_radius = std::sqrt(k.effective_radius * k.overlap);
        r.stiffness = 2.0 * p.effective_youngs_modulus * r.contact_radius;
        r.force = (2.0 / 3.0) * r.stiffness * k.overlap;
        r.energy = 0.4 * r.force * k.overlap;
        return r;
    }

    // delta_max (m) of a head-on impact at `speed` (m/s) of bodies of effective radius (m) and mass (kg), all > 0.
    [[nodiscard]] double impact_overlap(const pair_properties& p, double effective_radius, double effective_mass,
                                        double speed) const noexcept {
        return std::pow(15.0 * effective_mass * speed * speed /
                            (16.0 * p.effective_youngs_modulus * std::sqrt(effective_radius)),
                        0.4);
    }
};

}  // namespace agglo

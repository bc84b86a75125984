// Viscous damping calibrated by the coefficient of restitution e (Tsuji, Tanaka & Ishida 1992; the form MUSEN and
// EDEM use; physics.md section 3): a dashpot in parallel with a spring of current stiffness S has the coefficient
//     eta(S) = -2 sqrt(5/6) beta sqrt(S m*),     beta = ln e / sqrt(pi^2 + ln^2 e)  (pair_properties::damping_ratio)
// so the normal damping force on i is -eta(S_n) u_n n and the tangential one -eta(S_t) v_t: both oppose the
// relative motion. Because S_n grows as delta^(1/2), the rebound velocity ratio does not depend on impact speed.
//
// prevent_attraction clamps the total normal force (elastic + damping) at zero, so that a contact that unloads
// fast cannot pull the spheres together (LAMMPS's choice). MUSEN does not clamp, hence the default is false. Without
// the clamp the rebound ratio equals e up to a first-order time-step error (tests/unit/impact.cpp: within 1e-3 at
// T_c/dt = 2000 for e = 0.2 ... 0.9); with it the cut-off tensile tail raises the rebound (e = 0.2 gives 0.32).
// Cost: one square root per stiffness.
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/core/materials.hpp"

namespace agglo {

struct restitution_damping {
    static constexpr bool needs_rotation = false;
    using history_type = no_history;
    static constexpr double range_extension = 0.0;  // m

    bool prevent_attraction = false;  // clamp the total normal force at >= 0 (MUSEN: false)

    // Dashpot coefficient for a spring of stiffness `stiffness` (N/m), N s/m.
    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE double evaluate(const contact_kinematics& k, const pair_properties& p,
                                  double stiffness) const noexcept {
        return -2.0 * std::sqrt(5.0 / 6.0) * p.damping_ratio * std::sqrt(stiffness * k.effective_mass);
    }
};

}  // namespace agglo

// Constant rolling-resistance torque, model A of Ai, Chen, Rotter & Ooi (2011, Powder Technology 206:269), as MUSEN
// applies it: each particle's own spin is opposed by a torque of fixed magnitude
//     M_i = -mu_r |F_n,el| r_i w_i / |w_i|        (and likewise for j with r_j, w_j; nothing when w = 0)
// where F_n,el is the elastic normal force. It dissipates mu_r |F_n,el| (r_i |w_i| + r_j |w_j|) per unit time and
// cannot hold a static moment; with an explicit integrator a slowly turning particle's spin may flip sign from step
// to step instead of settling at zero. Not angular-momentum conserving by construction (it brakes each spin).
// Cost: up to two square roots and one division.
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/core/materials.hpp"

namespace agglo {

struct constant_torque_rolling {
    static constexpr bool needs_rotation = true;
    using history_type = no_history;
    static constexpr double range_extension = 0.0;  // m

    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE rolling_response evaluate(const contact_kinematics& k, const pair_properties& p,
                                            const normal_response& n, history_type&, double dt) const noexcept {
        rolling_response r;
        const double moment = p.rolling_friction * std::abs(n.force);
        const double spin_i = k.spin_i.norm();
        const double spin_j = k.spin_j.norm();
        // 1/|w_i| and 1/|w_j| from one division when both spin (the usual case, so the branch predicts well).
        // The product must stay a normal number for that: spins of 1e-154 rad/s and less take two divisions.
        double inverse_i = 0.0, inverse_j = 0.0;
        const double product = spin_i * spin_j;
        if (product > 1e-300 && product < 1e300) {
            const double inverse = 1.0 / product;
            inverse_i = spin_j * inverse;
            inverse_j = spin_i * inverse;
        } else {
            if (spin_i > 0.0) inverse_i = 1.0 / spin_i;
            if (spin_j > 0.0) inverse_j = 1.0 / spin_j;
        }
        if (spin_i > 0.0) {
            r.torque_i = (-moment * k.radius_i * inverse_i) * k.spin_i;
            r.loss += moment * k.radius_i * spin_i * dt;
        }
        if (spin_j > 0.0) {
            r.torque_j = (-moment * k.radius_j * inverse_j) * k.spin_j;
            r.loss += moment * k.radius_j * spin_j * dt;
        }
        return r;
    }
};

}  // namespace agglo

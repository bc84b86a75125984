// Constant rolling-resistance torque, model A of Ai, Chen, Rotter & Ooi (2011, Powder Technology 206:269), as MUSEN
// applies it: each particle's own spin is opposed by a torque of fixed magnitude
//     M_i = -mu_r |F_n,el| r_i w_i / |w_i|        (and likewise for j with r_j, w_j; nothing when w = 0)
// where F_n,el is the elastic normal force. It dissipates mu_r |F_n,el| (r_i |w_i| + r_j |w_j|) per unit time and
// cannot hold a static moment; with an explicit integrator a slowly turning particle's spin may flip sign from step
// to step instead of settling at zero. Not angular-momentum conserving by construction (it brakes each spin).
// Cost: up to two square roots.
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/materials.hpp"
#include "agglo/contact/none.hpp"

namespace agglo {

struct constant_torque_rolling {
    static constexpr bool needs_rotation = true;
    using history_type = no_history;
    static constexpr double range_extension = 0.0;  // m

    [[nodiscard]] rolling_response evaluate(const contact_kinematics& k, const pair_properties& p,
                                            const normal_response& n, history_type&, double dt) const noexcept {
        rolling_response r;
        const double moment = p.rolling_friction * std::abs(n.force);
        const double spin_i = k.spin_i.norm();
        if (spin_i > 0.0) {
            r.torque_i = (-moment * k.radius_i / spin_i) * k.spin_i;
            r.loss += moment * k.radius_i * spin_i * dt;
        }
        const double spin_j = k.spin_j.norm();
        if (spin_j > 0.0) {
            r.torque_j = (-moment * k.radius_j / spin_j) * k.spin_j;
            r.loss += moment * k.radius_j * spin_j * dt;
        }
        return r;
    }
};

}  // namespace agglo

// Elastic-plastic spring-dashpot rolling resistance, model C of Ai, Chen, Rotter & Ooi (2011, Powder Technology
// 206:269), the one recommended for quasi-static loading because it can hold a static moment:
//     relative rolling spin   w_r = (w_i - w_j) minus its component along n (twisting is not rolling)
//     spring                  theta += w_r dt (stored per contact, turned into the contact plane each step),
//                             M_k = -k_r theta,  k_r = c_k mu_r^2 R*^2 S_n   (Ai et al.: c_k = 2.25, with the
//                             Hertz tangent stiffness S_n standing in for their linear k_n),
//                             |M_k| <= M_m = mu_r R* |F_n,el| (full mobilisation; theta is reset onto the limit)
//     dashpot                 M_d = -C_r w_r, C_r = 2 eta_r sqrt(I_r k_r), times f once fully mobilised,
//                             1/I_r = 1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)
// The torque on i is M_k + M_d and on j its opposite, so angular momentum is conserved. A wall has no spin and adds
// nothing to 1/I_r. Energy: the spring stores U = k_r |theta|^2 / 2; each step books as dissipated the work the
// torques took from the relative spin, -M . w_r dt, less what U gained (kept in the history), so stored +
// dissipated closes against the work done, whether the dashpot or a reset at the limit did the dissipating. Cost: three square roots per contact and step.
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

struct spring_dashpot_rolling {
    static constexpr bool needs_rotation = true;
    struct history_type {
        vec3 angle = vec3::Zero();  // rolling spring theta, rad
        double energy = 0.0;        // k_r |theta|^2 / 2 at the end of the previous step, J
    };
    static constexpr double range_extension = 0.0;  // m

    double stiffness_coefficient = 2.25;  // c_k (Ai et al. 2011)
    double damping_ratio = 0.3;           // eta_r, fraction of critical rolling damping (Ai et al. 2011: 0.3)
    double plastic_damping_factor = 0.0;  // f: dashpot share kept once fully mobilised (Ai et al. 2011: 0)

    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE rolling_response evaluate(const contact_kinematics& k, const pair_properties& p,
                                            const normal_response& n, history_type& h, double dt) const noexcept {
        rolling_response r;
        const double lever = p.rolling_friction * k.effective_radius;
        const double stiffness = stiffness_coefficient * lever * lever * n.stiffness;
        vec3& theta = h.angle;
        if (!(stiffness > 0.0)) {
            h = history_type{};
            return r;
        }
        vec3 spin = k.spin_i - k.spin_j;
        spin -= spin.dot(k.normal) * k.normal;

        const double length2 = theta.squaredNorm();
        if (length2 > 0.0) {
            theta -= theta.dot(k.normal) * k.normal;
            const double projected2 = theta.squaredNorm();
            if (projected2 > 0.0) theta *= std::sqrt(length2 / projected2);
        }
        theta += dt * spin;
        vec3 moment = -stiffness * theta;
        const double limit = lever * std::abs(n.force);
        const double moment2 = moment.squaredNorm();
        double dashpot_share = 1.0;
        if (moment2 > limit * limit) {
            moment *= limit / std::sqrt(moment2);
            theta = moment / -stiffness;
            dashpot_share = plastic_damping_factor;
        }
        r.energy = 0.5 * stiffness * theta.squaredNorm();
        const double inverse_rolling_inertia =
            rolling_mobility(k.inverse_mass_i, k.inverse_inertia_i, k.radius_i) +
            rolling_mobility(k.inverse_mass_j, k.inverse_inertia_j, k.radius_j);
        if (inverse_rolling_inertia > 0.0) {
            const double coefficient =
                dashpot_share * 2.0 * damping_ratio * std::sqrt(stiffness / inverse_rolling_inertia);
            moment -= coefficient * spin;
        }
        r.loss = -moment.dot(spin) * dt - (r.energy - h.energy);
        h.energy = r.energy;
        r.torque_i = moment;
        r.torque_j = -moment;
        return r;
    }

private:
    // 1 / (I + m r^2) from the inverse mass and inertia; 0 for a body that cannot move or turn.
    [[nodiscard]] static double rolling_mobility(double inverse_mass, double inverse_inertia, double radius) noexcept {
        const double denominator = inverse_mass + radius * radius * inverse_inertia;
        return denominator > 0.0 ? inverse_mass * inverse_inertia / denominator : 0.0;
    }
};

}  // namespace agglo

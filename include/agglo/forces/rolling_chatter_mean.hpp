// MUSEN's constant rolling torque capped so that it never reverses a spin: each particle's total constant rolling
// torque (the sum over its contacts of -mu_r |F_n,el| r_i w_i / |w_i|, contact/rolling/constant_torque.hpp; every
// term points along -w_i) is capped at
//     |T_roll,i| <= I_i |w_i| / tau.
// With tau the step (experiments/uniaxial_compression.hpp's default) the torque may stop a spin within one step but
// not turn it: the viscous limit I w / dt that the uncapped law has on average when integrated explicitly
// (tests/unit/rolling_chatter.cpp: mean torque min(M, I w / dt)), without its step-to-step sign flips. MUSEN
// 1.74.2's runs at the paper's step follow this capped law, not the flipping one (docs/design.md, "Rolling").
// A wall s times faster turns the particles s times faster, so the cap at the run's own step resists s times more;
// with tau = s x the paper's step (agglo-study --fast) the fast run feels the resistance the paper's settings give
// (a viscous torque, which is what keeps the same value under the time scaling).
// Cost: a word per eight particles per step (core/detail/flag_scan.hpp), and O(1) for each particle a contact acted
// on (dissipative_contact_terms marks them), after the contact forces of the step have been summed.
#pragma once

#include <cmath>
#include <cstddef>

#include "agglo/core/concepts.hpp"
#include "agglo/core/detail/flag_scan.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/midpoint_work.hpp"

namespace agglo {

// Caps the rolling torques summed in `terms` (by the contact drivers, constant-torque rolling only) at I |w| / tau
// (tau in s, > 0) and takes the excess off the state's torques. The spins must still be the half-step ones the
// contact law saw.
template <RotationalState S>
void cap_rolling_torque_at_chatter_mean(S& state, double tau, dissipative_contact_terms& terms) {
    require_positive("tau", tau);
    auto w = state.angular_velocities();
    auto t = state.torques();
    auto inverse_inertia = state.inverse_inertias();
    const std::size_t n = terms.size();
    // A particle without contact has no rolling torque to cap.
    detail::for_each_flagged(terms.acted.data(), nullptr, n, [&](std::size_t i) {
        // The default runs this pass every step: compared squared, a particle under its cap costs no root or
        // division (|T| > |w| / (I^-1 tau) as |T|^2 (I^-1 tau)^2 > |w|^2; a fixed particle, I^-1 = 0, is never capped).
        const vec3 rolling = terms.rolling_torque[i];
        const double rate = inverse_inertia[i] * tau;
        const double spin_sq = vec3(w[i]).squaredNorm();
        if (!(rolling.squaredNorm() * (rate * rate) > spin_sq)) return;
        const double magnitude = rolling.norm();
        const double mean = std::sqrt(spin_sq) / rate;
        const vec3 capped = (mean / magnitude) * rolling;
        t[i] = vec3(t[i]) + (capped - rolling);
        terms.rolling_torque[i] = capped;
    });
}

}  // namespace agglo

// Local non-viscous damping (Cundall 1987, "Distinct element models of rock and soil structure", in Analytical and
// Computational Methods in Engineering Rock Mechanics, ch. 4; Potyondy & Cundall 2004, Eq. 3; PFC's and Yade's
// NewtonIntegrator "damping"): each component of every particle's resultant force and torque is reduced by a
// fraction alpha of its magnitude where it drives the motion, and raised by as much where it opposes it,
//     F_c <- F_c - alpha |F_c| sign(v_c),      M_c <- M_c - alpha |M_c| sign(w_c),
// with v and w estimated at the force's time from the half-step values, v(t - dt/2) + (kick / 2) F / m (Yade's
// second-order form).
//
// Why: over a cycle of an oscillation it removes about 4 alpha of the oscillation's energy (for small alpha, as a
// dashpot of damping ratio alpha / pi would), whatever the frequency, and it acts only where a particle's resultant
// force is out of balance: in a loading slow enough to be quasi-static the resultants vanish and so does the
// damping. PFC's bonded-particle model loads with alpha = 0.7 so that the rock settles after each bond break instead
// of ringing on. In the paper's compression it does not help a faster wall: it also resists the acceleration the
// wall imposes, and the force curve stiffens with alpha (docs/accuracy.md, "The rolling torque's chatter"). It is
// not in the paper's (MUSEN's) model; alpha = 0 leaves the forces untouched and costs nothing.
//
// Energy: the reductions are added to the step's dissipative contact terms (forces/midpoint_work.hpp), whose
// mid-step work is booked as damping loss, so an energy balance still closes.
// Cost: O(N) per step, after all other forces of the step have been summed.
#pragma once

#include <cstddef>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/midpoint_work.hpp"

namespace agglo {

// alpha in [0, 1): 0 is no damping; 1 would cancel every driving force.
inline void validate_local_damping(double alpha) { require_right_open("local_damping", alpha, 0.0, 1.0); }

// Applies the damping to the forces and torques of `state` (all other forces of the step summed, velocities and
// spins still the half-step ones) and adds what it took to `terms`. `kick` is the coming velocity increment's time
// (leapfrog::kick()).
template <RotationalState S>
void apply_local_damping(S& state, double alpha, double kick, dissipative_contact_terms& terms) {
    auto v = state.velocities();
    auto w = state.angular_velocities();
    auto f = state.forces();
    auto t = state.torques();
    auto inverse_mass = state.inverse_masses();
    auto inverse_inertia = state.inverse_inertias();
    const std::size_t n = terms.size();
    const auto damp = [alpha](double load, double rate) {
        return load * rate > 0.0 ? -alpha * load : load * rate < 0.0 ? alpha * load : 0.0;
    };
    for (std::size_t i = 0; i < n; ++i) {
        const vec3 force = f[i];
        const vec3 torque = t[i];
        const vec3 velocity = vec3(v[i]) + (0.5 * kick * inverse_mass[i]) * force;
        const vec3 spin = vec3(w[i]) + (0.5 * kick * inverse_inertia[i]) * torque;
        const vec3 force_change(damp(force.x(), velocity.x()), damp(force.y(), velocity.y()),
                                damp(force.z(), velocity.z()));
        const vec3 torque_change(damp(torque.x(), spin.x()), damp(torque.y(), spin.y()), damp(torque.z(), spin.z()));
        f[i] = force + force_change;
        t[i] = torque + torque_change;
        terms.mark(i);
        terms.damping_force[i] += force_change;
        terms.damping_torque[i] += torque_change;
    }
}

}  // namespace agglo

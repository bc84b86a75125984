// Contact kinematics: the first stage of every contact law (LAMMPS granular order; physics.md section 3).
//
// For spheres i and j with centres x, radii r, velocities v and spins w:
//     n = (x_i - x_j) / |x_i - x_j|              unit normal, from j to i
//     delta = r_i + r_j - |x_i - x_j|            overlap, > 0 in contact
//     l_i = r_i - delta/2, l_j = r_j - delta/2   lever arms to the contact point (l_i + l_j = |x_i - x_j|)
//     v_rel = v_i - v_j - (l_i w_i + l_j w_j) x n  velocity of i's surface relative to j's at the contact point
//     u_n = v_rel . n (< 0 approaching), v_t = v_rel - u_n n
//     R* = r_i r_j / (r_i + r_j), m* = m_i m_j / (m_i + m_j)
// The lever arms sum to the centre distance, so a tangential force F on i and -F on j applied at the contact point
// give torques that conserve angular momentum exactly. A plane wall is the limit r_j -> inf, m_j -> inf: n is the
// wall's normal, R* = r_i, m* = m_i, and the wall's velocity takes the place of v_j. Cost: O(1), two divisions.
//
// The records that later stages hand on (normal_response, tangential_response, rolling_response) live here too,
// so that a sub-law header needs nothing but this one.
#pragma once

#include <Eigen/Geometry>  // cross products

#include "agglo/core/vec.hpp"

// Contact laws are evaluated once per contact and step inside the drivers' loops; GCC's inliner gives up on the
// longer sub-laws (Mindlin's evaluate) and on the kinematics, and a call then passes every record through memory.
// Forced inlining keeps the whole law in registers.
#if defined(__GNUC__) || defined(__clang__)
#define AGGLO_DETAIL_FORCE_INLINE [[gnu::always_inline]] inline
#define AGGLO_DETAIL_INLINE_LAMBDA __attribute__((always_inline))
#else
#define AGGLO_DETAIL_FORCE_INLINE inline
#define AGGLO_DETAIL_INLINE_LAMBDA
#endif

namespace agglo {

struct contact_kinematics {
    vec3 normal = vec3::UnitZ();               // unit, from j to i
    double overlap = 0.0;                      // delta, m
    double effective_radius = 0.0;             // R*, m
    double effective_mass = 0.0;               // m*, kg
    double normal_speed = 0.0;                 // u_n, m/s (< 0 approaching)
    vec3 tangential_velocity = vec3::Zero();   // v_t, m/s
    vec3 spin_i = vec3::Zero();                // w_i, rad/s
    vec3 spin_j = vec3::Zero();                // w_j, rad/s (zero for a wall)
    double radius_i = 0.0, radius_j = 0.0;     // m (radius_j = 0 for a wall: it has no spin to resist)
    double lever_i = 0.0, lever_j = 0.0;       // m
    double inverse_mass_i = 0.0, inverse_mass_j = 0.0;        // 1/kg (0 for a wall)
    double inverse_inertia_i = 0.0, inverse_inertia_j = 0.0;  // 1/(kg m^2) (0 for a wall)
};

// Two spheres in contact. `separation` = x_i - x_j, `distance` = |separation| > 0. Pass zero spins and inverse
// inertias for a state without rotation.
[[nodiscard]] AGGLO_DETAIL_FORCE_INLINE contact_kinematics pair_kinematics(const vec3& separation, double distance, double radius_i,
                                                        double radius_j, const vec3& velocity_i,
                                                        const vec3& velocity_j, const vec3& spin_i,
                                                        const vec3& spin_j, double inverse_mass_i,
                                                        double inverse_mass_j, double inverse_inertia_i,
                                                        double inverse_inertia_j) noexcept {
    contact_kinematics k;
    // 1/|d| and R* from one division: divisions and square roots share one slow unit, which bounds a contact.
    const double radius_sum = radius_i + radius_j;
    const double inverse = 1.0 / (distance * radius_sum);
    k.normal = (radius_sum * inverse) * separation;
    k.overlap = radius_sum - distance;
    k.effective_radius = radius_i * radius_j * distance * inverse;
    k.effective_mass = 1.0 / (inverse_mass_i + inverse_mass_j);
    k.lever_i = radius_i - 0.5 * k.overlap;
    k.lever_j = radius_j - 0.5 * k.overlap;
    const vec3 relative = velocity_i - velocity_j - (k.lever_i * spin_i + k.lever_j * spin_j).cross(k.normal);
    k.normal_speed = relative.dot(k.normal);
    k.tangential_velocity = relative - k.normal_speed * k.normal;
    k.spin_i = spin_i;
    k.spin_j = spin_j;
    k.radius_i = radius_i;
    k.radius_j = radius_j;
    k.inverse_mass_i = inverse_mass_i;
    k.inverse_mass_j = inverse_mass_j;
    k.inverse_inertia_i = inverse_inertia_i;
    k.inverse_inertia_j = inverse_inertia_j;
    return k;
}

// A sphere touching a plane wall: `wall_normal` points into the particle side, `overlap` = r - signed distance of
// the centre from the plane.
[[nodiscard]] AGGLO_DETAIL_FORCE_INLINE contact_kinematics wall_kinematics(const vec3& wall_normal, double overlap, double radius,
                                                        const vec3& velocity, const vec3& wall_velocity,
                                                        const vec3& spin, double inverse_mass,
                                                        double inverse_inertia) noexcept {
    contact_kinematics k;
    k.normal = wall_normal;
    k.overlap = overlap;
    k.effective_radius = radius;
    k.effective_mass = 1.0 / inverse_mass;
    k.lever_i = radius - 0.5 * overlap;
    const vec3 relative = velocity - wall_velocity - k.lever_i * spin.cross(wall_normal);
    k.normal_speed = relative.dot(wall_normal);
    k.tangential_velocity = relative - k.normal_speed * wall_normal;
    k.spin_i = spin;
    k.radius_i = radius;
    k.inverse_mass_i = inverse_mass;
    k.inverse_inertia_i = inverse_inertia;
    return k;
}

// What a normal sub-law reports: the elastic part of the normal force and what later stages derive from it.
struct normal_response {
    double force = 0.0;           // elastic normal force on i along n, N (> 0 repulsive)
    double stiffness = 0.0;       // S_n = dF/d delta, N/m
    double contact_radius = 0.0;  // a, m
    double energy = 0.0;          // elastic energy stored, J
};

// The tangent stiffnesses of a spring between two bodies, what a law answers for the stiffness-based time step
// (integrate/stiffness_timestep.hpp).
struct spring_stiffness {
    double normal = 0.0;   // k_n, N/m
    double shear = 0.0;    // k_t, N/m
    double bending = 0.0;  // k_bend, N m/rad
    double torsion = 0.0;  // k_twist, N m/rad
};

// What the tangential stage receives from the composer.
// Which normal force sets the Coulomb limit: the elastic one (MUSEN) or elastic + damping (LAMMPS).
enum class coulomb_limit { elastic, total };

struct tangential_input {
    double stiffness = 0.0;            // S_t, N/m (from the tangential sub-law's own stiffness())
    double damping_coefficient = 0.0;  // dashpot coefficient for S_t, N s/m (0 without a damping sub-law)
    double critical_force = 0.0;       // Coulomb limit mu |F_n|, N
};

struct tangential_response {
    vec3 force = vec3::Zero();  // on i, in the contact plane, N
    double energy = 0.0;        // elastic energy in the tangential spring, J
    double slip_loss = 0.0;     // energy dissipated by sliding in this step, J
    double damping_loss = 0.0;  // energy dissipated by the tangential dashpot in this step, J
    double energy_change = 0.0;  // energy - the spring's energy after the previous step, J
    bool sliding = false;        // the force is on the Coulomb limit
};

struct rolling_response {
    vec3 torque_i = vec3::Zero();  // N m
    vec3 torque_j = vec3::Zero();  // N m (ignored for a wall)
    double energy = 0.0;           // elastic energy in the rolling spring, J
    double loss = 0.0;             // energy dissipated by rolling resistance in this step, J
};

}  // namespace agglo

// Single-contact impacts and their theory: the engine behind the Chung & Ooi (2011) benchmarks
// (verification/chung_ooi.hpp) and the time-step studies.
//
//   hertz_impact(E*, R*, m*, v)        Hertz's elastic head-on impact (Johnson 1985, section 11.4):
//                                      delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5),
//                                      F_max = (4/3) E* sqrt(R*) delta_max^(3/2),
//                                      t_c = 2 (delta_max / v) int_0^1 (1 - x^(5/2))^(-1/2) dx
//                                          = (4/5) B(2/5, 1/2) delta_max / v = 2.9432 delta_max / v
//   rigid_body_impact(i, j, n, e, mu)  rigid-body impulse theory of an oblique impact with Coulomb friction
//                                      (Maw, Barber & Fawcett 1976 in the rigid limit; Wu, Thornton & Li 2009):
//                                      J_n = (1 + e) u / (1/m_i + 1/m_j), the impulse that would stop the slip of
//                                      the contact points J_stick = |v_s| / (1/m_i + 1/m_j + l_i^2/I_i + l_j^2/I_j),
//                                      and J_t = min(J_stick, mu J_n) along -v_s: sticking (rolling at separation)
//                                      below the limit, gross sliding above it
//   simulate_impact(law, setup)        one collision run with the library's drivers and leapfrog, measuring peak
//                                      normal force, maximum overlap, contact time and the state after separation
//
// Geometry of simulate_impact: the contact normal is +z. Sphere i starts above, sphere j (or the plane z = 0) below,
// separated by a tenth of the predicted maximum overlap, so the free flight is short. The overlap is sampled at the
// start of every step and the contact time is taken between the interpolated zero crossings (linear near both
// ends, where the force vanishes and the overlap rate is finite, so the crossing is found to O(dt^2)).
// Cost: O(t_c / dt) steps of two particles.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "agglo/contact/contact_law.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo::verification {

struct hertz_prediction {
    double max_overlap = 0.0;   // m
    double peak_force = 0.0;    // N
    double contact_time = 0.0;  // s
};

// Elastic head-on impact at relative normal speed `speed` (m/s) for effective modulus E* (Pa), radius R* (m) and
// mass m* (kg).
[[nodiscard]] inline hertz_prediction hertz_impact(double effective_modulus, double effective_radius,
                                                   double effective_mass, double speed) {
    require_positive("effective_modulus", effective_modulus);
    require_positive("effective_radius", effective_radius);
    require_positive("effective_mass", effective_mass);
    require_positive("speed", speed);
    hertz_prediction p;
    p.max_overlap =
        std::pow(15.0 * effective_mass * speed * speed / (16.0 * effective_modulus * std::sqrt(effective_radius)), 0.4);
    p.peak_force = 4.0 / 3.0 * effective_modulus * std::sqrt(effective_radius) * std::pow(p.max_overlap, 1.5);
    const double beta = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    p.contact_time = 0.8 * beta * p.max_overlap / speed;
    return p;
}

// A rigid body in the impulse theory: inverse mass and inertia (0 for a wall or a fixed sphere), lever arm from its
// centre to the contact point (m), velocity and spin before the impact.
struct rigid_body {
    double inverse_mass = 0.0;     // 1/kg
    double inverse_inertia = 0.0;  // 1/(kg m^2)
    double lever = 0.0;            // m
    vec3 velocity = vec3::Zero();
    vec3 spin = vec3::Zero();
};

struct rigid_impact_result {
    double normal_impulse = 0.0;         // J_n on i, N s
    double tangential_impulse = 0.0;     // |J_t| on i, N s
    double sticking_impulse = 0.0;       // J_stick, N s
    bool sliding = false;                // mu J_n < J_stick: the contact slides throughout
    vec3 slip_direction = vec3::Zero();  // unit, of the initial slip velocity of i's contact point relative to j's
    vec3 velocity_i, spin_i, velocity_j, spin_j;  // after the impact
};

// n: unit normal from j to i; e: normal restitution; mu: friction. i's contact point lies at -l_i n from its
// centre, j's at +l_j n.
[[nodiscard]] inline rigid_impact_result rigid_body_impact(const rigid_body& i, const rigid_body& j, const vec3& n,
                                                           double restitution, double friction) {
    require_closed("restitution", restitution, 0.0, 1.0);
    require_non_negative("friction", friction);
    const double mobility = i.inverse_mass + j.inverse_mass;
    require_positive("inverse mass sum", mobility);
    const vec3 relative = i.velocity - j.velocity - (i.lever * i.spin + j.lever * j.spin).cross(n);
    const double approach = -relative.dot(n);
    require_positive("approach speed", approach);
    const vec3 slip = relative - relative.dot(n) * n;
    rigid_impact_result r;
    r.normal_impulse = (1.0 + restitution) * approach / mobility;
    const double slip_speed = slip.norm();
    const double tangential_mobility =
        mobility + i.lever * i.lever * i.inverse_inertia + j.lever * j.lever * j.inverse_inertia;
    r.sticking_impulse = slip_speed / tangential_mobility;
    r.tangential_impulse = std::min(r.sticking_impulse, friction * r.normal_impulse);
    r.sliding = friction * r.normal_impulse < r.sticking_impulse;
    r.slip_direction = slip_speed > 0.0 ? vec3(slip / slip_speed) : vec3::Zero();
    const vec3 impulse_on_i = r.normal_impulse * n - r.tangential_impulse * r.slip_direction;
    const vec3 turn = r.tangential_impulse * n.cross(r.slip_direction);  // torque impulse per unit lever, both bodies
    r.velocity_i = i.velocity + i.inverse_mass * impulse_on_i;
    r.velocity_j = j.velocity - j.inverse_mass * impulse_on_i;
    r.spin_i = i.spin + i.inverse_inertia * i.lever * turn;
    r.spin_j = j.spin + j.inverse_inertia * j.lever * turn;
    return r;
}

struct impact_body {
    material mat;
    double radius = 0.0;           // m
    vec3 velocity = vec3::Zero();  // m/s
    vec3 spin = vec3::Zero();      // rad/s
    bool fixed = false;            // infinite mass and inertia (it neither moves nor turns)
};

struct impact_setup {
    impact_body i;             // above the contact plane, moving down (velocity.z() < 0 relative to j)
    bool against_wall = true;  // true: the plane z = 0 of wall_material; false: sphere j
    impact_body j;             // below, for pair impacts
    material wall_material{std::numeric_limits<double>::infinity(), 0.3, 7800.0};  // rigid by default
    interaction coefficients{};  // friction, rolling friction, restitution
    double dt = 0.0;             // s, > 0
};

struct impact_outcome {
    bool separated = false;           // the contact ended within the step budget
    std::uint64_t steps = 0;          // steps taken
    double max_overlap = 0.0;         // m
    double peak_force = 0.0;          // largest normal force on i, N
    double min_normal_force = 0.0;    // most tensile normal force on i (< 0 with an unclamped dashpot), N
    double contact_time = 0.0;        // s
    double max_friction_ratio = 0.0;  // max over steps of |F_t| / (mu |F_n|), F_n the force of the law's Coulomb
                                      // limit (elastic or total, tangential/mindlin.hpp); 0 without friction
    double tangential_impulse_sum =
        0.0;                       // sum over steps of |F_t| dt on i, N s (>= |J_t|; equal if F_t keeps its sense)
    double tensile_impulse = 0.0;  // sum over steps of max(0, -F_n) dt on i, N s
    vec3 velocity_i = vec3::Zero(), spin_i = vec3::Zero(), velocity_j = vec3::Zero(), spin_j = vec3::Zero();
    double runtime_s = 0.0;  // wall-clock time of the stepping loop
};

// Normal approach speed and effective properties of a setup, as Hertz theory sees them.
struct impact_effective {
    pair_properties properties;
    double effective_radius = 0.0, effective_mass = 0.0, approach_speed = 0.0;
};

[[nodiscard]] inline impact_effective effective_parameters(const impact_setup& s) {
    impact_effective e;
    const double m_i = s.i.mat.density * sphere_volume(s.i.radius);
    if (s.against_wall) {
        e.properties = make_pair_properties(s.i.mat, s.wall_material, s.coefficients);
        e.effective_radius = s.i.radius;
        e.effective_mass = m_i;
        e.approach_speed = -s.i.velocity.z();
    } else {
        e.properties = make_pair_properties(s.i.mat, s.j.mat, s.coefficients);
        e.effective_radius = s.i.radius * s.j.radius / (s.i.radius + s.j.radius);
        const double m_j = s.j.mat.density * sphere_volume(s.j.radius);
        e.effective_mass = s.j.fixed ? m_i : m_i * m_j / (m_i + m_j);
        e.approach_speed = s.j.velocity.z() - s.i.velocity.z();
    }
    return e;
}

template <class Law>
[[nodiscard]] impact_outcome simulate_impact(const Law& law, const impact_setup& s) {
    require_positive("dt", s.dt);
    require_positive("radius_i", s.i.radius);
    if (!s.against_wall) require_positive("radius_j", s.j.radius);
    const impact_effective eff = effective_parameters(s);
    if (!(eff.approach_speed > 0.0))
        throw invalid_parameter("approach speed", eff.approach_speed, "(0, inf): the spheres must approach");
    const hertz_prediction theory = hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius,
                                                 eff.effective_mass, eff.approach_speed);
    const double gap = 0.1 * theory.max_overlap;

    sphere_packing spheres;
    spheres.push_back(vec3(0.0, 0.0, s.i.radius + (s.against_wall ? gap : 0.5 * gap)), s.i.radius);
    if (!s.against_wall) spheres.push_back(vec3(0.0, 0.0, -s.j.radius - 0.5 * gap), s.j.radius);
    particle_state<true> state(spheres, s.i.mat.density);
    state.velocities()[0] = s.i.velocity;
    state.angular_velocities()[0] = s.i.spin;
    material_table table(s.i.mat, s.coefficients);
    std::vector<material_id> ids;
    if (!s.against_wall) {
        const double m_j = s.j.mat.density * sphere_volume(s.j.radius);
        state.inverse_masses()[1] = s.j.fixed ? 0.0 : 1.0 / m_j;
        state.inverse_inertias()[1] = s.j.fixed ? 0.0 : 1.0 / (0.4 * m_j * s.j.radius * s.j.radius);
        state.velocities()[1] = s.j.fixed ? vec3::Zero() : s.j.velocity;
        state.angular_velocities()[1] = s.j.fixed ? vec3::Zero() : s.j.spin;
        ids = {0, table.add(s.j.mat, s.coefficients)};
    }
    if (s.i.fixed) throw invalid_parameter("i.fixed", "the impacting sphere must be free");
    std::vector<plane_wall> walls;
    if (s.against_wall) walls.emplace_back(vec3::Zero(), vec3::UnitZ(), table.add(s.wall_material, s.coefficients));

    const double min_radius = s.against_wall ? s.i.radius : std::min(s.i.radius, s.j.radius);
    pair_list<history_of<Law>> pairs(0.1 * min_radius);
    wall_contact_list<history_of<Law>> wall_contacts(0.1 * min_radius);
    leapfrog integrator(s.dt);
    const contact_options options{s.dt, ids};
    const auto forces = [&](particle_state<true>& st) {
        if (s.against_wall)
            accumulate_wall_forces(st, law, std::span<plane_wall>(walls), wall_contacts, table, options);
        else
            accumulate_contact_forces(st, law, pairs, table, options);
    };
    const auto overlap_now = [&] {
        const auto x = state.positions();
        return s.against_wall ? s.i.radius - x[0].z() : s.i.radius + s.j.radius - (x[0] - x[1]).norm();
    };
    const auto normal_now = [&]() -> vec3 {
        if (s.against_wall) return vec3::UnitZ();
        const vec3 d = state.positions()[0] - state.positions()[1];
        return d / d.norm();
    };

    impact_outcome out;
    const double friction = eff.properties.friction;
    const auto budget = static_cast<std::uint64_t>(std::ceil(50.0 * theory.contact_time / s.dt)) + 1000;
    double previous_overlap = overlap_now(), previous_t = 0.0, t_start = -1.0;
    const auto start = std::chrono::steady_clock::now();
    for (std::uint64_t n = 0; n < budget; ++n) {
        const double t = integrator.time();
        const double overlap = overlap_now();
        const vec3 normal = normal_now();
        integrator.step(state, forces);
        ++out.steps;
        const vec3 f = state.forces()[0];
        const double f_n = f.dot(normal);
        out.max_overlap = std::max(out.max_overlap, overlap);
        out.peak_force = std::max(out.peak_force, f_n);
        out.min_normal_force = std::min(out.min_normal_force, f_n);
        const double f_t = (f - f_n * normal).norm();
        // The force was evaluated at `overlap`: its Hertz part is 4/3 E* sqrt(R*) delta^(3/2).
        double limiting = overlap > 0.0 ? 4.0 / 3.0 * eff.properties.effective_youngs_modulus *
                                              std::sqrt(eff.effective_radius) * overlap * std::sqrt(overlap)
                                        : 0.0;
        if constexpr (requires { law.tangential.limit; }) {
            if (law.tangential.limit == coulomb_limit::total) limiting = f_n;
        }
        if (friction > 0.0 && limiting != 0.0)
            out.max_friction_ratio = std::max(out.max_friction_ratio, f_t / (friction * std::abs(limiting)));
        out.tangential_impulse_sum += f_t * s.dt;
        out.tensile_impulse += std::max(0.0, -f_n) * s.dt;
        if (n > 0 && previous_overlap <= 0.0 && overlap > 0.0)
            t_start = previous_t + (t - previous_t) * previous_overlap / (previous_overlap - overlap);
        if (t_start >= 0.0 && previous_overlap > 0.0 && overlap <= 0.0) {
            out.contact_time =
                previous_t + (t - previous_t) * previous_overlap / (previous_overlap - overlap) - t_start;
            out.separated = true;
            break;
        }
        previous_overlap = overlap;
        previous_t = t;
    }
    out.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.velocity_i = state.velocities()[0];
    out.spin_i = state.angular_velocities()[0];
    if (!s.against_wall) {
        out.velocity_j = state.velocities()[1];
        out.spin_j = state.angular_velocities()[1];
    }
    return out;
}

// The rigid bodies of a setup for rigid_body_impact (levers = radii: the contact ends at zero overlap).
[[nodiscard]] inline std::pair<rigid_body, rigid_body> rigid_bodies(const impact_setup& s) {
    const double m_i = s.i.mat.density * sphere_volume(s.i.radius);
    rigid_body i{1.0 / m_i, 1.0 / (0.4 * m_i * s.i.radius * s.i.radius), s.i.radius, s.i.velocity, s.i.spin};
    rigid_body j;
    if (!s.against_wall && !s.j.fixed) {
        const double m_j = s.j.mat.density * sphere_volume(s.j.radius);
        j = {1.0 / m_j, 1.0 / (0.4 * m_j * s.j.radius * s.j.radius), s.j.radius, s.j.velocity, s.j.spin};
    } else if (!s.against_wall) {
        j.lever = s.j.radius;
    }
    return {i, j};
}

}  // namespace agglo::verification

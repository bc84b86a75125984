// Verification of the solid bond (bonds/solid_bond.hpp, forces/bond_forces.hpp) against beam theory, each expected
// value computed here from its formula:
//
//   bond_stiffness_checks   one bond under prescribed motion: k_n = E A / L0, k_t = G A / L0, k_tor = G J / L0,
//                           k_bend = E I / L0 (Potyondy & Cundall 2004)
//   bond_break_checks       the load at which a slowly loaded bond breaks: sigma_c A (tension), sigma_c I / R_b
//                           (bending), tau_c J / R_b (torsion), tau_c A (shear)
//   cantilever_checks       a straight chain of n bonds clamped at one end under a tip load F, relaxed to rest:
//                           Euler-Bernoulli d = F L^3 / (3 E I), Timoshenko d = F L^3 / (3 E I) + F L / (G A) (shear
//                           coefficient 1, as the bond's k_t), tip rotation F L^2 / (2 E I), and the exact statics of
//                           the discrete chain (below)
//   axial_wave_checks       the fundamental axial mode of a clamped-free chain: wave speed c = L0 sqrt(k_n / m)
//                           (the long-wave limit of the mass-spring chain) and the chain's exact frequency
//
// Statics of the discrete chain. Element e carries the constant shear force F and, at its middle (where the bond
// applies the shear force, so that the moment balance of each particle involves the moment there), the bending
// moment M_e = F (L - x_mid). The relative rotation of its ends is M_e L0 / (E I), the midpoint rule of the exact
// curvature integral, which is exact for a linear M: the nodal rotations are the beam's. The relative transverse
// displacement is L0 (theta_a + theta_b) / 2 + F L0 / (G A): the trapezoidal rule of the integral of theta (exact
// beam rotation, quadratic), which overestimates by F L0^3 / (12 E I) per element. Hence
//     d_chain = F L^3 / (3 E I) + F L / (G A) - n F L0^3 / (12 E I) = d_Timoshenko - d_EB / (4 n^2).
//
// Axial modes of a clamped-free chain of N equal masses m and springs k: u_j = sin(q j), q = (2p - 1) pi / (2N + 1),
// omega_p = 2 sqrt(k/m) sin(q/2); the lumped bar has length (N + 1/2) L0 (the last mass carries half a spacing
// beyond its centre), so omega_1 = pi c / (2 (N + 1/2) L0) (1 + O(q^2)). Leapfrog turns omega into
// (2/dt) asin(omega dt / 2).
//
// Cost: a few hundred thousand steps of chains of tens of particles.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

// A chain of equal spheres along +x, bonded neighbour to neighbour.
struct bond_chain_params {
    std::size_t bonds = 20;           // n, >= 1 (n + 1 particles)
    double particle_radius = 0.5e-3;  // m
    double spacing = 1.2e-3;          // L0, centre distance, m (> 0)
    double bond_radius = 0.2e-3;      // R_b, m
    double density = 2500.0;          // kg/m^3 (glass)
    solid_bond_parameters binder{.youngs_modulus = 4e8,
                                 .poisson_ratio = 0.3,
                                 .tensile_strength = 1e30,
                                 .shear_strength = 1e30,
                                 .damping_time = 0.0};
};

namespace detail::bond_checks {

struct chain {
    particle_state<true> state;
    bond_state bonds;
    solid_bond law;
    double mass = 0.0, inertia = 0.0;
};

inline chain make_chain(const bond_chain_params& p) {
    if (p.bonds < 1) throw invalid_parameter("bonds", 0.0, "[1, inf)");
    require_positive("particle_radius", p.particle_radius);
    require_positive("spacing", p.spacing);
    require_positive("bond_radius", p.bond_radius);
    sphere_packing spheres;
    for (std::size_t k = 0; k <= p.bonds; ++k)
        spheres.push_back(vec3(static_cast<double>(k) * p.spacing, 0.0, 0.0), p.particle_radius);
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    for (std::size_t k = 0; k < p.bonds; ++k) pairs.emplace_back(k + 1, k);
    chain c{particle_state<true>(spheres, p.density), {}, solid_bond(p.binder), 0.0, 0.0};
    c.bonds = bond_state(c.state, pairs, std::vector<double>(p.bonds, p.bond_radius));
    c.mass = 1.0 / c.state.inverse_masses()[0];
    c.inertia = 1.0 / c.state.inverse_inertias()[0];
    return c;
}

inline check_inputs chain_inputs(const bond_chain_params& p) {
    return {{"bonds", static_cast<double>(p.bonds)},
            {"particle_radius_m", p.particle_radius},
            {"spacing_m", p.spacing},
            {"bond_radius_m", p.bond_radius},
            {"density_kg_per_m3", p.density},
            {"binder_youngs_modulus_Pa", p.binder.youngs_modulus},
            {"binder_poisson_ratio", p.binder.poisson_ratio}};
}

// Fastest mode of one free bonded pair (rad/s): axial sqrt(2 k_n / m); shear with counter-rotation
// sqrt(k_t (2/m + L0^2 / (2 I))) (the pair's translation-rotation mode that leaves its rigid rotation at rest);
// bending sqrt(2 k_bend / I); torsion sqrt(2 k_tor / I).
inline double pair_max_frequency(const bond_stiffness& k, double mass, double inertia, double length) {
    const double axial = 2.0 * k.normal / mass;
    const double shear = k.shear * (2.0 / mass + length * length / (2.0 * inertia));
    const double bending = 2.0 * k.bending / inertia;
    const double torsion = 2.0 * k.torsion / inertia;
    return std::sqrt(std::max({axial, shear, bending, torsion}));
}

}  // namespace detail::bond_checks

// Four stiffnesses of one bond whose particles move as prescribed (inverse mass and inertia zero).
[[nodiscard]] inline check_report bond_stiffness_checks(const bond_chain_params& base = {}) {
    using namespace detail::bond_checks;
    bond_chain_params p = base;
    p.bonds = 1;
    check_report report;
    const double dt = 1e-6, speed = p.spacing / 1.2, spin = 0.05;  // 1e-3 m/s at L0 = 1.2 mm: strain 1e-4
    const int steps = 100;
    const bond_stiffness k = solid_bond(p.binder).stiffness(p.bond_radius, p.spacing);
    struct mode {
        const char* name;
        vec3 velocity, spin_i;
        double expected;
        double tolerance;
        const char* reason;
    };
    const char* exact =
        "the bond axis stays fixed, so the update is exact: only rounding of a 1e-7 m stretch "
        "against 1e-3 m lengths (1e-12), bounded by 1e-9";
    const mode modes[] = {
        {"normal", vec3(speed, 0, 0), vec3::Zero(), k.normal, 1e-9, exact},
        {"shear", vec3(0, speed, 0), vec3::Zero(), k.shear, 1e-6,
         "the axis turns by theta = delta / L0 <= 1e-4; the incremental force differs from k_t delta by O(theta^2)"},
        {"bending", vec3::Zero(), vec3(0, 0, spin), k.bending, 1e-9, exact},
        {"torsion", vec3::Zero(), vec3(spin, 0, 0), k.torsion, 1e-9, exact},
    };
    const char* sources[] = {"k_n = E_b A / L0 (Potyondy & Cundall 2004)", "k_t = G_b A / L0",
                             "k_bend = E_b I / L0, I = pi R_b^4 / 4", "k_tor = G_b J / L0, J = pi R_b^4 / 2"};
    int index = 0;
    for (const mode& m : modes) {
        chain c = make_chain(p);
        for (std::size_t q = 0; q < 2; ++q) {
            c.state.inverse_masses()[q] = 0.0;
            c.state.inverse_inertias()[q] = 0.0;
        }
        c.state.velocities()[1] = m.velocity;  // particle 1 is the bond's i (on +x)
        c.state.angular_velocities()[1] = m.spin_i;
        c.state.angular_velocities()[0] = -m.spin_i;
        leapfrog integrator(dt);
        double load = 0.0, displacement = 0.0;
        for (int s = 0; s < steps; ++s) {
            integrator.step(c.state, [&](auto& st) {
                accumulate_bond_forces(st, c.bonds, c.law, integrator.time(), integrator.dt());
                const double increments = static_cast<double>(s);  // the first call takes no increment
                if (index == 0) {
                    load = -st.forces()[1].x();
                    displacement = (st.positions()[1] - st.positions()[0]).norm() - p.spacing;
                } else if (index == 1) {
                    load = std::abs(st.forces()[1].y());
                    displacement = increments * speed * dt;
                } else if (index == 2) {
                    load = std::abs(st.torques()[1].z());
                    displacement = 2.0 * spin * dt * increments;
                } else {
                    load = std::abs(st.torques()[1].x());
                    displacement = 2.0 * spin * dt * increments;
                }
            });
        }
        check_inputs in = chain_inputs(p);
        in.emplace_back("dt_s", dt);
        in.emplace_back("steps", steps);
        report.add(
            evaluate({std::string("bond_stiffness.") + m.name, in, m.expected, sources[index], m.tolerance, m.reason},
                     load / displacement));
        ++index;
    }
    return report;
}

// The load at which a slowly loaded bond breaks, in tension, bending, torsion and shear.
[[nodiscard]] inline check_report bond_break_checks(const bond_chain_params& base = {}) {
    using namespace detail::bond_checks;
    bond_chain_params p = base;
    p.bonds = 1;
    check_report report;
    const double dt = 1e-6;
    const bond_section sec = solid_bond::section(p.bond_radius);
    const double sigma = 5e7, tau = 5e7;
    const bond_stiffness k = solid_bond(p.binder).stiffness(p.bond_radius, p.spacing);
    struct mode {
        const char* name;
        double expected;  // the load at break
        const char* source;
        double rate;  // load increment per step
        double strength_tension, strength_shear;
    };
    // Rates chosen so that each load reaches its strength between steps 2000 and 2001 (not on a step, where
    // rounding would decide).
    const double steps_to_break = 2000.37;
    const mode modes[] = {
        {"tension", sigma * sec.area, "F = sigma_c A (Potyondy & Cundall 2004, Eq. 12)",
         sigma * sec.area / steps_to_break, sigma, 1e30},
        {"bending", sigma * sec.inertia / p.bond_radius, "M = sigma_c I / R_b",
         sigma * sec.inertia / p.bond_radius / steps_to_break, sigma, 1e30},
        {"torsion", tau * sec.polar_inertia / p.bond_radius, "M = tau_c J / R_b",
         tau * sec.polar_inertia / p.bond_radius / steps_to_break, 1e30, tau},
        {"shear", tau * sec.area, "F = tau_c A", tau * sec.area / steps_to_break, 1e30, tau},
    };
    int index = 0;
    for (const mode& m : modes) {
        bond_chain_params q = p;
        q.binder.tensile_strength = m.strength_tension;
        q.binder.shear_strength = m.strength_shear;
        chain c = make_chain(q);
        for (std::size_t j = 0; j < 2; ++j) {
            c.state.inverse_masses()[j] = 0.0;
            c.state.inverse_inertias()[j] = 0.0;
        }
        // Speeds that add `rate` of load per step.
        if (index == 0) c.state.velocities()[1] = vec3(m.rate / (k.normal * dt), 0, 0);
        if (index == 1) {
            c.state.angular_velocities()[1] = vec3(0, 0, 0.5 * m.rate / (k.bending * dt));
            c.state.angular_velocities()[0] = -c.state.angular_velocities()[1];
        }
        if (index == 2) {
            c.state.angular_velocities()[1] = vec3(0.5 * m.rate / (k.torsion * dt), 0, 0);
            c.state.angular_velocities()[0] = -c.state.angular_velocities()[1];
        }
        if (index == 3) c.state.velocities()[1] = vec3(0, m.rate / (k.shear * dt), 0);
        leapfrog integrator(dt);
        double load_at_break = std::nan("");
        for (int s = 0; s < 3 * static_cast<int>(steps_to_break) && !c.bonds.empty(); ++s) {
            integrator.step(c.state, [&](auto& st) {
                const auto r = accumulate_bond_forces(st, c.bonds, c.law, integrator.time(), integrator.dt());
                if (r.broken.empty()) return;
                // Loads in the bond's frame: the shear break comes at a shear strain tau_c / G_b (0.33 for the
                // paper's binder), where the axis has turned visibly.
                const vec3 axis = (st.positions()[1] - st.positions()[0]).normalized();
                const vec3 f = st.forces()[1];
                load_at_break = index == 0   ? -f.dot(axis)
                                : index == 1 ? std::abs(st.torques()[1].z())
                                : index == 2 ? std::abs(st.torques()[1].x())
                                             : (f - f.dot(axis) * axis).norm();
            });
        }
        check_inputs in = chain_inputs(q);
        in.emplace_back("strength_Pa", index < 2 ? sigma : tau);
        in.emplace_back("load_increment_per_step", m.rate);
        report.add(evaluate({std::string("bond_break.") + m.name, in, m.expected, m.source, m.rate / m.expected + 1e-9,
                             "the bond breaks on the first step whose load reaches the strength: within one step's "
                             "load increment (1/2000 of it)"},
                            load_at_break));
        ++index;
    }
    return report;
}

struct cantilever_result {
    check_report report;
    std::vector<double> x, deflection, euler_bernoulli, timoshenko;  // along the chain, m
};

// A chain clamped at x = 0 (particle 0 neither moves nor turns) under a transverse tip load, relaxed by viscous
// damping of every mode to rest. The load is small (tip deflection 1e-4 of the length), so geometric nonlinearity is
// below 1e-8.
[[nodiscard]] inline cantilever_result cantilever_checks(const bond_chain_params& p, const std::string& label) {
    using namespace detail::bond_checks;
    chain c = make_chain(p);
    const std::size_t n = p.bonds;
    c.state.inverse_masses()[0] = 0.0;
    c.state.inverse_inertias()[0] = 0.0;
    const bond_section sec = solid_bond::section(p.bond_radius);
    const double e = c.law.youngs_modulus(), g = c.law.shear_modulus();
    const double length = static_cast<double>(n) * p.spacing;
    const double ei = e * sec.inertia, ga = g * sec.area;
    const double force = 1e-4 * length * 3.0 * ei / (length * length * length);
    const bond_stiffness k = c.law.stiffness(p.bond_radius, p.spacing);
    const double omega_max = std::sqrt(2.0) * pair_max_frequency(k, c.mass, c.inertia, p.spacing);
    const double dt = 0.5 / omega_max;
    // Critical damping of the Euler-Bernoulli fundamental, 1.8751^2 sqrt(EI / (mu L^4)) with mu = m / L0.
    const double omega_1 = 1.8751 * 1.8751 * std::sqrt(ei / (c.mass / p.spacing * std::pow(length, 4)));
    const double damping = 2.0 * omega_1;  // 1/s
    leapfrog integrator(dt);
    std::vector<double> rotation(n + 1, 0.0);
    double previous_tip = 0.0;
    std::uint64_t steps = 0;
    const std::uint64_t check_every = 2000, max_steps = 20'000'000;
    for (; steps < max_steps; ++steps) {
        integrator.step(c.state, [&](auto& st) {
            accumulate_bond_forces(st, c.bonds, c.law, integrator.time(), integrator.dt());
            st.forces()[n].y() += force;
            for (std::size_t q = 1; q <= n; ++q) {
                st.forces()[q] -= damping * c.mass * st.velocities()[q];
                st.torques()[q] -= damping * c.inertia * st.angular_velocities()[q];
            }
        });
        for (std::size_t q = 0; q <= n; ++q) rotation[q] += dt * c.state.angular_velocities()[q].z();
        if ((steps + 1) % check_every == 0) {
            const double tip = c.state.positions()[n].y();
            if (std::abs(tip - previous_tip) < 1e-12 * std::abs(tip)) break;
            previous_tip = tip;
        }
    }
    cantilever_result out;
    const double d_eb = force * std::pow(length, 3) / (3.0 * ei);
    const double d_timoshenko = d_eb + force * length / ga;
    const double d_chain = d_timoshenko - static_cast<double>(n) * force * std::pow(p.spacing, 3) / (12.0 * ei);
    const double discretisation = 1.0 / (4.0 * static_cast<double>(n * n));
    const double shear_share = force * length / ga / d_eb;
    check_inputs in = chain_inputs(p);
    in.emplace_back("tip_force_N", force);
    in.emplace_back("dt_s", dt);
    in.emplace_back("steps", static_cast<double>(steps));
    const double tip = c.state.positions()[n].y();
    const std::string prefix = "cantilever." + label;
    const char* relax =
        "relaxed until the tip moves less than 1e-12 of its deflection per 2000 steps; geometric "
        "nonlinearity (d/L)^2 = 1e-8";
    out.report.add(
        evaluate({prefix + ".tip_deflection_discrete_chain", in, d_chain,
                  "exact statics of the bonded chain: F L^3/(3EI) + F L/(GA) - n F L0^3/(12 EI)", 1e-6, relax},
                 tip));
    out.report.add(evaluate({prefix + ".tip_deflection_timoshenko", in, d_timoshenko,
                             "Timoshenko beam (shear coefficient 1, as k_t = G A / L0): F L^3/(3EI) + F L/(GA)",
                             discretisation * d_eb / d_timoshenko + 1e-6,
                             "the chain's trapezoidal rule of the rotation: d_EB / (4 n^2) below Timoshenko"},
                            tip));
    out.report.add(evaluate(
        {prefix + ".tip_deflection_euler_bernoulli", in, d_eb, "Euler-Bernoulli beam: F L^3 / (3 E I)",
         discretisation + shear_share + 1e-6, "shear deformation F L/(GA) / d_EB plus the discretisation 1/(4 n^2)"},
        tip));
    out.report.add(evaluate({prefix + ".tip_rotation", in, force * length * length / (2.0 * ei),
                             "beam tip rotation F L^2 / (2 E I) (shear does not turn the sections)", 1e-6,
                             "the chain's midpoint rule is exact for the linear moment; relaxation as above"},
                            rotation[n]));
    for (std::size_t q = 0; q <= n; ++q) {
        const double x = static_cast<double>(q) * p.spacing;
        out.x.push_back(x);
        out.deflection.push_back(c.state.positions()[q].y());
        out.euler_bernoulli.push_back(force * x * x * (3.0 * length - x) / (6.0 * ei));
        out.timoshenko.push_back(out.euler_bernoulli.back() + force * x / ga);
    }
    data_table t{"cantilever_" + label, {"x_m", "deflection_m", "euler_bernoulli_m", "timoshenko_m"}, {}};
    for (std::size_t q = 0; q <= n; ++q)
        t.add_row({out.x[q], out.deflection[q], out.euler_bernoulli[q], out.timoshenko[q]});
    out.report.tables.push_back(std::move(t));
    return out;
}

// The fundamental axial mode of a chain of n bonds clamped at particle 0, started in its exact mode shape.
[[nodiscard]] inline check_report axial_wave_checks(const bond_chain_params& p) {
    using namespace detail::bond_checks;
    chain c = make_chain(p);
    const std::size_t n = p.bonds;
    c.state.inverse_masses()[0] = 0.0;
    c.state.inverse_inertias()[0] = 0.0;
    const bond_stiffness k = c.law.stiffness(p.bond_radius, p.spacing);
    const double w0 = std::sqrt(k.normal / c.mass);
    const double q = std::numbers::pi / (2.0 * static_cast<double>(2 * n + 1));
    const double omega_chain = 2.0 * w0 * std::sin(q);
    const double dt = 0.05 / w0;
    const double omega_leapfrog = 2.0 / dt * std::asin(0.5 * omega_chain * dt);
    const double amplitude = 1e-3 * p.spacing;
    for (std::size_t j = 1; j <= n; ++j)
        c.state.positions()[j].x() += amplitude * std::sin(2.0 * q * static_cast<double>(j));
    leapfrog integrator(dt);
    const double x_tip = static_cast<double>(n) * p.spacing;
    std::vector<double> crossings;
    double previous = c.state.positions()[n].x() - x_tip, previous_t = 0.0;
    const double period = 2.0 * std::numbers::pi / omega_chain;
    const auto steps = static_cast<std::uint64_t>(std::ceil(5.25 * period / dt));
    for (std::uint64_t s = 0; s < steps; ++s) {
        integrator.step(
            c.state, [&](auto& st) { accumulate_bond_forces(st, c.bonds, c.law, integrator.time(), integrator.dt()); });
        const double u = c.state.positions()[n].x() - x_tip, t = integrator.time();
        if ((previous > 0.0) != (u > 0.0))
            crossings.push_back(previous_t + (t - previous_t) * previous / (previous - u));
        previous = u;
        previous_t = t;
    }
    const double measured_omega = crossings.size() >= 2 ? std::numbers::pi * static_cast<double>(crossings.size() - 1) /
                                                              (crossings.back() - crossings.front())
                                                        : std::nan("");
    check_report report;
    check_inputs in = chain_inputs(p);
    in.emplace_back("dt_s", dt);
    report.add(evaluate({"axial_wave.frequency_discrete_chain", in, omega_leapfrog,
                         "clamped-free mass-spring chain: omega_1 = 2 sqrt(k_n/m) sin(pi / (2 (2N+1))), seen through "
                         "leapfrog as (2/dt) asin(omega dt / 2)",
                         1e-6,
                         "zero crossings interpolated linearly where the displacement's curvature vanishes: "
                         "O((omega dt)^3) = 1e-9 per crossing"},
                        measured_omega));
    const double c_expected = p.spacing * w0;
    const double c_measured = 2.0 * (static_cast<double>(n) + 0.5) * p.spacing * measured_omega / std::numbers::pi;
    report.add(evaluate({"axial_wave.speed", in, c_expected,
                         "long-wave speed of the bonded chain c = L0 sqrt(k_n / m) = sqrt(E_b A L0 / m)",
                         (1.0 - std::sin(q) / q) + std::pow(omega_chain * dt, 2) / 24.0 + 1e-6,
                         "lattice dispersion 1 - sin(q)/q at q = pi/(2(2N+1)) plus leapfrog's (omega dt)^2 / 24"},
                        c_measured));
    return report;
}

}  // namespace agglo::verification

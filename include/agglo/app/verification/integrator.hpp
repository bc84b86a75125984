// Verification of the time integration (integrate/leapfrog.hpp) with the contact and bond kernels:
//
//   convergence_order_checks   the observed order p = log2(e(dt) / e(dt/2)) of
//                              - a harmonic oscillator against its exact solution cos(omega t)       (p = 2)
//                              - an undamped Hertz impact, position after separation, against dt/32  (p = 2)
//                              - a free bonded cluster, positions and spins, against dt/16          (p = 2)
//                              - the rebound of a damped impact against the input restitution       (p = 1: the
//                                dashpot reads the half-step-old velocity, physics.md section 5)
//   energy_drift_check         total energy (kinetic + bond elastic + Hertz elastic) of an undamped, unbreakable
//                              bonded agglomerate of the paper's microstructure over many steps at the paper's step
//                              (0.1 of the Rayleigh time), with the blow-up guard watching
//
// Leapfrog is symplectic for position-dependent forces: its energy error oscillates with amplitude about
// (omega_max dt)^2 / 8 around a conserved nearby energy and does not drift. A drift (the mean over the last tenth of
// the run against the first) exposes a force that is not a function of the positions alone at second order (an
// incremental spring not turned with its contact or bond, a first-order rotational term).
// Cost: convergence O(10^5) steps of small systems; energy drift O(steps x bonds).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/random.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/stability_guard.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/microstructure/stochastic_agglomerate.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/app/verification/impact.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

// A random cluster of glass spheres (radii 0.25 and 0.5 mm) grown particle by particle at small gaps, every pair
// closer than 0.3 small radii bonded (k_b = 0.4), which includes the growth tree, so the cluster is connected.
struct bonded_cluster {
    sphere_packing spheres;
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
};

[[nodiscard]] inline bonded_cluster grow_bonded_cluster(std::size_t n, std::uint64_t seed) {
    constexpr double small = 0.25e-3, large = 0.5e-3;
    rng g(seed);
    bonded_cluster c;
    c.spheres.push_back(vec3::Zero(), large);
    while (c.spheres.size() < n) {
        const std::size_t parent = g.below(c.spheres.size());
        const double r = g.uniform() < 0.5 ? small : large;
        vec3 direction = g.in_unit_ball();
        if (direction.norm() < 1e-3) continue;
        direction.normalize();
        const vec3 x =
            c.spheres.centres[parent] + (c.spheres.radii[parent] + r + g.uniform(0.0, 0.2) * small) * direction;
        bool overlaps = false;
        for (std::size_t k = 0; k < c.spheres.size(); ++k)
            overlaps = overlaps || (x - c.spheres.centres[k]).norm() < c.spheres.radii[k] + r;
        if (!overlaps) c.spheres.push_back(x, r);
    }
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
            if ((c.spheres.centres[i] - c.spheres.centres[j]).norm() - c.spheres.radii[i] - c.spheres.radii[j] <=
                0.3 * small)
                c.pairs.emplace_back(i, j);
    return c;
}

// Uniform random velocities (speed scale, m/s) and spins (rad/s) in balls.
template <RotationalState S>
void stir(S& s, double speed, double spin, std::uint64_t seed) {
    rng g(seed);
    auto v = s.velocities();
    auto w = s.angular_velocities();
    for (std::size_t k = 0; k < std::ranges::size(v); ++k) {
        v[k] = speed * g.in_unit_ball();
        w[k] = spin * g.in_unit_ball();
    }
}

// Kinetic energy at the time t of the last force evaluation: leapfrog's velocities are at t + dt/2, so half a kick
// is taken back (v(t) = v(t + dt/2) - dt/2 F(t)/m), which makes it velocity Verlet's energy.
template <RotationalState S>
[[nodiscard]] double synchronous_kinetic_energy(S& s, double dt) {
    double e = 0.0;
    auto v = s.velocities();
    auto w = s.angular_velocities();
    auto f = s.forces();
    auto t = s.torques();
    auto im = s.inverse_masses();
    auto ii = s.inverse_inertias();
    for (std::size_t k = 0; k < std::ranges::size(v); ++k) {
        if (im[k] > 0.0) e += 0.5 * (v[k] - 0.5 * dt * im[k] * f[k]).squaredNorm() / im[k];
        if (ii[k] > 0.0) e += 0.5 * (w[k] - 0.5 * dt * ii[k] * t[k]).squaredNorm() / ii[k];
    }
    return e;
}

namespace detail::integrator_checks {

inline double order(double coarse_error, double fine_error) { return std::log2(coarse_error / fine_error); }

inline double oscillator_position(double stiffness, double t_end, int steps) {
    sphere_packing one;
    one.push_back(vec3(1, 0, 0), 1.0);
    particle_state<false> s(one, 1.0);
    s.inverse_masses()[0] = 1.0;
    leapfrog integrator(t_end / steps);
    for (int n = 0; n < steps; ++n)
        integrator.step(s, [&](auto& st) { st.forces()[0] = -stiffness * st.positions()[0]; });
    return s.positions()[0].x();
}

inline double hertz_position(double dt, double t_end) {
    const material glass{6e10, 0.21, 2500.0};
    sphere_packing spheres;
    spheres.push_back(vec3(2.52e-4, 0, 0), 2.5e-4);
    spheres.push_back(vec3(-2.52e-4, 0, 0), 2.5e-4);
    particle_state<true> state(spheres, glass.density);
    state.velocities()[0] = vec3(-1.0, 0, 0);
    state.velocities()[1] = vec3(1.0, 0, 0);
    const material_table table(glass, {});
    pair_list<> pairs(2.5e-5);
    leapfrog integrator(dt);
    const auto steps = static_cast<long>(std::llround(t_end / dt));
    for (long n = 0; n < steps; ++n)
        integrator.step(state, [&](auto& s) { accumulate_contact_forces(s, hertz_elastic{}, pairs, table, {dt}); });
    return state.positions()[0].x();
}

inline std::vector<double> cluster_state(const bonded_cluster& c, double t_end, int steps) {
    const double dt = t_end / steps;
    particle_state<true> state(c.spheres, 2500.0);
    bond_state bonds(c.spheres, c.pairs, 0.4);
    const solid_bond law({.tensile_strength = 1e30, .shear_strength = 1e30});
    stir(state, 0.05, 200.0, 32);
    leapfrog integrator(dt);
    for (int k = 0; k < steps; ++k)
        integrator.step(state,
                        [&](auto& s) { accumulate_bond_forces(s, bonds, law, integrator.time(), integrator.dt()); });
    // Spins moved on from t_end - dt/2 to t_end by half a kick, so that every run is compared at t_end.
    std::vector<double> out;
    for (std::size_t k = 0; k < state.size(); ++k) {
        const vec3 w = state.angular_velocities()[k] + 0.5 * dt * state.inverse_inertias()[k] * state.torques()[k];
        for (int d = 0; d < 3; ++d) out.push_back(state.positions()[k][d]);
        for (int d = 0; d < 3; ++d) out.push_back(w[d] * 0.25e-3);
    }
    return out;
}

inline double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
    double e = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) e = std::max(e, std::abs(a[k] - b[k]));
    return e;
}

inline void add_orders(check_report& report, const std::string& name, const check_inputs& in,
                       const std::vector<double>& errors, double expected, const char* source, double tolerance,
                       const char* reason) {
    for (std::size_t k = 0; k + 1 < errors.size(); ++k)
        report.add(evaluate({name + ".refinement" + std::to_string(k + 1), in, expected, source, tolerance, reason},
                            order(errors[k], errors[k + 1])));
}

}  // namespace detail::integrator_checks

[[nodiscard]] inline check_report convergence_order_checks() {
    using namespace detail::integrator_checks;
    check_report report;
    data_table table{"convergence_order", {"case", "steps_or_ratio", "error"}, {}};
    {
        const double k = 4.0, t = 10.0;
        std::vector<double> errors;
        for (int steps : {1000, 2000, 4000, 8000}) {
            errors.push_back(std::abs(oscillator_position(k, t, steps) - std::cos(2.0 * t)));
            table.add_row({0.0, static_cast<double>(steps), errors.back()});
        }
        add_orders(report, "convergence.oscillator", {{"stiffness_N_per_m", k}, {"mass_kg", 1.0}, {"t_end_s", t}},
                   errors, 2.0, "leapfrog is second order (Hairer, Lubich & Wanner 2003, ch. I.1)", 0.05,
                   "global error C dt^2 + O(dt^4): at >= 50 steps per period the ratio is 4 within 1 %, order "
                   "within 0.1");
    }
    {
        const double t_end = 1.0e-5, dt = t_end / 4000;
        const double reference = hertz_position(dt / 32, t_end);
        std::vector<double> errors;
        for (double f : {1.0, 0.5, 0.25}) {
            errors.push_back(std::abs(hertz_position(dt * f, t_end) - reference));
            table.add_row({1.0, 4000.0 / f, errors.back()});
        }
        add_orders(report, "convergence.hertz_impact",
                   {{"radius_m", 2.5e-4}, {"relative_speed_m_per_s", 2.0}, {"t_end_s", t_end}, {"coarsest_dt_s", dt}},
                   errors, 2.0, "leapfrog is second order for position-dependent forces", 0.1,
                   "the force's second derivative is singular at first contact, so the step where contact begins "
                   "adds a term depending on where it falls between grid points; tests/unit/leapfrog.cpp measured "
                   "ratios 3.98 and 4.39 (orders 1.99, 2.13): order within 0.2");
    }
    {
        const bonded_cluster c = grow_bonded_cluster(20, 31);
        const double t_end = 1.6e-5;
        const std::vector<double> reference = cluster_state(c, t_end, 3200);
        std::vector<double> errors;
        for (int steps : {200, 400, 800}) {
            errors.push_back(max_difference(cluster_state(c, t_end, steps), reference));
            table.add_row({2.0, static_cast<double>(steps), errors.back()});
        }
        add_orders(report, "convergence.bonded_cluster",
                   {{"particles", 20.0}, {"bonds", static_cast<double>(c.pairs.size())}, {"t_end_s", t_end}}, errors,
                   2.0, "the bond update is a mid-point rule in the spins: second order (forces/bond_forces.hpp)", 0.1,
                   "reference at dt/16 adds at most 1/64 of the finest error; omega dt ~ 0.1 at the coarsest: order "
                   "within 0.2");
    }
    {
        const material alumina{3.8e11, 0.23, 4000.0};
        const double r = 0.0025, v = 3.9, e = 0.2;
        impact_setup s;
        s.i = {alumina, r, vec3(0, 0, -v), vec3::Zero(), false};
        s.wall_material = {std::numeric_limits<double>::infinity(), 0.23, 4000.0};
        s.coefficients = {0.0, 0.0, e};
        const impact_effective eff = effective_parameters(s);
        const double t_c =
            hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius, eff.effective_mass, v)
                .contact_time;
        std::vector<double> errors;
        for (double steps : {1000.0, 2000.0, 4000.0}) {
            s.dt = t_c / steps;
            errors.push_back(std::abs(simulate_impact(hertz_damped{}, s).velocity_i.z() / v - e));
            table.add_row({3.0, steps, errors.back()});
        }
        add_orders(report, "convergence.damped_restitution",
                   {{"restitution", e}, {"radius_m", r}, {"speed_m_per_s", v}}, errors, 1.0,
                   "the dashpot reads the half-step-old velocity: first order in the damping term (leapfrog.hpp)", 0.3,
                   "the O(dt^2) term and the onset position blur the ratio at these errors (1e-4 ... 1e-3); "
                   "tests/unit/impact.cpp accepts ratios 1.6 ... 2.4 (order 0.68 ... 1.26)");
    }
    report.tables.push_back(std::move(table));
    return report;
}

struct energy_drift_options {
    std::uint64_t steps = 100'000;  // > 10
    double mixing_ratio = 1.0;      // of the agglomerate (1: 287 large spheres)
    std::uint64_t seed = 7;
    double speed = 0.05;               // m/s, random velocities
    double spin = 200.0;               // rad/s, random spins
    std::uint64_t guard_every = 1000;  // steps between blow-up checks
    std::uint64_t sample_every = 100;  // steps between energy samples
};

[[nodiscard]] inline check_report energy_drift_check(const energy_drift_options& o = {}) {
    if (o.steps < 20) throw invalid_parameter("steps", static_cast<double>(o.steps), "[20, inf)");
    if (o.sample_every < 1) throw invalid_parameter("sample_every", 0.0, "[1, inf)");
    agglomerate_params ap;
    ap.mixing_ratio = o.mixing_ratio;
    const stochastic_agglomerate agg = generate_agglomerate(ap, o.seed);
    const material glass{6e10, 0.21, 2500.0};
    particle_state<true> state(agg.spheres, glass.density);
    bond_state bonds(state, agg.bonds);
    const solid_bond law(
        {.youngs_modulus = 4e8, .poisson_ratio = 0.3, .tensile_strength = 1e30, .shear_strength = 1e30});
    const material_table table(glass, {});
    pair_list<> pairs(0.1 * ap.small_radius);
    for (const bond& b : agg.bonds) pairs.exclude(b.i, b.j);
    double min_radius = ap.large_radius;
    for (double r : agg.spheres.radii) min_radius = std::min(min_radius, r);
    const double dt = 0.1 * rayleigh_time(glass, min_radius);
    stir(state, o.speed, o.spin, o.seed + 1);
    leapfrog integrator(dt);
    double stored = 0.0;
    const auto step = [&](bool measure) {
        integrator.step(state, [&](auto& s) {
            accumulate_bond_forces(s, bonds, law, integrator.time(), integrator.dt());
            const contact_forces_result c = accumulate_contact_forces(s, hertz_elastic{}, pairs, table, {dt});
            if (measure) stored = bond_elastic_energy(s.positions(), bonds, law) + c.energy.normal_elastic;
        });
    };
    step(true);
    const double e0 = synchronous_kinetic_energy(state, dt) + stored;
    const stability_guard guard({.energy_growth_limit = 2.0, .critical_step = 10.0 * dt});
    data_table table_out{"energy_drift", {"step", "relative_energy_error"}, {}};
    const std::uint64_t window = std::max<std::uint64_t>(o.steps / 10, o.sample_every);
    double worst = 0.0, early = 0.0, late = 0.0;
    std::uint64_t early_n = 0, late_n = 0;
    const auto start = std::chrono::steady_clock::now();
    for (std::uint64_t k = 1; k < o.steps; ++k) {
        const bool measure = k % o.sample_every == 0;
        step(measure);
        if (k % o.guard_every == 0) guard.check(state, k, dt, e0);
        if (!measure) continue;
        const double error = (synchronous_kinetic_energy(state, dt) + stored - e0) / e0;
        worst = std::max(worst, std::abs(error));
        if (k < window) {
            early += error;
            ++early_n;
        }
        if (k >= o.steps - window) {
            late += error;
            ++late_n;
        }
        table_out.add_row({static_cast<double>(k), error});
    }
    const double runtime = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double drift = late / static_cast<double>(std::max<std::uint64_t>(late_n, 1)) -
                         early / static_cast<double>(std::max<std::uint64_t>(early_n, 1));
    check_report report;
    const check_inputs in{{"particles", static_cast<double>(state.size())},
                          {"bonds", static_cast<double>(bonds.size())},
                          {"steps", static_cast<double>(o.steps)},
                          {"dt_s", dt},
                          {"mixing_ratio", o.mixing_ratio},
                          {"runtime_s", runtime}};
    report.add(evaluate({"energy.oscillation", in, 0.0,
                         "leapfrog's energy error stays within ~(omega_max dt)^2 / 8 of the initial energy", 1e-3,
                         "stiffest bond mode omega_max dt <= ~0.05 at 0.1 T_R (pair frequencies times sqrt of the "
                         "coordination), so (omega dt)^2/8 <= 3e-4: bound 1e-3",
                         comparison::relative, 1.0},
                        worst));
    report.add(evaluate(
        {"energy.drift", in, 0.0, "symplectic integration: no secular drift (mean of the last tenth minus the first)",
         1e-4, "a tenth of the oscillation bound; a first-order term would grow linearly with the steps",
         comparison::relative, 1.0},
        drift));
    report.tables.push_back(std::move(table_out));
    return report;
}

}  // namespace agglo::verification

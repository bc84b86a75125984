// Numerical stability of the explicit scheme: where it breaks, and that it breaks loudly.
//
//   stability_limit_checks   the measured critical step of single modes against 2 / omega (leapfrog is stable iff
//                            omega dt < 2): a bonded pair's axial, shear-rotation, bending and torsion modes, a
//                            sphere pressed onto a plane (Hertz, linearised at the preload) and its coupled
//                            tangential-rotational mode (Mindlin, sticking: omega^2 = S_t (1/m + l^2/I));
//                            the limit of a bonded cluster against its stiffest pair and against the stiffness-based
//                            step (integrate/stiffness_timestep.hpp), which must lie below it; the guard stopping a run
//                            past the limit before any value becomes non-finite
//   stress_checks            far outside the paper's parameters: a wall 1e3 x stiffer than steel, a binder 1e3 x
//                            softer than HPMC, particles of 1 um and 10 cm, spheres started overlapping by up to half
//                            a radius, coincident centres, and a particle that escapes the domain
//
// Measuring a limit: bisection on dt / dt_theory in [0.5, 2] for "the run stays bounded over 4000 steps" (amplitude
// below 1e3 times the initial one, no exception). Past the limit, at omega dt = 2 (1 + eps), leapfrog's amplification
// per step is about 1 + 2.83 sqrt(eps), which crosses 1e3 within 4000 steps from eps ~ 4e-7 on; below it the
// amplitude stays below 1 / sqrt(2 eps) of the initial one, so the measured limit is resolved to ~1e-6 and a
// tolerance of 1e-3 (2e-3 where a Hertz contact is linearised) is far from both sides.
// Cost: tens of thousands of steps of one or two particles per limit; a few cluster runs.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/stability_guard.hpp"
#include "agglo/integrate/stiffness_timestep.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/app/verification/bonds.hpp"
#include "agglo/app/verification/impact.hpp"
#include "agglo/app/verification/integrator.hpp"
#include "agglo/app/verification/record.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo::verification {

// The smallest factor f in [lo, hi] (to `resolution`) for which stable(f) is false, assuming stable below and
// unstable above a single threshold; NaN when stable(hi) holds or stable(lo) fails.
[[nodiscard]] inline double bisect_stability_limit(const std::function<bool(double)>& stable, double lo, double hi,
                                                   double resolution = 1e-6) {
    if (!stable(lo) || stable(hi)) return std::nan("");
    while (hi - lo > resolution * lo) {
        const double mid = 0.5 * (lo + hi);
        (stable(mid) ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

namespace detail::stability_checks {

constexpr int sweep_steps = 4000;
constexpr double blowup_factor = 1e3;

inline const material glass{6e10, 0.21, 2500.0};

// A free bonded pair of glass spheres (r = 0.5 mm, L0 = 1.2 mm, R_b = 0.2 mm) oscillating in one mode.
enum class pair_mode { axial, shear, bending, torsion };

struct pair_setup {
    bond_chain_params chain{};
    pair_mode mode = pair_mode::axial;
};

inline double pair_mode_frequency(const pair_setup& p) {
    const solid_bond law(p.chain.binder);
    const bond_stiffness k = law.stiffness(p.chain.bond_radius, p.chain.spacing);
    const double m = p.chain.density * sphere_volume(p.chain.particle_radius);
    const double inertia = 0.4 * m * p.chain.particle_radius * p.chain.particle_radius;
    switch (p.mode) {
        case pair_mode::axial:
            return std::sqrt(2.0 * k.normal / m);
        case pair_mode::shear:
            return std::sqrt(k.shear * (2.0 / m + p.chain.spacing * p.chain.spacing / (2.0 * inertia)));
        case pair_mode::bending:
            return std::sqrt(2.0 * k.bending / inertia);
        default:
            return std::sqrt(2.0 * k.torsion / inertia);
    }
}

// Whether the pair stays bounded at dt = factor * 2 / omega.
inline bool pair_stable(const pair_setup& p, double factor) {
    bond_chain_params c = p.chain;
    c.bonds = 1;
    detail::bond_checks::chain ch = detail::bond_checks::make_chain(c);
    const double omega = pair_mode_frequency(p);
    const double dt = factor * 2.0 / omega;
    const double eps = 1e-9;  // m/s or rad/s: tiny, so the motion stays linear
    auto& s = ch.state;
    double initial = 0.0;
    switch (p.mode) {
        case pair_mode::axial:
            s.velocities()[1] = vec3(eps, 0, 0);
            s.velocities()[0] = vec3(-eps, 0, 0);
            break;
        case pair_mode::shear: {
            s.velocities()[1] = vec3(0, eps, 0);
            s.velocities()[0] = vec3(0, -eps, 0);
            const double w = -ch.mass * c.spacing * eps / (2.0 * ch.inertia);  // no rigid rotation of the pair
            s.angular_velocities()[0] = s.angular_velocities()[1] = vec3(0, 0, w);
            break;
        }
        case pair_mode::bending:
            s.angular_velocities()[1] = vec3(0, 0, eps);
            s.angular_velocities()[0] = vec3(0, 0, -eps);
            break;
        case pair_mode::torsion:
            s.angular_velocities()[1] = vec3(eps, 0, 0);
            s.angular_velocities()[0] = vec3(-eps, 0, 0);
            break;
    }
    initial = synchronous_kinetic_energy(s, dt);
    leapfrog integrator(dt);
    try {
        for (int n = 0; n < sweep_steps; ++n) {
            integrator.step(
                s, [&](auto& st) { accumulate_bond_forces(st, ch.bonds, ch.law, integrator.time(), integrator.dt()); });
            // Kinetic energy of the stored (half-step) velocities bounds the mode's energy from below; a growing
            // mode makes it grow as the amplitude squared.
            if (!(kinetic_energy(s) < blowup_factor * blowup_factor * initial)) return false;
        }
    } catch (const numerical_instability&) {
        return false;
    }
    return true;
}

// A glass sphere (r = 0.25 mm) pressed onto a rigid plane by a constant force, oscillating normally or
// tangentially (then with friction high enough to stick).
struct preload_setup {
    double radius = 0.25e-3;
    double preload = 0.01;  // N
    bool tangential = false;
};

struct preload_state {
    double overlap, mass, inertia, normal_stiffness, tangential_stiffness, omega;
};

inline preload_state preload_equilibrium(const preload_setup& p) {
    const material rigid{std::numeric_limits<double>::infinity(), 0.21, 2500.0};
    const pair_properties props = make_pair_properties(glass, rigid, {10.0, 0.0, 1.0});
    preload_state e;
    e.overlap = std::pow(3.0 * p.preload / (4.0 * props.effective_youngs_modulus * std::sqrt(p.radius)), 2.0 / 3.0);
    e.mass = glass.density * sphere_volume(p.radius);
    e.inertia = 0.4 * e.mass * p.radius * p.radius;
    const double a = std::sqrt(p.radius * e.overlap);
    e.normal_stiffness = 2.0 * props.effective_youngs_modulus * a;
    e.tangential_stiffness = 8.0 * props.effective_shear_modulus * a;
    const double lever = p.radius - 0.5 * e.overlap;
    e.omega = p.tangential ? std::sqrt(e.tangential_stiffness * (1.0 / e.mass + lever * lever / e.inertia))
                           : std::sqrt(e.normal_stiffness / e.mass);
    return e;
}

inline bool preload_stable(const preload_setup& p, double factor) {
    const preload_state eq = preload_equilibrium(p);
    const double dt = factor * 2.0 / eq.omega;
    sphere_packing one;
    // Tiny, so that the Hertz stiffness stays that of the preload: the frequency of a Hertz oscillator falls with
    // its amplitude, which would stop a slightly unstable oscillation from growing past a larger threshold.
    const double amplitude = 1e-6 * eq.overlap;
    one.push_back(vec3(0, 0, p.radius - eq.overlap - (p.tangential ? 0.0 : amplitude)), p.radius);
    particle_state<true> s(one, glass.density);
    const double eps = p.tangential ? amplitude * eq.omega : 0.0;
    s.velocities()[0] = vec3(eps, 0, 0);
    material_table table(glass, {10.0, 0.0, 1.0});
    const material_id plate = table.add({std::numeric_limits<double>::infinity(), 0.21, 2500.0}, {10.0, 0.0, 1.0});
    std::vector<plane_wall> walls{plane_wall(vec3::Zero(), vec3::UnitZ(), plate)};
    wall_contact_list<history_of<hertz_mindlin>> contacts(0.1 * p.radius);
    leapfrog integrator(dt);
    const hertz_mindlin law;
    try {
        for (int n = 0; n < sweep_steps; ++n) {
            integrator.step(s, [&](auto& st) {
                accumulate_wall_forces(st, law, std::span<plane_wall>(walls), contacts, table, {dt});
                st.forces()[0].z() -= p.preload;
            });
            const vec3& x = s.positions()[0];
            const double excursion = p.tangential ? std::abs(s.forces()[0].x()) / eq.tangential_stiffness
                                                  : std::abs(p.radius - x.z() - eq.overlap);
            if (!(excursion < blowup_factor * amplitude)) return false;
        }
    } catch (const numerical_instability&) {
        return false;
    }
    return true;
}

}  // namespace detail::stability_checks

[[nodiscard]] inline check_report stability_limit_checks() {
    using namespace detail::stability_checks;
    check_report report;
    data_table table{"stability_limits", {"case", "theory_step_s", "measured_step_s", "ratio"}, {}};
    double case_index = 0.0;
    const char* sweep_reason = "bisection resolves the limit to ~1e-6 (see stability.hpp); 1e-3 is far from both sides";
    const std::pair<pair_mode, const char*> modes[] = {{pair_mode::axial, "axial"},
                                                       {pair_mode::shear, "shear_rotation"},
                                                       {pair_mode::bending, "bending"},
                                                       {pair_mode::torsion, "torsion"}};
    for (const auto& [mode, name] : modes) {
        for (const double binder_scale : {1.0, 1e-3}) {
            pair_setup p;
            p.mode = mode;
            p.chain.binder.youngs_modulus *= binder_scale;
            const double theory = 2.0 / pair_mode_frequency(p);
            const double f = bisect_stability_limit([&](double x) { return pair_stable(p, x); }, 0.5, 2.0);
            const std::string label =
                std::string("stability.bond_pair.") + name + (binder_scale < 1.0 ? ".soft_binder" : "");
            report.add(evaluate({label,
                                 {{"binder_youngs_modulus_Pa", p.chain.binder.youngs_modulus},
                                  {"particle_radius_m", p.chain.particle_radius},
                                  {"bond_radius_m", p.chain.bond_radius},
                                  {"spacing_m", p.chain.spacing}},
                                 theory,
                                 "leapfrog stability limit dt = 2 / omega of the mode (omega^2 = 2 k_n/m, "
                                 "k_t (2/m + L0^2/(2I)), 2 k_bend/I, 2 k_tor/I)",
                                 1e-3,
                                 sweep_reason},
                                f * theory));
            table.add_row({case_index++, theory, f * theory, f});
        }
    }
    for (const bool tangential : {false, true}) {
        preload_setup p;
        p.tangential = tangential;
        const preload_state eq = preload_equilibrium(p);
        const double theory = 2.0 / eq.omega;
        const double f = bisect_stability_limit([&](double x) { return preload_stable(p, x); }, 0.5, 2.0);
        report.add(evaluate({tangential ? "stability.hertz_mindlin.tangential_rotational" : "stability.hertz.normal",
                             {{"radius_m", p.radius}, {"preload_N", p.preload}, {"overlap_m", eq.overlap}},
                             theory,
                             tangential ? "dt = 2 / omega, omega^2 = S_t (1/m + l^2/I), S_t = 8 G* a, l = r - delta/2 "
                                          "(the 3.5 S_t / m of timestep.hpp for l = r)"
                                        : "dt = 2 / omega, omega^2 = S_n / m, S_n = 2 E* sqrt(R delta) at the preload",
                             2e-3,
                             "bisection as above; the oscillation stays below 1e-3 of the preload overlap, where the "
                             "Hertz stiffness is that of the preload to 5e-4"},
                            f * theory));
        table.add_row({case_index++, theory, f * theory, f});
    }
    // A bonded cluster: its fastest mode is at least as fast as that of its stiffest pair (adding bonds only raises
    // the largest eigenvalue), so its limit cannot exceed the pair's.
    const bonded_cluster c = grow_bonded_cluster(20, 41);
    const solid_bond law({.tensile_strength = 1e30, .shear_strength = 1e30});
    double pair_limit = std::numeric_limits<double>::infinity();
    {
        particle_state<true> s(c.spheres, glass.density);
        const bond_state bonds(c.spheres, c.pairs, 0.4);
        for (std::size_t k = 0; k < bonds.size(); ++k) {
            const std::size_t i = bonds.first(k), j = bonds.second(k);
            // Exact frequencies of the pair's axial, shear-rotation, bending and torsion subsystems: each is a
            // Rayleigh quotient of the full system, hence a lower bound on its largest frequency.
            const double mobility = s.inverse_masses()[i] + s.inverse_masses()[j];
            const double turning = s.inverse_inertias()[i] + s.inverse_inertias()[j];
            const bond_stiffness bk = law.stiffness(bonds.radius(k), bonds.reference_length(k));
            const double l = bonds.reference_length(k);
            const double omega2 = std::max({bk.normal * mobility, bk.shear * (mobility + 0.25 * l * l * turning),
                                            bk.bending * turning, bk.torsion * turning});
            pair_limit = std::min(pair_limit, 2.0 / std::sqrt(omega2));
        }
    }
    const auto cluster_run = [&](double dt, bool guarded, std::string* message, bool* finite_at_stop) {
        particle_state<true> s(c.spheres, glass.density);
        bond_state bonds(c.spheres, c.pairs, 0.4);
        stir(s, 1e-4, 0.1, 42);
        const double e0 = kinetic_energy(s);
        leapfrog integrator(dt);
        const stability_guard guard({.energy_growth_limit = 10.0, .critical_step = pair_limit});
        try {
            for (int n = 0; n < sweep_steps; ++n) {
                integrator.step(
                    s, [&](auto& st) { accumulate_bond_forces(st, bonds, law, integrator.time(), integrator.dt()); });
                if (guarded && n % 10 == 0) guard.check(s, integrator.steps(), dt, e0);
                if (!guarded && !(kinetic_energy(s) < blowup_factor * blowup_factor * e0)) return false;
            }
        } catch (const numerical_instability& e) {
            if (message) *message = e.what();
            if (finite_at_stop) {
                bool finite = true;
                for (std::size_t k = 0; k < s.size(); ++k)
                    finite = finite && s.positions()[k].allFinite() && s.velocities()[k].allFinite() &&
                             s.angular_velocities()[k].allFinite();
                *finite_at_stop = finite;
            }
            return false;
        }
        return true;
    };
    const double f = bisect_stability_limit(
        [&](double x) { return cluster_run(x * pair_limit, false, nullptr, nullptr); }, 0.05, 2.0, 1e-4);
    report.add(evaluate({"stability.bonded_cluster_below_pair_limit",
                         {{"particles", 20.0}, {"bonds", static_cast<double>(c.pairs.size())}},
                         pair_limit,
                         "Rayleigh's principle: the cluster's largest eigenfrequency is at least that of any bonded "
                         "pair's subsystem (axial, shear-rotation, bending, torsion), so its limit is at most "
                         "2 / omega_pair",
                         1e-3,
                         "bisection resolution 1e-4 of the limit",
                         comparison::at_most},
                        f * pair_limit));
    table.add_row({case_index++, pair_limit, f * pair_limit, f});
    {
        // The stiffness-based step (integrate/stiffness_timestep.hpp) must be a safe step for the same cluster.
        const particle_state<true> s(c.spheres, glass.density);
        const bond_state bonds(c.spheres, c.pairs, 0.4);
        pair_list<> pairs(1e-5);
        const wall_contact_list<> no_walls(1e-5);
        const double stiffness_step =
            stiffness_time_step(s, hertz_mindlin{}, bonds, law, pairs, {}, no_walls, material_table(glass, {}));
        report.add(evaluate({"stability.stiffness_step_below_cluster_limit",
                             {{"particles", 20.0}, {"bonds", static_cast<double>(c.pairs.size())}},
                             stiffness_step,
                             "the global-stiffness rule (PFC, Yade): min over particles and axes of sqrt(m / K), "
                             "sqrt(I / K_rot); Gershgorin puts a scalar network's limit sqrt(2) above it",
                             1e-3,
                             "bisection resolution 1e-4 of the limit",
                             comparison::at_least},
                            f * pair_limit));
    }
    std::string message;
    bool finite = false;
    const bool survived = cluster_run(1.5 * pair_limit, true, &message, &finite);
    const check_inputs guard_in{{"dt_over_pair_limit", 1.5}, {"guard_every_steps", 10.0}};
    report.add(
        evaluate({"stability.guard_stops_blowup", guard_in, 1.0,
                  "a run at 1.5 x the stability limit must be stopped by agglo::stability_guard", 0.0, "yes or no"},
                 survived ? 0.0 : 1.0));
    report.add(evaluate({"stability.guard_stops_before_nan", guard_in, 1.0,
                         "the guard stops the run while every value is still finite", 0.0, "yes or no"},
                        finite ? 1.0 : 0.0));
    const bool informative = message.find("step") != std::string::npos && message.find("try dt") != std::string::npos;
    report.add(evaluate({"stability.guard_message_names_step_and_advice", guard_in, 1.0,
                         "the message names the step and suggests a time step", 0.0, "yes or no"},
                        informative ? 1.0 : 0.0));
    report.tables.push_back(std::move(table));
    return report;
}

[[nodiscard]] inline check_report stress_checks() {
    check_report report;
    const double n = 2000.0;
    const auto hertz_case = [&](const std::string& name, impact_setup s) {
        const impact_effective eff = effective_parameters(s);
        const hertz_prediction th = hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius,
                                                 eff.effective_mass, eff.approach_speed);
        s.dt = th.contact_time / n;
        const impact_outcome o = simulate_impact(hertz_elastic{}, s);
        const check_inputs in{{"radius_m", s.i.radius},
                              {"youngs_modulus_Pa", s.i.mat.youngs_modulus},
                              {"wall_youngs_modulus_Pa", s.wall_material.youngs_modulus},
                              {"speed_m_per_s", eff.approach_speed},
                              {"steps_per_contact", n}};
        const char* src = "Hertz impact (Johnson 1985), E* including the wall's compliance";
        const char* why = "100 / N^2 as in the Chung & Ooi checks: scale-free, so it must hold at every size";
        report.add(evaluate({name + ".peak_force", in, th.peak_force, src, 100.0 / (n * n), why}, o.peak_force));
        report.add(evaluate({name + ".contact_time", in, th.contact_time, src, 100.0 / (n * n), why},
                            o.separated ? o.contact_time : std::nan("")));
        report.add(evaluate({name + ".rebound", in, 1.0, "elastic: rebound speed equals impact speed", 10.0 / (n * n),
                             "leapfrog second order"},
                            o.velocity_i.z() / eff.approach_speed));
    };
    {
        const material glass = detail::stability_checks::glass;
        impact_setup s;
        s.i = {glass, 0.25e-3, vec3(0, 0, -1.0), vec3::Zero(), false};
        s.wall_material = {2e14, 0.3, 7800.0};  // 1e3 x the paper's steel
        hertz_case("stress.stiff_wall", s);
        for (const double r : {1e-6, 0.1}) {
            impact_setup t;
            t.i = {glass, r, vec3(0, 0, -1.0), vec3::Zero(), false};
            t.wall_material = {2e11, 0.3, 7800.0};
            hertz_case(r < 1e-3 ? "stress.radius_1um" : "stress.radius_10cm", t);
        }
    }
    for (const double scale : {2e-3, 200.0}) {
        bond_chain_params p;
        p.particle_radius *= scale;
        p.spacing *= scale;
        p.bond_radius *= scale;
        for (check_record r : bond_stiffness_checks(p).records) {
            r.name = (scale < 1.0 ? "stress.radius_1um." : "stress.radius_10cm.") + r.name;
            report.add(std::move(r));
        }
    }
    {
        bond_chain_params soft;
        soft.binder.youngs_modulus = 4e5;  // 1e3 x softer than the paper's HPMC
        for (check_record r : bond_stiffness_checks(soft).records) {
            r.name = "stress.soft_binder." + r.name;
            report.add(std::move(r));
        }
        bond_chain_params chain_p = soft;
        chain_p.bonds = 10;
        for (check_record r : cantilever_checks(chain_p, "soft_binder").report.records) {
            r.name = "stress." + r.name;
            report.add(std::move(r));
        }
    }
    // Spheres at rest started overlapping by delta0: they fly apart with the stored Hertz energy,
    // 1/2 m* v^2 = (8/15) E* sqrt(R*) delta0^(5/2), whatever the (unphysical) size of delta0.
    for (const double fraction : {0.01, 0.1, 0.5}) {
        const material glass = detail::stability_checks::glass;
        const double r = 0.25e-3, overlap = fraction * r;
        sphere_packing spheres;
        spheres.push_back(vec3(0, 0, r - 0.5 * overlap), r);
        spheres.push_back(vec3(0, 0, -r + 0.5 * overlap), r);
        particle_state<true> s(spheres, glass.density);
        const material_table table(glass, {});
        const double e_star = table(0, 0).effective_youngs_modulus;
        const double m_star = 0.5 / s.inverse_masses()[0], r_star = 0.5 * r;
        const double stiffness = 2.0 * e_star * std::sqrt(r_star * overlap);
        const double omega = std::sqrt(stiffness / m_star);
        const double dt = 0.04 / omega;
        pair_list<> pairs(0.1 * r);
        leapfrog integrator(dt);
        double speed = std::nan("");
        try {
            for (int k = 0; k < 200000; ++k) {
                integrator.step(s,
                                [&](auto& st) { accumulate_contact_forces(st, hertz_elastic{}, pairs, table, {dt}); });
                if ((s.positions()[0] - s.positions()[1]).norm() > 2.0 * r) {
                    speed = (s.velocities()[0] - s.velocities()[1]).norm();
                    break;
                }
            }
        } catch (const numerical_instability&) {
        }
        const double energy = 8.0 / 15.0 * e_star * std::sqrt(r_star) * std::pow(overlap, 2.5);
        report.add(evaluate({"stress.initial_overlap." + ::agglo::detail::format_number(fraction),
                             {{"radius_m", r}, {"initial_overlap_m", overlap}, {"dt_s", dt}},
                             std::sqrt(2.0 * energy / m_star),
                             "energy conservation: 1/2 m* v^2 = (8/15) E* sqrt(R*) delta0^(5/2)",
                             (0.04 * 0.04) / 8.0 + 1e-6,
                             "leapfrog energy error (omega dt)^2 / 8 at omega dt = 0.04 (omega at the initial, "
                             "largest stiffness); on the speed it is half that"},
                            speed));
    }
    {
        sphere_packing spheres;
        spheres.push_back(vec3::Zero(), 1e-3);
        spheres.push_back(vec3::Zero(), 1e-3);
        particle_state<true> s(spheres, 2500.0);
        const material_table table(detail::stability_checks::glass, {});
        pair_list<> pairs(1e-4);
        bool thrown = false;
        try {
            accumulate_contact_forces(s, hertz_elastic{}, pairs, table, {1e-8});
        } catch (const numerical_instability&) {
            thrown = true;
        }
        report.add(evaluate({"stress.coincident_centres_throw",
                             {{"radius_m", 1e-3}},
                             1.0,
                             "coincident centres have no contact normal: numerical_instability, never NaN",
                             0.0,
                             "yes or no"},
                            thrown ? 1.0 : 0.0));
    }
    {
        // A particle escaping: one sphere 1e6 m away from a cluster of mm spheres. The cell list caps its cell count,
        // so the pair list still finds every near pair, quickly; the guard's domain check stops the run.
        const bonded_cluster c = grow_bonded_cluster(30, 5);
        sphere_packing spheres = c.spheres;
        spheres.push_back(vec3(1e6, 0, 0), 0.25e-3);
        particle_state<true> s(spheres, 2500.0);
        pair_list<> pairs(0.05e-3);
        const auto start = std::chrono::steady_clock::now();
        pairs.rebuild(s.positions(), s.radii());
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::size_t brute = 0;
        for (std::size_t i = 0; i < spheres.size(); ++i)
            for (std::size_t j = i + 1; j < spheres.size(); ++j)
                brute +=
                    (spheres.centres[i] - spheres.centres[j]).norm() < spheres.radii[i] + spheres.radii[j] + 0.05e-3;
        report.add(evaluate({"stress.escaped_particle.pair_list_complete",
                             {{"distance_m", 1e6}},
                             static_cast<double>(brute),
                             "brute-force count of pairs within contact + skin",
                             0.0,
                             "exact: a count"},
                            static_cast<double>(pairs.size())));
        report.add(evaluate({"stress.escaped_particle.pair_list_build_s",
                             {{"distance_m", 1e6}},
                             0.1,
                             "a build must not scale with the domain's extent (cell count capped)",
                             0.0,
                             "0.1 s is a thousand times the build time of 31 spheres",
                             comparison::at_most},
                            seconds));
        const stability_guard guard({.escape_radius = 1.0});
        bool stopped = false;
        try {
            guard.check(s, 0, 1e-8, 1.0);
        } catch (const numerical_instability& e) {
            stopped = std::string(e.what()).find("escaped") != std::string::npos;
        }
        report.add(evaluate({"stress.escaped_particle.guard",
                             {{"escape_radius_m", 1.0}},
                             1.0,
                             "the guard stops a run whose particle left the domain, naming it",
                             0.0,
                             "yes or no"},
                            stopped ? 1.0 : 0.0));
    }
    return report;
}

}  // namespace agglo::verification

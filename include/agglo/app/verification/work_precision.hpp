// Run time against error, kernel by kernel, in the manner of the work-precision diagrams of ODE solver suites
// (Hairer & Wanner; DifferentialEquations.jl's DiffEqBenchmarks): each point is one setting of the kernel's accuracy
// knob, with the error it reached and the wall-clock time it took (the minimum of several repeats).
//
//   contact_work_precision(fractions)   time step dt = f T_R (Rayleigh time of the spheres): relative errors of the
//                                       peak force and contact time of Chung & Ooi test 1 (glass, elastic) against
//                                       Hertz theory, and of the rebound of test 3 (alumina, e = 0.5) against e
//   bond_work_precision(fractions)      dt = f T_R for a free bonded cluster of 30 glass spheres (0.25/0.5 mm) over
//                                       20 us (whole steps, dt rounded to reach it): the largest position error
//                                       against a run at f_min / 8, over the largest displacement
//   packing_work_precision(tolerances)  force-biased packing (packing/force_biased.hpp) of the paper's agglomerate
//                                       (a = 0.5): the overlap left, max overlap / smaller radius, against the
//                                       tolerance asked for
// These are measurements, not checks: they return tables only. Cost: as the finest setting asks.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/random.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/geometry/ball_domain.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/packing/force_biased.hpp"
#include "agglo/packing/initial_placement.hpp"
#include "agglo/sampling/size_distribution.hpp"
#include "agglo/app/verification/impact.hpp"
#include "agglo/app/verification/integrator.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

namespace detail::work_precision {

// Minimum wall-clock time of `repeats` calls of run(), which returns the measured error; the error of the last call.
template <class Run>
std::pair<double, double> timed(Run&& run, int repeats) {
    double best = std::numeric_limits<double>::infinity(), error = 0.0;
    for (int k = 0; k < repeats; ++k) {
        const auto start = std::chrono::steady_clock::now();
        error = run();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    return {best, error};
}

}  // namespace detail::work_precision

[[nodiscard]] inline data_table contact_work_precision(const std::vector<double>& fractions, int repeats = 5) {
    using detail::work_precision::timed;
    data_table t{"work_precision_contact",
                 {"dt_over_rayleigh", "steps_per_contact", "peak_force_error", "contact_time_error",
                  "runtime_elastic_s", "restitution_error", "runtime_damped_s"},
                 {}};
    const material glass{4.8e10, 0.20, 2800.0}, alumina{3.8e11, 0.23, 4000.0};
    impact_setup elastic;
    elastic.i = {glass, 0.01, vec3(0, 0, -10.0), vec3::Zero(), false};
    elastic.against_wall = false;
    elastic.j = {glass, 0.01, vec3(0, 0, 10.0), vec3::Zero(), false};
    impact_setup damped;
    damped.i = {alumina, 0.0025, vec3(0, 0, -3.9), vec3::Zero(), false};
    damped.wall_material = {std::numeric_limits<double>::infinity(), 0.23, 4000.0};
    damped.coefficients = {0.0, 0.0, 0.5};
    const impact_effective eff = effective_parameters(elastic);
    const hertz_prediction theory = hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius,
                                                 eff.effective_mass, eff.approach_speed);
    for (const double f : fractions) {
        elastic.dt = f * rayleigh_time(glass, 0.01);
        damped.dt = f * rayleigh_time(alumina, 0.0025);
        impact_outcome o;
        const auto [elastic_time, force_error] = timed(
            [&] {
                o = simulate_impact(hertz_elastic{}, elastic);
                return std::abs(o.peak_force - theory.peak_force) / theory.peak_force;
            },
            repeats);
        const double time_error =
            o.separated ? std::abs(o.contact_time - theory.contact_time) / theory.contact_time : std::nan("");
        const auto [damped_time, restitution_error] =
            timed([&] { return std::abs(simulate_impact(hertz_damped{}, damped).velocity_i.z() / 3.9 - 0.5) / 0.5; },
                  repeats);
        t.add_row({f, theory.contact_time / elastic.dt, force_error, time_error, elastic_time, restitution_error,
                   damped_time});
    }
    return t;
}

[[nodiscard]] inline data_table bond_work_precision(const std::vector<double>& fractions, int repeats = 3) {
    using detail::work_precision::timed;
    data_table t{"work_precision_bonds", {"dt_over_rayleigh", "steps", "position_error", "runtime_s"}, {}};
    if (fractions.empty()) return t;
    const bonded_cluster c = grow_bonded_cluster(30, 61);
    const material glass{6e10, 0.21, 2500.0};
    const double t_r = rayleigh_time(glass, 0.25e-3), t_end = 2e-5;
    const solid_bond law({.tensile_strength = 1e30, .shear_strength = 1e30});
    // Whole steps to exactly t_end, so that every run ends at the same time.
    const auto steps_for = [&](double f) {
        return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(t_end / (f * t_r))));
    };
    const auto run = [&](std::uint64_t steps, std::vector<vec3>& out) {
        particle_state<true> s(c.spheres, glass.density);
        bond_state bonds(c.spheres, c.pairs, 0.4);
        stir(s, 0.05, 200.0, 62);
        leapfrog integrator(t_end / static_cast<double>(steps));
        for (std::uint64_t k = 0; k < steps; ++k)
            integrator.step(
                s, [&](auto& st) { accumulate_bond_forces(st, bonds, law, integrator.time(), integrator.dt()); });
        out.assign(s.positions().begin(), s.positions().end());
    };
    std::vector<vec3> reference;
    run(8 * steps_for(*std::min_element(fractions.begin(), fractions.end())), reference);
    double largest = 0.0;
    for (std::size_t k = 0; k < reference.size(); ++k)
        largest = std::max(largest, (reference[k] - c.spheres.centres[k]).norm());
    for (const double f : fractions) {
        std::vector<vec3> x;
        const std::uint64_t steps = steps_for(f);
        const auto [seconds, error] = timed(
            [&] {
                run(steps, x);
                double e = 0.0;
                for (std::size_t k = 0; k < x.size(); ++k) e = std::max(e, (x[k] - reference[k]).norm());
                return e / largest;
            },
            repeats);
        t.add_row({t_end / static_cast<double>(steps) / t_r, static_cast<double>(steps), error, seconds});
    }
    return t;
}

[[nodiscard]] inline data_table packing_work_precision(const std::vector<double>& tolerances, int repeats = 3) {
    using detail::work_precision::timed;
    data_table t{"work_precision_packing", {"overlap_tolerance", "max_overlap_rel", "iterations", "runtime_s"}, {}};
    rng g(71);
    const ball_domain domain(vec3::Zero(), 4e-3);
    const two_point_radius_distribution radii(0.5e-3, 0.25e-3, 0.5);
    const sphere_packing initial = initial_placement(domain, radii, g, initial_placement_params{0.56});
    for (const double tol : tolerances) {
        force_biased_params p;
        p.overlap_tolerance = tol;
        force_biased_result r;
        const auto [seconds, achieved] = timed(
            [&] {
                r = force_biased(initial, domain, p);
                return r.max_overlap_rel;
            },
            repeats);
        t.add_row({tol, achieved, static_cast<double>(r.iterations), seconds});
    }
    return t;
}

}  // namespace agglo::verification

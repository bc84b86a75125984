// Run time against error for the paper's experiment: the uniaxial compression of one agglomerate
// (experiments/uniaxial_compression.hpp) at settings that trade fidelity for speed, each compared with a reference
// setting of the same agglomerate.
//
//   dt_fraction     time step / smallest Rayleigh time (the paper: 0.1)
//   stiffness       the same fraction of the stiffness-based step instead (integrate/stiffness_timestep.hpp,
//                   PFC's and Yade's rule), which follows the load: larger while the contacts are light
//   wall_speed      m/s (the paper: 0.02); fewer steps in proportion
//   density_scale   particle density x this factor: dt grows as its square root at the same wall speed. Inertia
//                   grows by the same factor, so this is the same trade as a faster wall (the dimensionless wall
//                   speed is v sqrt(rho / E)); it is measured to show it.
//
// Errors against the reference (relative):
//   elastic_curve     RMS over the reference's samples up to its first bond break of |F(u) - F_ref(u)| (F linearly
//                     interpolated in displacement u), over the largest reference force there: the deterministic part
//   curve             the same up to the earlier of the two primary breakages
//   max_force         of the largest force before the primary breakage
//   breakage_energy   of the wall work up to the primary breakage (J: the per-mass value would also scale with the
//                     density)
//   deformation       of the deformation at the primary breakage
// A setting that did not break counts as infinitely wrong in the breakage measures. The primary breakage is a
// threshold event in a system whose trajectories diverge once bonds break, so the breakage measures of one
// agglomerate scatter between any two settings (a run whose dt differs by one part in a million, the "perturbed"
// setting, measures that floor against its twin, the paper's settings); their bias is a question for a study of many
// agglomerates (docs/benchmarks.md).
// Before the first bond breaks the runs are deterministic and the elastic curve measures the settings themselves.
//
// recommended_setting() picks the fastest setting whose elastic_curve error is below a bound (1 %) and whose
// max_force and breakage_energy errors are below the bound or the noise floor, when one is given. Cost: the sum of
// the compressions (minutes to an hour at the paper's size).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/core/linear_interpolation.hpp"
#include "agglo/experiments/uniaxial_compression.hpp"
#include "agglo/microstructure/stochastic_agglomerate.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

struct compression_setting {
    std::string label;  // file-name safe, e.g. "dt0.2"
    double dt_fraction = 0.1;
    double wall_speed = 0.02;  // m/s
    double density_scale = 1.0;
    time_step_rule time_step = time_step_rule::rayleigh;

    void validate() const {
        if (label.empty()) throw invalid_parameter("label", "empty");
        require_left_open("dt_fraction", dt_fraction, 0.0, 1.0);
        require_positive("wall_speed", wall_speed);
        require_positive("density_scale", density_scale);
    }
};

// What one compression gave; all that the errors need, so that it can be stored and read back.
struct compression_outcome {
    std::vector<double> displacement;  // m, recorded samples
    std::vector<double> force;         // N, on the upper wall
    double first_break_displacement = std::numeric_limits<double>::quiet_NaN();  // m, first sample with a break
    bool detected = false;             // primary breakage found
    double breakage_displacement = std::numeric_limits<double>::quiet_NaN();  // m
    double max_force = std::numeric_limits<double>::quiet_NaN();              // N, before the breakage
    double breakage_energy = std::numeric_limits<double>::quiet_NaN();        // J, wall work up to the breakage
    double initial_height = 0.0;                                              // m
    double steps = 0.0;
    double particles = 0.0;
    double runtime_s = 0.0;  // wall time of the compression
};

// The finest setting first, the reference: half the paper's step. Then the paper's settings, and the same with the
// time step changed by one part in a million, whose differences from the paper's are those of diverging trajectories
// alone (the noise floor of the breakage measures); then the time step, the wall speed and the density, one at a
// time, and the stiffness-based step.
inline constexpr const char* noise_twin_label = "paper";
inline constexpr const char* noise_floor_label = "perturbed";
[[nodiscard]] inline std::vector<compression_setting> standard_compression_settings() {
    std::vector<compression_setting> s{
        {"dt0.05", 0.05, 0.02, 1.0}, {noise_twin_label, 0.1, 0.02, 1.0}, {noise_floor_label, 0.1000001, 0.02, 1.0}};
    for (double f : {0.2, 0.3, 0.5}) s.push_back({"dt" + agglo::detail::format_number(f), f, 0.02, 1.0});
    for (double v : {0.05, 0.1, 0.2, 0.5}) s.push_back({"v" + agglo::detail::format_number(v), 0.1, v, 1.0});
    for (double d : {10.0, 100.0}) s.push_back({"rho" + agglo::detail::format_number(d), 0.1, 0.02, d});
    for (double f : {0.4, 0.8, 1.0})
        s.push_back({"k" + agglo::detail::format_number(f), f, 0.02, 1.0, time_step_rule::stiffness});
    return s;
}

// `base` with the setting applied; the output interval follows the wall speed so that every setting samples the
// curve at the same displacements.
[[nodiscard]] inline compression_params apply_setting(compression_params base, const compression_setting& s) {
    s.validate();
    base.output_interval *= base.wall_speed / s.wall_speed;
    base.dt_fraction = s.dt_fraction;
    base.wall_speed = s.wall_speed;
    base.particle.density *= s.density_scale;
    base.time_step = s.time_step;
    return base;
}

// What a finished compression gave; runtime_s is its wall time.
template <class Law>
[[nodiscard]] compression_outcome outcome_of(const uniaxial_compression<Law>& run, double runtime_s) {
    compression_outcome out;
    for (const compression_sample& s : run.samples()) {
        out.displacement.push_back(s.displacement);
        out.force.push_back(s.force);
        if (s.broken_bonds > 0 && std::isnan(out.first_break_displacement))
            out.first_break_displacement = s.displacement;
    }
    const primary_breakage& b = run.breakage();
    out.detected = b.detected;
    if (b.detected) {
        out.breakage_displacement = b.displacement;
        out.max_force = b.max_force_before;
        out.breakage_energy = b.wall_work;
    }
    out.initial_height = run.initial_height();
    out.steps = static_cast<double>(run.steps());
    out.particles = static_cast<double>(run.state().size());
    out.runtime_s = runtime_s;
    return out;
}

template <class Law = musen_hertz_mindlin>
[[nodiscard]] compression_outcome run_compression_setting(const stochastic_agglomerate& agglomerate,
                                                          const compression_params& base,
                                                          const compression_setting& setting) {
    const auto start = std::chrono::steady_clock::now();
    uniaxial_compression<Law> run(agglomerate.spheres, agglomerate.bonds, apply_setting(base, setting));
    run.run();
    return outcome_of(run, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

namespace detail {
// F at displacement u by linear interpolation in a recorded curve (displacements increasing).
inline double force_at(const compression_outcome& c, double u) {
    const auto& x = c.displacement;
    if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
    if (u <= x.front()) return c.force.front();
    if (u >= x.back()) return c.force.back();
    return interpolate_linear(x, c.force, u);
}

inline double relative_difference(double value, double reference) {
    if (!std::isfinite(value) || !std::isfinite(reference) || reference == 0.0)
        return std::numeric_limits<double>::infinity();
    return std::abs(value - reference) / std::abs(reference);
}
}  // namespace detail

struct compression_errors {
    double elastic_curve = 0.0, curve = 0.0, max_force = 0.0, breakage_energy = 0.0, deformation = 0.0;
};

namespace detail {
// RMS of F - F_ref over the reference's samples up to `end` (m), over the largest |F_ref| among them.
inline double curve_difference(const compression_outcome& c, const compression_outcome& reference, double end) {
    double sum = 0.0, peak = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < reference.displacement.size() && reference.displacement[k] <= end; ++k) {
        const double d = force_at(c, reference.displacement[k]) - reference.force[k];
        sum += d * d;
        peak = std::max(peak, std::abs(reference.force[k]));
        ++n;
    }
    return n > 0 && peak > 0.0 ? std::sqrt(sum / static_cast<double>(n)) / peak
                               : std::numeric_limits<double>::infinity();
}
}  // namespace detail

[[nodiscard]] inline compression_errors compression_error(const compression_outcome& c,
                                                          const compression_outcome& reference) {
    compression_errors e;
    double end = reference.displacement.empty() ? 0.0 : reference.displacement.back();
    if (reference.detected) end = std::min(end, reference.breakage_displacement);
    if (c.detected) end = std::min(end, c.breakage_displacement);
    if (!c.displacement.empty()) end = std::min(end, c.displacement.back());
    e.curve = detail::curve_difference(c, reference, end);
    double elastic_end = reference.displacement.empty() ? 0.0 : reference.displacement.back();
    if (std::isfinite(reference.first_break_displacement)) elastic_end = reference.first_break_displacement;
    if (!c.displacement.empty()) elastic_end = std::min(elastic_end, c.displacement.back());
    e.elastic_curve = detail::curve_difference(c, reference, elastic_end);
    e.max_force = detail::relative_difference(c.max_force, reference.max_force);
    e.breakage_energy = detail::relative_difference(c.breakage_energy, reference.breakage_energy);
    e.deformation = detail::relative_difference(c.breakage_displacement / c.initial_height,
                                                reference.breakage_displacement / reference.initial_height);
    return e;
}

// The noise floor: the errors of the perturbed setting against its twin, when both were run.
[[nodiscard]] inline std::optional<compression_errors> noise_floor(const std::vector<compression_setting>& settings,
                                                                   const std::vector<compression_outcome>& outcomes) {
    const auto index = [&](const char* label) {
        for (std::size_t k = 0; k < settings.size() && k < outcomes.size(); ++k)
            if (settings[k].label == label) return k;
        return settings.size();
    };
    const std::size_t floor = index(noise_floor_label), twin = index(noise_twin_label);
    if (floor >= settings.size() || twin >= settings.size()) return std::nullopt;
    return compression_error(outcomes[floor], outcomes[twin]);
}

// The work-precision table: one row per setting, errors against outcomes[reference], the noise-floor row marked;
// and, when it was run, the noise floor itself (table compression_noise_floor).
[[nodiscard]] inline check_report compression_work_precision(const std::vector<compression_setting>& settings,
                                                             const std::vector<compression_outcome>& outcomes,
                                                             std::size_t reference = 0) {
    if (settings.size() != outcomes.size())
        throw invalid_parameter("outcomes", static_cast<double>(outcomes.size()),
                                "one per setting (" + agglo::detail::format_number(static_cast<double>(settings.size())) + ")");
    if (reference >= settings.size())
        throw invalid_parameter("reference", static_cast<double>(reference),
                                "[0, " + agglo::detail::format_number(static_cast<double>(settings.size())) + ")");
    check_report r;
    data_table t{"work_precision_compression",
                 {"setting", "dt_fraction", "stiffness_rule", "noise_floor", "wall_speed_m_per_s", "density_scale",
                  "steps", "particle_steps",
                  "runtime_s", "speed_up", "elastic_curve_error", "curve_error", "max_force_error", "breakage_energy_error",
                  "deformation_error", "max_force_N", "breakage_energy_J", "deformation_at_break"},
                 {}};
    const compression_outcome& ref = outcomes[reference];
    for (std::size_t k = 0; k < settings.size(); ++k) {
        const compression_outcome& c = outcomes[k];
        const compression_errors e = compression_error(c, ref);
        t.add_row({static_cast<double>(k), settings[k].dt_fraction,
                   settings[k].time_step == time_step_rule::stiffness ? 1.0 : 0.0,
                   settings[k].label == noise_floor_label ? 1.0 : 0.0, settings[k].wall_speed,
                   settings[k].density_scale,
                   c.steps, c.steps * c.particles, c.runtime_s, ref.runtime_s / c.runtime_s, e.elastic_curve, e.curve, e.max_force,
                   e.breakage_energy, e.deformation, c.max_force, c.breakage_energy,
                   c.breakage_displacement / c.initial_height});
    }
    r.tables.push_back(std::move(t));
    if (const auto floor = noise_floor(settings, outcomes)) {
        data_table f{"compression_noise_floor",
                     {"elastic_curve_error", "curve_error", "max_force_error", "breakage_energy_error",
                      "deformation_error"},
                     {}};
        f.add_row({floor->elastic_curve, floor->curve, floor->max_force, floor->breakage_energy, floor->deformation});
        r.tables.push_back(std::move(f));
    }
    return r;
}

// Index of the fastest setting (by particle-steps, which do not depend on the machine's load) whose elastic_curve
// error is below `bound` and whose max_force and breakage_energy errors are each below `bound` or below the same
// error of `floor` (the errors of a run that differs from the reference by round-off only: no setting can be told
// apart more finely); the reference always qualifies. A floor that is not finite (one of the two twins did not
// break) says nothing about the breakage measures, and the bound alone applies to them.
[[nodiscard]] inline std::size_t recommended_setting(const std::vector<compression_outcome>& outcomes,
                                                     std::size_t reference = 0, double bound = 0.01,
                                                     const compression_errors& floor = {}) {
    const auto allowed = [bound](double floor_error) {
        return std::isfinite(floor_error) ? std::max(bound, floor_error) : bound;
    };
    std::size_t best = reference;
    for (std::size_t k = 0; k < outcomes.size(); ++k) {
        const compression_errors e = compression_error(outcomes[k], outcomes[reference]);
        const bool good = e.elastic_curve <= bound && e.max_force <= allowed(floor.max_force) &&
                          e.breakage_energy <= allowed(floor.breakage_energy);
        if (good && outcomes[k].steps * outcomes[k].particles < outcomes[best].steps * outcomes[best].particles)
            best = k;
    }
    return best;
}

}  // namespace agglo::verification

// Everything that defines a study's results: the number of agglomerates, the master seed, the microstructure model
// (paper Table 2), the compression (Tables 1 and 3, section 2.2) and the contact law; and their manifest, the text
// that every output folder and checkpoint carries so that a resume or a merge cannot mix two different studies.
// apply_quick() is the preset that finishes a few agglomerates in minutes on a small machine, apply_fast() the one
// that runs the paper's whole study, with a faster wall, in 15 minutes on two cores (docs/benchmarks.md, "The study at
// the defaults of issue 15", where it was measured); both leave the options a user named as they are.
// Cost: O(1).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/experiments/uniaxial_compression.hpp"
#include "agglo/io/json.hpp"
#include "agglo/microstructure/stochastic_agglomerate.hpp"

namespace agglo::study {

// Files of one study met where another study's are expected (another manifest, a foreign checkpoint).
class study_mismatch : public error {
public:
    using error::error;
};

// The rolling resistance of the contact law (contact/presets.hpp), as agglo-compress --rolling names it.
using agglo::rolling_model;

struct study_settings {
    std::uint64_t count = 300;               // agglomerates, as in the paper (section 2.1.4), >= 1
    std::uint64_t master_seed = 1;           // every agglomerate's seeds derive from it (study_plan.hpp)
    agglomerate_params microstructure{};     // its mixing_ratio is replaced by each agglomerate's a_i
    compression_params compression{};
    rolling_model rolling = rolling_model::constant;

    void validate() const {
        if (count < 1) throw invalid_parameter("count", static_cast<double>(count), "[1, inf)");
        // At a = 0, all small particles, the agglomerate is the largest of any a_i: its size bound holds for all.
        agglomerate_params p = microstructure;
        p.mixing_ratio = 0.0;
        p.validate();
        compression.validate();
    }
};

// The settings as a JSON object, every value exact (17 digits; 64-bit integers as decimal strings, since JSON
// numbers are read back as doubles). Equal manifests mean equal results.
[[nodiscard]] inline std::string settings_manifest(const study_settings& s) {
    const auto& m = s.microstructure;
    const auto& c = s.compression;
    io::json_object j;
    j.add("format", "agglo-study 1")
        .add("count", fmt::format("{}", s.count))
        .add("master_seed", fmt::format("{}", s.master_seed))
        .add("agglomerate_radius_m", m.agglomerate_radius)
        .add("large_radius_m", m.large_radius)
        .add("small_radius_m", m.small_radius)
        .add("packing_density", m.packing_density)
        .add("binder_ratio", m.binder_ratio)
        .add("bond_radius_factor", m.bond_radius_factor)
        .add("overlap_tolerance", m.packing.overlap_tolerance)
        .add("max_iterations", fmt::format("{}", m.packing.max_iterations))
        .add("packing_scheme", name_of(m.packing.scheme))
        .add("contraction_rate", m.packing.contraction_rate)
        .add("initial_nominal_density", m.packing.initial_nominal_density)
        .add("relaxation", relaxation_of(m.packing))
        .add("packing_skin", m.packing.skin)
        .add("particle_youngs_modulus_Pa", c.particle.youngs_modulus)
        .add("particle_poisson_ratio", c.particle.poisson_ratio)
        .add("particle_density_kg_m3", c.particle.density)
        .add("wall_youngs_modulus_Pa", c.wall.youngs_modulus)
        .add("wall_poisson_ratio", c.wall.poisson_ratio)
        .add("wall_density_kg_m3", c.wall.density)
        .add("particle_friction", c.particle_particle.friction)
        .add("particle_rolling_friction", c.particle_particle.rolling_friction)
        .add("particle_restitution", c.particle_particle.restitution)
        .add("wall_friction", c.particle_wall.friction)
        .add("wall_rolling_friction", c.particle_wall.rolling_friction)
        .add("wall_restitution", c.particle_wall.restitution)
        .add("binder_youngs_modulus_Pa", c.binder.youngs_modulus)
        .add("binder_poisson_ratio", c.binder.poisson_ratio)
        .add("tensile_strength_Pa", c.binder.tensile_strength)
        .add("shear_strength_Pa", c.binder.shear_strength)
        .add("bond_damping_time_s", c.binder.damping_time)
        .add("wall_speed_m_per_s", c.wall_speed)
        .add("max_deformation", c.max_deformation)
        .add("dt_fraction", c.dt_fraction)
        .add("time_step_rule", name_of(c.time_step))
        .add("output_interval_s", c.output_interval)
        .add("stop_after_break", c.stop_after_break)
        .add("stop_margin", c.stop_margin)
        .add("skin_fraction", c.skin_fraction)
        .add("thick_bond_radius_m", c.thick_bond_radius)
        .add("largest_fraction", c.criterion.largest_fraction)
        .add("debris_particles", fmt::format("{}", c.criterion.min_fragment_particles))
        .add("breakage_volume", name_of(c.criterion.basis))
        .add("local_damping", c.local_damping)
        .add("rolling_chatter_step", c.rolling_chatter_step)
        .add("rolling_chatter", c.rolling_chatter)
        .add("bond_failure", name_of(c.binder.failure))
        .add("compressive_break", c.binder.compressive_break)
        .add("bonded_contacts", c.bonded_contacts == bonded_contact_model::parallel ? "parallel" : "excluded")
        .add("rolling", std::string(rolling_model_name(s.rolling)));
    // Only where used, so that the manifests of studies made before the option existed stay the same.
    if (c.collapse_wall_speed > 0.0)
        j.add("collapse_wall_speed_m_per_s", c.collapse_wall_speed).add("collapse_force_fraction", c.collapse_force_fraction);
    return j.str() + "\n";
}

// What a preset (--quick, --fast) changes, and to what, so that the program can say so. `given` is true where the
// user named the option: the preset then leaves the setting as it is and reports the value it would have chosen.
struct preset_change {
    std::string option, value, reason;
    bool given = false;
};

// Which options the user named; a preset changes only the others.
using option_given = std::function<bool(std::string_view option)>;

namespace detail {

// Sets `setting` to `value` unless the user named `option`, and records the change either way.
template <class T>
void preset_one(std::vector<preset_change>& changes, const option_given& given, std::string option, T& setting,
                T value, std::string shown, std::string reason) {
    const bool named = given && given(option);
    if (!named) setting = value;
    changes.push_back({std::move(option), std::move(shown), std::move(reason), named});
}

}  // namespace detail

// The force samples per metre of wall travel of the paper's 0.4 ms at 0.02 m/s, at another wall speed (m/s).
[[nodiscard]] inline double paper_output_interval(double wall_speed) {
    const compression_params paper;
    return paper.output_interval * paper.wall_speed / wall_speed;
}

namespace detail {

// Both presets: the paper's force samples per mm at the final wall speed, and the run stopped after its breakage.
inline void preset_sampling_and_stop(std::vector<preset_change>& c, const option_given& given,
                                     compression_params& comp) {
    const double interval = paper_output_interval(comp.wall_speed);
    preset_one(c, given, "--output-interval", comp.output_interval, interval, fmt::format("{:.3g}", interval),
               "the paper's force samples per mm of displacement at this wall speed");
    preset_one(c, given, "--stop-after-break", comp.stop_after_break, true, "on",
               "stop --stop-margin after the primary breakage instead of at 35 %");
}

}  // namespace detail

// A study that finishes in minutes on two cores: few and smaller agglomerates (r = 3 mm: about 950 particles at
// a = 0 instead of 2300), a wall 25 times faster, a time step of 0.2 Rayleigh times, and the run stopped shortly
// after the primary breakage. The paper's materials, bonds and breakage criterion are kept. (At r = 2 mm and
// 0.3 Rayleigh times it takes 15 s, but only 3 of 8 agglomerates break by 35 % and the energy balance is off by
// up to 30 %.) Applied to settings that already hold the user's options; the sampling follows the final wall speed.
inline constexpr double quick_wall_speed = 0.5;  // m/s

[[nodiscard]] inline std::vector<preset_change> apply_quick(study_settings& s, const option_given& given = {}) {
    std::vector<preset_change> c;
    auto& comp = s.compression;
    detail::preset_one(c, given, "--count", s.count, std::uint64_t{8}, "8", "a few agglomerates");
    detail::preset_one(c, given, "--agglomerate-radius", s.microstructure.agglomerate_radius, 3e-3, "0.003",
                       "about 2.4x fewer particles than the paper's 4 mm");
    detail::preset_one(c, given, "--wall-speed", comp.wall_speed, quick_wall_speed, fmt::format("{}", quick_wall_speed),
                       fmt::format("{0:.3g}x the paper's 0.02 m/s: {0:.3g}x fewer steps",
                                   quick_wall_speed / compression_params{}.wall_speed));
    detail::preset_one(c, given, "--dt-fraction", comp.dt_fraction, 0.2, "0.2", "2x the paper's 0.1 Rayleigh times");
    detail::preset_sampling_and_stop(c, given, comp);
    return c;
}

// The paper's study, agglomerates, materials and contact law at 150 times fewer steps: the wall 50 times faster, the
// step 3 times longer, each run stopped shortly after its primary breakage, and MUSEN's rolling torque applied as
// the mean it has at the paper's settings. Why the last: integrated explicitly, the constant rolling torque chatters
// into a viscous torque I w / dt (tests/unit/rolling_chatter.cpp). A wall 50 times faster spins the particles 50
// times faster, so at the same step the law would resist 50 times more (the earlier --fast, the wall alone: maximum
// forces 10 to 12 % high, breakage energies 14 %); switched off, breakage came early (energies 10 % low). Capped at
// I w / (50 x 0.1 T_R), each particle feels what it felt at the paper's settings (forces/rolling_chatter_mean.hpp),
// and the curve hardly depends on the step. docs/benchmarks.md compares the preset with the paper's settings
// agglomerate by agglomerate; docs/accuracy.md, "The rolling torque's chatter", has the single-agglomerate curves.
inline constexpr double fast_wall_speed = 1.0;   // m/s
inline constexpr double fast_dt_fraction = 0.3;  // of the smallest Rayleigh time

// The chatter step (in Rayleigh times) that gives a run at wall_speed (m/s) the rolling resistance of the paper's
// settings: the paper's step times the speed-up over the paper's wall.
[[nodiscard]] inline double paper_rolling_chatter_step(double wall_speed) {
    const compression_params paper;
    return paper.dt_fraction * wall_speed / paper.wall_speed;
}

// Applied to settings that already hold the user's options (s.rolling included). What derives from the wall speed,
// the chatter step and the sampling, follows the final one, so that --fast --wall-speed V is the same preset at V.
[[nodiscard]] inline std::vector<preset_change> apply_fast(study_settings& s, const option_given& given = {}) {
    std::vector<preset_change> c;
    auto& comp = s.compression;
    const compression_params paper;
    detail::preset_one(c, given, "--wall-speed", comp.wall_speed, fast_wall_speed, fmt::format("{}", fast_wall_speed),
                       fmt::format("{0:.3g}x the paper's 0.02 m/s: {0:.3g}x fewer steps",
                                   fast_wall_speed / paper.wall_speed));
    // The cap belongs to the constant rolling torque; another --rolling, or the chattering law, has none to scale.
    const bool capped = s.rolling == rolling_model::constant && !comp.rolling_chatter;
    const double chatter = capped ? paper_rolling_chatter_step(comp.wall_speed) : 0.0;
    detail::preset_one(c, given, "--rolling-chatter-step", comp.rolling_chatter_step, chatter,
                       fmt::format("{:.3g}", chatter),
                       capped                        ? "the rolling torque capped as at the paper's step and wall speed "
                                                       "(I w / dt), which the faster wall would otherwise multiply"
                       : comp.rolling_chatter        ? "none: --rolling-chatter asks for the torque uncapped"
                                                     : "none: the cap is the constant rolling torque's, not this --rolling's");
    // The step stays within the final cap's time, which a wall below 0.06 m/s brings under 0.3 (compression_params).
    const double cap = comp.rolling_chatter_step;
    const double step = cap > 0.0 ? std::min(fast_dt_fraction, cap) : fast_dt_fraction;
    detail::preset_one(c, given, "--dt-fraction", comp.dt_fraction, step, fmt::format("{:.3g}", step),
                       fmt::format("{0:.3g}x the paper's step: {0:.3g}x fewer steps{1}", step / paper.dt_fraction,
                                   step < fast_dt_fraction ? " (no longer than the rolling cap's time)" : ""));
    detail::preset_sampling_and_stop(c, given, comp);
    return c;
}

// The paper's study at about 24 times fewer steps, measured against the paper's settings on the same agglomerates:
// the wall 10 times faster (0.2 m/s) up to the force's collapse and 2.5 times faster (0.05 m/s) after it, the step
// 3 times longer (0.3 T_R), the rolling cap at the step as at the paper's settings, each run stopped shortly after
// its primary breakage. Why these: up to the collapse the load path hardly depends on the wall (force at 10 to 20 %
// deformation within 0.5 % at 0.2 m/s), but the pieces of a collapsed agglomerate part within a time of their own,
// so at 0.2 m/s throughout the breakage came 5 to 6 % later (41 pairs, sign test p = 0.002); slowed at the
// collapse, it comes a median 1.3 to 1.7 % later (p = 0.21) for 1.22 times the particle-steps, and slowed to the
// paper's 0.02 m/s, 0.1 to 0.6 % (p = 0.76) for 1.86 times. The step hardly matters at 0.2 m/s (0.3 against
// 0.1 T_R: a median +0.5 % on 23 pairs), nor does the cap's scaling help (at 0.2 m/s a cap scaled with the wall
// broke 4.5 % later, the cap at the step 2 %). docs/benchmarks.md, "A wall that slows at the collapse", has the
// figures.
inline constexpr double faithful_wall_speed = 0.2;            // m/s
inline constexpr double faithful_collapse_wall_speed = 0.05;  // m/s
inline constexpr double faithful_dt_fraction = 0.3;           // of the smallest Rayleigh time
// Of the initial height past the breakage: enough curve for the collapse's averaging window (0.5 %, agglo-study
// --compare), where the default 2 % would spend 40 % of a run's steps at the slow wall after the breakage.
inline constexpr double faithful_stop_margin = 0.005;

[[nodiscard]] inline std::vector<preset_change> apply_faithful(study_settings& s, const option_given& given = {}) {
    std::vector<preset_change> c;
    auto& comp = s.compression;
    const compression_params paper;
    detail::preset_one(c, given, "--wall-speed", comp.wall_speed, faithful_wall_speed,
                       fmt::format("{}", faithful_wall_speed),
                       fmt::format("{0:.3g}x the paper's 0.02 m/s up to the force's collapse: {0:.3g}x fewer steps",
                                   faithful_wall_speed / paper.wall_speed));
    detail::preset_one(c, given, "--collapse-wall-speed", comp.collapse_wall_speed, faithful_collapse_wall_speed,
                       fmt::format("{}", faithful_collapse_wall_speed),
                       fmt::format("{:.3g}x the paper's wall after the collapse, so that the pieces part about where "
                                   "they part at the paper's wall",
                                   faithful_collapse_wall_speed / paper.wall_speed));
    detail::preset_one(c, given, "--dt-fraction", comp.dt_fraction, faithful_dt_fraction,
                       fmt::format("{:.3g}", faithful_dt_fraction),
                       fmt::format("{0:.3g}x the paper's step: {0:.3g}x fewer steps",
                                   faithful_dt_fraction / paper.dt_fraction));
    detail::preset_one(c, given, "--rolling-chatter-step", comp.rolling_chatter_step, 0.0, "0",
                       "the rolling cap at the step, as at the paper's settings");
    detail::preset_sampling_and_stop(c, given, comp);
    detail::preset_one(c, given, "--stop-margin", comp.stop_margin, faithful_stop_margin,
                       fmt::format("{}", faithful_stop_margin),
                       "past the breakage, enough curve to date the collapse, no slow steps beyond");
    return c;
}

}  // namespace agglo::study

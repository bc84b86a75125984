// What agglo-compress writes for one compression (force_displacement.csv, breaks.csv, breakage.json and the
// force-displacement PNG), shared with agglo-verify, whose compression sweep keeps each setting's run in this form
// and reads it back (read_compression_outcome) to continue an interrupted sweep.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <agglo/io/atomic_file.hpp>
#include <agglo/io/csv.hpp>
#include <agglo/io/json.hpp>
#include <agglo/io/plot.hpp>
#include <agglo/app/model_io/result_fields.hpp>
#include <agglo/app/verification/compression_work_precision.hpp>

namespace agglo::cli {

// Facts about the run that the compression object does not know.
struct compression_run_info {
    std::string contact_law;
    std::string bonded_contacts;
    double mixing_ratio = std::nan("");  // NaN: read from files
    std::uint64_t seed = 0;
};

inline std::string criterion_name(bond_break_criterion c) {
    return c == bond_break_criterion::tensile ? "tensile" : "shear";
}

template <class Run>
void write_compression_results(const Run& run, const std::filesystem::path& dir, double runtime_s,
                               const compression_run_info& info) {
    const auto& samples = run.samples();
    io::csv_writer fd({"time_s", "displacement_m", "force_N", "force_lower_N", "wall_work_J", "kinetic_energy_J",
                       "broken_bonds"});
    for (const auto& s : samples)
        fd.row(s.time, s.displacement, s.force, s.force_lower, s.wall_work, s.kinetic_energy, s.broken_bonds);
    fd.save(dir / "force_displacement.csv");

    io::csv_writer br({"time_s", "bond", "i", "j", "criterion"});
    for (const auto& b : run.breaks()) br.row(b.time, b.bond, b.i, b.j, criterion_name(b.criterion));
    br.save(dir / "breaks.csv");

    const auto& b = run.breakage();
    io::json_object j;
    io::visit_breakage_fields(run, [&](std::string_view name, auto value) { j.add(name, value); });
    j.add("n_particles", static_cast<std::uint64_t>(run.state().size()))
        .add("n_bonds", static_cast<std::uint64_t>(run.initial_bonds()))
        .add("stopped_by", run.params().stop_after_break && b.detected ? "stop_after_break" : "max_deformation")
        .add("runtime_s", runtime_s)
        .add("particle_steps_per_s",
             static_cast<double>(run.state().size()) * static_cast<double>(run.steps()) / runtime_s)
        .add("contact_activation_energy_J", run.contact_activation_energy())
        .add("contact_law", info.contact_law)
        .add("bonded_contacts", info.bonded_contacts)
        .add("wall_speed_m_per_s", run.params().wall_speed)
        .add("collapse_wall_speed_m_per_s", run.params().collapse_wall_speed)
        .add("collapse_displacement_m", run.collapse_seen() ? run.collapse_displacement() : std::nan(""))
        .add("dt_fraction", run.params().dt_fraction)
        .add("time_step_rule", name_of(run.params().time_step))
        .add("mean_dt_s", run.steps() > 0 ? run.time() / static_cast<double>(run.steps()) : run.dt())
        .add("rayleigh_time_s", run.rayleigh_time())
        .add("breakage_volume", name_of(run.params().criterion.basis))
        .add("local_damping", run.params().local_damping)
        .add("rolling_chatter_step", run.params().rolling_chatter_step)
        .add("rolling_chatter", run.params().rolling_chatter)
        .add("bond_failure", agglo::name_of(run.params().binder.failure))
        .add("compressive_break", run.params().binder.compressive_break)
        .add("particle_density_kg_per_m3", run.params().particle.density)
        .add("mixing_ratio", info.mixing_ratio)
        .add("seed", info.seed);
    io::write_file_atomically(dir / "breakage.json", j.str() + "\n");

    std::vector<double> u, f;
    for (const auto& s : samples) {
        u.push_back(1e3 * s.displacement);
        f.push_back(s.force);
    }
    io::figure fig;
    auto& p = fig.at(0, 0);
    p.title("Uniaxial compression").x_label("displacement / mm").y_label("force / N");
    p.line(u, f, "upper wall");
    if (b.detected) p.annotate(1e3 * b.displacement, b.force_at_break, "primary breakage");
    fig.save(dir / "force_displacement.png");
}

// A compression written by write_compression_results: its outcome, and breakage.json's fields (to tell which run
// it was).
struct stored_compression {
    verification::compression_outcome outcome;
    std::map<std::string, io::json_value> fields;
};

// What `dir` holds, or nothing when it lacks a complete run (breakage.json is written after the curve, so its
// presence means both are there).
[[nodiscard]] inline std::optional<stored_compression> read_compression_outcome(const std::filesystem::path& dir) {
    if (!std::filesystem::exists(dir / "breakage.json")) return std::nullopt;
    stored_compression stored{{}, io::parse_flat_json(io::read_file(dir / "breakage.json"), (dir / "breakage.json").string())};
    const auto number = [&](const char* key) {
        const auto it = stored.fields.find(key);
        if (it == stored.fields.end()) throw error((dir / "breakage.json").string() + ": no field '" + key + "'");
        if (const double* d = std::get_if<double>(&it->second)) return *d;
        if (const bool* b = std::get_if<bool>(&it->second)) return *b ? 1.0 : 0.0;
        return std::nan("");  // null
    };
    const io::csv_table curve = io::csv_table::load(dir / "force_displacement.csv");
    verification::compression_outcome& c = stored.outcome;
    c.displacement = curve.column("displacement_m");
    c.force = curve.column("force_N");
    const std::vector<double> broken = curve.column("broken_bonds");
    for (std::size_t k = 0; k < broken.size(); ++k)
        if (broken[k] > 0.0) {
            c.first_break_displacement = c.displacement[k];
            break;
        }
    c.detected = number("breakage_detected") != 0.0;
    if (c.detected) {
        c.breakage_displacement = number("breakage_displacement_m");
        c.max_force = number("max_force_before_break_N");
        c.breakage_energy = number("breakage_energy_J_per_kg") * number("agglomerate_mass_kg");
    }
    c.initial_height = number("initial_height_m");
    c.steps = number("steps");
    c.particles = number("n_particles");
    c.runtime_s = number("runtime_s");
    return stored;
}

}  // namespace agglo::cli

// The result of one agglomerate of a study, its columns and its file: the microstructure statistics under the names
// of agglo-generate's summary.json (paper section 2.1.4), every breakage measure under the names of agglo-compress's
// breakage.json (sections 2.3 and 3), and the runtimes. One small JSON file per finished agglomerate, written
// atomically, is what makes a study resumable and its shards mergeable; the force-displacement curve (Figure 7) goes
// into a CSV file beside it, written first, so that a record on disk always has its curve.
// Cost: O(columns) per record, O(samples) per curve.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/io/atomic_file.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/io/json.hpp"

namespace agglo::study {

// The measured columns, in results.csv order (after index, seed, mixing_ratio and failed).
inline const std::vector<std::string>& record_columns() {
    static const std::vector<std::string> names = {
        // microstructure (summary.json)
        "n_particles", "n_large", "n_small", "packing_density", "max_overlap_rel", "mean_overlap_rel",
        "fba_iterations", "fba_converged", "n_bonds", "n_spanning_tree_bonds", "coordination_mean", "coordination_sd",
        "particle_radius_mean_m", "particle_radius_sd_m", "bond_radius_mean_m", "bond_radius_sd_m", "threshold_l",
        "bond_volume_ratio", "bond_volume_target_reached", "connected",
        // breakage (breakage.json)
        "breakage_detected", "breakage_time_s", "breakage_displacement_m", "max_force_before_break_N",
        "breakage_energy_J_per_kg", "deformation_at_break", "damage_ratio", "damage_ratio_volume",
        "thin_broken_bond_volume_fraction", "thick_broken_bond_volume_fraction", "largest_fragment_volume_fraction",
        "second_fragment_volume_fraction", "rest_volume_fraction", "n_fragments_at_break", "n_broken_bonds_end",
        "steps", "dt_s", "simulated_time_s", "final_deformation", "initial_height_m", "agglomerate_mass_kg",
        "energy_balance_error", "wall_work_J",
        // wall time, s: the only columns that differ between two runs of the same study
        "generation_runtime_s", "compression_runtime_s", "runtime_s"};
    return names;
}

[[nodiscard]] inline bool is_timing_column(std::string_view name) {
    return name == "generation_runtime_s" || name == "compression_runtime_s" || name == "runtime_s";
}

[[nodiscard]] inline std::size_t column_index(std::string_view name) {
    const auto& names = record_columns();
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return k;
    throw error(fmt::format("agglo-study: no result column '{}'", name));
}

struct study_record {
    std::uint64_t index = 0;
    std::uint64_t seed = 0;
    double mixing_ratio = 0.0;
    std::string error;  // empty when the agglomerate was generated and compressed; else why not
    std::vector<double> values = std::vector<double>(record_columns().size(), std::numeric_limits<double>::quiet_NaN());

    [[nodiscard]] bool failed() const noexcept { return !error.empty(); }
    [[nodiscard]] double operator[](std::string_view name) const { return values[column_index(name)]; }
    study_record& set(std::string_view name, double value) {
        values[column_index(name)] = value;
        return *this;
    }
};

// The force on the upper wall against its displacement, as recorded every output interval.
struct study_curve {
    std::uint64_t index = 0;
    double mixing_ratio = 0.0;
    std::vector<double> displacement_m, force_N;
};

// The curve of agglomerate `index`, if it can be found.
using curve_source = std::function<std::optional<study_curve>(std::uint64_t index, double mixing_ratio)>;

// ---------------------------------------------------------------------------------------------------------------
// Files: DIR/agglomerates/agglomerate_NNNNNN.{json,curve.csv,checkpoint}

[[nodiscard]] inline std::filesystem::path agglomerate_path(const std::filesystem::path& dir, std::uint64_t index,
                                                            std::string_view extension) {
    return dir / "agglomerates" / fmt::format("agglomerate_{:06d}.{}", index, extension);
}

[[nodiscard]] inline std::string record_json(const study_record& r) {
    io::json_object j;
    j.add("index", r.index).add("seed", fmt::format("{}", r.seed)).add("mixing_ratio", r.mixing_ratio).add("error", r.error);
    for (std::size_t k = 0; k < r.values.size(); ++k) j.add(record_columns()[k], r.values[k]);
    return j.str() + "\n";
}

[[nodiscard]] inline study_record parse_record(std::string_view text, const std::string& source) {
    const auto fields = io::parse_flat_json(text, source);
    const auto get = [&](const std::string& key) -> const io::json_value& {
        const auto it = fields.find(key);
        if (it == fields.end()) throw error(fmt::format("{}: no '{}' (written by another version?)", source, key));
        return it->second;
    };
    const auto number = [&](const std::string& key) {
        const io::json_value& v = get(key);
        if (const double* d = std::get_if<double>(&v)) return *d;
        if (const bool* b = std::get_if<bool>(&v)) return *b ? 1.0 : 0.0;
        if (std::holds_alternative<std::monostate>(v)) return std::numeric_limits<double>::quiet_NaN();
        throw error(fmt::format("{}: '{}' is not a number", source, key));
    };
    const auto text_of = [&](const std::string& key) {
        const std::string* s = std::get_if<std::string>(&get(key));
        if (s == nullptr) throw error(fmt::format("{}: '{}' is not a string", source, key));
        return *s;
    };
    study_record r;
    const double index = number("index");
    // Exact integers only: 2^53 bounds the integers a double holds, and the conversion of anything else is undefined.
    if (!(index >= 0.0 && index <= 9007199254740992.0 && index == std::floor(index)))
        throw error(fmt::format("{}: 'index' = {} is not an agglomerate index (an integer in [0, 2^53])", source, index));
    r.index = static_cast<std::uint64_t>(index);
    const std::string seed = text_of("seed");
    const auto [end, ec] = std::from_chars(seed.data(), seed.data() + seed.size(), r.seed);
    if (ec != std::errc() || end != seed.data() + seed.size()) throw error(source + ": 'seed' is not an integer");
    r.mixing_ratio = number("mixing_ratio");
    r.error = text_of("error");
    for (std::size_t k = 0; k < r.values.size(); ++k) r.values[k] = number(record_columns()[k]);
    return r;
}

inline void save_curve(const std::filesystem::path& path, const study_curve& c) {
    io::csv_writer w({"displacement_m", "force_N"});
    for (std::size_t k = 0; k < c.displacement_m.size(); ++k) w.row(c.displacement_m[k], c.force_N[k]);
    w.save(path);
}

[[nodiscard]] inline study_curve load_curve(const std::filesystem::path& path, std::uint64_t index, double mixing_ratio) {
    const io::csv_table t = io::csv_table::load(path);
    return {index, mixing_ratio, t.column("displacement_m"), t.column("force_N")};
}

// The curve of agglomerate `index` in dir, if it has one.
[[nodiscard]] inline std::optional<study_curve> load_curve_if_any(const std::filesystem::path& dir, std::uint64_t index,
                                                                  double mixing_ratio) {
    const auto path = agglomerate_path(dir, index, "curve.csv");
    if (!std::filesystem::exists(path)) return std::nullopt;
    return load_curve(path, index, mixing_ratio);
}

// The finished record of agglomerate `index` in dir, if there is one.
[[nodiscard]] inline std::optional<study_record> load_record(const std::filesystem::path& dir, std::uint64_t index) {
    const auto path = agglomerate_path(dir, index, "json");
    if (!std::filesystem::exists(path)) return std::nullopt;
    return parse_record(io::read_file(path), path.string());
}

// The curve first, then the record: a record on disk means a finished agglomerate with its curve.
inline void save_result(const std::filesystem::path& dir, const study_record& r, const study_curve& c) {
    save_curve(agglomerate_path(dir, r.index, "curve.csv"), c);
    io::write_file_atomically(agglomerate_path(dir, r.index, "json"), record_json(r));
}

}  // namespace agglo::study

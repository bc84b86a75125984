// agglo-compress: uniaxial compression of one bonded agglomerate between two steel walls (paper section 2.2), its
// primary breakage from the microstructure (section 2.3) and the measures of section 3.
#include <agglo/core/progress.hpp>
#include <agglo/experiments/uniaxial_compression.hpp>
#include <agglo/io/binary_archive.hpp>
#include <agglo/io/checksum.hpp>
#include <agglo/io/json.hpp>
#include <agglo/io/plot.hpp>
#include <agglo/io/vtk.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/model_io/agglomerate_files.hpp>
#include <agglo/app/model_io/result_fields.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "common/cli.hpp"
#include "common/memory_estimate.hpp"
#include "common/compression_options.hpp"
#include "common/compression_outputs.hpp"

namespace fs = std::filesystem;

namespace {

struct options {
    double mixing_ratio = 0.5;
    std::uint64_t seed = 1;
    fs::path in, out = "agglo-compress-out";
    agglo::cli::compression_choices choice;
    double snapshot_interval = 4e-3;  // s; 0 writes none
    double checkpoint_interval = 60;  // s of wall time between checkpoints; 0 writes none
    bool quiet = false;
    std::string threads = "1";  // a count, or "auto" (thread_count)
    std::string fingerprint;  // the parsed options that define the run (cli::parser::parsed_values), so that a
                              // resume cannot mix two runs
};

// Particles a slab should hold at least under --threads auto: the default agglomerate's two slabs hold 623 each
// (1.45 times one thread's speed on two cores); thinner slabs, whose ghosts are a larger share, were not measured.
constexpr std::size_t particles_per_auto_thread = 600;

// --threads: a count in [1, 1024], or "auto": the processor's threads, at most one per particles_per_auto_thread
// particles, at least one.
unsigned thread_count(const std::string& text, std::size_t particles) {
    if (text == "auto") {
        const std::size_t processors = std::max(1u, std::thread::hardware_concurrency());
        return static_cast<unsigned>(
            std::clamp<std::size_t>(std::min(processors, particles / particles_per_auto_thread), 1, 1024));
    }
    double count = 0.0;
    const auto [end, failure] = std::from_chars(text.data(), text.data() + text.size(), count);
    if (failure != std::errc() || end != text.data() + text.size() || count != std::floor(count))
        throw agglo::invalid_parameter("--threads", "'" + text + "' is neither auto nor a whole number in [1, 1024]");
    agglo::require_closed("--threads", count, 1.0, 1024.0);
    return static_cast<unsigned>(count);
}

// The options whose values differ between the fingerprints of two runs, as "--name A there, B here".
std::string fingerprint_difference(const std::string& there, const std::string& here) {
    const auto lines = [](const std::string& text) {
        std::vector<std::pair<std::string, std::string>> out;
        for (std::size_t k = 0; k < text.size();) {
            const std::size_t end = std::min(text.find('\n', k), text.size());
            const std::string line = text.substr(k, end - k);
            const std::size_t space = std::min(line.find(' '), line.size());
            out.emplace_back(line.substr(0, space), space < line.size() ? line.substr(space + 1) : "");
            k = end + 1;
        }
        return out;
    };
    const auto a = lines(there), b = lines(here);
    std::vector<std::string> differences;
    for (std::size_t k = 0; k < b.size(); ++k) {
        // Another version of the program writes other options, or in another order.
        if (a.size() != b.size() || a[k].first != b[k].first) return "written by another version of agglo-compress";
        if (a[k].second != b[k].second)
            differences.push_back(fmt::format("{} {} there, {} here", b[k].first, a[k].second, b[k].second));
    }
    return fmt::format("{}", fmt::join(differences, "; "));
}


template <class Run>
void save_snapshot(const Run& run, const fs::path& dir, std::size_t index,
                   std::vector<std::pair<std::string, double>>& series) {
    const auto& state = run.state();
    std::vector<agglo::vec3> points(state.positions().begin(), state.positions().end());
    agglo::io::vtk_polydata poly(std::move(points));
    poly.add_point_data("radius", std::vector<double>(state.radii().begin(), state.radii().end()));
    const agglo::fragment_set fragments = run.current_fragments();
    std::vector<double> label(fragments.label.begin(), fragments.label.end());
    std::vector<double> debris(state.size());
    for (std::size_t i = 0; i < state.size(); ++i)
        debris[i] = fragments.particle_count[fragments.label[i]] < run.params().criterion.min_fragment_particles;
    poly.add_point_data("fragment", std::move(label));
    poly.add_point_data("debris", std::move(debris));
    const auto& bonds = run.bonds();
    std::vector<double> bond_radius;
    for (std::size_t k = 0; k < bonds.size(); ++k) {
        poly.add_line(bonds.first(k), bonds.second(k));
        bond_radius.push_back(bonds.radius(k));
    }
    poly.add_line_data("bond_radius", std::move(bond_radius));
    const std::string name = fmt::format("snapshot_{:05d}.vtk", index);
    poly.save(dir / name, fmt::format("agglo compression t = {:.6e} s", run.time()));
    series.emplace_back(name, run.time());
    agglo::io::save_vtk_series(dir / "snapshots.vtk.series", series);
}

agglo::cli::compression_run_info run_info(const options& o, const agglo::compression_params& c) {
    const agglo::rolling_model rolling = o.choice.rolling;
    return {rolling == agglo::rolling_model::constant         ? "hertz-mindlin, constant rolling torque (MUSEN)"
            : rolling == agglo::rolling_model::spring_dashpot ? "hertz-mindlin, spring-dashpot rolling (Ai et al. type C)"
                                                              : "hertz-mindlin, no rolling resistance",
            agglo::name_of(c.bonded_contacts), o.in.empty() ? o.mixing_ratio : std::nan(""), o.seed};
}

template <class Law>
int compress(const agglo::sphere_packing& spheres, const agglo::bond_set& bonds, const agglo::compression_params& params,
             const options& o) {
    const auto start = std::chrono::steady_clock::now();
    agglo::uniaxial_compression<Law> run(spheres, bonds, params);
    fs::create_directories(o.out);
    std::vector<std::pair<std::string, double>> series;
    std::size_t snapshots = 0;
    double next_snapshot = 0.0, earlier_runtime = 0.0;
    const fs::path checkpoint_path = o.out / "checkpoint.bin";
    auto save_checkpoint = [&] {
        agglo::io::binary_writer a;
        std::vector<double> times;
        for (const auto& entry : series) times.push_back(entry.second);
        const double runtime = earlier_runtime + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        a(std::vector<char>(o.fingerprint.begin(), o.fingerprint.end()), snapshots, next_snapshot, times, runtime);
        const std::string state = run.checkpoint();
        a(std::vector<char>(state.begin(), state.end()));
        agglo::io::write_file_atomically(checkpoint_path, agglo::io::seal(a.bytes()));
    };
    // A folder with a checkpoint is resumed, as agglo-study resumes its folder: starting over would overwrite the
    // snapshots and results of the earlier run without a word. A checkpoint of other options is refused.
    if (fs::exists(checkpoint_path)) {
        const std::string fresh =
            fmt::format("start afresh in another --out folder, or delete {}", checkpoint_path.string());
        std::vector<char> fingerprint, state;
        std::vector<double> times;
        try {
            const std::string bytes = agglo::io::read_file(checkpoint_path);
            agglo::io::binary_reader a(agglo::io::unseal(bytes, "it"));
            a(fingerprint, snapshots, next_snapshot, times, earlier_runtime, state);
        } catch (const std::exception& e) {
            throw agglo::error(fmt::format("{} cannot be read ({}): {}", checkpoint_path.string(), e.what(), fresh));
        }
        const std::string earlier(fingerprint.begin(), fingerprint.end());
        if (earlier != o.fingerprint)
            throw agglo::error(fmt::format("{} holds a run with other options ({}): give the same options to resume "
                                           "it, or {}", checkpoint_path.string(),
                                           fingerprint_difference(earlier, o.fingerprint), fresh));
        run.restore(std::string_view(state.data(), state.size()));
        for (std::size_t k = 0; k < times.size(); ++k) series.emplace_back(fmt::format("snapshot_{:05d}.vtk", k), times[k]);
        if (!o.quiet)
            fmt::print("resumed from {} at t = {:.6e} s ({} steps done; another --out, or deleting the checkpoint, "
                       "starts afresh)\n", checkpoint_path.string(), run.time(), run.steps());
    }
    const double fraction_at_start = run.progress_fraction();
    auto last_checkpoint = std::chrono::steady_clock::now();
    auto snapshot_if_due = [&] {
        if (o.snapshot_interval > 0 && run.time() + 0.5 * run.dt() >= next_snapshot) {
            save_snapshot(run, o.out, snapshots++, series);
            next_snapshot += o.snapshot_interval;
        }
    };
    snapshot_if_due();
    const bool tty = ::isatty(2);
    auto last_print = start;
    if (!o.quiet)
        fmt::print("{} particles, {} bonds, dt = {:.4e} s, initial height {:.4f} mm, wall at {} m/s{}, {}\n",
                   run.state().size(), run.initial_bonds(), run.dt(), 1e3 * run.initial_height(), params.wall_speed,
                   params.collapse_wall_speed > 0
                       ? fmt::format(", at {} m/s once the force has collapsed", params.collapse_wall_speed)
                       : std::string(),
                   params.threads == 1 ? std::string("one thread") : fmt::format("{} threads", params.threads));
    run.run([&](const auto& r) {
        snapshot_if_due();
        const auto now = std::chrono::steady_clock::now();
        if (o.checkpoint_interval > 0 && now - last_checkpoint >= std::chrono::duration<double>(o.checkpoint_interval)) {
            save_checkpoint();
            last_checkpoint = now;
        }
        if (o.quiet || now - last_print < std::chrono::seconds(2)) return;
        last_print = now;
        const double done = r.progress_fraction();
        const double elapsed = std::chrono::duration<double>(now - start).count();
        const int width = 30, filled = static_cast<int>(done * width);
        const auto eta = agglo::remaining_seconds(fraction_at_start, done, elapsed);
        fmt::print(stderr, "{}[{}{}] {:5.1f}%  displacement {:.3f} mm  force {:8.3f} N  broken {}  ETA {}{}",
                   tty ? "\r" : "", std::string(static_cast<std::size_t>(filled), '#'),
                   std::string(static_cast<std::size_t>(width - filled), '.'), 100 * done, 1e3 * r.displacement(),
                   r.upper_force(), r.broken_bonds(), eta ? fmt::format("{:.0f} s", *eta) : "?", tty ? "" : "\n");
        std::fflush(stderr);
    });
    if (tty && !o.quiet) fmt::print(stderr, "\n");
    const double runtime =
        earlier_runtime + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    agglo::cli::write_compression_results(run, o.out, runtime, run_info(o, params));
    if (o.checkpoint_interval > 0) save_checkpoint();
    if (!o.quiet) {
        const auto& b = run.breakage();
        if (b.detected)
            fmt::print("primary breakage at {:.3f} mm ({:.1f} % of the height): max force {:.3f} N, energy {:.4e} J/kg, "
                       "damage ratio {:.3f}, fragments {:.2f} + {:.2f} of the volume\n",
                       1e3 * b.displacement, 100 * run.deformation_at_break(), b.max_force_before,
                       run.breakage_energy_per_mass(), b.damage.damage_ratio,
                       b.fragments.largest_fragment_volume_fraction, b.fragments.second_fragment_volume_fraction);
        else
            fmt::print("no primary breakage up to {:.1f} % deformation\n", 100 * run.displacement() / run.initial_height());
        if (run.collapse_seen())
            fmt::print("the force collapsed at {:.3f} mm ({:.1f} % of the height): the wall went on at {} m/s\n",
                       1e3 * run.collapse_displacement(), 100 * run.collapse_displacement() / run.initial_height(),
                       params.collapse_wall_speed);
        else if (params.collapse_wall_speed > 0)
            fmt::print("the force did not collapse: the wall kept {} m/s\n", params.wall_speed);
        fmt::print("{} steps in {:.1f} s ({:.3e} particle-steps/s), energy balance error {:.2e}; wrote {}\n", run.steps(),
                   runtime, static_cast<double>(run.state().size()) * static_cast<double>(run.steps()) / runtime,
                   run.energy_balance_error(), o.out.string());
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    options o;
    agglo::compression_params c;
    agglo::agglomerate_params g;
    agglo::cli::parser cli("agglo-compress",
                           "Compresses one bonded agglomerate between two steel walls (paper section 2.2), finds its\n"
                           "primary breakage from the microstructure (section 2.3) and reports the measures of section 3.\n"
                           "With no arguments: the default agglomerate (mixing ratio 0.5, seed 1) at the paper's\n"
                           "settings. Killed and started again with the same options, it continues from\n"
                           "DIR/checkpoint.bin (as agglo-study does); a checkpoint of other options is refused.\n"
                           "To start afresh, give another --out.");
    cli.option("--mixing-ratio", "A", "mixing ratio of the generated agglomerate, [0, 1]", &o.mixing_ratio);
    cli.option("--seed", "N", "seed of the generated agglomerate", &o.seed);
    cli.option("--in", "DIR", "compress DIR/particles.csv and DIR/bonds.csv (as agglo-generate writes) instead", &o.in);
    cli.option("--out", "DIR",
               "output folder; a DIR/checkpoint.bin of an earlier run with the same options is resumed, one of other "
               "options refused",
               &o.out);
    agglo::cli::bind_compression_options(cli, c, o.choice);
    cli.option("--snapshot-interval", "S", "time between VTK snapshots, s (0: none)", &o.snapshot_interval);
    cli.option("--checkpoint-interval", "S", "wall-clock seconds between checkpoints (0: none)", &o.checkpoint_interval);
    cli.option("--threads", "N|auto", "threads of the run, [1, 1024], or auto: the processor's threads, at most one "
               "per 600 particles: the scene is split into as many slabs, stepped side by side; the results are the "
               "same bits for any count, and a checkpoint resumes on any count (docs/benchmarks.md, \"The scene on "
               "slabs\": 1.45 times the speed of one thread for the main job on two cores)", &o.threads);
    cli.flag("--quiet", "print nothing but errors", &o.quiet);
    try {
        if (!cli.parse(argc, argv)) return 0;
        // Where the run goes and how often it is saved or reported do not change its results.
        o.fingerprint = cli.parsed_values({"--out", "--checkpoint-interval", "--quiet", "--threads"});
        agglo::cli::finish_compression_options(c);
        agglo::cli::validate_compression_options(c, o.choice);
        agglo::require_non_negative("--snapshot-interval", o.snapshot_interval);
        (void)thread_count(o.threads, 0);  // a bad count refused before any agglomerate is built
        agglo::require_non_negative("--checkpoint-interval", o.checkpoint_interval);
        agglo::sphere_packing spheres;
        agglo::bond_set bonds;
        if (o.in.empty()) {
            g.mixing_ratio = o.mixing_ratio;
            auto agg = agglo::cli::with_flag_names({{"mixing_ratio", "--mixing-ratio"}},
                                                   [&] { return agglo::generate_agglomerate(g, o.seed); });
            spheres = std::move(agg.spheres);
            bonds = std::move(agg.bonds);
        } else {
            cli.refuse_given({"--mixing-ratio", "--seed"}, "with --in: the agglomerate is read from DIR, not generated");
            agglo::cli::require_file_memory(o.in / "particles.csv");
            spheres = agglo::io::load_particles_csv(o.in / "particles.csv");
            agglo::cli::require_memory(static_cast<double>(spheres.size()) * agglo::cli::compression_bytes_per_particle,
                                       fmt::format("{} ({} particles)", (o.in / "particles.csv").string(), spheres.size()),
                                       "compress a smaller agglomerate");
            bonds = agglo::io::load_bonds_csv(o.in / "bonds.csv", spheres);
        }
        c.threads = thread_count(o.threads, spheres.size());
        // The run itself refuses a step count no one would wait for (uniaxial_compression::max_steps).
        return agglo::cli::with_flag_names(agglo::cli::compression_flag_names(), [&] {
            return agglo::with_rolling_law(o.choice.rolling, [&]<class Law>(std::type_identity<Law>) {
                return compress<Law>(spheres, bonds, c, o);
            });
        });
    } catch (const std::exception& e) {
        std::fprintf(stderr, "agglo-compress: %s\n", e.what());
        return 1;
    }
}

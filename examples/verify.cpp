// agglo-verify: runs the standard verification suite (agglo/app/verification/suite.hpp) and writes, into --out DIR,
// verification.json (one object per check and compared quantity), one CSV per data table, PNG figures and a
// Markdown summary (summary.md). Exits 0 when every check passes, 1 when one fails, 2 on bad usage or an error.
#include <agglo/io/atomic_file.hpp>
#include <agglo/app/verification/report.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/verification/compression_work_precision.hpp>
#include <agglo/app/verification/figures.hpp>
#include <agglo/app/verification/suite.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "common/cli.hpp"
#include "common/compression_outputs.hpp"
#include "common/cpus.hpp"

namespace {

namespace ver = agglo::verification;

struct compression_sweep {
    double mixing_ratio = 0.5;
    std::uint64_t seed = 1;
    std::uint64_t workers = 1;  // compressions run at once, one thread each
    std::vector<ver::compression_setting> settings = ver::standard_compression_settings();
    std::vector<ver::compression_outcome> outcomes;
};

// One compression per setting, each kept in DIR/compression/LABEL as agglo-compress writes it; a setting whose
// folder holds a finished run of the same agglomerate and setting is read back instead of run again. The settings
// still to run are taken in order by `workers` threads; each run is single-threaded and its results depend on its
// setting alone, so the sweep's are the same for any worker count (their run times are not: runs beside each other
// share the memory system).
ver::check_report run_compression_sweep(compression_sweep& sweep, const std::filesystem::path& out, bool quiet) {
    agglo::agglomerate_params params;
    params.mixing_ratio = sweep.mixing_ratio;
    const agglo::stochastic_agglomerate agglomerate = agglo::generate_agglomerate(params, sweep.seed);
    agglo::compression_params base;
    base.stop_after_break = true;
    double volume = 0.0;
    for (double r : agglomerate.spheres.radii) volume += agglo::sphere_volume(r);
    const auto folder_of = [&](const ver::compression_setting& setting) { return out / "compression" / setting.label; };
    std::vector<std::optional<ver::compression_outcome>> outcomes(sweep.settings.size());
    std::vector<std::size_t> to_run;
    for (std::size_t k = 0; k < sweep.settings.size(); ++k) {
        const auto& setting = sweep.settings[k];
        const agglo::compression_params c = ver::apply_setting(base, setting);
        const std::filesystem::path dir = folder_of(setting);
        if (const auto kept = agglo::cli::read_compression_outcome(dir)) {
            const auto same = [&](const char* key, double expected) {
                const auto it = kept->fields.find(key);
                const double* v = it == kept->fields.end() ? nullptr : std::get_if<double>(&it->second);
                return v != nullptr && std::abs(*v - expected) <= 1e-9 * std::abs(expected);
            };
            // Runs written before the stiffness rule existed have no time_step_rule: they used the Rayleigh rule.
            const auto rule = kept->fields.find("time_step_rule");
            const std::string* kept_rule =
                rule == kept->fields.end() ? nullptr : std::get_if<std::string>(&rule->second);
            const std::string kept_name =
                kept_rule == nullptr ? agglo::name_of(agglo::time_step_rule::rayleigh) : *kept_rule;
            const bool same_rule = kept_name == agglo::name_of(c.time_step);
            if (!same_rule || !same("dt_fraction", c.dt_fraction) || !same("wall_speed_m_per_s", c.wall_speed) ||
                !same("agglomerate_mass_kg", c.particle.density * volume) ||
                !same("mixing_ratio", sweep.mixing_ratio) || !same("seed", static_cast<double>(sweep.seed)))
                throw agglo::error(dir.string() + " holds a run of another agglomerate or setting: remove it or "
                                   "choose another --out");
            if (!quiet) std::printf("compression %-8s kept from %s\n", setting.label.c_str(), dir.string().c_str());
            outcomes[k] = kept->outcome;
        } else {
            to_run.push_back(k);
        }
    }
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::exception_ptr first_error;
    std::mutex lock;  // first_error and the progress lines
    const auto work = [&] {
        for (std::size_t n = next++; n < to_run.size() && !failed; n = next++) {
            const std::size_t k = to_run[n];
            const auto& setting = sweep.settings[k];
            try {
                const auto start = std::chrono::steady_clock::now();
                agglo::uniaxial_compression<> run(agglomerate.spheres, agglomerate.bonds,
                                                  ver::apply_setting(base, setting));
                run.run();
                const double runtime = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                const std::filesystem::path dir = folder_of(setting);
                std::filesystem::create_directories(dir);
                agglo::cli::write_compression_results(
                    run, dir, runtime,
                    {"hertz-mindlin, constant rolling torque (MUSEN)", "parallel", sweep.mixing_ratio, sweep.seed});
                outcomes[k] = ver::outcome_of(run, runtime);
                const std::scoped_lock held(lock);
                if (!quiet)
                    std::printf("compression %-8s %.3g steps in %.1f s\n", setting.label.c_str(),
                                static_cast<double>(run.steps()), runtime);
            } catch (...) {
                const std::scoped_lock held(lock);
                if (!first_error) first_error = std::current_exception();
                failed = true;
            }
        }
    };
    {
        std::vector<std::jthread> threads;
        const std::size_t extra = std::min<std::size_t>(sweep.workers, to_run.size());
        for (std::size_t t = 1; t < extra; ++t) threads.emplace_back(work);
        work();
    }
    if (first_error) std::rethrow_exception(first_error);
    sweep.outcomes.clear();
    for (auto& o : outcomes) sweep.outcomes.push_back(std::move(*o));
    return ver::compression_work_precision(sweep.settings, sweep.outcomes);
}

std::string compression_summary(const compression_sweep& sweep) {
    if (sweep.outcomes.empty()) return {};
    std::string s = fmt::format(
        "\n## Compression: run time against error\n\nAgglomerate a = {}, seed {}; the reference is setting `{}`; "
        "errors relative to it (work_precision_compression.csv); the elastic curve runs to the reference's first bond "
        "break, the curve to the primary breakage. dt is a fraction of the smallest Rayleigh time T_R, or (rule "
        "`stiffness`) of the stiffness-based step of the springs acting at the time.\n\n| setting | dt rule | dt "
        "fraction | wall speed / (m/s) | density x | particle-steps | run time / s | elastic curve | curve | max force "
        "| breakage energy | deformation at break |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
        "--- | --- |\n",
        sweep.mixing_ratio, sweep.seed, sweep.settings.front().label);
    for (std::size_t k = 0; k < sweep.settings.size(); ++k) {
        const auto& c = sweep.outcomes[k];
        const ver::compression_errors e = ver::compression_error(c, sweep.outcomes.front());
        s += fmt::format("| {} | {} | {} | {} | {} | {:.3g} | {:.1f} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} |\n",
                         sweep.settings[k].label,
                         sweep.settings[k].time_step == agglo::time_step_rule::stiffness ? "stiffness" : "T_R",
                         sweep.settings[k].dt_fraction, sweep.settings[k].wall_speed,
                         sweep.settings[k].density_scale, c.steps * c.particles, c.runtime_s, e.elastic_curve, e.curve,
                         e.max_force, e.breakage_energy, e.deformation);
    }
    const std::size_t strict = ver::recommended_setting(sweep.outcomes);
    s += fmt::format("\nWithin 1 % of the reference in the elastic curve, the maximum force and the breakage energy: "
                     "`{}` is the fastest ({:.1f} times fewer particle-steps than the reference).\n",
                     sweep.settings[strict].label, sweep.outcomes.front().steps / sweep.outcomes[strict].steps);
    if (const auto floor = ver::noise_floor(sweep.settings, sweep.outcomes)) {
        s += fmt::format("\nNoise floor: the paper's settings with dt changed by one part in a million differ from the "
                         "paper's by {:.2e} in the elastic curve, {:.2e} in the curve, {:.2e} in the maximum force, "
                         "{:.2e} in the breakage energy and {:.2e} in the deformation at break: trajectories diverge "
                         "once bonds break, and one agglomerate cannot tell settings apart more finely than this{}.\n",
                         floor->elastic_curve, floor->curve, floor->max_force, floor->breakage_energy,
                         floor->deformation,
                         std::isfinite(floor->max_force)
                             ? ""
                             : " (infinite: one of the two met the breakage criterion by the end and the other did "
                               "not, so the floor bounds nothing there and the 1 % bound alone applies)");
        const std::size_t best = ver::recommended_setting(sweep.outcomes, 0, 0.01, *floor);
        s += fmt::format("Elastic curve within 1 %, maximum force and breakage energy within 1 % or the noise floor: "
                         "`{}` ({:.1f} times fewer particle-steps than the reference). Whether such a setting biases "
                         "the breakage measures is a question for many agglomerates (docs/benchmarks.md).\n",
                         sweep.settings[best].label, sweep.outcomes.front().steps / sweep.outcomes[best].steps);
    }
    return s;
}

std::string markdown_summary(const std::vector<std::pair<ver::check_group, ver::check_report>>& results,
                             const std::map<std::string, double>& seconds, const std::vector<std::string>& figures,
                             bool long_runs, double total_seconds) {
    std::size_t records = 0, failures = 0;
    for (const auto& [g, r] : results) {
        records += r.records.size();
        failures += r.failures();
    }
    std::string s = "# agglo verification summary\n\n";
    s += fmt::format("{} checks, {} failed ({} suite, {:.1f} s).\n\n", records, failures,
                     long_runs ? "long" : "standard", total_seconds);
    s += "| group | checks | failed | time / s | what |\n| --- | --- | --- | --- | --- |\n";
    for (const auto& [g, r] : results)
        s += fmt::format("| {} | {} | {} | {:.2f} | {} |\n", g.name, r.records.size(), r.failures(), seconds.at(g.name),
                         g.description);
    s += "\n## Failed checks\n\n";
    if (failures == 0)
        s += "None.\n";
    else {
        s += "| check | expected | measured | rel. error | tolerance | source |\n| --- | --- | --- | --- | --- | --- "
             "|\n";
        for (const auto& [g, r] : results)
            for (const auto& c : r.records)
                if (!c.pass)
                    s += fmt::format("| {} | {:.6g} | {:.6g} | {:.2e} | {:.2e} | {} |\n", c.name, c.expected,
                                     c.measured, c.rel_error, c.tolerance, c.source);
    }
    s += "\n## Largest error relative to its tolerance, per group\n\n| group | check | rel. error | tolerance |\n"
         "| --- | --- | --- | --- |\n";
    for (const auto& [g, r] : results) {
        const ver::check_record* worst = nullptr;
        double worst_ratio = -1.0;
        for (const auto& c : r.records) {
            if (!c.pass) continue;
            const double ratio = c.tolerance > 0.0 ? c.rel_error / c.tolerance : (c.rel_error > 0.0 ? 1.0 : 0.0);
            if (ratio > worst_ratio) {
                worst_ratio = ratio;
                worst = &c;
            }
        }
        if (worst != nullptr)
            s +=
                fmt::format("| {} | {} | {:.2e} | {:.2e} |\n", g.name, worst->name, worst->rel_error, worst->tolerance);
    }
    s += "\n## Figures\n\n";
    for (const auto& f : figures) s += fmt::format("![{}]({})\n\n", f, f);
    s += "Every check with its inputs, expected value, source and tolerance reason is in verification.json.\n";
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    std::filesystem::path out = "verify-out";
    bool long_runs = false, quiet = false, compression = false;
    std::string only;
    compression_sweep sweep;
    ver::suite_options options;
    agglo::cli::parser cli("agglo-verify",
                           "Runs agglo's verification suite: Chung & Ooi (2011) impacts, bonds against beam theory,\n"
                           "integrator order and energy drift, stability limits and stress tests, and run time\n"
                           "against error. Writes verification.json, CSV tables, PNG figures and summary.md; exits\n"
                           "1 if a check fails.");
    cli.option("--out", "DIR", "output folder (created)", &out);
    cli.flag("--long", "also the long runs: 1e6-step energy drift and fine work-precision sweeps (minutes)",
             &long_runs);
    cli.option("--only", "GROUP",
               "run one group: chung_ooi, bonds, integrator, stability, stress, work_precision, compression", &only);
    cli.flag("--compression",
             "also the compression sweep: one paper agglomerate at 15 settings of time step, wall speed, density and "
             "step rule (about half an hour on one core; each finished run is kept in DIR/compression and not run "
             "again)",
             &compression);
    cli.option("--compression-workers", "N",
               "compressions of the sweep run at once, one thread each, [1, the CPUs this process may use]; the "
               "results do not depend on it",
               &sweep.workers);
    cli.option("--compression-mixing-ratio", "A", "mixing ratio of the swept agglomerate, [0, 1]", &sweep.mixing_ratio);
    cli.option("--compression-seed", "N", "seed of the swept agglomerate", &sweep.seed);
    cli.option("--steps-per-contact", "N", "Chung & Ooi: contact time / dt, >= 20", &options.steps_per_contact);
    cli.option("--energy-steps", "N", "steps of the energy-drift run (--long: at least 1e6)", &options.energy_steps);
    cli.flag("--quiet", "print only the final line", &quiet);
    try {
        if (!cli.parse(argc, argv)) return 0;
        options.long_runs = long_runs;
        agglo::require_closed("steps-per-contact", options.steps_per_contact, 20.0, 1e7);
        if (options.energy_steps < 20)
            throw agglo::invalid_parameter("energy-steps", static_cast<double>(options.energy_steps), "[20, inf)");
        agglo::require_closed("compression-mixing-ratio", sweep.mixing_ratio, 0.0, 1.0);
        agglo::require_closed("compression-workers", static_cast<double>(sweep.workers), 1.0,
                              agglo::cli::cpu_count(agglo::cli::usable_cpus()));
        std::vector<ver::check_group> groups = ver::standard_check_groups();
        groups.push_back({"compression",
                          "run time against error of a paper agglomerate's compression (time step, wall speed, "
                          "density scaling)",
                          [&](const ver::suite_options&) { return run_compression_sweep(sweep, out, quiet); }});
        // The sweep takes an hour: it runs only when asked for, but --only knows it (and names it in its error).
        if (only.empty() && !compression) groups.pop_back();
        if (!only.empty()) {
            std::vector<ver::check_group> chosen;
            std::string names;
            for (auto& g : groups) {
                names += (names.empty() ? "" : ", ") + g.name;
                if (g.name == only) chosen.push_back(g);
            }
            if (chosen.empty())
                throw agglo::cli::usage_error(fmt::format("--only: '{}' is not one of {}", only, names));
            groups = std::move(chosen);
        }
        std::filesystem::create_directories(out);
        std::vector<std::pair<ver::check_group, ver::check_report>> results;
        std::map<std::string, double> seconds;
        std::vector<ver::check_record> all_records;
        std::vector<ver::data_table> all_tables;
        const auto start = std::chrono::steady_clock::now();
        for (const auto& g : groups) {
            const auto t0 = std::chrono::steady_clock::now();
            ver::check_report r = g.run(options);
            seconds[g.name] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (!quiet)
                std::printf("%-15s %4zu checks, %3zu failed, %7.2f s\n", g.name.c_str(), r.records.size(), r.failures(),
                            seconds[g.name]);
            all_records.insert(all_records.end(), r.records.begin(), r.records.end());
            all_tables.insert(all_tables.end(), r.tables.begin(), r.tables.end());
            results.emplace_back(g, std::move(r));
        }
        const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        agglo::io::write_file_atomically(out / "verification.json", ver::records_json(all_records));
        for (const auto& t : all_tables) agglo::io::write_file_atomically(out / (t.name + ".csv"), ver::table_csv(t));
        std::vector<std::string> figures;
        const auto figure = [&](const char* name, auto&& draw, bool wanted) {
            if (!wanted) return;
            draw(all_tables, out / name);
            if (std::filesystem::exists(out / name)) figures.emplace_back(name);
        };
        const auto has = [&](const char* table) { return ver::find_table(all_tables, table) != nullptr; };
        figure("chung_ooi.png", ver::plot_chung_ooi, has("chung_ooi_3") || has("chung_ooi_4_alumina"));
        figure("cantilever.png", ver::plot_cantilevers, has("cantilever_slender"));
        figure("energy_drift.png", ver::plot_energy, has("energy_drift"));
        figure("stability.png", ver::plot_stability, has("stability_limits"));
        figure("work_precision.png", ver::plot_work_precision, has("work_precision_contact"));
        figure("work_precision_compression.png", ver::plot_compression, has("work_precision_compression"));
        agglo::io::write_file_atomically(out / "summary.md",
                                         markdown_summary(results, seconds, figures, long_runs, total) +
                                             compression_summary(sweep));
        std::size_t failures = 0;
        for (const auto& c : all_records) failures += c.pass ? 0 : 1;
        if (!quiet)
            for (const auto& c : all_records)
                if (!c.pass)
                    std::printf("FAIL %s: expected %.6g (%s), measured %.6g, rel. error %.2e > tolerance %.2e\n",
                                c.name.c_str(), c.expected, c.source.c_str(), c.measured, c.rel_error, c.tolerance);
        std::printf("agglo-verify: %zu checks, %zu failed, %.1f s; results in %s\n", all_records.size(), failures,
                    total, out.string().c_str());
        return failures == 0 ? 0 : 1;
    } catch (const agglo::cli::usage_error& e) {
        std::fprintf(stderr, "agglo-verify: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "agglo-verify: error: %s\n", e.what());
        return 2;
    }
}

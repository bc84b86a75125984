// agglo-verify: runs the standard verification suite (agglo/verification/suite.hpp) and writes, into --out DIR,
// verification.json (one object per check and compared quantity), one CSV per data table, PNG figures and a
// Markdown summary (summary.md). Exits 0 when every check passes, 1 when one fails, 2 on bad usage or an error.
#include <agglo/io/atomic_file.hpp>
#include <agglo/io/plot.hpp>
#include <agglo/verification/report.hpp>
#include <agglo/verification/suite.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common/cli.hpp"

namespace {

namespace ver = agglo::verification;

std::vector<double> log10_of(const std::vector<double>& v) {
    std::vector<double> out;
    out.reserve(v.size());
    for (double x : v) out.push_back(x > 0.0 ? std::log10(x) : std::nan(""));
    return out;
}

const ver::data_table* find_table(const std::vector<ver::data_table>& tables, const std::string& name) {
    for (const auto& t : tables)
        if (t.name == name) return &t;
    return nullptr;
}

void plot_chung_ooi(const std::vector<ver::data_table>& tables, const std::filesystem::path& file) {
    agglo::io::figure fig(2, 3);
    if (const auto* t = find_table(tables, "chung_ooi_3")) {
        auto& p = fig.at(0, 0);
        p.title("Test 3: restitution").x_label("e in").y_label("e out");
        const auto in = t->column("restitution_in"), out = t->column("restitution_out");
        p.line(in, in, "e out = e in", {.colour = agglo::io::rgb8{90, 90, 90}, .line_width = 1.0});
        p.scatter(in, out, "alumina, cast iron");
    }
    const auto oblique = [&](int row, int col, const std::string& name, const std::string& title,
                             const std::string& x_label, const std::string& x_column) {
        auto& p = fig.at(row, col);
        p.title(title).x_label(x_label).y_label("slip after / slip before");
        for (const char* material : {"alumina", "aluminium_alloy", "steel", "polyethylene", "nylon"}) {
            const auto* t = find_table(tables, name + "_" + material);
            if (t == nullptr) continue;
            const auto x = t->column(x_column);
            p.scatter(x, t->column("slip_ratio"), material);
            p.line(x, t->column("rigid_slip_ratio"), std::string("rigid body, ") + material, {.line_width = 1.0});
        }
    };
    oblique(0, 1, "chung_ooi_4", "Test 4: oblique, 3.9 m/s", "incidence angle / deg", "angle_deg");
    oblique(0, 2, "chung_ooi_5", "Test 5: normalised angle", "psi = v_s / (mu v_n)", "psi");
    oblique(1, 0, "chung_ooi_6", "Test 6: spin on a plane", "v_s / v_n", "slip_over_normal_speed");
    oblique(1, 1, "chung_ooi_8", "Test 8: spin on a large sphere", "v_s / v_n", "slip_over_normal_speed");
    if (const auto* t = find_table(tables, "chung_ooi_4_alumina")) {
        auto& p = fig.at(1, 2);
        p.title("Test 4: tangential restitution").x_label("incidence angle / deg").y_label("v_t after / v_t before");
        const auto x = t->column("angle_deg");
        p.scatter(x, t->column("tangential_velocity_ratio"), "alumina");
        p.line(x, t->column("rigid_tangential_velocity_ratio"), "rigid body (5/7 sticking, sliding)");
    }
    fig.save(file);
}

void plot_cantilevers(const std::vector<ver::data_table>& tables, const std::filesystem::path& file) {
    agglo::io::figure fig(1, 2);
    int col = 0;
    for (const char* name : {"cantilever_slender", "cantilever_stubby"}) {
        const auto* t = find_table(tables, name);
        if (t == nullptr) continue;
        auto& p = fig.at(0, col++);
        p.title(std::string(name) == "cantilever_slender" ? "Slender chain, 20 bonds" : "Stubby chain, 4 bonds")
            .x_label("x / mm")
            .y_label("deflection / um");
        std::vector<double> x = t->column("x_m");
        for (double& v : x) v *= 1e3;
        const auto um = [&](const char* c) {
            std::vector<double> v = t->column(c);
            for (double& y : v) y *= 1e6;
            return v;
        };
        p.line(x, um("euler_bernoulli_m"), "Euler-Bernoulli");
        p.line(x, um("timoshenko_m"), "Timoshenko");
        p.scatter(x, um("deflection_m"), "bonded chain (DEM)");
        p.legend(agglo::io::legend_position::top_left);
    }
    fig.save(file);
}

void plot_energy(const std::vector<ver::data_table>& tables, const std::filesystem::path& file) {
    const auto* t = find_table(tables, "energy_drift");
    if (t == nullptr) return;
    agglo::io::figure fig(1, 1);
    auto& p = fig.at(0, 0);
    p.title("Undamped bonded agglomerate at 0.1 T_R").x_label("step").y_label("(E - E0) / E0");
    p.line(t->column("step"), t->column("relative_energy_error"), "kinetic + bond + contact energy");
    fig.save(file);
}

void plot_work_precision(const std::vector<ver::data_table>& tables, const std::filesystem::path& file) {
    agglo::io::figure fig(2, 2);
    if (const auto* t = find_table(tables, "work_precision_contact")) {
        auto& p = fig.at(0, 0);
        p.title("Contacts: impact error vs run time").x_label("log10(run time / s)").y_label("log10(relative error)");
        p.line(log10_of(t->column("runtime_elastic_s")), log10_of(t->column("peak_force_error")), "peak force");
        p.line(log10_of(t->column("runtime_elastic_s")), log10_of(t->column("contact_time_error")), "contact time");
        p.line(log10_of(t->column("runtime_damped_s")), log10_of(t->column("restitution_error")), "restitution");
        auto& q = fig.at(1, 0);
        q.title("Contacts: error vs time step (paper: 0.1 T_R)")
            .x_label("log10(dt / T_Rayleigh)")
            .y_label("log10(relative error)");
        const auto f = log10_of(t->column("dt_over_rayleigh"));
        q.line(f, log10_of(t->column("peak_force_error")), "peak force");
        q.line(f, log10_of(t->column("contact_time_error")), "contact time");
        q.line(f, log10_of(t->column("restitution_error")), "restitution");
    }
    if (const auto* t = find_table(tables, "work_precision_bonds")) {
        auto& p = fig.at(0, 1);
        p.title("Bonds: cluster trajectory error vs run time").x_label("log10(run time / s)").y_label("log10(error)");
        p.line(log10_of(t->column("runtime_s")), log10_of(t->column("position_error")), "positions after 20 us");
        p.scatter(log10_of(t->column("runtime_s")), log10_of(t->column("position_error")));
    }
    if (const auto* t = find_table(tables, "work_precision_packing")) {
        auto& p = fig.at(1, 1);
        p.title("Packing: overlap left vs run time").x_label("log10(run time / s)").y_label("log10(max overlap / r)");
        p.line(log10_of(t->column("runtime_s")), log10_of(t->column("max_overlap_rel")), "force-biased, a = 0.5");
        p.scatter(log10_of(t->column("runtime_s")), log10_of(t->column("max_overlap_rel")));
    }
    fig.save(file);
}

void plot_stability(const std::vector<ver::data_table>& tables, const std::filesystem::path& file) {
    const auto* t = find_table(tables, "stability_limits");
    if (t == nullptr) return;
    agglo::io::figure fig(1, 1);
    auto& p = fig.at(0, 0);
    p.title("Measured stability limit / (2 / omega)")
        .x_label("case (stability_limits.csv)")
        .y_label("dt_measured / dt_theory");
    p.scatter(t->column("case"), t->column("ratio"), "bond pair modes, Hertz, Mindlin, cluster");
    fig.save(file);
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
    bool long_runs = false, quiet = false;
    std::string only;
    ver::suite_options options;
    agglo::cli::parser cli("agglo-verify",
                           "Runs agglo's verification suite: Chung & Ooi (2011) impacts, bonds against beam theory,\n"
                           "integrator order and energy drift, stability limits and stress tests, and run time\n"
                           "against error. Writes verification.json, CSV tables, PNG figures and summary.md; exits\n"
                           "1 if a check fails.");
    cli.option("--out", "DIR", "output folder (created)", &out);
    cli.flag("--long", "also the long runs: 1e6-step energy drift and fine work-precision sweeps (minutes)",
             &long_runs);
    cli.option("--only", "GROUP", "run one group: chung_ooi, bonds, integrator, stability, stress, work_precision",
               &only);
    cli.option("--steps-per-contact", "N", "Chung & Ooi: contact time / dt, >= 20", &options.steps_per_contact);
    cli.option("--energy-steps", "N", "steps of the energy-drift run (--long: at least 1e6)", &options.energy_steps);
    cli.flag("--quiet", "print only the final line", &quiet);
    try {
        if (!cli.parse(argc, argv)) return 0;
        options.long_runs = long_runs;
        agglo::require_closed("steps-per-contact", options.steps_per_contact, 20.0, 1e7);
        if (options.energy_steps < 20)
            throw agglo::invalid_parameter("energy-steps", static_cast<double>(options.energy_steps), "[20, inf)");
        std::vector<ver::check_group> groups = ver::standard_check_groups();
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
        const auto has = [&](const char* table) { return find_table(all_tables, table) != nullptr; };
        figure("chung_ooi.png", plot_chung_ooi, has("chung_ooi_3") || has("chung_ooi_4_alumina"));
        figure("cantilever.png", plot_cantilevers, has("cantilever_slender"));
        figure("energy_drift.png", plot_energy, has("energy_drift"));
        figure("stability.png", plot_stability, has("stability_limits"));
        figure("work_precision.png", plot_work_precision, has("work_precision_contact"));
        agglo::io::write_file_atomically(out / "summary.md",
                                         markdown_summary(results, seconds, figures, long_runs, total));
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

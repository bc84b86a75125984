// The figures of the verification suite (suite.hpp, compression_work_precision.hpp), drawn from its data tables
// as PNG files (io/plot.hpp): the Chung & Ooi tests, the cantilevers, energy conservation, the work-precision
// diagrams of the integrator and of whole compressions, and the measured stability limits. A figure whose table is
// absent is not drawn. Cost: linear in the tables' rows.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "agglo/app/verification/report.hpp"
#include "agglo/io/plot.hpp"

namespace agglo::verification {

namespace detail {
// log10 of each value; NaN for values that are not positive, which the plots leave out.
inline std::vector<double> log10_of(const std::vector<double>& v) {
    std::vector<double> out;
    out.reserve(v.size());
    for (double x : v) out.push_back(x > 0.0 ? std::log10(x) : std::nan(""));
    return out;
}
}  // namespace detail

// The table named `name`, or nullptr.
inline const data_table* find_table(const std::vector<data_table>& tables, const std::string& name) {
    for (const auto& t : tables)
        if (t.name == name) return &t;
    return nullptr;
}

inline void plot_chung_ooi(const std::vector<data_table>& tables, const std::filesystem::path& file) {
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

inline void plot_cantilevers(const std::vector<data_table>& tables, const std::filesystem::path& file) {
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

inline void plot_energy(const std::vector<data_table>& tables, const std::filesystem::path& file) {
    const auto* t = find_table(tables, "energy_drift");
    if (t == nullptr) return;
    agglo::io::figure fig(1, 1);
    auto& p = fig.at(0, 0);
    p.title("Undamped bonded agglomerate at 0.1 T_R").x_label("step").y_label("(E - E0) / E0");
    p.line(t->column("step"), t->column("relative_energy_error"), "kinetic + bond + contact energy");
    fig.save(file);
}

inline void plot_work_precision(const std::vector<data_table>& tables, const std::filesystem::path& file) {
    agglo::io::figure fig(2, 2);
    if (const auto* t = find_table(tables, "work_precision_contact")) {
        auto& p = fig.at(0, 0);
        p.title("Contacts: impact error vs run time").x_label("log10(run time / s)").y_label("log10(relative error)");
        p.line(detail::log10_of(t->column("runtime_elastic_s")),
               detail::log10_of(t->column("peak_force_error")), "peak force");
        p.line(detail::log10_of(t->column("runtime_elastic_s")),
               detail::log10_of(t->column("contact_time_error")), "contact time");
        p.line(detail::log10_of(t->column("runtime_damped_s")),
               detail::log10_of(t->column("restitution_error")), "restitution");
        auto& q = fig.at(1, 0);
        q.title("Contacts: error vs time step (paper: 0.1 T_R)")
            .x_label("log10(dt / T_Rayleigh)")
            .y_label("log10(relative error)");
        const auto f = detail::log10_of(t->column("dt_over_rayleigh"));
        q.line(f, detail::log10_of(t->column("peak_force_error")), "peak force");
        q.line(f, detail::log10_of(t->column("contact_time_error")), "contact time");
        q.line(f, detail::log10_of(t->column("restitution_error")), "restitution");
    }
    if (const auto* t = find_table(tables, "work_precision_bonds")) {
        auto& p = fig.at(0, 1);
        p.title("Bonds: cluster trajectory error vs run time").x_label("log10(run time / s)").y_label("log10(error)");
        p.line(detail::log10_of(t->column("runtime_s")),
               detail::log10_of(t->column("position_error")), "positions after 20 us");
        p.scatter(detail::log10_of(t->column("runtime_s")), detail::log10_of(t->column("position_error")));
    }
    if (const auto* t = find_table(tables, "work_precision_packing")) {
        auto& p = fig.at(1, 1);
        // The contracting scheme leaves no overlap at all at any tolerance (max_overlap_rel is 0, whose logarithm
        // has no point), so the panel shows what the tolerance costs instead.
        p.title("Packing: run time vs overlap tolerance")
            .x_label("log10(overlap tolerance / r)")
            .y_label("log10(run time / s)");
        p.line(detail::log10_of(t->column("overlap_tolerance")), detail::log10_of(t->column("runtime_s")),
               "force-biased, a = 0.5");
        p.scatter(detail::log10_of(t->column("overlap_tolerance")), detail::log10_of(t->column("runtime_s")));
    }
    fig.save(file);
}

inline void plot_stability(const std::vector<data_table>& tables, const std::filesystem::path& file) {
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

inline void plot_compression(const std::vector<data_table>& tables, const std::filesystem::path& file) {
    const auto* t = find_table(tables, "work_precision_compression");
    if (t == nullptr) return;
    agglo::io::figure fig(2, 2);
    const auto runtime = detail::log10_of(t->column("runtime_s"));
    const auto dt = t->column("dt_fraction"), v = t->column("wall_speed_m_per_s"), rho = t->column("density_scale");
    const auto stiffness = t->column("stiffness_rule"), floor_row = t->column("noise_floor");
    // Row 0 is the reference (no error); the perturbed run is drawn as the noise floor it measures against its twin.
    const auto is_floor = [&](std::size_t k) { return floor_row[k] != 0.0; };
    const auto* noise = find_table(tables, "compression_noise_floor");
    const double lo = *std::min_element(runtime.begin(), runtime.end());
    const double hi = *std::max_element(runtime.begin(), runtime.end());
    int col = 0;
    for (const auto& [column, title] : {std::pair{"elastic_curve_error", "Force curve to the first bond break"},
                                        std::pair{"curve_error", "Force curve to the primary breakage"},
                                        std::pair{"max_force_error", "Maximum force"},
                                        std::pair{"breakage_energy_error", "Breakage energy"}}) {
        auto& p = fig.at(col / 2, col % 2);
        ++col;
        p.title(title).x_label("log10(run time / s)").y_label("log10(relative error)");
        const auto error = detail::log10_of(t->column(column));
        // One series per knob, sorted by run time; settings that did not break (infinite error) are left out.
        int colour = 0;
        const auto series = [&](const char* name, auto&& member) {
            std::vector<std::pair<double, double>> points;
            for (std::size_t k = 1; k < error.size(); ++k)
                if (member(k) && !is_floor(k) && std::isfinite(error[k])) points.emplace_back(runtime[k], error[k]);
            std::sort(points.begin(), points.end());
            std::vector<double> x, y;
            for (const auto& [a, b] : points) {
                x.push_back(a);
                y.push_back(b);
            }
            const agglo::io::series_style style{.colour = agglo::io::default_palette[colour++]};
            p.line(x, y, name, style);
            p.scatter(x, y, "", style);
        };
        series("time step / T_R", [&](std::size_t k) { return dt[k] != dt[0] && stiffness[k] == 0.0; });
        series("time step / stiffness step", [&](std::size_t k) { return stiffness[k] != 0.0; });
        series("wall speed", [&](std::size_t k) { return v[k] != v[0]; });
        series("density scaling", [&](std::size_t k) { return rho[k] != rho[0]; });
        const std::vector<double> bound_x{lo, hi}, one_percent{-2.0, -2.0};
        p.line(bound_x, one_percent, "1 %", {.colour = agglo::io::rgb8{150, 150, 150}, .line_width = 1.0});
        if (noise != nullptr && !noise->rows.empty()) {
            const double level = std::log10(noise->column(column).front());
            if (std::isfinite(level)) {
                const std::vector<double> floor{level, level};
                p.line(bound_x, floor, "noise floor (paper vs dt x (1 + 1e-6))",
                       {.colour = agglo::io::rgb8{90, 90, 90}, .line_width = 1.0});
            }
        }
    }
    fig.save(file);
}

}  // namespace agglo::verification

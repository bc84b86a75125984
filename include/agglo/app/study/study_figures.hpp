// The paper's figures from a study's results.csv, as PNG images (io/plot.hpp): Figure 4 (mean and SD of particle and
// bond radii against the mixing ratio a), Figure 5 (coordination numbers), Figure 7 (force-displacement curves in
// four bands of a), Figure 9 (maximum force before the primary breakage, mass-related breakage energy and deformation
// at the breakage, each with a fitted quadratic), Figure 10 (damage ratios) and Figure 11 (volume fractions of the
// fragments). Failed agglomerates and those without a detected breakage have NaN there and are left out. A quadratic
// is fitted where at least three distinct a have a value.
// Cost: O(rows) per panel plus O(pixels); about 0.5 s for all six figures.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "agglo/io/csv.hpp"
#include "agglo/io/plot.hpp"
#include "agglo/app/study/study_record.hpp"

namespace agglo::study {

// The four bands of a of the paper's Figure 7: almost only small particles, about 80 vol-% small, about 80 vol-%
// large, almost only large.
inline constexpr std::array<std::array<double, 2>, 4> figure7_bands = {
    {{0.0, 0.04}, {0.18, 0.22}, {0.78, 0.82}, {0.96, 1.0}}};

namespace detail {

inline std::vector<double> scaled(std::vector<double> v, double factor) {
    for (double& x : v) x *= factor;
    return v;
}

inline std::size_t finite_pairs(std::span<const double> x, std::span<const double> y) {
    std::vector<double> xs;
    for (std::size_t k = 0; k < x.size(); ++k)
        if (std::isfinite(x[k]) && std::isfinite(y[k])) xs.push_back(x[k]);
    std::sort(xs.begin(), xs.end());
    return static_cast<std::size_t>(std::unique(xs.begin(), xs.end()) - xs.begin());
}

// A scatter of y against x with the fitted quadratic, when there are points enough for one.
inline void scatter_with_fit(io::panel& p, std::span<const double> x, std::span<const double> y, std::string label) {
    p.scatter(x, y, std::move(label), io::series_style{io::rgb8{40, 40, 40}});
    if (finite_pairs(x, y) >= 3) p.add_quadratic_fit(x, y);
}

inline io::panel& mixing_panel(io::panel& p, std::string title, std::string y_label) {
    return p.title(std::move(title)).x_label("mixing ratio a").y_label(std::move(y_label)).x_range(0.0, 1.0);
}

}  // namespace detail

inline void figure4_radii(const io::csv_table& t, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    io::figure fig(1, 2);
    const io::series_style black{io::rgb8{20, 20, 20}}, gray{io::rgb8{150, 150, 150}};
    auto& mean = detail::mixing_panel(fig.at(0, 0), "Fig. 4: mean radius", "mean radius / mm");
    mean.scatter(a, detail::scaled(t.column("particle_radius_mean_m"), 1e3), "particles", black);
    mean.scatter(a, detail::scaled(t.column("bond_radius_mean_m"), 1e3), "bonds", gray);
    auto& sd = detail::mixing_panel(fig.at(0, 1), "Fig. 4: SD of radii", "SD of radii / mm");
    sd.scatter(a, detail::scaled(t.column("particle_radius_sd_m"), 1e3), "particles", black);
    sd.scatter(a, detail::scaled(t.column("bond_radius_sd_m"), 1e3), "bonds", gray);
    fig.save(path);
}

inline void figure5_coordination(const io::csv_table& t, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    io::figure fig(1, 2);
    const io::series_style black{io::rgb8{20, 20, 20}};
    detail::mixing_panel(fig.at(0, 0), "Fig. 5: mean coordination number", "mean coordination number")
        .scatter(a, t.column("coordination_mean"), {}, black);
    detail::mixing_panel(fig.at(0, 1), "Fig. 5: SD of coordination numbers", "SD of coordination numbers")
        .scatter(a, t.column("coordination_sd"), {}, black);
    fig.save(path);
}

inline void figure7_curves(const io::csv_table& t, const curve_source& curves, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    const auto index = t.column("index");
    const auto broke_at = t.column("breakage_displacement_m");
    io::figure fig(2, 2);
    for (std::size_t b = 0; b < figure7_bands.size(); ++b) {
        const auto [lo, hi] = figure7_bands[b];
        auto& p = fig.at(static_cast<int>(b / 2), static_cast<int>(b % 2));
        std::size_t shown = 0;
        for (std::size_t r = 0; r < a.size(); ++r) {
            if (!(a[r] >= lo && a[r] <= hi)) continue;
            const std::optional<study_curve> c = curves(static_cast<std::uint64_t>(index[r]), a[r]);
            if (!c) continue;
            p.line(detail::scaled(c->displacement_m, 1e3), c->force_N,
                   shown < 6 ? fmt::format("a = {:.3f}", a[r]) : std::string{},
                   io::series_style{std::nullopt, 1.5});
            if (std::isfinite(broke_at[r])) {
                // The breakage on the curve: the recorded force at the first sample at or after it.
                for (std::size_t k = 0; k < c->displacement_m.size(); ++k)
                    if (c->displacement_m[k] >= broke_at[r]) {
                        p.scatter(std::vector<double>{1e3 * c->displacement_m[k]}, std::vector<double>{c->force_N[k]},
                                  {}, io::series_style{io::rgb8{20, 20, 20}, 2.0, 4.0});
                        break;
                    }
            }
            ++shown;
        }
        p.title(shown == 0 ? fmt::format("Fig. 7: a in [{:g}, {:g}]: none in the study", lo, hi)
                           : fmt::format("Fig. 7: a in [{:g}, {:g}], {} agglomerate{}", lo, hi, shown,
                                         shown == 1 ? "" : "s"))
            .x_label("displacement / mm")
            .y_label("force / N")
            .legend(io::legend_position::top_left);
    }
    fig.save(path);
}

inline void figure9_strength(const io::csv_table& t, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    io::figure fig(2, 2);
    detail::scatter_with_fit(
        detail::mixing_panel(fig.at(0, 0), "Fig. 9: max. force before primary break", "force / N"), a,
        t.column("max_force_before_break_N"), "agglomerates");
    detail::scatter_with_fit(
        detail::mixing_panel(fig.at(0, 1), "Fig. 9: mass-related breakage energy", "energy / (J/kg)"), a,
        t.column("breakage_energy_J_per_kg"), "agglomerates");
    detail::scatter_with_fit(
        detail::mixing_panel(fig.at(1, 0), "Fig. 9: deformation at primary break", "deformation / diameter"), a,
        t.column("deformation_at_break"), "agglomerates");
    fig.save(path);
}

inline void figure10_damage(const io::csv_table& t, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    const auto damage = t.column("damage_ratio");
    const io::series_style black{io::rgb8{40, 40, 40}};
    io::figure fig(2, 2);
    detail::mixing_panel(fig.at(0, 0), "Fig. 10: damage ratio", "broken / initial bonds").scatter(a, damage, {}, black);
    fig.at(0, 1)
        .title("Fig. 10: damage ratio and breakage energy")
        .x_label("damage ratio")
        .y_label("energy / (J/kg)")
        .scatter(damage, t.column("breakage_energy_J_per_kg"), {}, black);
    detail::mixing_panel(fig.at(1, 0), "Fig. 10: volume fraction of broken bonds", "broken / initial bond volume")
        .scatter(a, t.column("damage_ratio_volume"), {}, black);
    auto& split = detail::mixing_panel(fig.at(1, 1), "Fig. 10: broken thin and thick bonds",
                                       "broken / initial bond volume");
    split.scatter(a, t.column("thin_broken_bond_volume_fraction"), "thin bonds",
                  io::series_style{io::rgb8{150, 150, 150}});
    split.scatter(a, t.column("thick_broken_bond_volume_fraction"), "thick bonds",
                  io::series_style{io::rgb8{20, 20, 20}, 2.0, 3.5, io::marker_shape::diamond});
    fig.save(path);
}

inline void figure11_fragments(const io::csv_table& t, const std::filesystem::path& path) {
    const auto a = t.column("mixing_ratio");
    const io::series_style black{io::rgb8{40, 40, 40}};
    io::figure fig(2, 2);
    detail::mixing_panel(fig.at(0, 0), "Fig. 11: largest fragment", "volume fraction")
        .y_range(0.0, 1.0)
        .scatter(a, t.column("largest_fragment_volume_fraction"), {}, black);
    detail::mixing_panel(fig.at(0, 1), "Fig. 11: second largest fragment", "volume fraction")
        .y_range(0.0, 1.0)
        .scatter(a, t.column("second_fragment_volume_fraction"), {}, black);
    detail::mixing_panel(fig.at(1, 0), "Fig. 11: remaining fragments and debris", "volume fraction")
        .y_range(0.0, 1.0)
        .scatter(a, t.column("rest_volume_fraction"), {}, black);
    fig.save(path);
}

// All six figures into folder `out`; returns the file names written.
inline std::vector<std::string> write_figures(const io::csv_table& results, const curve_source& curves,
                                              const std::filesystem::path& out) {
    const std::vector<std::string> names = {"figure4_radii.png",    "figure5_coordination.png",
                                            "figure7_force_displacement.png", "figure9_strength.png",
                                            "figure10_damage.png",  "figure11_fragments.png"};
    figure4_radii(results, out / names[0]);
    figure5_coordination(results, out / names[1]);
    figure7_curves(results, curves, out / names[2]);
    figure9_strength(results, out / names[3]);
    figure10_damage(results, out / names[4]);
    figure11_fragments(results, out / names[5]);
    return names;
}

}  // namespace agglo::study

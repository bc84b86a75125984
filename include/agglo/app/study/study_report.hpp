// A short Markdown report that puts a study's numbers beside the paper's statements: the coordination numbers near
// a = 0 and a = 1 against a in [0.6, 0.8] (section 2.1.4, Figure 5: SD about 2 against almost 4, mean a bit
// smaller), the mean volume fractions of the two largest fragments (section 3, Figure 11: 48 % and 34 %, together
// 83 %), where the maximum force before the primary breakage is lowest (Figure 9: in the mixing range
// a in [0.2, 0.8]) and how the breakage energy grows with a (almost linearly). Means are over the agglomerates with
// a value (NaN, e.g. no breakage detected, is left out), each with its SD and count.
// Cost: O(rows).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "agglo/io/csv.hpp"
#include "agglo/io/plot.hpp"
#include "agglo/stats/summary_statistics.hpp"
#include "agglo/app/study/study_figures.hpp"

namespace agglo::study {

struct report_context {
    std::uint64_t planned = 0;                                   // agglomerates the study plans
    std::vector<std::uint64_t> missing;                          // planned ones without a record here
    std::vector<std::pair<std::uint64_t, std::string>> failures;  // index and error
    std::vector<std::string> notes;                               // e.g. what --quick changed
};

namespace detail {

inline summary_statistics band_statistics(std::span<const double> a, std::span<const double> y, double lo, double hi) {
    summary_statistics s;
    for (std::size_t k = 0; k < a.size(); ++k)
        if (a[k] >= lo && a[k] <= hi && std::isfinite(y[k])) s.add(y[k]);
    return s;
}

inline std::string mean_sd(const summary_statistics& s, double scale = 1.0, int digits = 3) {
    if (s.count() == 0) return "n/a (none)";
    if (s.count() == 1) return fmt::format("{:.{}f} (n = 1)", scale * s.mean(), digits);
    return fmt::format("{:.{}f} +- {:.{}f} (n = {})", scale * s.mean(), digits, scale * s.sd(), digits, s.count());
}

// The minimum of the fitted quadratic over [0, 1]: its vertex when that is a minimum inside, else an end.
inline double fitted_minimum_at(const io::quadratic_fit& f) {
    if (f.c2 > 0.0) {
        const double vertex = -f.c1 / (2.0 * f.c2);
        if (vertex > 0.0 && vertex < 1.0) return vertex;
    }
    return f(0.0) <= f(1.0) ? 0.0 : 1.0;
}

}  // namespace detail

[[nodiscard]] inline std::string study_report(const io::csv_table& t, const report_context& ctx) {
    using detail::band_statistics;
    using detail::mean_sd;
    const auto a = t.column("mixing_ratio");
    const auto detected = t.column("breakage_detected");
    std::size_t n_detected = 0;
    for (const double d : detected) n_detected += d == 1.0;

    std::string md = "# agglo-study report\n\n";
    md += fmt::format("{} of {} planned agglomerates have results here ({} failed, {} missing); the primary breakage "
                      "was detected in {} of them. Paper: 300 agglomerates, all broken by 35 % deformation.\n\n",
                      t.rows(), ctx.planned, ctx.failures.size(), ctx.missing.size(), n_detected);
    for (const std::string& note : ctx.notes) md += "- " + note + "\n";
    if (!ctx.notes.empty()) md += "\n";

    md += "## Coordination numbers (section 2.1.4, Figure 5)\n\n"
          "Paper: the mean coordination number is a bit smaller for very small and very large a than for mixtures; "
          "the SD is largest for a in [0.6, 0.8], almost 4, against about 2 for very low or high a.\n\n"
          "| a | mean coordination number | SD of coordination numbers |\n| --- | --- | --- |\n";
    const auto mean = t.column("coordination_mean"), sd = t.column("coordination_sd");
    for (const auto& [lo, hi] : {std::pair{0.0, 0.1}, std::pair{0.6, 0.8}, std::pair{0.9, 1.0}})
        md += fmt::format("| [{:g}, {:g}] | {} | {} |\n", lo, hi, mean_sd(band_statistics(a, mean, lo, hi)),
                          mean_sd(band_statistics(a, sd, lo, hi)));
    md += "\n(Each cell: the mean over the agglomerates in the band of their own mean or SD, +- the SD of that.)\n\n";

    md += "## Fragments at the primary breakage (section 3, Figure 11)\n\n"
          "| volume fraction | this study | paper |\n| --- | --- | --- |\n";
    const auto largest = t.column("largest_fragment_volume_fraction");
    const auto second = t.column("second_fragment_volume_fraction");
    const auto rest = t.column("rest_volume_fraction");
    std::vector<double> both(largest.size());
    for (std::size_t k = 0; k < both.size(); ++k) both[k] = largest[k] + second[k];
    md += fmt::format("| largest fragment | {} % | 48 % |\n", mean_sd(band_statistics(a, largest, 0, 1), 100, 1));
    md += fmt::format("| second largest | {} % | 34 % |\n", mean_sd(band_statistics(a, second, 0, 1), 100, 1));
    md += fmt::format("| both together | {} % | 83 % |\n", mean_sd(band_statistics(a, both, 0, 1), 100, 1));
    md += fmt::format("| remaining fragments and debris | {} % | 17 % |\n\n", mean_sd(band_statistics(a, rest, 0, 1), 100, 1));

    md += "## Maximum force before the primary breakage (section 3, Figure 9)\n\n"
          "Paper: smaller for mixtures (a in [0.2, 0.8]) than for almost only small (a < 0.2) or large particles.\n\n"
          "| a | max. force before break / N | breakage energy / (J/kg) | deformation at break |\n"
          "| --- | --- | --- | --- |\n";
    const auto force = t.column("max_force_before_break_N");
    const auto energy = t.column("breakage_energy_J_per_kg");
    const auto deformation = t.column("deformation_at_break");
    for (const auto& [lo, hi] : {std::pair{0.0, 0.2}, std::pair{0.2, 0.8}, std::pair{0.8, 1.0}})
        md += fmt::format("| [{:g}, {:g}] | {} | {} | {} |\n", lo, hi, mean_sd(band_statistics(a, force, lo, hi)),
                          mean_sd(band_statistics(a, energy, lo, hi), 1.0, 1),
                          mean_sd(band_statistics(a, deformation, lo, hi)));
    md += "\n";
    std::size_t lowest = force.size();
    for (std::size_t k = 0; k < force.size(); ++k)
        if (std::isfinite(force[k]) && (lowest == force.size() || force[k] < force[lowest])) lowest = k;
    if (lowest < force.size())
        md += fmt::format("Lowest single value: {:.3f} N at a = {:.3f}.\n", force[lowest], a[lowest]);
    if (detail::finite_pairs(a, force) >= 3) {
        const io::quadratic_fit f = io::fit_quadratic(a, force);
        const double at = detail::fitted_minimum_at(f);
        md += fmt::format("Fitted quadratic (red in Figure 9): F(a) = {:.4g} + {:.4g} a + {:.4g} a^2, lowest on [0, 1] "
                          "at a = {:.2f} ({:.3f} N){}.\n",
                          f.c0, f.c1, f.c2, at, f(at),
                          at >= 0.2 && at <= 0.8 ? ", inside the mixing range as in the paper"
                                                 : ", outside the mixing range [0.2, 0.8] named by the paper");
    } else {
        md += "Too few agglomerates with a breakage for a fitted quadratic.\n";
    }
    if (detail::finite_pairs(a, energy) >= 3) {
        const io::quadratic_fit e = io::fit_quadratic(a, energy);
        md += fmt::format("\nBreakage energy (paper: increases almost linearly with a): the fitted quadratic goes from "
                          "{:.1f} J/kg at a = 0 over {:.1f} at a = 0.5 to {:.1f} at a = 1.\n",
                          e(0.0), e(0.5), e(1.0));
    }

    if (!ctx.failures.empty()) {
        md += "\n## Failed agglomerates\n\n";
        for (const auto& [index, what] : ctx.failures) md += fmt::format("- {}: {}\n", index, what);
    }
    if (!ctx.missing.empty() && ctx.missing.size() < ctx.planned) {
        md += fmt::format("\n{} planned agglomerates have no result here (other shards, not chosen by --indices, or not "
                          "yet run); merge the shards with agglo-study --merge.\n", ctx.missing.size());
    }
    return md;
}

}  // namespace agglo::study

// Paired comparison of two studies of the same agglomerates (the same master seed: agglomerate i is the same in
// both), for choosing numerical settings: is a cheaper study's report within the statistical error of a reference
// study's (every band mean of the report within its statistical error of a run at the paper's settings)?
//
// For each statistic of the report (study_report.hpp: maximum force, breakage energy and deformation at the primary
// breakage in the bands a in [0, 0.2], [0.2, 0.8], [0.8, 1]; fragment volume fractions and damage ratio over all a;
// the share of agglomerates that break, per band):
//   reference     band mean over the reference's agglomerates with a value, and its statistical error SE = SD / sqrt(n)
//   candidate     the same for the candidate
//   shift         candidate mean - reference mean, and shift / SE_ref; "within" when |shift| <= SE_ref
//   paired        mean and standard error of candidate - reference over the agglomerates with a value in both: the
//                 bias of the settings with the scatter between agglomerates taken out, far sharper than the shift
//                 when the two studies share agglomerates
//   bias bound    (|paired mean| + 2 SE_paired) / band error, where the band error is the SE of the band mean of the
//                 study with more values there: the paired bias's upper 95 % bound in units of the whole study's
//                 statistical error. Below 1, the candidate's band mean is shown to be within the error; with a
//                 reference of chosen agglomerates (agglo-study --indices) this is the test that can pass, since
//                 its band means are of a few agglomerates. Pooled rows over all a (force, energy, deformation)
//                 give the sharpest bound and take no part in the verdict on the report.
//   pairs needed  (2 SD_paired / band error)^2: how many pairs would bound a bias of zero below one band error; where
//                 breakage is chaotic, SD_paired is as large as the scatter between agglomerates, and this is about
//                 four times the whole study's count
// And, per band and over all a, the deformation at breakage with the runs that do not break counted as censored
// (above the study's last deformation, study.json's max_deformation; stats/censored_paired_median.hpp): the median
// of candidate / reference - 1 over every pair that breaks in either study, its 95 % interval and the sign test. The
// share that breaks and the deformation at breakage are then one statistic, and no pair is left out for how it
// came out in one of the two.
// And, where both studies have their curves (compare_curves), the paired force at 10, 15 and 20 % deformation: the
// load path before breakage, which is hardly chaotic and so shows a bias of the law or its integration sharply; and
// the deformation at which the force collapses (compare_collapse), censored likewise: whether the load-bearing
// structure fails earlier, whether or not bonds still join its pieces.
// Rows are matched by index; a pair whose seeds differ is refused (two different studies). Cost: O(rows) per
// statistic.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/core/linear_interpolation.hpp"
#include "agglo/experiments/uniaxial_compression.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/stats/censored_paired_median.hpp"
#include "agglo/stats/summary_statistics.hpp"
#include "agglo/app/study/study_record.hpp"

namespace agglo::study {

struct compared_statistic {
    std::string column;  // results.csv column; "breakage_detected" is the share that breaks
    double a_lo = 0.0, a_hi = 1.0;
    summary_statistics reference, candidate, paired_difference;

    [[nodiscard]] double shift() const { return candidate.mean() - reference.mean(); }
    [[nodiscard]] double shift_in_errors() const { return shift() / reference.sem(); }
    // |shift| <= SE_ref; false when either side has fewer than two values (no error to compare with).
    [[nodiscard]] bool within_error() const {
        return reference.count() >= 2 && candidate.count() >= 1 && std::abs(shift()) <= reference.sem();
    }
    [[nodiscard]] double band_error() const {
        return (candidate.count() > reference.count() ? candidate : reference).sem();
    }
    [[nodiscard]] double paired_relative() const { return paired_difference.mean() / reference.mean(); }
    // NaN with fewer than two pairs; 0 for pairs that agree exactly, even where every value is the same (a band
    // in which all break has a band error of 0 in its share broken), and infinite where they differ there.
    [[nodiscard]] double bias_bound_in_band_errors() const {
        if (paired_difference.count() < 2) return std::numeric_limits<double>::quiet_NaN();
        const double bound = std::abs(paired_difference.mean()) + 2.0 * paired_difference.sem();
        return bound == 0.0 ? 0.0 : bound / band_error();
    }
    [[nodiscard]] double pairs_needed() const {
        if (paired_difference.count() < 2) return std::numeric_limits<double>::quiet_NaN();
        if (paired_difference.sd() == 0.0) return 0.0;
        const double ratio = 2.0 * paired_difference.sd() / band_error();
        return std::ceil(ratio * ratio);
    }
};

// The deformation at breakage of one band, the runs that do not break as censored.
struct censored_deformation {
    double a_lo = 0.0, a_hi = 1.0;
    censored_median relative;  // of candidate / reference - 1, over the band's pairs that break in either study
    std::size_t broken_in_reference_only = 0, broken_in_candidate_only = 0, broken_in_neither = 0;

    [[nodiscard]] bool consistent_with_zero() const { return relative.ci_lo <= 0.0 && 0.0 <= relative.ci_hi; }
};

// The force at one deformation before breakage, paired over one band: candidate / reference - 1.
struct curve_point_comparison {
    double a_lo = 0.0, a_hi = 1.0, deformation = 0.0;
    summary_statistics relative;
};

// The last deformation of each study's runs (its max_deformation): a run not broken there breaks above it.
struct deformation_limits {
    double reference = compression_params{}.max_deformation;
    double candidate = compression_params{}.max_deformation;
};

struct study_comparison {
    std::vector<compared_statistic> statistics;  // the report's
    std::vector<compared_statistic> pooled;      // force, energy and deformation over all a: paired bias only
    std::vector<censored_deformation> deformation;  // per band of the report, then over all a
    std::vector<curve_point_comparison> curves;     // compare_curves(), where both studies have their curves
    std::vector<censored_deformation> collapse;     // compare_collapse(), likewise; "broken" there is "collapsed"
    deformation_limits limits;
    std::size_t paired_rows = 0;  // agglomerates present in both studies

    [[nodiscard]] bool all_within_error() const {
        for (const auto& s : statistics)
            if (!s.within_error()) return false;
        return !statistics.empty();
    }
};

struct statistic_spec {
    const char* column;
    double a_lo, a_hi;
};

// The report's statistics (study_report.hpp), band by band.
[[nodiscard]] inline std::vector<statistic_spec> report_statistics() {
    std::vector<statistic_spec> s;
    for (const char* column : {"max_force_before_break_N", "breakage_energy_J_per_kg", "deformation_at_break",
                               "breakage_detected"})
        for (const auto& [lo, hi] : {std::pair{0.0, 0.2}, std::pair{0.2, 0.8}, std::pair{0.8, 1.0}})
            s.push_back({column, lo, hi});
    for (const char* column : {"largest_fragment_volume_fraction", "second_fragment_volume_fraction",
                               "rest_volume_fraction", "damage_ratio"})
        s.push_back({column, 0.0, 1.0});
    return s;
}

[[nodiscard]] inline std::vector<statistic_spec> pooled_statistics() {
    return {{"max_force_before_break_N", 0.0, 1.0}, {"breakage_energy_J_per_kg", 0.0, 1.0},
            {"deformation_at_break", 0.0, 1.0}};
}

namespace detail {

// For each reference row, the candidate row of the same agglomerate (the candidate's row count where there is none).
// Refuses two different studies: the same index with another seed.
[[nodiscard]] inline std::vector<std::size_t> partners(const io::csv_table& reference, const io::csv_table& candidate) {
    const auto ref_index = reference.column("index"), cand_index = candidate.column("index");
    const auto ref_seed = reference.column("seed"), cand_seed = candidate.column("seed");
    std::map<double, std::size_t> candidate_row;
    for (std::size_t k = 0; k < cand_index.size(); ++k) candidate_row[cand_index[k]] = k;
    std::vector<std::size_t> partner(ref_index.size(), cand_index.size());
    for (std::size_t k = 0; k < ref_index.size(); ++k) {
        const auto it = candidate_row.find(ref_index[k]);
        if (it == candidate_row.end()) continue;
        if (cand_seed[it->second] != ref_seed[k])
            throw error(fmt::format("agglomerate {} has seed {} in the reference and {} in the candidate: not the same "
                                    "study (use the same --seed)",
                                    ref_index[k], ref_seed[k], cand_seed[it->second]));
        partner[k] = it->second;
    }
    return partner;
}

// The bands of the report, then all a.
inline constexpr std::array<std::array<double, 2>, 4> comparison_bands = {
    {{0.0, 0.2}, {0.2, 0.8}, {0.8, 1.0}, {0.0, 1.0}}};

// One pair's values as intervals: the reference's, then the candidate's.
struct interval_pair {
    value_interval reference, candidate;
};

// Per band of comparison_bands: the censored median of candidate / reference - 1 over the pairs (one per reference
// row, none where a side is unknown) in which either value is known exactly, and the count of each kind of pair.
// An open interval (lo, inf) is a run in which the event (a breakage, a collapse) did not come by lo.
[[nodiscard]] inline std::vector<censored_deformation> censored_bands(std::span<const double> mixing_ratio,
                                                                      const std::vector<std::optional<interval_pair>>& pairs) {
    std::vector<censored_deformation> out;
    for (const auto& [lo, hi] : comparison_bands) {
        censored_deformation band{lo, hi, {}};
        std::vector<value_interval> differences;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            if (!pairs[k] || mixing_ratio[k] < lo || mixing_ratio[k] > hi) continue;
            const bool r_came = pairs[k]->reference.hi < std::numeric_limits<double>::infinity();
            const bool c_came = pairs[k]->candidate.hi < std::numeric_limits<double>::infinity();
            band.broken_in_reference_only += r_came && !c_came;
            band.broken_in_candidate_only += c_came && !r_came;
            // Neither run's event by its limit says nothing of which comes first; like the sign test, the interval
            // leaves such pairs out, so that it estimates the median over the agglomerates with the event in either.
            if (!r_came && !c_came) {
                ++band.broken_in_neither;
                continue;
            }
            differences.push_back(relative_difference(pairs[k]->candidate, pairs[k]->reference));
        }
        band.relative = median_of_intervals(differences);
        out.push_back(band);
    }
    return out;
}

}  // namespace detail

[[nodiscard]] inline study_comparison compare_studies(const io::csv_table& reference, const io::csv_table& candidate,
                                                      deformation_limits limits = {},
                                                      const std::vector<statistic_spec>& specs = report_statistics(),
                                                      const std::vector<statistic_spec>& pooled = pooled_statistics()) {
    const auto ref_index = reference.column("index"), cand_index = candidate.column("index");
    const auto ref_a = reference.column("mixing_ratio"), cand_a = candidate.column("mixing_ratio");
    for (const double limit : {limits.reference, limits.candidate})
        if (!(limit > 0.0 && limit < 1.0)) throw invalid_parameter("max_deformation", limit, "(0, 1)");
    study_comparison out;
    out.limits = limits;
    const std::vector<std::size_t> partner = detail::partners(reference, candidate);
    for (const std::size_t p : partner) out.paired_rows += p < cand_index.size();
    const auto compare_one = [&](const statistic_spec& spec) {
        const auto ref_y = reference.column(spec.column), cand_y = candidate.column(spec.column);
        compared_statistic s{spec.column, spec.a_lo, spec.a_hi, {}, {}, {}};
        const auto in_band = [&](double a) { return a >= spec.a_lo && a <= spec.a_hi; };
        for (std::size_t k = 0; k < cand_y.size(); ++k)
            if (in_band(cand_a[k]) && std::isfinite(cand_y[k])) s.candidate.add(cand_y[k]);
        for (std::size_t k = 0; k < ref_y.size(); ++k) {
            if (!in_band(ref_a[k]) || !std::isfinite(ref_y[k])) continue;
            s.reference.add(ref_y[k]);
            if (partner[k] < cand_y.size() && std::isfinite(cand_y[partner[k]]))
                s.paired_difference.add(cand_y[partner[k]] - ref_y[k]);
        }
        return s;
    };
    for (const statistic_spec& spec : specs) out.statistics.push_back(compare_one(spec));
    for (const statistic_spec& spec : pooled) out.pooled.push_back(compare_one(spec));

    const auto ref_broken = reference.column("breakage_detected"), cand_broken = candidate.column("breakage_detected");
    const auto ref_d = reference.column("deformation_at_break"), cand_d = candidate.column("deformation_at_break");
    // The interval a run's deformation at breakage lies in; none for a run that failed or left no deformation.
    const auto seen = [](double broken, double d, double limit) -> std::optional<value_interval> {
        if (broken == 0.0) return value_interval{limit, std::numeric_limits<double>::infinity()};
        if (broken == 1.0 && std::isfinite(d) && d > 0.0) return value_interval{d, d};
        return std::nullopt;
    };
    std::vector<std::optional<detail::interval_pair>> pairs(ref_index.size());
    for (std::size_t k = 0; k < ref_index.size(); ++k) {
        if (partner[k] == cand_index.size()) continue;
        const auto r = seen(ref_broken[k], ref_d[k], limits.reference);
        const auto c = seen(cand_broken[partner[k]], cand_d[partner[k]], limits.candidate);
        if (r && c) pairs[k] = detail::interval_pair{*r, *c};
    }
    out.deformation = detail::censored_bands(ref_a, pairs);
    return out;
}

// The force at a fixed deformation (displacement / initial height), interpolated linearly between samples; NaN
// where the curve does not reach it.
[[nodiscard]] inline double force_at_deformation(const study_curve& c, double deformation, double initial_height) {
    return interpolate_linear(c.displacement_m, c.force_N, deformation * initial_height);
}

namespace detail {

// Calls visit(k, reference curve, candidate curve) for each reference row k whose agglomerate both studies have,
// with a positive initial height and both curves.
template <class Visit>
void for_each_curve_pair(const io::csv_table& reference, const io::csv_table& candidate,
                         const curve_source& reference_curves, const curve_source& candidate_curves, Visit&& visit) {
    const std::vector<std::size_t> partner = partners(reference, candidate);
    const auto index = reference.column("index"), a = reference.column("mixing_ratio");
    const auto height = reference.column("initial_height_m");
    for (std::size_t k = 0; k < index.size(); ++k) {
        if (partner[k] == candidate.rows() || !(height[k] > 0.0)) continue;
        const auto i = static_cast<std::uint64_t>(index[k]);
        const auto r = reference_curves(i, a[k]);
        const auto c = r ? candidate_curves(i, a[k]) : std::nullopt;
        if (r && c) visit(k, *r, *c);
    }
}

}  // namespace detail

// Paired force at the deformations of curve_deformations, per band and over all a: the load path before breakage.
// Unlike the breakage measures it is hardly chaotic (at the paper's settings a run and its twin agree to 0.1 % at
// 10 % and 1 % at 15 %; docs/accuracy.md), so a few dozen pairs resolve a bias of a per cent or two in the law or
// its integration. Pairs without both curves, or whose reference force there is not positive, are left out.
inline constexpr std::array<double, 3> curve_deformations = {0.10, 0.15, 0.20};

[[nodiscard]] inline std::vector<curve_point_comparison> compare_curves(const io::csv_table& reference,
                                                                        const io::csv_table& candidate,
                                                                        const curve_source& reference_curves,
                                                                        const curve_source& candidate_curves) {
    const auto a = reference.column("mixing_ratio"), height = reference.column("initial_height_m");
    std::vector<curve_point_comparison> out;
    for (const auto& [lo, hi] : detail::comparison_bands)
        for (const double e : curve_deformations) out.push_back({lo, hi, e, {}});
    detail::for_each_curve_pair(reference, candidate, reference_curves, candidate_curves,
                                [&](std::size_t k, const study_curve& r, const study_curve& c) {
                                    for (auto& row : out) {
                                        if (a[k] < row.a_lo || a[k] > row.a_hi) continue;
                                        const double fr = force_at_deformation(r, row.deformation, height[k]);
                                        const double fc = force_at_deformation(c, row.deformation, height[k]);
                                        if (fr > 0.0 && std::isfinite(fc)) row.relative.add(fc / fr - 1.0);
                                    }
                                });
    return out;
}

// Where the agglomerate stops carrying the load, from its force curve alone: the first deformation at which the
// force, averaged over collapse_window of the initial height, falls below collapse_fraction of the largest such
// average before it, counted once that average has reached collapse_fraction of the curve's largest (the wall's
// first touches bounce). Unlike the primary breakage it does not ask whether bonds still join the pieces: at the
// paper's settings agglomerate 207 of the study carries 1 % of its peak force from 31 % deformation on while 18
// intact bonds still join the two pieces that a faster wall separates (docs/benchmarks.md, "After the peak"), and
// never breaks by the criterion. A curve that does not collapse gives (its last deformation, inf); one with fewer
// than two samples or no positive force, nothing. Cost: O(samples).
inline constexpr double collapse_fraction = 0.5;
inline constexpr double collapse_window = 0.005;

[[nodiscard]] inline std::optional<value_interval> force_collapse(const study_curve& c, double initial_height) {
    const std::size_t n = std::min(c.displacement_m.size(), c.force_N.size());
    if (n < 2 || !(initial_height > 0.0)) return std::nullopt;
    const double half_window = 0.5 * collapse_window * initial_height;
    std::vector<double> mean(n);
    double sum = 0.0;
    std::size_t lo = 0, hi = 0;  // the samples within half_window of sample k: [lo, hi)
    for (std::size_t k = 0; k < n; ++k) {
        while (hi < n && c.displacement_m[hi] <= c.displacement_m[k] + half_window) sum += c.force_N[hi++];
        while (c.displacement_m[lo] < c.displacement_m[k] - half_window) sum -= c.force_N[lo++];
        mean[k] = sum / static_cast<double>(hi - lo);
    }
    const double largest = *std::max_element(mean.begin(), mean.end());
    if (!(largest > 0.0)) return std::nullopt;
    double running = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        running = std::max(running, mean[k]);
        if (running >= collapse_fraction * largest && mean[k] < collapse_fraction * running) {
            const double d = c.displacement_m[k] / initial_height;
            return value_interval{d, d};
        }
    }
    return value_interval{c.displacement_m[n - 1] / initial_height, std::numeric_limits<double>::infinity()};
}

// The deformation at the force's collapse (force_collapse), paired per band with the curves that do not collapse
// censored, as the deformation at breakage is: whether the load-bearing structure fails earlier, apart from whether
// the fragments' bonds have all let go. Pairs without both curves are left out.
[[nodiscard]] inline std::vector<censored_deformation> compare_collapse(const io::csv_table& reference,
                                                                        const io::csv_table& candidate,
                                                                        const curve_source& reference_curves,
                                                                        const curve_source& candidate_curves) {
    const auto a = reference.column("mixing_ratio"), height = reference.column("initial_height_m");
    std::vector<std::optional<detail::interval_pair>> pairs(a.size());
    detail::for_each_curve_pair(reference, candidate, reference_curves, candidate_curves,
                                [&](std::size_t k, const study_curve& r, const study_curve& c) {
                                    const auto rc = force_collapse(r, height[k]), cc = force_collapse(c, height[k]);
                                    if (rc && cc) pairs[k] = detail::interval_pair{*rc, *cc};
                                });
    return detail::censored_bands(a, pairs);
}

// comparison.md: one row per statistic, the verdict first.
[[nodiscard]] inline std::string comparison_report(const study_comparison& c, const std::string& reference_name,
                                                   const std::string& candidate_name) {
    std::size_t within = 0;
    for (const auto& s : c.statistics) within += s.within_error();
    std::string md = "# agglo-study comparison\n\n";
    md += fmt::format("Reference `{}`, candidate `{}`, {} agglomerates in both. {} of {} statistics of the candidate "
                      "lie within the statistical error of the reference's band mean (|shift| <= SD / sqrt(n)){}.\n\n",
                      reference_name, candidate_name, c.paired_rows, within, c.statistics.size(),
                      c.all_within_error() ? ": the candidate reproduces the reference's report" : "");
    md += "The paired difference (candidate - reference on the same agglomerates) estimates the bias of the "
          "candidate's settings with the scatter between agglomerates taken out; +- is its standard error.\n\n"
          "| statistic | a | reference: mean +- SE (n) | candidate: mean (n) | shift / SE | within | paired difference "
          "(n) |\n| --- | --- | --- | --- | --- | --- | --- |\n";
    const auto cell = [](const summary_statistics& s, bool with_error) {
        if (s.count() == 0) return std::string("n/a");
        if (!with_error || s.count() < 2) return fmt::format("{:.4g} ({})", s.mean(), s.count());
        return fmt::format("{:.4g} +- {:.2g} ({})", s.mean(), s.sem(), s.count());
    };
    const auto name = [](const compared_statistic& s) {
        return s.column == "breakage_detected" ? std::string("share broken") : s.column;
    };
    for (const auto& s : c.statistics) {
        const double z = s.shift_in_errors();
        md += fmt::format("| {} | [{:g}, {:g}] | {} | {} | {} | {} | {} |\n", name(s), s.a_lo, s.a_hi,
                          cell(s.reference, true), cell(s.candidate, false),
                          std::isfinite(z) ? fmt::format("{:+.2f}", z) : "n/a", s.within_error() ? "yes" : "**no**",
                          cell(s.paired_difference, true));
    }
    std::size_t bounded = 0, bounds = 0;
    std::string rows;
    const auto bias_row = [&](const compared_statistic& s) {
        const double bound = s.bias_bound_in_band_errors(), relative = s.paired_relative();
        if (!std::isnan(bound)) {
            ++bounds;
            bounded += bound < 1.0;
        }
        const double band = s.band_error();
        const double needed = s.pairs_needed();
        rows += fmt::format("| {} | [{:g}, {:g}] | {} | {} | {} | {} | {} |\n", name(s), s.a_lo, s.a_hi,
                            cell(s.paired_difference, true),
                            std::isfinite(relative) ? fmt::format("{:+.1f} %", 100.0 * relative) : "n/a",
                            std::isfinite(band) ? fmt::format("{:.2g} ({})", band,
                                                              std::max(s.reference.count(), s.candidate.count()))
                                                : "n/a",
                            !std::isnan(bound) ? fmt::format("{:.2f}{}", bound, bound < 1.0 ? "" : " **>= 1**")
                                                 : "n/a",
                            !std::isnan(needed) ? fmt::format("{:.0f}", needed) : "n/a");
    };
    for (const auto& s : c.statistics) bias_row(s);
    for (const auto& s : c.pooled) bias_row(s);
    md += fmt::format("\n## Paired bias\n\nThe band error is the SE of the band mean of the study with more values in "
                      "the band. The bound, (|paired mean| + 2 SE) / band error, is the bias's upper 95 % bound in "
                      "band errors: below 1, the candidate's band mean is within the statistical error even where "
                      "the reference holds only a few chosen agglomerates. {} of {} bounds are below 1. The rows "
                      "over a in [0, 1] pool the bands. Pairs needed, (2 SD_paired / band error)^2, is how many "
                      "pairs would bound a bias of zero below 1.\n\n| statistic | a | paired difference (n) | of the "
                      "reference mean | band error (n) | bias bound / band error | pairs needed |\n| --- | --- | "
                      "--- | --- | --- | --- | --- |\n",
                      bounded, bounds);
    md += rows;
    md += fmt::format("\n## Deformation at breakage, with the runs that do not break\n\nA run that does not break by "
                      "its study's last deformation (reference {:g}, candidate {:g}) breaks above it, and counts as "
                      "that interval: the share that breaks is part of this statistic. Pairs in which neither breaks "
                      "are left out, as they say nothing of which breaks first. The median of candidate / reference "
                      "- 1 lies in the range given (one value where no censored pair decides it); the interval "
                      "covers the median over the agglomerates that break in either study with at least 95 % "
                      "confidence (order statistics); the sign test counts the pairs known to differ each way.\n\n"
                      "| a | pairs | broken in reference only : candidate only : neither | candidate lower : higher | "
                      "sign test p | median | 95 % interval | consistent with 0 |\n| --- | --- | --- | --- | --- | "
                      "--- | --- | --- |\n",
                      c.limits.reference, c.limits.candidate);
    const auto percent = [](double x) {
        return std::isfinite(x) ? fmt::format("{:+.1f} %", 100.0 * x) : fmt::format("{}", x);
    };
    const auto censored_rows = [&](const std::vector<censored_deformation>& bands) {
        for (const auto& d : bands) {
            const auto& m = d.relative;
            const std::string median = m.count == 0                  ? std::string("n/a")
                                       : m.median_lo == m.median_hi ? percent(m.median_lo)
                                                                    : percent(m.median_lo) + " to " + percent(m.median_hi);
            md += fmt::format("| [{:g}, {:g}] | {} | {} : {} : {} | {} : {} | {:.2g} | {} | [{}, {}] | {} |\n", d.a_lo,
                              d.a_hi, m.count, d.broken_in_reference_only, d.broken_in_candidate_only,
                              d.broken_in_neither, m.below, m.above, m.sign_test_p, median, percent(m.ci_lo),
                              percent(m.ci_hi), m.count == 0 ? "n/a" : d.consistent_with_zero() ? "yes" : "**no**");
        }
    };
    censored_rows(c.deformation);
    if (!c.curves.empty()) {
        md += "\n## Force before breakage at fixed deformations\n\nThe force at a deformation (displacement / initial "
              "height), candidate / reference - 1 on the same agglomerates, mean +- SE. Unlike the breakage measures "
              "this is hardly chaotic (a paper-setting run and its twin agree to 0.1 % at 10 % and 1 % at 15 %), so "
              "it shows a bias in the load path that the pairs above cannot resolve.\n\n| a | deformation | pairs | "
              "force difference |\n| --- | --- | --- | --- |\n";
        for (const auto& p : c.curves)
            md += fmt::format("| [{:g}, {:g}] | {:g} | {} | {} |\n", p.a_lo, p.a_hi, p.deformation, p.relative.count(),
                              p.relative.count() < 2 ? std::string("n/a")
                                                     : fmt::format("{:+.2f} +- {:.2f} %", 100.0 * p.relative.mean(),
                                                                   100.0 * p.relative.sem()));
    }
    if (!c.collapse.empty()) {
        md += fmt::format("\n## Deformation at the force's collapse\n\nWhere the force, averaged over {:g} % of the "
                          "initial height, first falls below {:g} % of its largest value before (force_collapse in "
                          "app/study/study_comparison.hpp): where the agglomerate stops carrying the load, whether or not "
                          "bonds still join its pieces. Counted as the deformation at breakage is above, a curve that "
                          "does not collapse as censored at its end.\n\n| a | pairs | collapsed in reference only : "
                          "candidate only : neither | candidate lower : higher | sign test p | median | 95 % interval | "
                          "consistent with 0 |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
                          100.0 * collapse_window, 100.0 * collapse_fraction);
        censored_rows(c.collapse);
    }
    return md;
}

}  // namespace agglo::study

// The paired comparison of two studies (study/study_comparison.hpp) on results tables built here: a candidate equal
// to the reference is within error everywhere with zero paired difference; one whose forces are 5 % higher on the
// agglomerates with a < 0.2 fails exactly that band, and its paired difference is those 5 %; studies of
// other seeds are refused. A reference of chosen agglomerates (agglo-study --indices) bounds a candidate's bias in
// units of the whole study's band error.
#include <catch2/catch.hpp>

#include <agglo/app/study/study_comparison.hpp>

#include <fmt/format.h>

#include <cmath>
#include <string>

namespace {

// index, seed, mixing_ratio and the report's columns; agglomerate k has a = (k + 0.5) / n and a force that scatters
// by +-10 % around 200 N, so that each band's SE is a few newtons.
std::string results(int n, double force_factor_below_02, double seed_offset = 0.0, int keep_every = 1,
                    double force_factor = 1.0) {
    std::string csv = "index,seed,mixing_ratio,max_force_before_break_N,breakage_energy_J_per_kg,deformation_at_break,"
                      "breakage_detected,largest_fragment_volume_fraction,second_fragment_volume_fraction,"
                      "rest_volume_fraction,damage_ratio\n";
    for (int k = 0; k < n; k += keep_every) {
        const double a = (k + 0.5) / n;
        const double scatter = 1.0 + 0.1 * std::sin(7.0 * k);
        const double force = 200.0 * scatter * force_factor * (a < 0.2 ? force_factor_below_02 : 1.0);
        const bool broken = k % 9 != 4;
        csv += std::to_string(k) + "," + std::to_string(1000 + k + seed_offset) + "," + std::to_string(a) + "," +
               (broken ? std::to_string(force) : "nan") + ",700,0.3," + (broken ? "1" : "0") + ",0.48,0.34,0.18,0.2\n";
    }
    return csv;
}

}  // namespace

TEST_CASE("study comparison: a copy is within error everywhere, a 5 % bias below a = 0.2 is found there alone") {
    const auto reference = agglo::io::csv_table::parse(results(60, 1.0));
    const auto same = agglo::study::compare_studies(reference, reference);
    CHECK(same.paired_rows == 60);
    CHECK(same.all_within_error());
    for (const auto& s : same.statistics) CHECK(s.paired_difference.mean() == 0.0);

    const auto biased = agglo::study::compare_studies(reference, agglo::io::csv_table::parse(results(60, 1.05)));
    for (const auto& s : biased.statistics) {
        INFO(s.column << " [" << s.a_lo << ", " << s.a_hi << "]: shift / SE " << s.shift_in_errors());
        const bool low_force = s.column == "max_force_before_break_N" && s.a_hi == 0.2;
        CHECK(s.within_error() != low_force);
        // std::to_string writes six decimals: the paired difference is 5 % of the mean to 1e-6.
        if (low_force) CHECK(s.paired_difference.mean() == Approx(0.05 * s.reference.mean()).epsilon(1e-6));
    }
    CHECK_FALSE(biased.all_within_error());
    const std::string md = agglo::study::comparison_report(biased, "paper", "fast");
    CHECK_THAT(md, Catch::Contains("of 16 statistics") && Catch::Contains("**no**") && Catch::Contains("share broken"));
}

TEST_CASE("study comparison: studies of other agglomerates are refused, missing ones are left out") {
    const auto reference = agglo::io::csv_table::parse(results(20, 1.0));
    CHECK_THROWS_WITH(agglo::study::compare_studies(reference, agglo::io::csv_table::parse(results(20, 1.0, 7.0))),
                      Catch::Contains("same --seed"));
    const auto fewer = agglo::study::compare_studies(reference, agglo::io::csv_table::parse(results(10, 1.0)));
    CHECK(fewer.paired_rows == 10);
}

TEST_CASE("study comparison: chosen agglomerates bound the bias of a whole study in its band errors") {
    const auto whole = agglo::io::csv_table::parse(results(120, 1.0));
    const auto chosen = agglo::io::csv_table::parse(results(120, 1.0, 0.0, 3));
    const auto same = agglo::study::compare_studies(chosen, whole);
    CHECK(same.paired_rows == 40);
    REQUIRE(same.pooled.size() == 3);
    for (const auto* group : {&same.statistics, &same.pooled})
        for (const auto& s : *group) {
            INFO(s.column << " [" << s.a_lo << ", " << s.a_hi << "]");
            // The band error is the whole study's, the side with three times the values.
            CHECK(s.band_error() == s.candidate.sem());
            CHECK(s.bias_bound_in_band_errors() == 0.0);
            CHECK(s.pairs_needed() == 0.0);
        }

    // Forces 5 % higher everywhere: the paired difference is 10 N with an SE near 0.05 x 14 N / sqrt(36), while the
    // pooled band error is about 14 N / sqrt(107) = 1.4 N, so the force bounds exceed 1 by far; the unbiased
    // columns stay at 0.
    const auto biased = agglo::study::compare_studies(chosen, agglo::io::csv_table::parse(results(120, 1.0, 0.0, 1, 1.05)));
    for (const auto* group : {&biased.statistics, &biased.pooled})
        for (const auto& s : *group) {
            INFO(s.column << " [" << s.a_lo << ", " << s.a_hi << "]");
            if (s.column == "max_force_before_break_N") {
                CHECK(s.paired_relative() == Approx(0.05).epsilon(1e-5));
                CHECK(s.bias_bound_in_band_errors() > 2.0);
                // The paired SD is 5 % of the scatter: 2 x 0.05 x SD / (SD / sqrt(107)) is about 1.
                if (s.a_hi - s.a_lo == 1.0) CHECK((s.pairs_needed() >= 1.0 && s.pairs_needed() <= 3.0));
            } else {
                CHECK(s.bias_bound_in_band_errors() == 0.0);
            }
        }
    const std::string md = agglo::study::comparison_report(biased, "paper-chosen", "fast");
    CHECK_THAT(md, Catch::Contains("## Paired bias") && Catch::Contains("+5.0 %") && Catch::Contains("**>= 1**") &&
                       Catch::Contains("15 of 19 bounds are below 1"));
}

TEST_CASE("study comparison: where every agglomerate of the whole study's band breaks, a pair that differs has no bound") {
    agglo::study::compared_statistic s;
    s.column = "breakage_detected";
    for (int k = 0; k < 5; ++k) s.candidate.add(1.0);
    s.reference.add(1.0);
    s.reference.add(0.0);
    s.paired_difference.add(0.0);
    s.paired_difference.add(1.0);
    CHECK(s.band_error() == 0.0);
    CHECK(std::isinf(s.bias_bound_in_band_errors()));
    CHECK(std::isinf(s.pairs_needed()));
    agglo::study::compared_statistic agree = s;
    agree.paired_difference = {};
    agree.paired_difference.add(0.0);
    agree.paired_difference.add(0.0);
    CHECK(agree.bias_bound_in_band_errors() == 0.0);
    CHECK(agree.pairs_needed() == 0.0);
}

namespace {

// Agglomerate k's deformation at breakage scatters by +-8 % around 0.33; those above the study's last deformation
// limit do not break there (breakage_detected 0, no deformation), as in a study.
std::string censored_results(int n, double deformation_factor, double limit) {
    std::string csv = "index,seed,mixing_ratio,max_force_before_break_N,breakage_energy_J_per_kg,deformation_at_break,"
                      "breakage_detected,largest_fragment_volume_fraction,second_fragment_volume_fraction,"
                      "rest_volume_fraction,damage_ratio\n";
    for (int k = 0; k < n; ++k) {
        const double d = 0.33 * (1.0 + 0.08 * std::sin(3.0 * k)) * deformation_factor;
        const bool broken = d < limit;
        csv += std::to_string(k) + "," + std::to_string(1000 + k) + "," + std::to_string((k + 0.5) / n) + ",200,700," +
               (broken ? std::to_string(d) : "nan") + "," + (broken ? "1" : "0") + ",0.48,0.34,0.18,0.2\n";
    }
    return csv;
}

}  // namespace

// Deformations 6 % lower: a third of the reference's runs do not break by 0.35, and most of them break in the
// candidate. The pairs that broke in both give -6 % exactly; over all pairs the median's interval must exclude 0
// and the sign test must find the bias, with the pairs that break in one only counted on the right side.
TEST_CASE("study comparison: the deformation at breakage counts the runs that do not break as censored") {
    const auto reference = agglo::io::csv_table::parse(censored_results(90, 1.0, 0.35));
    const auto same = agglo::study::compare_studies(reference, reference);
    REQUIRE(same.deformation.size() == 4);
    for (const auto& d : same.deformation) {
        INFO("[" << d.a_lo << ", " << d.a_hi << "]");
        CHECK(d.broken_in_reference_only + d.broken_in_candidate_only == 0);
        CHECK(d.consistent_with_zero());
        CHECK(d.relative.below + d.relative.above == 0);
    }
    const auto& whole = same.deformation.back();
    CHECK(whole.broken_in_neither > 10);
    CHECK(whole.relative.count == 90 - whole.broken_in_neither);

    const auto earlier =
        agglo::study::compare_studies(reference, agglo::io::csv_table::parse(censored_results(90, 0.94, 0.35)));
    const auto& all = earlier.deformation.back();
    INFO("median [" << all.relative.median_lo << ", " << all.relative.median_hi << "], interval [" << all.relative.ci_lo
                    << ", " << all.relative.ci_hi << "], " << all.relative.below << " : " << all.relative.above);
    CHECK(all.broken_in_candidate_only > 10);
    CHECK(all.broken_in_reference_only == 0);
    CHECK(all.relative.above == 0);
    CHECK(all.relative.ci_hi == Approx(-0.06).margin(1e-5));
    CHECK_FALSE(all.consistent_with_zero());
    CHECK(all.relative.sign_test_p < 1e-9);
    const std::string md = agglo::study::comparison_report(earlier, "paper", "fast");
    CHECK(all.relative.count + all.broken_in_neither == 90);
    CHECK_THAT(md, Catch::Contains("## Deformation at breakage, with the runs that do not break") &&
                       Catch::Contains(fmt::format("| [0, 1] | {} |", all.relative.count)) &&
                       Catch::Contains("**no**"));

    CHECK_THROWS_AS(agglo::study::compare_studies(reference, reference, {0.35, 1.2}), agglo::invalid_parameter);
}

// Curves F = k x (reference) and 1.05 k x + a wiggle that both share (candidate): +5 % at every deformation and
// every band; a candidate curve that stops at 12 % counts at 10 % only, and a missing curve nowhere.
TEST_CASE("study comparison: the force at fixed deformations is paired on the curves") {
    const auto table = agglo::io::csv_table::parse(
        "index,seed,mixing_ratio,initial_height_m\n0,1000,0.1,0.008\n1,1001,0.5,0.008\n2,1002,0.9,0.008\n"
        "3,1003,0.95,0.008\n");
    const auto curve = [](std::uint64_t i, double a, double factor, double last) {
        agglo::study::study_curve c{i, a, {}, {}};
        for (double x = 0.0; x <= last * 0.008 + 1e-12; x += 8e-6) {
            c.displacement_m.push_back(x);
            c.force_N.push_back(factor * (2e4 * x + std::sin(1e4 * x)));
        }
        return c;
    };
    const agglo::study::curve_source reference = [&](std::uint64_t i, double a) {
        return std::optional<agglo::study::study_curve>(curve(i, a, 1.0, 0.35));
    };
    const agglo::study::curve_source candidate = [&](std::uint64_t i,
                                                     double a) -> std::optional<agglo::study::study_curve> {
        if (i == 3) return std::nullopt;
        return curve(i, a, 1.05, i == 2 ? 0.12 : 0.35);
    };
    const auto rows = agglo::study::compare_curves(table, table, reference, candidate);
    REQUIRE(rows.size() == 12);
    for (const auto& r : rows) {
        INFO("[" << r.a_lo << ", " << r.a_hi << "] at " << r.deformation);
        const bool high_a = r.a_lo == 0.8;
        const std::size_t expected = r.a_hi - r.a_lo == 1.0 ? (r.deformation == 0.10 ? 3 : 2)
                                     : high_a             ? (r.deformation == 0.10 ? 1 : 0)
                                                          : 1;
        CHECK(r.relative.count() == expected);
        if (expected > 0) CHECK(r.relative.mean() == Approx(0.05).epsilon(1e-9));
    }
    agglo::study::study_curve c = curve(0, 0.1, 1.0, 0.2);
    CHECK(agglo::study::force_at_deformation(c, 0.1, 0.008) == Approx(2e4 * 8e-4 + std::sin(8.0)).epsilon(1e-4));
    CHECK(std::isnan(agglo::study::force_at_deformation(c, 0.3, 0.008)));
    auto comparison = agglo::study::compare_studies(agglo::io::csv_table::parse(censored_results(10, 1.0, 0.35)),
                                                    agglo::io::csv_table::parse(censored_results(10, 1.0, 0.35)));
    comparison.curves = rows;
    CHECK_THAT(agglo::study::comparison_report(comparison, "paper", "fast"),
               Catch::Contains("## Force before breakage at fixed deformations") && Catch::Contains("+5.00 +- 0.00 %"));
}

namespace {

// A curve over a height of 8 mm, sampled every 8 um to `last`: F = 2e4 N/m x, but `peak` N at most, falling to
// 5 N from `collapse` on (none where collapse is beyond last), after three bounces of 3 N and ten samples of 0 at
// the first touch.
agglo::study::study_curve collapsing(std::uint64_t i, double a, double peak, double collapse, double last) {
    agglo::study::study_curve c{i, a, {}, {}};
    for (int k = 0; k * 8e-6 <= last * 0.008 + 1e-12; ++k) {
        const double x = k * 8e-6;
        c.displacement_m.push_back(x);
        c.force_N.push_back(k < 3 ? 3.0 : k < 13 ? 0.0 : x >= collapse * 0.008 ? 5.0 : std::min(peak, 2e4 * x));
    }
    return c;
}

}  // namespace

// The collapse is found within the half window on either side of a sudden drop; the first touch's bounces, a drop
// from a small early peak and a dip to above half the load are not collapses; a curve that keeps its load is
// censored at its end.
TEST_CASE("study comparison: the force's collapse is read from the curve alone") {
    using agglo::study::force_collapse;
    const double half_window = 0.5 * agglo::study::collapse_window;
    const auto sudden = force_collapse(collapsing(0, 0.5, 40.0, 0.25, 0.35), 0.008);
    REQUIRE(sudden);
    CHECK(sudden->lo == sudden->hi);
    CHECK(sudden->lo >= 0.25 - half_window);
    CHECK(sudden->lo <= 0.25 + half_window);

    const auto kept = force_collapse(collapsing(0, 0.5, 40.0, 0.5, 0.30), 0.008);
    REQUIRE(kept);
    CHECK(kept->lo == Approx(0.30).margin(1e-3));
    CHECK(std::isinf(kept->hi));

    // 15 N at 5 %, down to 5 N (a third of it) and up to 40 N, down to 25 N at 20 % and up to 50 N, collapse at 28 %.
    agglo::study::study_curve two_peaks{0, 0.5, {}, {}};
    for (int k = 0; k * 8e-6 <= 0.35 * 0.008; ++k) {
        const double e = k * 8e-6 / 0.008;
        two_peaks.displacement_m.push_back(k * 8e-6);
        two_peaks.force_N.push_back(e < 0.05   ? 300.0 * e
                                    : e < 0.06 ? 5.0
                                    : e < 0.20 ? std::min(40.0, 5.0 + 400.0 * (e - 0.06))
                                    : e < 0.21 ? 25.0
                                    : e < 0.28 ? std::min(50.0, 25.0 + 500.0 * (e - 0.21))
                                               : 2.0);
    }
    const auto late = force_collapse(two_peaks, 0.008);
    REQUIRE(late);
    CHECK(late->lo == Approx(0.28).margin(half_window));

    CHECK_FALSE(force_collapse(agglo::study::study_curve{0, 0.5, {0.0}, {1.0}}, 0.008));
    CHECK_FALSE(force_collapse(collapsing(0, 0.5, 40.0, 0.25, 0.35), 0.0));
}

// Candidates that collapse 6 % earlier on three agglomerates and not at all on the fourth: three lower, one known
// higher, one collapsed in the reference alone; a missing curve leaves its pair out.
TEST_CASE("study comparison: the force's collapse is paired, the curves that keep their load censored") {
    const auto table = agglo::io::csv_table::parse(
        "index,seed,mixing_ratio,initial_height_m\n0,1000,0.1,0.008\n1,1001,0.5,0.008\n2,1002,0.9,0.008\n"
        "3,1003,0.95,0.008\n4,1004,0.97,0.008\n");
    const agglo::study::curve_source reference = [](std::uint64_t i,
                                                    double a) -> std::optional<agglo::study::study_curve> {
        if (i == 4) return std::nullopt;
        return collapsing(i, a, 40.0, 0.25, 0.35);
    };
    const agglo::study::curve_source candidate = [](std::uint64_t i, double a) {
        return std::optional<agglo::study::study_curve>(
            i == 3 ? collapsing(i, a, 40.0, 0.5, 0.35) : collapsing(i, a, 40.0, 0.235, 0.255));
    };
    const auto bands = agglo::study::compare_collapse(table, table, reference, candidate);
    REQUIRE(bands.size() == 4);
    const auto& all = bands.back();
    CHECK(all.relative.count == 4);
    CHECK(all.relative.below == 3);
    CHECK(all.relative.above == 1);
    CHECK(all.broken_in_reference_only == 1);
    CHECK(all.broken_in_candidate_only == 0);
    CHECK(all.relative.median_lo == Approx(0.235 / 0.25 - 1.0).margin(0.02));
    CHECK(bands[0].relative.count == 1);
    CHECK(bands[2].relative.count == 2);

    auto comparison = agglo::study::compare_studies(agglo::io::csv_table::parse(censored_results(10, 1.0, 0.35)),
                                                    agglo::io::csv_table::parse(censored_results(10, 1.0, 0.35)));
    comparison.collapse = bands;
    CHECK_THAT(agglo::study::comparison_report(comparison, "paper", "fast"),
               Catch::Contains("## Deformation at the force's collapse") && Catch::Contains("| [0, 1] | 4 | 1 : 0 : 0 | 3 : 1 |"));
}

// The paired comparison of two studies (study/study_comparison.hpp) on results tables built here: a candidate equal
// to the reference is within error everywhere with zero paired difference; one whose forces are 5 % higher on the
// agglomerates with a < 0.2 fails exactly that band, and its paired difference is those 5 %; studies of
// other seeds are refused. A reference of chosen agglomerates (agglo-study --indices) bounds a candidate's bias in
// units of the whole study's band error.
#include <catch2/catch.hpp>

#include <agglo/study/study_comparison.hpp>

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

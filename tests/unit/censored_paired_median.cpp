// The median of interval-valued paired differences (stats/censored_paired_median.hpp): against the tabulated
// order-statistic interval and exact binomial tails, by Monte Carlo coverage with and without censoring, and on
// the case it exists for: a 6 % earlier breakage that right-censoring at F hides from the pairs that both broke.
#include <catch2/catch.hpp>

#include <agglo/core/error.hpp>
#include <agglo/stats/censored_paired_median.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();

// A value as a run at the censoring limit sees it: exact below, only "above the limit" from there.
agglo::value_interval seen_below(double x, double limit) {
    return x < limit ? agglo::value_interval{x, x} : agglo::value_interval{limit, inf};
}

std::vector<agglo::value_interval> exact(const std::vector<double>& d) {
    std::vector<agglo::value_interval> v;
    for (double x : d) v.push_back({x, x});
    return v;
}
}  // namespace

TEST_CASE("censored median: exact values give the sample median, the tabulated interval and the exact sign test") {
    std::vector<double> d;
    for (int k = 1; k <= 20; ++k) d.push_back(0.01 * k - 0.055);  // -0.045 .. 0.145, sorted
    const auto m = agglo::median_of_intervals(exact(d));
    CHECK(m.count == 20);
    CHECK(m.median_lo == Approx(0.5 * (d[9] + d[10])));
    CHECK(m.median_hi == m.median_lo);
    // n = 20 at 95 %: the 6th and 15th order statistics (P(B <= 5) = 0.0207, P(B <= 6) = 0.0577).
    CHECK(m.ci_lo == d[5]);
    CHECK(m.ci_hi == d[14]);
    // 5 below zero, 15 above: p = 2 P(B <= 5) = 2 * 21700 / 2^20.
    CHECK(m.below == 5);
    CHECK(m.above == 15);
    CHECK(m.sign_test_p == Approx(2.0 * 21700.0 / 1048576.0).epsilon(1e-12));
    CHECK(agglo::detail::binomial_half_cdf(600, 2000) < 1e-60);  // no underflow to NaN or to 0 of the sum's terms
    CHECK(agglo::detail::binomial_half_cdf(1000, 2000) == Approx(0.5 + 0.5 * 0.017838).epsilon(1e-4));
}

TEST_CASE("censored median: too few pairs give an unbounded interval, bad input a clear error") {
    const auto m = agglo::median_of_intervals(exact({0.1, 0.2, 0.3, 0.4, 0.5}));
    CHECK(m.ci_lo == -inf);  // n = 5: P(B <= 0) = 1/32 > 0.025
    CHECK(m.ci_hi == inf);
    CHECK(m.sign_test_p == Approx(2.0 / 32.0));
    CHECK(std::isnan(agglo::median_of_intervals({}).median_lo));
    CHECK_THROWS_AS(agglo::median_of_intervals(exact({0.1}), 1.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::median_of_intervals({{0.2, 0.1}}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::relative_difference({0.0, 1.0}, {0.3, 0.3}), agglo::invalid_parameter);
    const auto r = agglo::relative_difference({0.30, 0.30}, {0.35, inf});  // broke at 0.30, the other not by 0.35
    CHECK(r.lo == -1.0);
    CHECK(r.hi == Approx(0.30 / 0.35 - 1.0));
}

// 4000 samples of 30 pairs: the interval's coverage of the true median is at least 95 % less three Monte Carlo
// standard errors (sqrt(0.95 * 0.05 / 4000) = 0.34 %), for exact values and with a third of them censored.
TEST_CASE("censored median: the interval covers the true median at least as often as it says") {
    std::mt19937_64 rng(12345);
    std::normal_distribution<double> scatter(0.0, 0.1);
    const double shift = -0.06;  // the population median of the relative difference
    const int samples = 4000;
    int covered = 0, covered_censored = 0;
    for (int s = 0; s < samples; ++s) {
        std::vector<agglo::value_interval> plain, censored;
        for (int i = 0; i < 30; ++i) {
            const double reference = 0.30 + 0.04 * scatter(rng) / 0.1;
            const double candidate = reference * (1.0 + shift + scatter(rng));
            const double limit = 0.33;  // both runs stop here; above it the deformation at breakage is not seen
            plain.push_back(agglo::relative_difference({candidate, candidate}, {reference, reference}));
            censored.push_back(agglo::relative_difference(seen_below(candidate, limit), seen_below(reference, limit)));
        }
        const auto m = agglo::median_of_intervals(plain);
        covered += m.ci_lo <= shift && shift <= m.ci_hi;
        const auto c = agglo::median_of_intervals(censored);
        covered_censored += c.ci_lo <= shift && shift <= c.ci_hi;
    }
    INFO("coverage " << covered << " and, censored, " << covered_censored << " of " << samples);
    CHECK(covered >= (0.95 - 3 * 0.0034) * samples);
    CHECK(covered_censored >= (0.95 - 3 * 0.0034) * samples);
}

// 400 pairs near the censoring limit, a third of them censored: the interval over all of them holds the true shift
// and not zero, and the sign test finds the bias.
TEST_CASE("censored median: with right-censoring at F every pair counts, and a 6 % earlier breakage is found") {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> unit(0.0, 1.0);
    const double limit = 0.35, shift = -0.06;
    std::vector<agglo::value_interval> all;
    std::size_t censored = 0;
    for (int i = 0; i < 400; ++i) {
        const double reference = 0.34 + 0.03 * unit(rng);
        const double candidate = reference * (1.0 + shift + 0.05 * unit(rng));
        censored += candidate >= limit || reference >= limit;
        all.push_back(agglo::relative_difference(seen_below(candidate, limit), seen_below(reference, limit)));
    }
    const auto m = agglo::median_of_intervals(all);
    INFO(censored << " censored; median in [" << m.median_lo << ", " << m.median_hi << "], 95 % interval [" << m.ci_lo
                  << ", " << m.ci_hi << "]");
    CHECK(censored > 100);
    CHECK(m.ci_lo <= shift);
    CHECK(shift <= m.ci_hi);
    CHECK(m.ci_hi < 0.0);
    CHECK(m.below > 3 * m.above);
    CHECK(m.sign_test_p < 1e-6);
}

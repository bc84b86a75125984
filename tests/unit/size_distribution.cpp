#include <catch2/catch.hpp>

#include <agglo/sampling/size_distribution.hpp>

#include <cmath>

TEST_CASE("Eq. (1): mixing ratio and number fraction are inverse to each other") {
    const double r1 = 0.5e-3, r2 = 0.25e-3;
    for (double a : {0.0, 1e-6, 0.1, 0.25, 0.5, 0.75, 0.99, 1.0}) {
        const double p = agglo::number_fraction_from_mixing_ratio(a, r1, r2);
        CHECK(agglo::mixing_ratio_from_number_fraction(p, r1, r2) == Approx(a).margin(1e-15));
    }
    // With v1 = 8 v2, a = 0.5 means equal volumes, so one large sphere per eight small ones: p = 1/9.
    CHECK(agglo::number_fraction_from_mixing_ratio(0.5, r1, r2) == Approx(1.0 / 9.0).epsilon(1e-14));
    CHECK_THROWS_AS(agglo::number_fraction_from_mixing_ratio(1.1, r1, r2), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::number_fraction_from_mixing_ratio(-0.1, r1, r2), agglo::invalid_parameter);
}

TEST_CASE("two-point distribution draws the large radius with probability p") {
    agglo::two_point_radius_distribution dist(0.5e-3, 0.25e-3, 0.5);
    agglo::rng g(3);
    const int n = 200000;
    int large = 0;
    for (int i = 0; i < n; ++i) large += dist(g) == 0.5e-3;
    const double p = dist.number_fraction_large();
    const double sigma = std::sqrt(p * (1 - p) / n);  // binomial standard error; 5 sigma keeps false alarms ~1e-6
    CHECK(std::abs(large / double(n) - p) < 5 * sigma);
    CHECK_THROWS_AS(agglo::two_point_radius_distribution(0.25e-3, 0.5e-3, 0.5), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::two_point_radius_distribution(0.5e-3, -1.0, 0.5), agglo::invalid_parameter);
    CHECK(agglo::two_point_radius_distribution(0.5e-3, 0.25e-3, 0.0).max_radius() == 0.25e-3);
    CHECK(agglo::two_point_radius_distribution(0.5e-3, 0.25e-3, 1.0).min_radius() == 0.5e-3);
}

TEST_CASE("discrete distribution normalises its probabilities") {
    agglo::discrete_radius_distribution dist({1e-3, 2e-3, 3e-3}, {1, 2, 1});
    CHECK(dist.probability(1) == Approx(0.5));
    agglo::rng g(5);
    const int n = 100000;
    int middle = 0;
    for (int i = 0; i < n; ++i) middle += dist(g) == 2e-3;
    CHECK(std::abs(middle / double(n) - 0.5) < 5 * std::sqrt(0.25 / n));
    CHECK_THROWS_AS(agglo::discrete_radius_distribution({1e-3}, {0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::discrete_radius_distribution({1e-3, 2e-3}, {1}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::discrete_radius_distribution({-1e-3}, {1}), agglo::invalid_parameter);
}

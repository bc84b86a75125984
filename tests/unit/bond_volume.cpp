#include <catch2/catch.hpp>

#include <agglo/core/error.hpp>
#include <agglo/core/random.hpp>
#include <agglo/geometry/bond_volume.hpp>

#include <cmath>
#include <cstdint>
#include <numbers>

namespace {

struct monte_carlo_estimate {
    double volume;
    double sigma;  // standard error of the estimate
    std::uint64_t hits;
};

// Uniform points in the cylinder of radius rb between the centres (axis t in [0, D]); the bond is the part outside
// both spheres. Binomial count: V = p * pi rb^2 D with standard error pi rb^2 D sqrt(p (1 - p) / N).
monte_carlo_estimate monte_carlo_bond_volume(double D, double r1, double r2, double rb, std::uint64_t samples,
                                             std::uint64_t seed) {
    agglo::rng g(seed);
    std::uint64_t hits = 0;
    for (std::uint64_t k = 0; k < samples; ++k) {
        // Uniform in the disc by rejection from its square, then uniform along the axis.
        double x, y;
        do {
            x = g.uniform(-rb, rb);
            y = g.uniform(-rb, rb);
        } while (x * x + y * y > rb * rb);
        const double t = g.uniform(0.0, D);
        const double rho2 = x * x + y * y;
        const bool in_1 = rho2 + t * t <= r1 * r1;
        const bool in_2 = rho2 + (D - t) * (D - t) <= r2 * r2;
        hits += (!in_1 && !in_2) ? 1 : 0;
    }
    const double cylinder = std::numbers::pi * rb * rb * D;
    const double p = static_cast<double>(hits) / static_cast<double>(samples);
    return {p * cylinder, cylinder * std::sqrt(p * (1.0 - p) / static_cast<double>(samples)), hits};
}

}  // namespace

TEST_CASE("bond volume: closed form against Monte Carlo") {
    struct scenario {
        const char* name;
        double D, r1, r2, rb;
    };
    const double r = 2.5e-4;  // m
    // rho0 for the overlapping cases: lens circle radius sqrt(r1^2 - x^2), x = (D^2 + r1^2 - r2^2) / (2 D).
    const scenario cases[] = {
        {"separated, equal radii, k_b = 0.4", 2.2 * r, r, r, 0.4 * r},
        {"touching, equal radii", 2.0 * r, r, r, 0.4 * r},
        {"overlapping, lens circle inside the bond (rho0 = 0.22 r < r_b)", 1.95 * r, r, r, 0.4 * r},
        {"separated, unequal radii", 3.3 * r, 2.0 * r, r, 0.4 * r},
        {"overlapping, unequal radii", 2.9 * r, 2.0 * r, r, 0.6 * r},
        {"separated, r_b = min r (k_b = 1)", 2.5 * r, 1.5 * r, r, r},
        {"overlapping, r_b = min r", 1.9 * r, r, r, r},
        {"touching, unequal radii, r_b = min r", 3.0 * r, 2.0 * r, r, r},
    };
    std::uint64_t seed = 100;
    for (const scenario& c : cases) {
        INFO(c.name);
        const double exact = agglo::bond_volume(c.D, c.r1, c.r2, c.rb);
        const auto mc = monte_carlo_bond_volume(c.D, c.r1, c.r2, c.rb, 2'000'000, seed++);
        REQUIRE(exact > 0.0);
        REQUIRE(mc.hits > 1000);
        // 5 standard errors: a correct formula fails this with probability below 1e-6 per case (and the seeds are
        // fixed, so the test is deterministic); a wrong cap or lens term is off by far more.
        CHECK(std::abs(exact - mc.volume) < 5.0 * mc.sigma);
        CHECK(exact <= agglo::centre_to_centre_bond_volume(c.D, c.rb));
    }
}

TEST_CASE("bond volume: exactly zero when the spheres cover the whole cylinder") {
    const double r = 2.5e-4;
    // Deep overlap: rho0 = sqrt(r^2 - (0.8 r)^2) = 0.6 r > r_b = 0.4 r.
    CHECK(agglo::bond_volume(1.6 * r, r, r, 0.4 * r) == 0.0);
    CHECK(monte_carlo_bond_volume(1.6 * r, r, r, 0.4 * r, 200'000, 7).hits == 0);
    // Small sphere's centre inside the large one, and the lens circle beyond the small centre (x > D).
    CHECK(agglo::bond_volume(0.5 * r, 2.0 * r, r, 0.4 * r) == 0.0);
    CHECK(agglo::bond_volume(1.5 * r, 2.0 * r, r, 0.4 * r) == 0.0);
    CHECK(monte_carlo_bond_volume(1.5 * r, 2.0 * r, r, 0.4 * r, 200'000, 8).hits == 0);
    CHECK(agglo::bond_volume(1.5 * r, r, 2.0 * r, 0.4 * r) == 0.0);  // x < 0: the mirror case
    CHECK(agglo::bond_volume(0.0, r, r, 0.4 * r) == 0.0);           // concentric
    CHECK(agglo::bond_volume(2.2 * r, r, r, 0.0) == 0.0);
}

TEST_CASE("bond volume: limits, continuity and symmetry") {
    const double r = 2.5e-4;
    // Thin bond: V = pi r_b^2 (g + O(r_b^2 / r)); for r_b = 1e-4 r the correction is about 1e-8 r against g = 0.1 r,
    // so 1e-6 relative checks the cancellation-free form (the naive difference of cubes loses ~8 digits here).
    const double thin = 1e-4 * r;
    CHECK(agglo::bond_volume(2.1 * r, r, r, thin) ==
          Approx(std::numbers::pi * thin * thin * 0.1 * r).epsilon(1e-6));
    // Continuity across touching: the overlap branch and the separated branch meet. V is Lipschitz in D with
    // constant pi r_b^2, so a step of 4e-9 r changes it by at most 4e-9 r * pi r_b^2.
    const double rb = 0.4 * r;
    const double below = agglo::bond_volume(2.0 * r * (1 - 1e-9), r, r, rb);
    const double above = agglo::bond_volume(2.0 * r * (1 + 1e-9), r, r, rb);
    CHECK(std::abs(above - below) <= 4.1e-9 * r * std::numbers::pi * rb * rb);
    // Growing the gap by dg adds exactly the cylinder pi r_b^2 dg (rounding: 1e-12 relative).
    const double v1 = agglo::bond_volume(2.6 * r, r, 1.5 * r, rb), v2 = agglo::bond_volume(3.1 * r, r, 1.5 * r, rb);
    CHECK(v2 - v1 == Approx(std::numbers::pi * rb * rb * 0.5 * r).epsilon(1e-12));
    // Swapping the spheres mirrors the bond; only rounding differs (1e-14 relative).
    for (double D : {1.7 * r, 2.6 * r, 3.1 * r})
        CHECK(agglo::bond_volume(D, r, 2.0 * r, rb) == Approx(agglo::bond_volume(D, 2.0 * r, r, rb)).epsilon(1e-14));
    // Monotone in D: the bond can only lengthen as the spheres separate.
    double previous = 0.0;
    for (int k = 0; k <= 400; ++k) {
        const double v = agglo::bond_volume(1.2 * r + k * 0.005 * r, r, 1.3 * r, 0.9 * r);
        CHECK(v >= previous);
        previous = v;
    }
    CHECK(agglo::centre_to_centre_bond_volume(3.0, 0.5) == Approx(std::numbers::pi * 0.75));
}

TEST_CASE("bond geometry: gap, radius and argument checks") {
    CHECK(agglo::surface_gap(agglo::vec3(0, 0, 0), 1.0, agglo::vec3(0, 3, 4), 2.0) == 2.0);
    CHECK(agglo::surface_gap(agglo::vec3(0, 0, 0), 1.0, agglo::vec3(1, 0, 0), 1.0) == -1.0);
    CHECK(agglo::bond_radius(2.0, 3.0, 0.4) == Approx(0.8));
    CHECK(agglo::bond_radius(2.0, 3.0, 1.0) == 2.0);
    CHECK_THROWS_AS(agglo::bond_radius(2.0, 3.0, 0.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_radius(2.0, 3.0, 1.1), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_radius(0.0, 3.0, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_volume(1.0, 1.0, 1.0, 1.5), agglo::invalid_parameter);  // r_b > min r
    CHECK_THROWS_AS(agglo::bond_volume(-1.0, 1.0, 1.0, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_volume(2.0, -1.0, 1.0, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_volume(std::nan(""), 1.0, 1.0, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::centre_to_centre_bond_volume(1.0, -0.1), agglo::invalid_parameter);
}

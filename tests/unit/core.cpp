#include <catch2/catch.hpp>

#include <agglo/core/concepts.hpp>
#include <agglo/core/error.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/core/thread_pool.hpp>

#include <algorithm>
#include <cmath>
#include <ranges>
#include <vector>

namespace {

// A user's own array-of-structs container, as another DEM code would have it.
struct grain {
    agglo::vec3 x, v, f;
    double inv_m;
    double r;
};

struct grain_view {
    std::vector<grain>* grains;
    auto positions() { return *grains | std::views::transform(&grain::x); }
    auto velocities() { return *grains | std::views::transform(&grain::v); }
    auto forces() { return *grains | std::views::transform(&grain::f); }
    auto inverse_masses() { return *grains | std::views::transform(&grain::inv_m); }
};

struct grain_cloud {
    std::vector<grain> grains;
};

}  // namespace

template <>
struct agglo::sphere_access<grain_cloud> {
    static std::size_t size(const grain_cloud& c) { return c.grains.size(); }
    static agglo::vec3 position(const grain_cloud& c, std::size_t i) { return c.grains[i].x; }
    static double radius(const grain_cloud& c, std::size_t i) { return c.grains[i].r; }
};

TEST_CASE("a user's array of structs plugs into both concept tiers without copying") {
    STATIC_REQUIRE(agglo::SphereSet<grain_cloud>);
    STATIC_REQUIRE(agglo::ParticleState<grain_view>);
    STATIC_REQUIRE_FALSE(agglo::RotationalState<grain_view>);
    STATIC_REQUIRE_FALSE(agglo::SphereSet<std::vector<double>>);

    grain_cloud cloud{{{agglo::vec3(1, 2, 3), agglo::vec3::Zero(), agglo::vec3::Zero(), 2.0, 0.5}}};
    grain_view view{&cloud.grains};
    view.velocities()[0] = agglo::vec3(4, 5, 6);  // writes through to the user's storage
    CHECK(cloud.grains[0].v == agglo::vec3(4, 5, 6));
    CHECK(agglo::sphere_radius(cloud, 0) == 0.5);
    CHECK(&view.positions()[0] == &cloud.grains[0].x);
}

TEST_CASE("particle_state stores rotation fields only when asked") {
    agglo::sphere_packing p;
    p.push_back(agglo::vec3::Zero(), 1e-3);
    agglo::particle_state<true> with(p, 2500.0);
    const double m = 2500.0 * agglo::sphere_volume(1e-3);
    CHECK(with.inverse_masses()[0] == Approx(1.0 / m).epsilon(1e-14));
    CHECK(with.inverse_inertias()[0] == Approx(1.0 / (0.4 * m * 1e-6)).epsilon(1e-14));
    STATIC_REQUIRE(sizeof(agglo::particle_state<false>) < sizeof(agglo::particle_state<true>));
    CHECK_THROWS_AS(agglo::particle_state<false>(p, -1.0), agglo::invalid_parameter);
}

TEST_CASE("rng: same seed, same stream, uniforms in range with the right moments") {
    agglo::rng a(42), b(42), c(43);
    bool differs = false;
    for (int i = 0; i < 100; ++i) {
        const auto x = a(), y = b(), z = c();
        REQUIRE(x == y);
        differs = differs || x != z;
    }
    CHECK(differs);

    // Mean and variance of U(0,1): 1/2 and 1/12; with n = 1e6 the standard errors are 2.9e-4 and 8.3e-5, so 5 sigma.
    agglo::rng r(7);
    const int n = 1'000'000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
        const double u = r.uniform();
        REQUIRE(u >= 0.0);
        REQUIRE(u < 1.0);
        sum += u;
        sum2 += u * u;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    CHECK(std::abs(mean - 0.5) < 5 * 2.9e-4);
    CHECK(std::abs(var - 1.0 / 12) < 5 * 8.3e-5);

    // below(n) hits every value with equal frequency: chi-square with 9 dof stays below 27.9 (p = 0.001).
    std::vector<int> counts(10, 0);
    for (int i = 0; i < 100000; ++i) ++counts[r.below(10)];
    double chi2 = 0;
    for (int k : counts) chi2 += (k - 10000.0) * (k - 10000.0) / 10000.0;
    CHECK(chi2 < 27.9);
}

TEST_CASE("derived seeds are distinct and depend on both master seed and index") {
    CHECK(agglo::derive_seed(1, 0) != agglo::derive_seed(1, 1));
    CHECK(agglo::derive_seed(1, 0) != agglo::derive_seed(2, 0));
    CHECK(agglo::derive_seed(5, 9) == agglo::derive_seed(5, 9));
}

TEST_CASE("parameter errors name the parameter, the value and the range") {
    try {
        agglo::require_closed("mixing_ratio", 1.5, 0.0, 1.0);
        FAIL("no exception");
    } catch (const agglo::invalid_parameter& e) {
        const std::string what = e.what();
        CHECK(what.find("mixing_ratio") != std::string::npos);
        CHECK(what.find("1.5") != std::string::npos);
        CHECK(what.find("[0, 1]") != std::string::npos);
        CHECK(e.parameter() == "mixing_ratio");
    }
    CHECK_THROWS_AS(agglo::require_positive("radius", std::nan("")), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::require_open("packing_density", 0.74, 0.0, 0.74), agglo::invalid_parameter);
    CHECK_NOTHROW(agglo::require_left_open("k_b", 1.0, 0.0, 1.0));
}

TEST_CASE("thread_pool: every index once, on any thread count, and the first exception rethrown") {
    for (const unsigned threads : {1u, 2u, 3u, 8u}) {
        agglo::thread_pool pool(threads);
        CHECK(pool.size() == threads);
        for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{1000}}) {
            std::vector<int> visits(count, 0);
            pool.for_each_index(count, [&](std::size_t k) { ++visits[k]; });
            CHECK(std::all_of(visits.begin(), visits.end(), [](int v) { return v == 1; }));
        }
        CHECK_THROWS_AS(pool.for_each_index(100, [](std::size_t k) {
                            if (k == 37) throw agglo::error("item 37");
                        }),
                        agglo::error);
        // The pool still serves after an exception.
        std::vector<int> again(50, 0);
        pool.for_each_index(again.size(), [&](std::size_t k) { again[k] = static_cast<int>(k); });
        CHECK(again[49] == 49);
    }
    CHECK_THROWS_AS(agglo::thread_pool(0), agglo::invalid_parameter);
}

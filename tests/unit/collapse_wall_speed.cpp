#include <catch2/catch.hpp>

#include <agglo/experiments/uniaxial_compression.hpp>
#include <agglo/fragments/breakage_measures.hpp>

#include "small_agglomerate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace {

using agglo_test::fast_params;
using agglo_test::small_agglomerate;
using run_type = agglo::uniaxial_compression<>;

agglo::compression_params slowing_params() {
    agglo::compression_params c = fast_params();
    c.collapse_wall_speed = 0.1;  // a fifth of fast_params' 0.5 m/s
    return c;
}

run_type compressed(const agglo::compression_params& c) {
    run_type run(small_agglomerate().spheres, small_agglomerate().bonds, c);
    run.run();
    return run;
}

// The sample at which the wall must change its speed, found from the record alone: the first whose force is below
// the fraction of the largest before it, once a bond has broken.
std::size_t first_collapsed_sample(const run_type& run) {
    double largest = 0.0;
    const auto& s = run.samples();
    for (std::size_t k = 1; k < s.size(); ++k) {
        if (s[k].broken_bonds > 0 && s[k].force < run.params().collapse_force_fraction * largest) return k;
        largest = std::max(largest, s[k].force);
    }
    return s.size();
}

}  // namespace

TEST_CASE("collapse wall speed: the wall slows at the first collapsed sample and the record follows it") {
    const auto params = slowing_params();
    const auto run = compressed(params);
    REQUIRE(run.collapse_seen());
    REQUIRE(run.breakage().detected);
    const auto& s = run.samples();
    const std::size_t k = first_collapsed_sample(run);
    REQUIRE(k + 2 < s.size());
    CHECK(s[k].displacement == run.collapse_displacement());
    CHECK(run.wall_speed() == params.collapse_wall_speed);
    // The displacement is the wall's own travel, before and after the change, to the rounding of the wall's
    // position summed over the steps: at most half an ulp of the position per step.
    const double start = run.walls()[0].point().z() + run.initial_height();
    const double rounding = static_cast<double>(run.steps()) * 0.5 * std::numeric_limits<double>::epsilon() *
                            std::max(std::abs(start), std::abs(run.walls()[1].point().z()));
    CHECK(std::abs(start - run.walls()[1].point().z() - run.displacement()) <= rounding);
    // Each interval between samples moved the wall at the speed of its side of the change, and the samples keep
    // their spacing in displacement (the interval scales with the speed). The interval that holds the change
    // moves at the new speed from the sample on, so only its neighbours are left out.
    const double spacing = params.wall_speed * params.output_interval;
    for (std::size_t m = 1; m + 1 < s.size(); ++m) {
        if (m == k + 1) continue;
        const double speed = (s[m].displacement - s[m - 1].displacement) / (s[m].time - s[m - 1].time);
        INFO("sample " << m << " of " << s.size() << ", the change at " << k);
        CHECK(speed == Approx(m <= k ? params.wall_speed : params.collapse_wall_speed).epsilon(1e-9));
        CHECK(s[m].displacement - s[m - 1].displacement == Approx(spacing).epsilon(0.05));
    }
    // The walls' work is still the force over the displacement, and the energy balance closes as in the runs at one
    // speed (compression.cpp: 2e-3).
    std::vector<double> x, f;
    for (const auto& sample : s) {
        x.push_back(sample.displacement);
        f.push_back(sample.force);
    }
    CHECK(agglo::integrate_work(x, f) == Approx(run.wall_work()).epsilon(1e-3));
    CHECK(run.energy_balance_error() < 2e-3);
    // The breakage is dated on the same displacement.
    CHECK(run.deformation_at_break() == Approx(run.breakage().displacement / run.initial_height()));
    CHECK(run.breakage().displacement <= run.displacement());
}

TEST_CASE("collapse wall speed: changing to the same speed changes no force, and 0 keeps the speed") {
    auto params = fast_params();
    const auto constant = compressed(params);
    CHECK_FALSE(constant.collapse_seen());
    params.collapse_wall_speed = params.wall_speed;
    const auto same = compressed(params);
    REQUIRE(same.collapse_seen());
    REQUIRE(same.samples().size() == constant.samples().size());
    for (std::size_t k = 0; k < same.samples().size(); ++k) {
        REQUIRE(same.samples()[k].force == constant.samples()[k].force);
        REQUIRE(same.samples()[k].time == constant.samples()[k].time);
        REQUIRE(same.samples()[k].displacement == Approx(constant.samples()[k].displacement).epsilon(1e-12));
    }
    CHECK(same.breakage().time == constant.breakage().time);
    CHECK(same.breakage().displacement == Approx(constant.breakage().displacement).epsilon(1e-12));
}

TEST_CASE("collapse wall speed: a run resumed before or after the change continues exactly") {
    const auto params = slowing_params();
    const auto whole = compressed(params);
    REQUIRE(whole.collapse_seen());
    const auto& agg = small_agglomerate();
    run_type probe(agg.spheres, agg.bonds, params);
    while (!probe.collapse_seen()) probe.step();
    const auto change = probe.steps();
    const bool after = GENERATE(false, true);
    run_type first(agg.spheres, agg.bonds, params);
    const auto stop = after ? change + (whole.steps() - change) / 2 : change / 2;
    while (first.steps() < stop) first.step();
    CHECK(first.collapse_seen() == after);
    const std::string saved = first.checkpoint();
    run_type resumed(agg.spheres, agg.bonds, params);
    resumed.restore(saved);
    resumed.run();
    REQUIRE(resumed.samples().size() == whole.samples().size());
    for (std::size_t k = 0; k < whole.samples().size(); ++k) {
        REQUIRE(resumed.samples()[k].force == whole.samples()[k].force);
        REQUIRE(resumed.samples()[k].displacement == whole.samples()[k].displacement);
    }
    CHECK(resumed.collapse_displacement() == whole.collapse_displacement());
    CHECK(resumed.breakage().time == whole.breakage().time);
    CHECK(resumed.breakage().displacement == whole.breakage().displacement);
}

TEST_CASE("collapse wall speed: a negative speed or a fraction outside (0, 1) is named") {
    const auto& agg = small_agglomerate();
    auto bad = [&](auto mutate) {
        agglo::compression_params c = fast_params();
        mutate(c);
        return run_type(agg.spheres, agg.bonds, c);
    };
    CHECK_THROWS_WITH(bad([](auto& c) { c.collapse_wall_speed = -0.1; }), Catch::Contains("collapse_wall_speed"));
    CHECK_THROWS_WITH(bad([](auto& c) { c.collapse_wall_speed = std::nan(""); }), Catch::Contains("collapse_wall_speed"));
    CHECK_THROWS_WITH(bad([](auto& c) { c.collapse_force_fraction = 0.0; }), Catch::Contains("collapse_force_fraction"));
    CHECK_THROWS_WITH(bad([](auto& c) { c.collapse_force_fraction = 1.0; }), Catch::Contains("collapse_force_fraction"));
    // A slow wall after the collapse counts in the refusal of runs that could never end.
    CHECK_THROWS_WITH(bad([](auto& c) { c.collapse_wall_speed = 1e-300; }),
                      Catch::Contains("collapse_wall_speed") && Catch::Contains("steps to max_deformation"));
}

// Compression work-precision (verification/compression_work_precision.hpp): the error measures, the choice of the
// recommended setting, and the dynamic similarity that makes density scaling the same trade as a faster wall.
#include <catch2/catch.hpp>

#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/verification/compression_work_precision.hpp>

#include "small_agglomerate.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace ver = agglo::verification;

using agglo_test::small_agglomerate;

TEST_CASE("compression work-precision: settings scale the sampling with the wall speed and are validated") {
    const agglo::compression_params base = agglo_test::fast_params();
    const agglo::compression_params fast = ver::apply_setting(base, {"v1", 0.1, 1.0, 1.0});
    CHECK(fast.wall_speed == 1.0);
    CHECK(fast.output_interval == Approx(base.output_interval / 2).epsilon(1e-15));
    const agglo::compression_params heavy = ver::apply_setting(base, {"rho4", 0.1, 0.5, 4.0});
    CHECK(heavy.particle.density == 4 * base.particle.density);
    CHECK_THROWS_WITH(ver::apply_setting(base, {"x", 0.0, 0.5, 1.0}), Catch::Contains("dt_fraction"));
    CHECK_THROWS_WITH(ver::apply_setting(base, {"x", 0.1, -1.0, 1.0}), Catch::Contains("wall_speed"));
    CHECK_THROWS_WITH(ver::apply_setting(base, {"x", 0.1, 0.5, 0.0}), Catch::Contains("density_scale"));
    CHECK_THROWS_WITH(ver::apply_setting(base, {"", 0.1, 0.5, 1.0}), Catch::Contains("label"));
}

TEST_CASE("compression work-precision: density x s at wall speed v is the run at v sqrt(s), up to round-off") {
    // Scaling every mass by s and time by sqrt(s) leaves Hertz, Mindlin, constant rolling torque and the bonds
    // unchanged and multiplies the restitution dashpots (proportional to sqrt(k m)) by sqrt(s) while velocities
    // fall by as much; the time step (a Rayleigh time, proportional to sqrt(density)) follows. So the two runs are
    // the same sequence of states. With s = 4 every scaling is by a power of two, exact in binary floating point,
    // and the runs agree bit for bit (measured: 0), breakage included; other factors agree to round-off until
    // breaking bonds amplify it. A plain doubling of the wall speed changes the curve up to the first bond break
    // by 0.21 of the force there (measured: this weak agglomerate breaks its first bond early), so the check can
    // tell the two apart.
    // With the default rolling torque (capped at the step, which the scaling leaves unchanged too: I w / dt goes as
    // s s^-1/2 s^-1/2) this agglomerate holds past the shared 30 %: run it to 45 %.
    agglo::compression_params base = agglo_test::fast_params();
    base.max_deformation = 0.45;
    const std::vector<ver::compression_setting> settings{
        {"base", 0.1, 0.5, 1.0}, {"rho4", 0.1, 0.5, 4.0}, {"v1", 0.1, 1.0, 1.0}};
    std::vector<ver::compression_outcome> outcomes;
    for (const auto& s : settings) outcomes.push_back(ver::run_compression_setting(small_agglomerate(), base, s));
    for (const auto& c : outcomes) REQUIRE(c.detected);

    const ver::compression_errors self = ver::compression_error(outcomes[0], outcomes[0]);
    CHECK(self.curve == 0.0);
    CHECK(self.max_force == 0.0);
    CHECK(self.breakage_energy == 0.0);
    CHECK(self.deformation == 0.0);

    const ver::compression_errors similar = ver::compression_error(outcomes[1], outcomes[2]);
    const ver::compression_errors faster = ver::compression_error(outcomes[2], outcomes[0]);
    CHECK(similar.curve < 1e-12);
    CHECK(similar.elastic_curve < 1e-12);
    REQUIRE(std::isfinite(outcomes[0].first_break_displacement));
    CHECK(outcomes[0].first_break_displacement < outcomes[0].breakage_displacement);
    CHECK(similar.max_force < 1e-12);
    CHECK(similar.deformation < 1e-12);
    CHECK(faster.elastic_curve > 1e-3);
    CHECK(outcomes[1].steps == outcomes[2].steps);

    const agglo::verification::check_report report = ver::compression_work_precision(settings, outcomes);
    REQUIRE(report.tables.size() == 1);
    CHECK(report.tables[0].rows.size() == 3);
    CHECK(report.tables[0].column("curve_error")[0] == 0.0);
    CHECK_THROWS_WITH(ver::compression_work_precision(settings, {outcomes[0]}), Catch::Contains("outcomes"));
}

TEST_CASE("compression work-precision: the recommendation is the cheapest setting within the bound") {
    ver::compression_outcome reference;
    reference.displacement = {0.0, 1e-4, 2e-4, 3e-4};
    reference.force = {0.0, 1.0, 2.0, 3.0};
    reference.detected = true;
    reference.breakage_displacement = 3e-4;
    reference.max_force = 3.0;
    reference.breakage_energy = 4.5e-4;
    reference.initial_height = 1e-3;
    reference.steps = 1000;
    reference.particles = 10;
    ver::compression_outcome close = reference, cheap_but_wrong = reference, cheaper_close = reference;
    close.steps = 500;
    close.force = {0.0, 1.001, 2.002, 3.003};
    close.max_force = 3.003;
    cheap_but_wrong.steps = 100;
    cheap_but_wrong.max_force = 3.3;  // 10 % off
    cheaper_close.steps = 250;
    cheaper_close.breakage_energy = 4.5e-4 * 1.005;
    const std::vector<ver::compression_outcome> outcomes{reference, close, cheap_but_wrong, cheaper_close};
    CHECK(ver::compression_error(close, reference).curve == Approx(1e-3 * std::sqrt(14.0 / 4.0) / 3.0));
    CHECK(ver::recommended_setting(outcomes) == 3);
    CHECK(ver::recommended_setting(outcomes, 0, 1e-3) == 0);
    // A noise floor of 20 % in the maximum force admits the cheapest one, 10 % off.
    ver::compression_errors floor;
    floor.max_force = 0.2;
    CHECK(ver::recommended_setting(outcomes, 0, 1e-2, floor) == 2);
    // A floor from twins of which one did not break is infinite: it must not admit anything, the bound alone holds.
    floor.max_force = std::numeric_limits<double>::infinity();
    CHECK(ver::recommended_setting(outcomes, 0, 1e-2, floor) == 3);
    ver::compression_outcome unbroken = reference;
    unbroken.detected = false;
    unbroken.max_force = unbroken.breakage_energy = unbroken.breakage_displacement = std::nan("");
    CHECK(std::isinf(ver::compression_error(unbroken, reference).max_force));
}

TEST_CASE("compression work-precision: the noise floor is the perturbed run against its twin, not the reference") {
    // The reference is the finest run; the perturbed run's twin is the paper's settings. A perturbed run 2 % off the
    // twin and 7 % off the reference must give a floor of 2 %, and no floor when either run is missing.
    ver::compression_outcome reference;
    reference.displacement = {0.0, 1e-4};
    reference.force = {0.0, 1.0};
    reference.detected = true;
    reference.breakage_displacement = 1e-4;
    reference.max_force = 1.0;
    reference.breakage_energy = 5e-5;
    reference.initial_height = 1e-3;
    ver::compression_outcome twin = reference, perturbed = reference;
    twin.max_force = 1.05;
    perturbed.max_force = 1.05 * 1.02;
    const auto settings = ver::standard_compression_settings();
    REQUIRE(settings[1].label == ver::noise_twin_label);
    REQUIRE(settings[2].label == ver::noise_floor_label);
    const std::vector<ver::compression_outcome> outcomes{reference, twin, perturbed};
    const std::vector<ver::compression_setting> first_three(settings.begin(), settings.begin() + 3);
    const auto floor = ver::noise_floor(first_three, outcomes);
    REQUIRE(floor.has_value());
    CHECK(floor->max_force == Approx(0.02).epsilon(1e-12));
    CHECK(ver::compression_error(perturbed, reference).max_force == Approx(0.071).epsilon(1e-12));
    const auto report = ver::compression_work_precision(first_three, outcomes);
    REQUIRE(report.tables.size() == 2);
    CHECK(report.tables[0].column("noise_floor") == std::vector<double>{0.0, 0.0, 1.0});
    CHECK(report.tables[1].column("max_force_error").front() == Approx(0.02).epsilon(1e-12));
    const std::vector<ver::compression_setting> without_twin{settings[0], settings[2]};
    CHECK_FALSE(ver::noise_floor(without_twin, {reference, perturbed}).has_value());
}

#include <catch2/catch.hpp>

#include <agglo/fragments/fragments.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>

#include <cmath>

TEST_CASE("the paper's model end to end: density, overlaps, containment, binder, connectivity") {
    for (double a : {0.0, 0.5, 1.0}) {
        agglo::agglomerate_params p;
        p.mixing_ratio = a;
        const auto agg = agglo::generate_agglomerate(p, 11);
        const auto& s = agg.statistics;
        // Placement stops at the first sphere that would exceed eta, so the density misses eta by at most one
        // large sphere's share: v1 / vol W = (0.5 / 4)^3 = 0.002.
        CHECK(s.packing_density <= p.packing_density);
        CHECK(s.packing_density > p.packing_density - 0.002);
        CHECK(agg.packing_report.converged);
        CHECK(agg.packing_report.max_overlap_rel <= p.packing.overlap_tolerance);
        for (const auto& c : agg.spheres.centres) CHECK(c.norm() <= p.agglomerate_radius * (1 + 1e-12));
        CHECK(agg.bond_report.connected);
        CHECK(agg.bond_report.target_reached);
        // The calibration picks the step of the volume staircase nearest to the target; one bond of the largest
        // kind holds well under 0.1 % of the binder at these sizes, so the ratio lands within 1e-3 relative.
        CHECK(s.binder_ratio == Approx(p.binder_ratio).epsilon(1e-3));
        CHECK(agglo::find_fragments(agg.spheres, agg.bonds).size() == 1);
        CHECK(s.n_bonds >= s.n_particles - 1);
    }
}

TEST_CASE("same seed, same agglomerate, another seed, another one") {
    agglo::agglomerate_params p;
    const auto a = agglo::generate_agglomerate(p, 5), b = agglo::generate_agglomerate(p, 5),
               c = agglo::generate_agglomerate(p, 6);
    REQUIRE(a.spheres.size() == b.spheres.size());
    for (std::size_t i = 0; i < a.spheres.size(); ++i) {
        REQUIRE(a.spheres.centres[i] == b.spheres.centres[i]);
        REQUIRE(a.spheres.radii[i] == b.spheres.radii[i]);
    }
    REQUIRE(a.bonds.size() == b.bonds.size());
    for (std::size_t k = 0; k < a.bonds.size(); ++k) REQUIRE((a.bonds[k].i == b.bonds[k].i && a.bonds[k].j == b.bonds[k].j));
    CHECK(a.bond_report.threshold_l == b.bond_report.threshold_l);
    CHECK(a.spheres.centres[0] != c.spheres.centres[0]);
}

namespace {
// The SD of the coordination numbers at mixing ratio a, averaged over seeds first to first + 2, with the outer
// spheres of the packing starting at `nominal_density` (the default's unless given).
double mean_coordination_sd(double a, std::uint64_t first,
                            double nominal_density = agglo::force_biased_params{}.initial_nominal_density) {
    agglo::agglomerate_params p;
    p.mixing_ratio = a;
    p.packing.initial_nominal_density = nominal_density;
    double sum = 0;
    for (std::uint64_t seed = first; seed < first + 3; ++seed)
        sum += agglo::generate_agglomerate(p, seed).statistics.coordination.sd();
    return sum / 3;
}
}  // namespace

TEST_CASE("Figure 5: coordination numbers vary more in mixtures than in one-size agglomerates") {
    // The paper: SD about 2 near a = 0 and a = 1, almost 4 for a in [0.6, 0.8]. Averaged over three seeds the
    // realisation-to-realisation scatter of the SD (about 0.1) is far below the gap being tested.
    const double sd0 = mean_coordination_sd(0.0, 1), sd07 = mean_coordination_sd(0.7, 1),
                 sd1 = mean_coordination_sd(1.0, 1);
    CHECK(sd0 == Approx(2.0).margin(0.5));
    CHECK(sd1 == Approx(2.0).margin(0.5));
    CHECK(sd07 > sd0 + 1.0);
    CHECK(sd07 > sd1 + 1.0);
}

TEST_CASE("Figure 5 in full: starting the outer spheres at a nominal density of 0.6 gives SD about 2 and almost 4") {
    // The paper's numbers themselves, which the default start (nominal density 1) misses in the middle (SD 2.6 at
    // a = 0.7): at 0.6 seeds 1 to 3 gave 2.0, 3.7 and 2.3 (docs/benchmarks.md, "The packing's starting density").
    // "About 2" is read as 2 +- 0.5, as above, and "almost 4" as [3.4, 4]; the seed-to-seed scatter of a three-seed
    // mean is about 0.05.
    const double sd0 = mean_coordination_sd(0.0, 4, 0.6), sd07 = mean_coordination_sd(0.7, 4, 0.6),
                 sd1 = mean_coordination_sd(1.0, 4, 0.6);
    CHECK(sd0 == Approx(2.0).margin(0.5));
    CHECK(sd1 == Approx(2.0).margin(0.5));
    CHECK(sd07 >= 3.4);
    CHECK(sd07 <= 4.0);
}

TEST_CASE("invalid model parameters are named in the error") {
    auto fails_on = [](auto mutate, const char* name) {
        agglo::agglomerate_params p;
        mutate(p);
        try {
            (void)agglo::generate_agglomerate(p, 1);
        } catch (const agglo::invalid_parameter& e) {
            return e.parameter() == name;
        }
        return false;
    };
    CHECK(fails_on([](auto& p) { p.mixing_ratio = -0.1; }, "mixing_ratio"));
    CHECK(fails_on([](auto& p) { p.mixing_ratio = 1.1; }, "mixing_ratio"));
    CHECK(fails_on([](auto& p) { p.large_radius = 0.1e-3; }, "large_radius"));
    CHECK(fails_on([](auto& p) { p.packing_density = 0.74; }, "packing_density"));
    CHECK(fails_on([](auto& p) { p.packing_density = 0.0; }, "packing_density"));
    CHECK(fails_on([](auto& p) { p.bond_radius_factor = 1.5; }, "bond_radius_factor"));
    CHECK(fails_on([](auto& p) { p.bond_radius_factor = 0.0; }, "bond_radius_factor"));
    CHECK(fails_on([](auto& p) { p.binder_ratio = -0.1; }, "binder_ratio"));
    CHECK(fails_on([](auto& p) { p.small_radius = -1.0; }, "small_radius"));
    CHECK(fails_on([](auto& p) { p.agglomerate_radius = std::nan(""); }, "agglomerate_radius"));
    // 2e10 particles: refused at once, before the placement allocates anything.
    CHECK(fails_on([](auto& p) { p.agglomerate_radius = 1.0; }, "agglomerate_radius"));
}

TEST_CASE("the expected particle count, by which sizes are refused, is the count the placement reaches") {
    // One size: the placement stops at the first sphere beyond eta, so it holds floor(eta vol W / v) spheres.
    for (double a : {0.0, 1.0}) {
        agglo::agglomerate_params p;
        p.mixing_ratio = a;
        const auto agg = agglo::generate_agglomerate(p, 5);
        CHECK(std::abs(static_cast<double>(agg.spheres.size()) - p.expected_particle_count()) <= 1.0);
    }
    // A mixture: the count is random. At a = 0.5 one in nine spheres is large, the sampled volumes have a
    // coefficient of variation of 1.24, so about 1300 spheres give a count within 3.4 % (one SD); the mean of eight
    // seeds lies within 1.2 %, and 4 % is beyond three SDs.
    agglo::agglomerate_params p;
    double total = 0.0;
    for (std::uint64_t seed = 1; seed <= 8; ++seed) total += static_cast<double>(agglo::generate_agglomerate(p, seed).spheres.size());
    CHECK(total / 8.0 == Approx(p.expected_particle_count()).epsilon(0.04));
}

TEST_CASE("coordination numbers of both force-biased schemes lie in their measured bands (a = 0, 0.5, 1)") {
    // Bands: the range over seeds 1 to 15 (bench_generate's seeds, docs/benchmarks.md), widened by 0.15, about one
    // and a half times the seed-to-seed spread of the mean. The contracting scheme's even gaps buy fewer, longer
    // bonds with the same binder: its mean is below the fixed-radius one's at every a, by 0.6 to 1.4.
    struct band {
        agglo::force_biased_scheme scheme;
        double a, mean_lo, mean_hi, sd_lo, sd_hi;
    };
    const agglo::force_biased_scheme contracting = agglo::force_biased_scheme::contracting,
                                     fixed = agglo::force_biased_scheme::fixed_radius;
    const band bands[] = {{contracting, 0.0, 6.31, 6.40, 1.46, 1.57}, {contracting, 0.5, 7.03, 7.14, 2.33, 2.57},
                          {contracting, 1.0, 4.90, 5.12, 1.44, 1.68}, {fixed, 0.0, 7.50, 7.61, 1.88, 1.98},
                          {fixed, 0.5, 7.74, 7.91, 3.05, 3.39},       {fixed, 1.0, 6.26, 6.58, 1.79, 2.23}};
    const double widen = 0.15;
    for (const band& b : bands) {
        for (std::uint64_t seed = 21; seed <= 23; ++seed) {  // seeds the bands were not measured on
            agglo::agglomerate_params p;
            p.mixing_ratio = b.a;
            p.packing.scheme = b.scheme;
            const auto& c = agglo::generate_agglomerate(p, seed).statistics.coordination;
            INFO(agglo::name_of(b.scheme) << " a = " << b.a << " seed " << seed << ": mean " << c.mean() << ", SD "
                                          << c.sd());
            CHECK(c.mean() >= b.mean_lo - widen);
            CHECK(c.mean() <= b.mean_hi + widen);
            CHECK(c.sd() >= b.sd_lo - widen);
            CHECK(c.sd() <= b.sd_hi + widen);
        }
    }
}

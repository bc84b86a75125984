// The umbrella header alone is enough to build an agglomerate and compress it: the library's whole chain compiles
// together in one translation unit (no name defined twice, no header missing one of its own includes).
#include <catch2/catch.hpp>

#include <agglo/agglo.hpp>

TEST_CASE("agglo.hpp alone builds a small agglomerate and runs compression steps on it") {
    agglo::agglomerate_params p;
    p.agglomerate_radius = 1.2e-3;
    const agglo::stochastic_agglomerate agg = agglo::generate_agglomerate(p, 5);
    REQUIRE(agg.spheres.size() > 10);
    agglo::compression_params c;
    c.wall_speed = 1.0;
    agglo::uniaxial_compression<> run(agg.spheres, agg.bonds, c);
    for (int k = 0; k < 200; ++k) run.step();
    CHECK(run.steps() == 200);
    CHECK(run.displacement() == Approx(200 * run.dt() * 1.0).epsilon(1e-12));
}

// The contact driver's AVX2 touch test (forces/detail/touch_test_avx2.hpp) against the scalar test it stands in
// for: the same outcome for every pair, at distances within an ulp or two of touching, and whole runs of the driver
// with the same bits.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/forces/detail/touch_test_avx2.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/spatial/pair_list.hpp>

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#if AGGLO_DETAIL_SIMD_DISPATCH && AGGLO_DETAIL_AVX2_VEC3
namespace {
using agglo::vec3;

const agglo::material glass{6e10, 0.21, 2500.0};

bool processor_has_avx2() {
    if (agglo::detail::processor_simd_isa() != agglo::detail::simd_isa::build) return true;
    WARN("this processor lacks AVX2: the contact driver's AVX2 touch test is not compared");
    return false;
}

}  // namespace

TEST_CASE("the AVX2 touch test decides every pair as the scalar test does, at an ulp from touching") {
    if (!processor_has_avx2()) return;
    // Pairs whose distance is the sum of their radii moved by -3 to +3 ulps, in random directions, and far pairs;
    // 1203 of them, so that the last three go to the scalar rest; the last particle in several.
    agglo::rng g(21);
    std::vector<vec3> x;
    std::vector<double> radius;
    std::vector<agglo::index_pair> pairs;
    const double reach = 0.0;
    for (int k = 0; k < 1203; ++k) {
        const double ri = g.uniform(0.1e-3, 0.5e-3), rj = g.uniform(0.1e-3, 0.5e-3);
        double distance = ri + rj;
        for (int step = static_cast<int>(g.uniform(-3.0, 4.0)); step != 0; step += step > 0 ? -1 : 1)
            distance = std::nextafter(distance, step > 0 ? 1.0 : 0.0);
        if (k % 10 == 0) distance *= 1.5;
        const vec3 centre = 1e-2 * g.in_unit_ball();
        x.push_back(centre);
        x.push_back(centre + distance * g.in_unit_ball().normalized());
        radius.push_back(ri);
        radius.push_back(rj);
        const auto i = static_cast<std::uint32_t>(x.size() - 2);
        pairs.push_back({i, i + 1});
    }
    for (std::uint32_t i = 0; i < 8; ++i) pairs.push_back({i, static_cast<std::uint32_t>(x.size() - 1)});
    pairs.push_back({0, 1});
    const auto scalar_touches = [&](const agglo::index_pair& p) {
        const vec3& xi = x[p.i];
        const vec3& xj = x[p.j];
        const double sx = xi[0] - xj[0], sy = xi[1] - xj[1], sz = xi[2] - xj[2];
        const double touch = radius[p.i] + radius[p.j] + reach;
        return sx * sx + sy * sy + sz * sz < touch * touch;
    };
    std::vector<int> wide(pairs.size(), -1);
    const std::size_t tested =
        agglo::detail::touch_test_avx2(pairs.data(), pairs.size(), x.data()->data(), radius.data(), x.size(), reach,
                                       [&](std::size_t a, bool touches) { wide[a] = touches ? 1 : 0; });
    REQUIRE(tested == pairs.size() - pairs.size() % 4);
    std::size_t touching = 0, apart = 0;
    for (std::size_t a = 0; a < tested; ++a) {
        INFO("pair " << a);
        REQUIRE(wide[a] == (scalar_touches(pairs[a]) ? 1 : 0));
        ++(wide[a] == 1 ? touching : apart);
    }
    for (std::size_t a = tested; a < pairs.size(); ++a) CHECK(wide[a] == -1);
    // Both outcomes are common, so the ulps decide many pairs.
    CHECK(touching > 300);
    CHECK(apart > 300);
}

TEST_CASE("a run with the AVX2 touch test equals one with the scalar test bit for bit") {
    if (!processor_has_avx2()) return;
    // A jittered grid with gaps of about a per cent of a radius, moving fast enough for contacts to close and
    // open over the run, the last particle among them.
    agglo::rng g(22);
    agglo::sphere_packing spheres;
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 7; ++x)
                spheres.push_back(0.565e-3 * vec3(x, y, z) + 0.01e-3 * g.in_unit_ball(), g.uniform(0.27e-3, 0.29e-3));
    agglo::particle_state<true> start(spheres, glass.density);
    for (auto& v : start.velocities()) v = 0.5 * g.in_unit_ball();
    for (auto& w : start.angular_velocities()) w = 300.0 * g.in_unit_ball();
    const agglo::material_table table(glass, {0.3, 0.05, 0.5});
    const agglo::musen_hertz_mindlin law;

    struct outcome {
        std::vector<vec3> positions, spins;
        std::vector<std::size_t> contacts;  // per step
        std::vector<double> damping_losses;
    };
    const auto run = [&](std::optional<agglo::detail::simd_isa> isa) {
        agglo::detail::pinned_simd_isa() = isa;
        agglo::particle_state<true> state = start;
        agglo::pair_list<agglo::history_of<agglo::musen_hertz_mindlin>> pairs(0.05e-3);
        agglo::leapfrog integrator(2e-8);
        outcome out;
        for (int step = 0; step < 400; ++step)
            integrator.step(state, [&](agglo::particle_state<true>& s) {
                const auto r = agglo::accumulate_contact_forces(s, law, pairs, table,
                                                                agglo::contact_options{integrator.dt()});
                out.contacts.push_back(r.contacts);
                out.damping_losses.push_back(r.energy.damping_loss);
            });
        agglo::detail::pinned_simd_isa().reset();
        out.positions.assign(state.positions().begin(), state.positions().end());
        out.spins.assign(state.angular_velocities().begin(), state.angular_velocities().end());
        return out;
    };
    const outcome reference = run(agglo::detail::simd_isa::build);
    // Contacts both close and open over the run.
    std::size_t fewest = reference.contacts.front(), most = fewest;
    for (const std::size_t c : reference.contacts) fewest = std::min(fewest, c), most = std::max(most, c);
    REQUIRE(fewest > 0);
    REQUIRE(most > fewest + 10);
    const outcome wide = run(std::nullopt);
    CHECK(wide.contacts == reference.contacts);
    CHECK(wide.damping_losses == reference.damping_losses);
    CHECK(wide.positions == reference.positions);
    CHECK(wide.spins == reference.spins);
}
#else
TEST_CASE("the contact driver's AVX2 touch test is compared with the scalar one only where the build dispatches") {
    WARN("this build does not choose the contact driver's touch test at run time: its AVX2 copy is not compared");
}
#endif

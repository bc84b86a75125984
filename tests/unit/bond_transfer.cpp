// The bond driver's AVX2 gather and scatter (forces/detail/bond_transfer_avx2.hpp) against its scalar passes, which
// stay the reference: after each call of accumulate_bond_forces the particles' forces and torques and the bonds'
// stored state are the same bytes (a -0 told from a +0), for bond orders that exercise every path of the passes.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/error.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/core/thread_pool.hpp>
#include <agglo/forces/bond_forces.hpp>

#include <cstddef>
#include <cstring>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#if AGGLO_DETAIL_SIMD_DISPATCH && AGGLO_DETAIL_AVX2_VEC3
namespace {

using pairs_type = std::vector<std::pair<std::size_t, std::size_t>>;

// 40 spheres of 0.5 mm within a 3 mm cube (overlapping freely: the passes do not care), moving and spinning.
agglo::particle_state<true> scattered_spheres(agglo::rng& random) {
    agglo::sphere_packing spheres;
    std::uniform_real_distribution<double> place(0.0, 3e-3);
    for (int k = 0; k < 40; ++k) spheres.push_back(agglo::vec3(place(random), place(random), place(random)), 0.5e-3);
    agglo::particle_state<true> state(spheres, 2500.0);
    std::normal_distribution<double> speed(0.0, 0.05), spin(0.0, 50.0);
    for (std::size_t k = 0; k < state.size(); ++k) {
        state.velocities()[k] = agglo::vec3(speed(random), speed(random), speed(random));
        state.angular_velocities()[k] = agglo::vec3(spin(random), spin(random), spin(random));
    }
    return state;
}

// The bond orders: the passes hold the first particle's sums while it repeats, cover particle p + 1's x with each
// access to particle p, mask the last particle's, and go four bonds at a time with a scalar rest.
std::vector<pairs_type> bond_orders(std::size_t particles, agglo::rng& random) {
    std::vector<pairs_type> orders;
    const std::size_t last = particles - 1;
    // Neighbours in index, both ways, and the last particle at both ends: 2 * 39 + 2 bonds (a rest of 0).
    pairs_type neighbours;
    for (std::size_t i = 0; i + 1 < particles; ++i) neighbours.emplace_back(i, i + 1);
    for (std::size_t i = 0; i + 1 < particles; ++i) neighbours.emplace_back(i + 1, i);
    neighbours.emplace_back(last, 0);
    neighbours.emplace_back(3, last);
    orders.push_back(neighbours);
    // A star: one first particle, every other as the second, then every other as the first with the same second
    // (the second particle repeats in consecutive bonds): 2 * 39 + 1 bonds (a rest of 1).
    pairs_type star;
    for (std::size_t j = 1; j < particles; ++j) star.emplace_back(0, j);
    for (std::size_t i = 1; i < particles; ++i) star.emplace_back(i, 0);
    star.emplace_back(last, last - 1);
    orders.push_back(star);
    // Sparse bonds whose second particles' neighbours have none, so that their -0 and +0 stay as they were: 10
    // bonds (a rest of 2).
    pairs_type sparse;
    for (std::size_t i = 0; i + 3 < particles; i += 4) sparse.emplace_back(i, i + 2);
    orders.push_back(sparse);
    // Random pairs in random order, so the first particle changes at almost every bond: 263 bonds (a chunk of 256
    // and one of 7: a rest of 3), and 2 (a lone partial group).
    std::uniform_int_distribution<std::size_t> pick(0, last);
    for (const std::size_t count : {263, 2}) {
        pairs_type shuffled;
        while (shuffled.size() < count) {
            const std::size_t i = pick(random), j = pick(random);
            if (i != j) shuffled.emplace_back(i, j);
        }
        orders.push_back(shuffled);
    }
    return orders;
}

struct outcome {
    std::vector<agglo::vec3> forces, torques;
    std::vector<double> shear, bend, twist;
};

bool same_bytes(const std::vector<agglo::vec3>& a, const std::vector<agglo::vec3>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(agglo::vec3)) == 0;
}
bool same_bytes(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Three calls of the driver on the spheres, starting from forces and torques whose components are random, +0 and
// -0 (so a pass that turned a -0 into +0 would show), with `threads` threads under instruction set `isa`.
outcome run(const agglo::particle_state<true>& start, const pairs_type& pairs, agglo::detail::simd_isa isa,
            unsigned threads) {
    agglo::detail::pinned_simd_isa() = isa;
    agglo::particle_state<true> state = start;
    agglo::bond_state bonds(state, pairs, std::vector<double>(pairs.size(), 0.2e-3));
    const agglo::solid_bond law{agglo::solid_bond_parameters{}};
    agglo::thread_pool pool(threads);
    agglo::bond_thread_workspace workspace;
    outcome out;
    for (int call = 0; call < 3; ++call) {
        for (std::size_t k = 0; k < state.size(); ++k) {
            const double sign = k % 2 == 0 ? 1.0 : -1.0;
            state.forces()[k] = agglo::vec3(sign * 0.0, 1e-3 * static_cast<double>(k), -0.0);
            state.torques()[k] = agglo::vec3(-0.0, sign * 0.0, 1e-6 * static_cast<double>(k));
        }
        // Moves that turn the bonds, so that the stored springs are loaded by the next call.
        for (std::size_t k = 0; k < state.size(); ++k) state.positions()[k] += 1e-7 * state.velocities()[k];
        agglo::accumulate_bond_forces(state, bonds, law, 1e-7 * call, 1e-7, threads > 1 ? &pool : nullptr,
                                      threads > 1 ? &workspace : nullptr);
        out.forces.insert(out.forces.end(), state.forces().begin(), state.forces().end());
        out.torques.insert(out.torques.end(), state.torques().begin(), state.torques().end());
    }
    agglo::detail::pinned_simd_isa().reset();
    for (std::size_t k = 0; k < bonds.size(); ++k) {
        for (int d = 0; d < 3; ++d) {
            out.shear.push_back(bonds.shear_force(k)[d]);
            out.bend.push_back(bonds.bending_moment(k)[d]);
        }
        out.twist.push_back(bonds.twisting_moment(k));
    }
    return out;
}

}  // namespace

TEST_CASE("the AVX2 gather and scatter of the bond driver give the scalar passes' bytes") {
    const agglo::detail::simd_isa best = agglo::detail::processor_simd_isa();
    if (best == agglo::detail::simd_isa::build) {
        WARN("this processor lacks AVX2: the bond driver's AVX2 passes are not tested");
        return;
    }
    agglo::rng random(11);
    const agglo::particle_state<true> start = scattered_spheres(random);
    for (const pairs_type& pairs : bond_orders(start.size(), random)) {
        INFO(pairs.size() << " bonds");
        const outcome reference = run(start, pairs, agglo::detail::simd_isa::build, 1);
        for (const unsigned threads : {1u, 3u}) {
            INFO(threads << " threads");
            const outcome wide = run(start, pairs, best, threads);
            CHECK(same_bytes(wide.forces, reference.forces));
            CHECK(same_bytes(wide.torques, reference.torques));
            CHECK(same_bytes(wide.shear, reference.shear));
            CHECK(same_bytes(wide.bend, reference.bend));
            CHECK(same_bytes(wide.twist, reference.twist));
        }
    }
}

TEST_CASE("the AVX2 gather refuses a bond to a particle the state does not have, as the scalar one does") {
    agglo::rng random(12);
    const agglo::particle_state<true> all = scattered_spheres(random);
    // The bond to the missing particle comes first, in a whole group of four.
    pairs_type pairs{{0, all.size() - 1}};
    for (std::size_t i = 0; i + 2 < all.size(); ++i) pairs.emplace_back(i, i + 1);
    agglo::sphere_packing fewer;
    for (std::size_t k = 0; k + 1 < all.size(); ++k) fewer.push_back(all.positions()[k], all.radii()[k]);
    for (const agglo::detail::simd_isa isa : {agglo::detail::simd_isa::build, agglo::detail::processor_simd_isa()}) {
        agglo::particle_state<true> state(fewer, 2500.0);
        agglo::bond_state bonds(all, pairs, std::vector<double>(pairs.size(), 0.2e-3));
        agglo::detail::pinned_simd_isa() = isa;
        CHECK_THROWS_AS(agglo::accumulate_bond_forces(state, bonds, agglo::solid_bond{agglo::solid_bond_parameters{}},
                                                      0.0, 1e-7),
                        agglo::invalid_parameter);
        agglo::detail::pinned_simd_isa().reset();
    }
}
#else
TEST_CASE("the bond driver's AVX2 passes are compared with the scalar ones only where the build dispatches") {
    WARN("this build does not choose the bond driver's passes at run time: their AVX2 copy is not compared");
}
#endif

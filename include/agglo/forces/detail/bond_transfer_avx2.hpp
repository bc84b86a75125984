// The bond driver's gather and scatter (forces/bond_forces.hpp) four bonds at a time in AVX2, for particle arrays
// that are contiguous vec3 (core/detail/avx2_vec3.hpp): a particle's vector is one 256-bit load, four bonds' vectors
// are transposed into the chunk's rows, and the loads come back the same way. Done one double at a time, the two
// passes took as long as the bond law itself (a whole run's profile: the gather 17 %, the scatter 18 %, the law
// 31 %), held up by their 23 scalar loads and stores per bond each.
//
// The bits are the scalar passes': every sum is the same IEEE operation in the same order. The scatter subtracts
// the chunk's (moment - arm) from the second particle's torque, which is exactly minus (arm - moment) in
// round-to-nearest, so that the lane beyond the vector subtracts +0. Cost: O(m) per chunk, about 4 loads, 3 stores
// and 5 shuffles per bond in each pass.
#pragma once

#include <cstddef>
#include <cstdint>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/core/detail/avx2_vec3.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3

// Bonds [0, m) of the chunk whose particle indices start at first and second: the kinematics into c as
// gather_bond_chunk writes them (the rows of d = x_i - x_j, w_i + w_j, w_i - w_j), four bonds at a time; returns the
// number gathered (m less m % 4, the rest for the scalar pass) or m + 1 if an index is not below `particles`.
[[gnu::target("avx2")]] inline std::size_t gather_bond_rows_avx2(const std::uint32_t* first,
                                                                 const std::uint32_t* second, const double* x,
                                                                 const double* w, std::size_t particles,
                                                                 std::size_t m, bond_chunk& c) noexcept {
    const std::size_t whole = m - m % 4;
    for (std::size_t k = 0; k < whole; k += 4) {
        __m256d d[4], sum[4], difference[4];
        for (std::size_t q = 0; q < 4; ++q) {
            const std::size_t a = first[k + q], b = second[k + q];
            if (a >= particles || b >= particles) return m + 1;
            const __m256d wa = load_vec3(w, a, particles), wb = load_vec3(w, b, particles);
            d[q] = _mm256_sub_pd(load_vec3(x, a, particles), load_vec3(x, b, particles));
            sum[q] = _mm256_add_pd(wa, wb);
            difference[q] = _mm256_sub_pd(wa, wb);
        }
        store_rows(d[0], d[1], d[2], d[3], c.v[0] + k, c.v[1] + k, c.v[2] + k);
        store_rows(sum[0], sum[1], sum[2], sum[3], c.v[3] + k, c.v[4] + k, c.v[5] + k);
        store_rows(difference[0], difference[1], difference[2], difference[3], c.v[6] + k, c.v[7] + k, c.v[8] + k);
    }
    return whole;
}

// The loads of bonds [0, m) of the evaluated chunk added to their particles as scatter_bond_chunk adds them: the
// first particle's sums held in registers while it stays the same (detail/held_sums.hpp), the second's in memory.
[[gnu::target("avx2")]] inline void scatter_bond_rows_avx2(const std::uint32_t* first, const std::uint32_t* second,
                                                           double* f, double* torque, std::size_t particles,
                                                           std::size_t m, const bond_chunk& c) noexcept {
    if (m == 0) return;
    held_vec3_sums held(f, torque, particles, first[0]);
    for (std::size_t k = 0; k < m; k += 4) {
        // A chunk holds bond_chunk_size (a multiple of 4) rows, so the last group's rows exist; lanes past m are
        // not used.
        __m256d force[4], arm[4], moment[4];
        load_columns(c.v[0] + k, c.v[1] + k, c.v[2] + k, force);
        load_columns(c.v[3] + k, c.v[4] + k, c.v[5] + k, arm);
        load_columns(c.v[6] + k, c.v[7] + k, c.v[8] + k, moment);
        const std::size_t group = m - k < 4 ? m - k : 4;
        for (std::size_t q = 0; q < group; ++q) {
            const std::size_t b = second[k + q];
            held.hold(first[k + q]);
            held.add(force[q], _mm256_add_pd(arm[q], moment[q]));
            subtract_from_vec3(f, b, particles, force[q]);
            subtract_from_vec3(torque, b, particles, _mm256_sub_pd(moment[q], arm[q]));
        }
    }
    held.store();
}

#endif

}  // namespace agglo::detail

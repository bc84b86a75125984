// The bond driver's gather and scatter (forces/bond_forces.hpp) four bonds at a time in AVX2, for particle arrays
// that are contiguous vec3 (three doubles each): a particle's vector is one 256-bit load, four bonds' vectors are
// transposed into the chunk's rows with seven shuffles, and the loads come back the same way. Done one double at a
// time, the two passes took as long as the bond law itself (a whole run's profile: the gather 17 %, the scatter
// 18 %, the law 31 %), held up by their 23 scalar loads and stores per bond each.
//
// The bits are the scalar passes': every sum is the same IEEE operation in the same order. A 256-bit access to
// particle p also covers the x of particle p + 1: a load of it is never used; the scatter's read-modify-write of
// p's force subtracts 0 from it (x - 0 = x, for -0 too) and of p's torque subtracts the chunk's (moment - arm),
// which is exactly minus (arm - moment) in round-to-nearest, so both are what the scalar pass adds. The last
// particle's accesses are masked, never beyond the arrays. Cost: O(m) per chunk, about 4 loads, 3 stores and 5
// shuffles per bond in each pass.
#pragma once

#include <cstddef>
#include <cstdint>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/core/detail/simd_isa.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define AGGLO_DETAIL_BOND_TRANSFER_AVX2 1
#include <immintrin.h>
#else
#define AGGLO_DETAIL_BOND_TRANSFER_AVX2 0
#endif

namespace agglo::detail {

#if AGGLO_DETAIL_BOND_TRANSFER_AVX2

// Whether this process runs the AVX2 passes: always where the build targets AVX2, else where the processor has it.
[[nodiscard]] inline bool bond_transfer_avx2_runs() noexcept {
#if defined(__AVX2__)
    return true;
#else
    return chosen_simd_isa() != simd_isa::build;
#endif
}

[[gnu::target("avx2"), gnu::always_inline]] inline __m256i lanes_of_a_vec3() noexcept {
    return _mm256_setr_epi64x(-1, -1, -1, 0);
}

// The vector of particle p at lanes 0 to 2 of the result; lane 3 is not to be used.
[[gnu::target("avx2"), gnu::always_inline]] inline __m256d load_vec3(const double* base, std::size_t p,
                                                                     std::size_t particles) noexcept {
    const double* at = base + 3 * p;
    return p + 1 < particles ? _mm256_loadu_pd(at) : _mm256_maskload_pd(at, lanes_of_a_vec3());
}

// Stores lanes 0 to 2 of v as particle p's vector.
[[gnu::target("avx2"), gnu::always_inline]] inline void store_vec3(double* base, std::size_t p, __m256d v) noexcept {
    double* at = base + 3 * p;
    _mm_storeu_pd(at, _mm256_castpd256_pd128(v));
    _mm_store_sd(at + 2, _mm256_extractf128_pd(v, 1));
}

// Particle p's vector less lanes 0 to 2 of v, whose lane 3 is +0 (p's neighbour, which the access covers, is
// rewritten with its own value: the scatter runs on one thread, and the neighbour's held sums are stored later).
[[gnu::target("avx2"), gnu::always_inline]] inline void subtract_from_vec3(double* base, std::size_t p,
                                                                           std::size_t particles, __m256d v) noexcept {
    double* at = base + 3 * p;
    if (p + 1 < particles) {
        _mm256_storeu_pd(at, _mm256_sub_pd(_mm256_loadu_pd(at), v));
    } else {
        const __m256i lanes = lanes_of_a_vec3();
        _mm256_maskstore_pd(at, lanes, _mm256_sub_pd(_mm256_maskload_pd(at, lanes), v));
    }
}

// Rows 0 to 2 of the four vectors a, b, c, d, written to row0[0..3], row1[0..3], row2[0..3].
[[gnu::target("avx2"), gnu::always_inline]] inline void store_rows(__m256d a, __m256d b, __m256d c, __m256d d,
                                                                   double* row0, double* row1, double* row2) noexcept {
    const __m256d ab_even = _mm256_unpacklo_pd(a, b), ab_odd = _mm256_unpackhi_pd(a, b);
    const __m256d cd_even = _mm256_unpacklo_pd(c, d), cd_odd = _mm256_unpackhi_pd(c, d);
    _mm256_storeu_pd(row0, _mm256_permute2f128_pd(ab_even, cd_even, 0x20));
    _mm256_storeu_pd(row1, _mm256_permute2f128_pd(ab_odd, cd_odd, 0x20));
    _mm256_storeu_pd(row2, _mm256_permute2f128_pd(ab_even, cd_even, 0x31));
}

// The four vectors (row0[q], row1[q], row2[q], +0) for q = 0..3.
[[gnu::target("avx2"), gnu::always_inline]] inline void load_columns(const double* row0, const double* row1,
                                                                     const double* row2, __m256d out[4]) noexcept {
    const __m256d a = _mm256_loadu_pd(row0), b = _mm256_loadu_pd(row1), c = _mm256_loadu_pd(row2);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d ab_even = _mm256_unpacklo_pd(a, b), ab_odd = _mm256_unpackhi_pd(a, b);
    const __m256d c_even = _mm256_unpacklo_pd(c, zero), c_odd = _mm256_unpackhi_pd(c, zero);
    out[0] = _mm256_permute2f128_pd(ab_even, c_even, 0x20);
    out[1] = _mm256_permute2f128_pd(ab_odd, c_odd, 0x20);
    out[2] = _mm256_permute2f128_pd(ab_even, c_even, 0x31);
    out[3] = _mm256_permute2f128_pd(ab_odd, c_odd, 0x31);
}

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
    std::size_t held = first[0];
    __m256d held_force = load_vec3(f, held, particles), held_torque = load_vec3(torque, held, particles);
    for (std::size_t k = 0; k < m; k += 4) {
        // A chunk holds bond_chunk_size (a multiple of 4) rows, so the last group's rows exist; lanes past m are
        // not used.
        __m256d force[4], arm[4], moment[4];
        load_columns(c.v[0] + k, c.v[1] + k, c.v[2] + k, force);
        load_columns(c.v[3] + k, c.v[4] + k, c.v[5] + k, arm);
        load_columns(c.v[6] + k, c.v[7] + k, c.v[8] + k, moment);
        const std::size_t group = m - k < 4 ? m - k : 4;
        for (std::size_t q = 0; q < group; ++q) {
            const std::size_t a = first[k + q], b = second[k + q];
            if (a != held) {
                store_vec3(f, held, held_force);
                store_vec3(torque, held, held_torque);
                held = a;
                held_force = load_vec3(f, a, particles);
                held_torque = load_vec3(torque, a, particles);
            }
            held_force = _mm256_add_pd(held_force, force[q]);
            subtract_from_vec3(f, b, particles, force[q]);
            held_torque = _mm256_add_pd(held_torque, _mm256_add_pd(arm[q], moment[q]));
            subtract_from_vec3(torque, b, particles, _mm256_sub_pd(moment[q], arm[q]));
        }
    }
    store_vec3(f, held, held_force);
    store_vec3(torque, held, held_torque);
}

#endif

}  // namespace agglo::detail

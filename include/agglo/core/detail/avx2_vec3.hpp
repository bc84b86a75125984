// Particle vectors stored as contiguous vec3 (three doubles each), read and written in AVX2: a vector is one 256-bit
// access, four of them are transposed into rows (structure of arrays) with seven shuffles and back. Used by the
// bond driver's gather and scatter (forces/detail/bond_transfer_avx2.hpp) and the contact driver's touch test
// (forces/detail/touch_test_avx2.hpp), which keep their scalar passes' bits.
//
// A 256-bit access to particle p also covers the x of particle p + 1: a load of it is never used, and
// subtract_from_vec3 rewrites it with x - 0 = x (exact, for -0 too). The last particle's accesses must be the masked
// ones, never beyond the arrays. Cost: none beyond the accesses.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <ranges>
#include <type_traits>

#include "agglo/core/detail/simd_isa.hpp"
#include "agglo/core/vec.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define AGGLO_DETAIL_AVX2_VEC3 1
#include <immintrin.h>
#else
#define AGGLO_DETAIL_AVX2_VEC3 0
#endif

namespace agglo::detail {

// A view of particle vectors stored as contiguous vec3, which the AVX2 copies read and write directly.
template <class View>
concept contiguous_vec3s = std::ranges::contiguous_range<View> &&
                           std::same_as<std::remove_cv_t<std::ranges::range_value_t<View>>, vec3> &&
                           sizeof(vec3) == 3 * sizeof(double);

// A view of contiguous doubles (radii, masses).
template <class View>
concept contiguous_doubles =
    std::ranges::contiguous_range<View> && std::same_as<std::remove_cv_t<std::ranges::range_value_t<View>>, double>;

#if AGGLO_DETAIL_AVX2_VEC3

// Whether this process runs the AVX2 copies: always where the build targets AVX2, else where the processor has
// it (and no test pinned a narrower copy, core/detail/simd_isa.hpp).
[[nodiscard]] inline bool avx2_runs() noexcept {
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

// Particle p's vector less lanes 0 to 2 of v, whose lane 3 must be +0: p + 1's x, which the access covers, is
// rewritten with its own value, so the caller must be the array's only writer while it runs, and store any sums of
// p + 1 it holds in registers afterwards.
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

// All four rows of a, b, c, d: rows[r] = (a[r], b[r], c[r], d[r]).
[[gnu::target("avx2"), gnu::always_inline]] inline void transpose_rows4(__m256d a, __m256d b, __m256d c, __m256d d,
                                                                        __m256d rows[4]) noexcept {
    const __m256d ab_even = _mm256_unpacklo_pd(a, b), ab_odd = _mm256_unpackhi_pd(a, b);
    const __m256d cd_even = _mm256_unpacklo_pd(c, d), cd_odd = _mm256_unpackhi_pd(c, d);
    rows[0] = _mm256_permute2f128_pd(ab_even, cd_even, 0x20);
    rows[1] = _mm256_permute2f128_pd(ab_odd, cd_odd, 0x20);
    rows[2] = _mm256_permute2f128_pd(ab_even, cd_even, 0x31);
    rows[3] = _mm256_permute2f128_pd(ab_odd, cd_odd, 0x31);
}

// Rows 0 to 2 only (the fourth row's shuffle is left out by the compiler).
[[gnu::target("avx2"), gnu::always_inline]] inline void transpose_rows(__m256d a, __m256d b, __m256d c, __m256d d,
                                                                       __m256d rows[3]) noexcept {
    __m256d all[4];
    transpose_rows4(a, b, c, d, all);
    rows[0] = all[0], rows[1] = all[1], rows[2] = all[2];
}

// The same rows written to row0[0..3], row1[0..3], row2[0..3].
[[gnu::target("avx2"), gnu::always_inline]] inline void store_rows(__m256d a, __m256d b, __m256d c, __m256d d,
                                                                   double* row0, double* row1, double* row2) noexcept {
    __m256d rows[3];
    transpose_rows(a, b, c, d, rows);
    _mm256_storeu_pd(row0, rows[0]);
    _mm256_storeu_pd(row1, rows[1]);
    _mm256_storeu_pd(row2, rows[2]);
}

// Particle p's vector plus lanes 0 to 2 of v, whose lane 3 must be +0 (subtract_from_vec3's conditions): p's
// vector less v with its first three signs flipped, which is the sum exactly.
[[gnu::target("avx2"), gnu::always_inline]] inline void add_to_vec3(double* base, std::size_t p, std::size_t particles,
                                                                    __m256d v) noexcept {
    subtract_from_vec3(base, p, particles, _mm256_xor_pd(v, _mm256_setr_pd(-0.0, -0.0, -0.0, 0.0)));
}

// The four vectors (a[q], b[q], c[q], +0) for q = 0..3 of the rows a, b, c.
[[gnu::target("avx2"), gnu::always_inline]] inline void columns_of(__m256d a, __m256d b, __m256d c,
                                                                   __m256d out[4]) noexcept {
    transpose_rows4(a, b, c, _mm256_setzero_pd(), out);
}

// The four vectors (row0[q], row1[q], row2[q], +0) for q = 0..3.
[[gnu::target("avx2"), gnu::always_inline]] inline void load_columns(const double* row0, const double* row1,
                                                                     const double* row2, __m256d out[4]) noexcept {
    columns_of(_mm256_loadu_pd(row0), _mm256_loadu_pd(row1), _mm256_loadu_pd(row2), out);
}

// Particles which[0..count) of the vec3 arrays a, b, c (`particles` vectors each) packed as nine doubles each, a's
// vector, b's, c's, into out, which must have a double to spare after the last: one load and one store a vector,
// each store's fourth lane overwritten by the next one (the last by the spare double). The exports of the slabs'
// ghost exchange (experiments/bonded_dem.hpp).
[[gnu::target("avx2")]] inline void pack_vec3_triples(const double* a, const double* b, const double* c,
                                                      std::size_t particles, const std::uint32_t* which,
                                                      std::size_t count, double* out) noexcept {
    for (std::size_t q = 0; q < count; ++q, out += 9) {
        const std::size_t p = which[q];
        _mm256_storeu_pd(out, load_vec3(a, p, particles));
        _mm256_storeu_pd(out + 3, load_vec3(b, p, particles));
        _mm256_storeu_pd(out + 6, load_vec3(c, p, particles));
    }
}

// The reverse for one particle: the nine doubles at in, which must have a double readable after them, to particle
// p of a, b and c.
[[gnu::target("avx2"), gnu::always_inline]] inline void unpack_vec3_triple(const double* in, double* a, double* b,
                                                                           double* c, std::size_t p) noexcept {
    store_vec3(a, p, _mm256_loadu_pd(in));
    store_vec3(b, p, _mm256_loadu_pd(in + 3));
    store_vec3(c, p, _mm256_loadu_pd(in + 6));
}

// The force and torque sums of one particle held in registers while consecutive loads act on it first, as
// detail/held_sums.hpp holds them for the scalar passes: the sums of adding in memory, in the same order, as long as
// no load's second particle is the held one.
class held_vec3_sums {
public:
    [[gnu::target("avx2"), gnu::always_inline]] held_vec3_sums(double* f, double* t, std::size_t particles,
                                                               std::size_t first) noexcept
        : f_(f), t_(t), particles_(particles), held_(first), force_(load_vec3(f, first, particles)),
          torque_(load_vec3(t, first, particles)) {}

    // Holds particle i's sums, storing the last one's back if i is another.
    [[gnu::target("avx2"), gnu::always_inline]] void hold(std::size_t i) noexcept {
        if (i == held_) return;
        store();
        held_ = i;
        force_ = load_vec3(f_, i, particles_);
        torque_ = load_vec3(t_, i, particles_);
    }
    [[gnu::target("avx2"), gnu::always_inline]] void add(__m256d force, __m256d torque) noexcept {
        force_ = _mm256_add_pd(force_, force);
        torque_ = _mm256_add_pd(torque_, torque);
    }
    // Stores the held sums back; call once the last load is added.
    [[gnu::target("avx2"), gnu::always_inline]] void store() noexcept {
        store_vec3(f_, held_, force_);
        store_vec3(t_, held_, torque_);
    }

private:
    double* f_;
    double* t_;
    std::size_t particles_;
    std::size_t held_;
    __m256d force_, torque_;
};

#endif

}  // namespace agglo::detail

// Whether some particle moved beyond its allowance since a reference: the test every step makes three times (the
// pair list, spatial/pair_list.hpp; the wall contacts, walls/plane_wall.hpp; a slab's ghosts,
// experiments/bonded_dem.hpp). Every allowance is at least a common one. In AVX2, four particles' twelve coordinates
// are three loads, and when no coordinate moved by more than the common allowance over the square root of three,
// no particle of the four can have: no per-particle sum (the wall contacts' reference, renewed as the wall moves,
// passes so nearly always). A group that fails this has its four squared displacements formed side by side, and
// only a particle above the common allowance goes to the caller's own exact test (the pair list's reference ages
// over tens of thousands of steps, and then most groups hold a particle that moved past that bound). So
// the answer is the scalar loop's; a NaN fails every test, as it fails the scalar one.
// Cost: O(n): per four particles three loads, three subtractions, three products and two maxima, and for a group
// that fails, about twenty instructions more.
#pragma once

#include <cstddef>

#include "agglo/core/detail/avx2_vec3.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3
// Groups of four particles from the start: n + 1 when exact(i) held for one, else where the scalar rest starts.
template <class Exact>
[[gnu::target("avx2")]] std::size_t moved_groups_avx2(const double* x, const double* reference, std::size_t n,
                                                      double common2, double bound, Exact& exact) {
    const __m256d limit = _mm256_set1_pd(bound), near = _mm256_set1_pd(common2 * (1.0 - 1e-12));
    const std::size_t whole = n - n % 4;
    for (std::size_t i = 0; i < whole; i += 4) {
        const double* a = x + 3 * i;
        const double* b = reference + 3 * i;
        const __m256d d0 = _mm256_sub_pd(_mm256_loadu_pd(a), _mm256_loadu_pd(b));
        const __m256d d1 = _mm256_sub_pd(_mm256_loadu_pd(a + 4), _mm256_loadu_pd(b + 4));
        const __m256d d2 = _mm256_sub_pd(_mm256_loadu_pd(a + 8), _mm256_loadu_pd(b + 8));
        const __m256d largest = _mm256_max_pd(_mm256_max_pd(_mm256_mul_pd(d0, d0), _mm256_mul_pd(d1, d1)),
                                              _mm256_mul_pd(d2, d2));
        if (_mm256_movemask_pd(_mm256_cmp_pd(largest, limit, _CMP_GT_OQ)) == 0) continue;
        // The four squared displacements side by side; the caller's test only for those above common2 (less a
        // margin for a sum taken in another order).
        __m256d rows[3];
        transpose_rows(_mm256_sub_pd(_mm256_loadu_pd(a), _mm256_loadu_pd(b)),
                       _mm256_sub_pd(_mm256_loadu_pd(a + 3), _mm256_loadu_pd(b + 3)),
                       _mm256_sub_pd(_mm256_loadu_pd(a + 6), _mm256_loadu_pd(b + 6)),
                       _mm256_sub_pd(load_vec3(x, i + 3, n), load_vec3(reference, i + 3, n)), rows);
        const __m256d moved2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(rows[0], rows[0]), _mm256_mul_pd(rows[1], rows[1])),
            _mm256_mul_pd(rows[2], rows[2]));
        int candidates = _mm256_movemask_pd(_mm256_cmp_pd(moved2, near, _CMP_GT_OQ));
        for (std::size_t q = i; candidates != 0; ++q, candidates >>= 1)
            if ((candidates & 1) != 0 && exact(q)) return n + 1;
    }
    return whole;
}
#endif

// True when exact(i) holds for some i in [0, n), where x and reference are n contiguous vec3 each and exact(i) can
// only hold where |x_i - reference_i|^2 > common2 (m^2).
template <class Exact>
[[nodiscard]] bool any_moved_beyond(const double* x, const double* reference, std::size_t n, double common2,
                                    Exact&& exact) {
    std::size_t i = 0;
#if AGGLO_DETAIL_AVX2_VEC3
    if (avx2_runs()) {
        // The three squares of a particle are each at most bound, their rounded sum at most 3 bound (1 + 2^-52)^2,
        // which the 1e-12 keeps at or below common2.
        const double bound = common2 / 3.0 * (1.0 - 1e-12);
        i = moved_groups_avx2(x, reference, n, common2, bound, exact);
        if (i == n + 1) return true;
    }
#endif
    for (; i < n; ++i)
        if (exact(i)) return true;
    return false;
}

}  // namespace agglo::detail

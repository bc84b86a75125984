// The contact driver's first pass (forces/contact_forces.hpp) four candidate pairs at a time in AVX2: whether each
// pair of the pair list touches, |x_i - x_j|^2 < (r_i + r_j + reach)^2, for particle arrays of contiguous vec3 and
// radii of contiguous doubles (core/detail/avx2_vec3.hpp). The four separations are one 256-bit subtraction each,
// transposed into rows so that their squared lengths and the four reaches take one operation per term; the pair's
// bookkeeping (listing a touching pair, resetting a separated pair's history) stays the driver's, handed each
// pair's outcome in list order. The sums are the scalar pass's, in its order, so the outcome is the same for every
// pair. Cost: O(pairs), about 4 loads and 4 shuffles per pair where the scalar pass does 8 loads.
#pragma once

#include <cstddef>
#include <cstdint>

#include "agglo/core/detail/avx2_vec3.hpp"
#include "agglo/spatial/pair_list.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3

// Calls visit(a, touches) for the pairs a in [0, count - count % 4) of `pairs`, in order, and returns that count
// (the rest are for the scalar pass). Every index must be below `particles` (the pair list's are).
template <class Visit>
[[gnu::target("avx2")]] std::size_t touch_test_avx2(const index_pair* pairs, std::size_t count, const double* x,
                                                    const double* radius, std::size_t particles, double reach,
                                                    Visit&& visit) {
    const std::size_t whole = count - count % 4;
    const __m256d extra = _mm256_set1_pd(reach);
    for (std::size_t a = 0; a < whole; a += 4) {
        __m256d separation[4];
        for (std::size_t q = 0; q < 4; ++q) {
            const std::size_t i = pairs[a + q].i, j = pairs[a + q].j;
            separation[q] = _mm256_sub_pd(load_vec3(x, i, particles), load_vec3(x, j, particles));
        }
        __m256d s[3];
        transpose_rows(separation[0], separation[1], separation[2], separation[3], s);
        const __m256d distance2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(s[0], s[0]), _mm256_mul_pd(s[1], s[1])),
                                                _mm256_mul_pd(s[2], s[2]));
        const __m256d radius_i = _mm256_setr_pd(radius[pairs[a].i], radius[pairs[a + 1].i], radius[pairs[a + 2].i],
                                                radius[pairs[a + 3].i]);
        const __m256d radius_j = _mm256_setr_pd(radius[pairs[a].j], radius[pairs[a + 1].j], radius[pairs[a + 2].j],
                                                radius[pairs[a + 3].j]);
        const __m256d touch = _mm256_add_pd(_mm256_add_pd(radius_i, radius_j), extra);
        const int touching = _mm256_movemask_pd(_mm256_cmp_pd(distance2, _mm256_mul_pd(touch, touch), _CMP_LT_OQ));
        for (std::size_t q = 0; q < 4; ++q) visit(a + q, ((touching >> q) & 1) != 0);
    }
    return whole;
}

#endif

}  // namespace agglo::detail

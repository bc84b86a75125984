// The leapfrog's kick and drift (integrate/leapfrog.hpp) four particles at a time in AVX2, for states whose
// vectors are contiguous vec3 and whose inverse masses and inertias are contiguous doubles
// (core/detail/avx2_vec3.hpp): four particles' vectors are three 256-bit vectors of each array, read and written
// whole, and each particle's kick factor is spread over its three lanes by one permutation. Every component gets
// the scalar loop's operations, v + (kick / m) F, then x + dt v, and w + (kick / I) M, so the state is the same bits.
// Cost: O(N), about 9 loads, 6 stores and 8 operations per four particles' array triple.
#pragma once

#include <cstddef>

#include "agglo/core/detail/avx2_vec3.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3

// s = (s0, s1, s2, s3) spread over four particles' twelve components: (s0 s0 s0 s1), (s1 s1 s2 s2), (s2 s3 s3 s3).
[[gnu::target("avx2"), gnu::always_inline]] inline void spread_over_vec3s(__m256d s, __m256d out[3]) noexcept {
    out[0] = _mm256_permute4x64_pd(s, 0x40);
    out[1] = _mm256_permute4x64_pd(s, 0xA5);
    out[2] = _mm256_permute4x64_pd(s, 0xFE);
}

// vector[k] += (kick * factor[particle of k]) * rate[k] for the 12 components of particles [i, i + 4).
[[gnu::target("avx2"), gnu::always_inline]] inline void kick_vec3s(double* vector, const double* rate,
                                                                   const double* factor, double kick,
                                                                   std::size_t i) noexcept {
    __m256d scale[3];
    spread_over_vec3s(_mm256_mul_pd(_mm256_set1_pd(kick), _mm256_loadu_pd(factor + i)), scale);
    for (std::size_t part = 0; part < 3; ++part) {
        double* at = vector + 3 * i + 4 * part;
        _mm256_storeu_pd(at, _mm256_add_pd(_mm256_loadu_pd(at),
                                           _mm256_mul_pd(scale[part], _mm256_loadu_pd(rate + 3 * i + 4 * part))));
    }
}

// The kick and drift of particles [0, n - n % 4), translation and (Rotation) spin; returns that count, the rest for
// the scalar loop.
template <bool Rotation>
[[gnu::target("avx2")]] std::size_t kick_drift_avx2(double* x, double* v, const double* f, const double* inverse_mass,
                                                   double* w, const double* torque, const double* inverse_inertia,
                                                   double kick, double dt, std::size_t n) noexcept {
    const std::size_t whole = n - n % 4;
    const __m256d step = _mm256_set1_pd(dt);
    for (std::size_t i = 0; i < whole; i += 4) {
        kick_vec3s(v, f, inverse_mass, kick, i);
        for (std::size_t part = 0; part < 3; ++part) {
            double* at = x + 3 * i + 4 * part;
            _mm256_storeu_pd(at, _mm256_add_pd(_mm256_loadu_pd(at),
                                               _mm256_mul_pd(step, _mm256_loadu_pd(v + 3 * i + 4 * part))));
        }
        if constexpr (Rotation) kick_vec3s(w, torque, inverse_inertia, kick, i);
    }
    return whole;
}

#endif

}  // namespace agglo::detail

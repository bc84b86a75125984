// The gather of the contact driver's batches (forces/contact_forces.hpp, batched_contact_forces) four touching
// pairs at a time in AVX2, for particle arrays of contiguous vec3 and doubles (core/detail/avx2_vec3.hpp): each
// particle vector is one 256-bit load, a pair's differences one subtraction, and four pairs' vectors go into the
// batch's rows (detail/contact_batch.hpp) through shuffles; a tangential spring stored as four doubles (xi, then
// its energy) is one load too. A group with a pair of two fixed particles, or with coincident centres, is left to
// the scalar gather, which skips the one and reports the other. The values are the scalar gather's: the same
// differences and sums. The springs the law leaves go back the same way, four lanes' rows turned into four springs.
// Cost: O(pairs), about 8 loads, 8 stores and 10 shuffles per pair where the scalar gather does some 40 scalar loads
// and stores.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

#include "agglo/contact/tangential/mindlin.hpp"
#include "agglo/core/detail/avx2_vec3.hpp"
#include "agglo/forces/detail/contact_batch.hpp"
#include "agglo/spatial/pair_list.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3

// A Mindlin spring as the gather loads it and the store writes it back: xi and its energy, four doubles in a row.
inline const double* stored_spring(const mindlin_tangential::history_type& h) noexcept {
    using history = mindlin_tangential::history_type;
    static_assert(offsetof(history, displacement) == 0 && offsetof(history, energy) == 3 * sizeof(double) &&
                  sizeof(history) == 4 * sizeof(double));
    return reinterpret_cast<const double*>(&h);
}
inline double* stored_spring(mindlin_tangential::history_type& h) noexcept {
    return const_cast<double*>(stored_spring(std::as_const(h)));
}

// The particle arrays the gather reads.
struct contact_gather_arrays {
    const double* x;             // positions, vec3
    const double* v;             // velocities, vec3
    const double* w;             // spins, vec3
    const double* radius;        // m
    const double* inverse_mass;  // 1/kg
    std::size_t particles;
};

// Gathers touching pairs t = from, from + 4, ... into lanes b.size on, while a whole group of four fits before
// `end` and is one the gather takes; returns the first pair not gathered. touching[t] indexes `list`; spring(k), if
// Spring, gives list pair k's spring as four doubles, and marked(k) is called for each pair gathered, in order.
template <bool Spring, class SpringOf, class Marked>
[[gnu::target("avx2")]] std::size_t gather_contact_rows_avx2(const std::uint32_t* touching, const index_pair* list,
                                                            std::size_t from, std::size_t end,
                                                            const contact_gather_arrays& p, contact_batch& b,
                                                            SpringOf&& spring, Marked&& marked) {
    using C = contact_batch;
    std::size_t t = from;
    for (; t + 4 <= end; t += 4) {
        std::uint32_t i[4], j[4];
        double radius_i[4], radius_j[4], mass_sum[4];
        bool movable = true;
        for (std::size_t q = 0; q < 4; ++q) {
            const index_pair pair = list[touching[t + q]];
            i[q] = pair.i, j[q] = pair.j;
            mass_sum[q] = p.inverse_mass[pair.i] + p.inverse_mass[pair.j];
            movable &= mass_sum[q] != 0.0;
            radius_i[q] = p.radius[pair.i], radius_j[q] = p.radius[pair.j];
        }
        if (!movable) break;
        __m256d separation[4], velocity[4], spin_i[4], spin_j[4];
        for (std::size_t q = 0; q < 4; ++q) {
            separation[q] = _mm256_sub_pd(load_vec3(p.x, i[q], p.particles), load_vec3(p.x, j[q], p.particles));
            velocity[q] = _mm256_sub_pd(load_vec3(p.v, i[q], p.particles), load_vec3(p.v, j[q], p.particles));
            spin_i[q] = load_vec3(p.w, i[q], p.particles);
            spin_j[q] = load_vec3(p.w, j[q], p.particles);
        }
        __m256d s[3];
        transpose_rows(separation[0], separation[1], separation[2], separation[3], s);
        // Some lane's centres coincide: the scalar gather says which.
        const __m256d length2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(s[0], s[0]), _mm256_mul_pd(s[1], s[1])),
                                              _mm256_mul_pd(s[2], s[2]));
        if (_mm256_movemask_pd(_mm256_cmp_pd(length2, _mm256_setzero_pd(), _CMP_GT_OQ)) != 0xF) break;
        const std::size_t l = b.size;
        for (int d = 0; d < 3; ++d) _mm256_storeu_pd(b.v[C::separation_x + d] + l, s[d]);
        store_rows(velocity[0], velocity[1], velocity[2], velocity[3], b.v[C::velocity_x] + l,
                   b.v[C::velocity_y] + l, b.v[C::velocity_z] + l);
        store_rows(spin_i[0], spin_i[1], spin_i[2], spin_i[3], b.v[C::spin_i_x] + l, b.v[C::spin_i_y] + l,
                   b.v[C::spin_i_z] + l);
        store_rows(spin_j[0], spin_j[1], spin_j[2], spin_j[3], b.v[C::spin_j_x] + l, b.v[C::spin_j_y] + l,
                   b.v[C::spin_j_z] + l);
        _mm256_storeu_pd(b.v[C::radius_i] + l, _mm256_loadu_pd(radius_i));
        _mm256_storeu_pd(b.v[C::radius_j] + l, _mm256_loadu_pd(radius_j));
        _mm256_storeu_pd(b.v[C::inverse_mass_sum] + l, _mm256_loadu_pd(mass_sum));
        if constexpr (Spring) {
            __m256d rows[4];
            transpose_rows4(_mm256_loadu_pd(spring(touching[t])), _mm256_loadu_pd(spring(touching[t + 1])),
                            _mm256_loadu_pd(spring(touching[t + 2])), _mm256_loadu_pd(spring(touching[t + 3])), rows);
            for (int d = 0; d < 4; ++d) _mm256_storeu_pd(b.v[C::spring_x + d] + l, rows[d]);
        }
        for (std::size_t q = 0; q < 4; ++q) {
            marked(touching[t + q]);
            b.pair[l + q] = touching[t + q];
            b.first[l + q] = i[q];
            b.second[l + q] = j[q];
        }
        b.size = l + 4;
    }
    return t;
}

// The springs the law left in lanes [0, b.size) written back, four lanes' rows turned into four springs at a time;
// spring(k) gives list pair k's spring as four doubles. Returns the first lane not written (the rest, fewer than
// four, are the caller's).
template <class SpringOf>
[[gnu::target("avx2")]] std::size_t store_spring_rows_avx2(const contact_batch& b, SpringOf&& spring) {
    using C = contact_batch;
    std::size_t l = 0;
    for (; l + 4 <= b.size; l += 4) {
        __m256d springs[4];
        transpose_rows4(_mm256_loadu_pd(b.v[C::spring_x] + l), _mm256_loadu_pd(b.v[C::spring_y] + l),
                        _mm256_loadu_pd(b.v[C::spring_z] + l), _mm256_loadu_pd(b.v[C::spring_energy] + l), springs);
        for (std::size_t q = 0; q < 4; ++q) _mm256_storeu_pd(spring(b.pair[l + q]), springs[q]);
    }
    return l;
}

#endif

}  // namespace agglo::detail

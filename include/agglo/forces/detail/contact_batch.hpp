// The contact law on a batch of touching pairs across SIMD lanes: the composed law of contact/contact_law.hpp for
// Hertz with or without restitution damping, Mindlin friction and MUSEN's constant rolling torque (each slot
// optional but the normal one), evaluated for up to 64 pairs at a time, each pair in one lane, with the branches of
// the scalar sub-laws (a slip, a contact plane that turned far, a spin at rest) as selections. Every lane does the
// IEEE operations of contact_law::evaluate in the same order (the dot products summed x, y, z, as Eigen sums a
// 3-vector in a generic build), and no copy contracts into FMA (core/detail/simd_isa.hpp), so each pair's result is
// bit for bit the scalar law's: the scalar law is the reference, and forces/contact_forces.hpp takes this path only
// where it holds (tests/unit/contact_batch.cpp compares them on random contacts of every slot combination).
//
// The driver gathers each pair's kinematics and stored spring into the batch (structure of arrays, in L1 cache),
// calls contact_batch_kernel(), and adds the results in pair order as it adds the scalar law's. Laws with a sub-law
// of another kind (the spring-dashpot rolling, a user's sub-law), several materials or a state without rotation take
// the scalar path. Cost: per pair the scalar law's arithmetic and that of the branches it did not take (for the
// full law eight square roots and eight divisions), at two, four or eight pairs per instruction, and no branch.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "agglo/contact/contact_law.hpp"
#include "agglo/contact/damping/restitution.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/contact/normal/hertz.hpp"
#include "agglo/contact/rolling/constant_torque.hpp"
#include "agglo/contact/tangential/mindlin.hpp"
#include "agglo/core/detail/simd_isa.hpp"
#include "agglo/core/materials.hpp"

#if defined(__SSE2__)
#include <immintrin.h>
#define AGGLO_DETAIL_CONTACT_BATCH 1
#else
#define AGGLO_DETAIL_CONTACT_BATCH 0
#endif

namespace agglo::detail {

// Whether a law's every slot has a lane form here.
template <class Law>
constexpr bool has_contact_batch = [] {
    if constexpr (requires {
                      typename Law::normal_type;
                      typename Law::damping_type;
                      typename Law::tangential_type;
                      typename Law::rolling_type;
                  }) {
        using D = typename Law::damping_type;
        using T = typename Law::tangential_type;
        using R = typename Law::rolling_type;
        return AGGLO_DETAIL_CONTACT_BATCH != 0 && std::is_same_v<typename Law::normal_type, hertz_normal> &&
               (is_none_v<D> || std::is_same_v<D, restitution_damping>) &&
               (is_none_v<T> || std::is_same_v<T, mindlin_tangential>) &&
               (is_none_v<R> || std::is_same_v<R, constant_torque_rolling>);
    } else {
        return false;
    }
}();

inline constexpr std::size_t contact_batch_size = 64;

// A batch's pairs, one lane each: the gathered inputs first, then what the law leaves. The stored spring is read
// from spring_x.. and spring_energy_before and left, updated, in spring_x.. and spring_energy.
struct contact_batch {
    enum column : int {
        separation_x, separation_y, separation_z,  // x_i - x_j, m
        velocity_x, velocity_y, velocity_z,        // v_i - v_j, m/s
        spin_i_x, spin_i_y, spin_i_z,              // rad/s
        spin_j_x, spin_j_y, spin_j_z,
        radius_i, radius_j,   // m
        inverse_mass_sum,     // 1/m_i + 1/m_j, 1/kg
        spring_x, spring_y, spring_z,  // the tangential spring xi, m
        spring_energy_before,          // J
        // The results: the fields of contact_result, and of contact_kinematics that the driver's sums read.
        force_x, force_y, force_z,
        torque_i_x, torque_i_y, torque_i_z,
        torque_j_x, torque_j_y, torque_j_z,
        tangential_x, tangential_y, tangential_z,
        damping_force_x, damping_force_y, damping_force_z,
        rolling_i_x, rolling_i_y, rolling_i_z,
        rolling_j_x, rolling_j_y, rolling_j_z,
        normal_x, normal_y, normal_z,
        lever_i, lever_j,
        normal_energy, spring_energy, damping_loss, friction_loss, rolling_loss,
        sliding,  // 1 or 0
        columns
    };
    alignas(64) double v[columns][contact_batch_size];
    // Each lane's pair: its index in the pair list, and its two particles, which the additions and the springs'
    // store read without going through the list again.
    std::uint32_t pair[contact_batch_size];
    std::uint32_t first[contact_batch_size], second[contact_batch_size];
    std::size_t size = 0;
};

#if AGGLO_DETAIL_CONTACT_BATCH
// The lanes may alias the batch's doubles, as the intrinsics' own vector types do. Vectors are passed by reference
// only: a function compiled for the build's instruction set may not pass wider ones by value.
using lanes2 = double __attribute__((vector_size(16), __may_alias__));
using lanes4 = double __attribute__((vector_size(32), __may_alias__));
using lanes8 = double __attribute__((vector_size(64), __may_alias__));

inline void lane_sqrt(lanes2& x) noexcept { x = reinterpret_cast<lanes2>(_mm_sqrt_pd(reinterpret_cast<__m128d>(x))); }
#if AGGLO_DETAIL_SIMD_DISPATCH || defined(__AVX__)
#if AGGLO_DETAIL_SIMD_DISPATCH
[[gnu::target("avx2")]]
#endif
inline void lane_sqrt(lanes4& x) noexcept {
    x = reinterpret_cast<lanes4>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(x)));
}
#endif
#if AGGLO_DETAIL_SIMD_DISPATCH || defined(__AVX512F__)
#if AGGLO_DETAIL_SIMD_DISPATCH
[[gnu::target("avx512f")]]
#endif
// The masked form with every lane set: GCC 12 warns falsely (-Wmaybe-uninitialized) inside _mm512_sqrt_pd.
inline void lane_sqrt(lanes8& x) noexcept {
    const __m512d v = reinterpret_cast<__m512d>(x);
    x = reinterpret_cast<lanes8>(_mm512_mask_sqrt_pd(v, 0xFF, v));
}
#endif

// The law on lanes [0, padded) of b (padded a multiple of the lane count; lanes past b.size hold copies of a real
// pair and are not read back). V: lanes2, lanes4 or lanes8, as the caller's instruction set allows.
template <class V, class Law>
[[gnu::always_inline]] inline void contact_batch_lanes(const Law& law, const pair_properties& p, double dt,
                                                      contact_batch& b, std::size_t padded) noexcept {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    using D = typename Law::damping_type;
    using T = typename Law::tangential_type;
    using R = typename Law::rolling_type;
    constexpr bool damped = !is_none_v<D>, tangential = !is_none_v<T>, rolling = !is_none_v<R>;
    constexpr std::size_t width = sizeof(V) / sizeof(double);
    const V zero{}, one = zero + 1.0;
    using bits = decltype(zero < zero);
    const bits magnitude_bits = bits{} + 0x7FFFFFFFFFFFFFFFLL;
    const auto absolute = [&](V& x) { x = reinterpret_cast<V>(reinterpret_cast<bits>(x) & magnitude_bits); };

    const double twice_youngs = 2.0 * p.effective_youngs_modulus;
    const double eight_shear = 8.0 * p.effective_shear_modulus;
    const double dashpot_factor = -2.0 * std::sqrt(5.0 / 6.0) * p.damping_ratio;
    bool clamp = false, total_limit = false;
    if constexpr (damped) clamp = law.damping.prevent_attraction;
    if constexpr (tangential) total_limit = law.tangential.limit == coulomb_limit::total;

    for (std::size_t k = 0; k < padded; k += width) {
        using C = contact_batch;
        const auto at = [&](int column) -> V& { return *reinterpret_cast<V*>(&b.v[column][k]); };
        const V sx = at(C::separation_x), sy = at(C::separation_y), sz = at(C::separation_z);
        const V wix = at(C::spin_i_x), wiy = at(C::spin_i_y), wiz = at(C::spin_i_z);
        const V wjx = at(C::spin_j_x), wjy = at(C::spin_j_y), wjz = at(C::spin_j_z);
        const V ri = at(C::radius_i), rj = at(C::radius_j);

        // pair_kinematics
        V distance = sx * sx + sy * sy + sz * sz;
        lane_sqrt(distance);
        const V radius_sum = ri + rj;
        const V inverse = 1.0 / (distance * radius_sum);
        const V scale = radius_sum * inverse;
        const V nx = scale * sx, ny = scale * sy, nz = scale * sz;
        const V overlap = radius_sum - distance;
        const V effective_radius = ri * rj * distance * inverse;
        const V effective_mass = 1.0 / at(C::inverse_mass_sum);
        const V li = ri - 0.5 * overlap, lj = rj - 0.5 * overlap;
        const V ax = li * wix + lj * wjx, ay = li * wiy + lj * wjy, az = li * wiz + lj * wjz;
        const V relx = at(C::velocity_x) - (ay * nz - az * ny);
        const V rely = at(C::velocity_y) - (az * nx - ax * nz);
        const V relz = at(C::velocity_z) - (ax * ny - ay * nx);
        const V normal_speed = relx * nx + rely * ny + relz * nz;
        const V vtx = relx - normal_speed * nx, vty = rely - normal_speed * ny, vtz = relz - normal_speed * nz;

        // hertz_normal
        V contact_radius = effective_radius * overlap;
        lane_sqrt(contact_radius);
        const V stiffness = twice_youngs * contact_radius;
        const V elastic = (2.0 / 3.0) * stiffness * overlap;
        at(C::normal_energy) = 0.4 * elastic * overlap;

        // restitution_damping, normally
        V normal_force = elastic;
        at(C::damping_loss) = zero;
        at(C::damping_force_x) = zero, at(C::damping_force_y) = zero, at(C::damping_force_z) = zero;
        if constexpr (damped) {
            V root = stiffness * effective_mass;
            lane_sqrt(root);
            V damping_force = -(dashpot_factor * root) * normal_speed;
            if (clamp) damping_force = elastic + damping_force < 0.0 ? -elastic : damping_force;
            normal_force = elastic + damping_force;
            at(C::damping_loss) = -damping_force * normal_speed * dt;
            at(C::damping_force_x) = damping_force * nx;
            at(C::damping_force_y) = damping_force * ny;
            at(C::damping_force_z) = damping_force * nz;
        }
        V fx = normal_force * nx, fy = normal_force * ny, fz = normal_force * nz;
        V tix = zero, tiy = zero, tiz = zero, tjx = zero, tjy = zero, tjz = zero;

        at(C::friction_loss) = zero, at(C::sliding) = zero, at(C::spring_energy) = zero;
        at(C::tangential_x) = zero, at(C::tangential_y) = zero, at(C::tangential_z) = zero;
        if constexpr (tangential) {
            // mindlin_tangential
            V critical = total_limit ? normal_force : elastic;
            absolute(critical);
            critical = p.friction * critical;
            const V shear_stiffness = eight_shear * contact_radius;
            V damping_coefficient = zero;
            if constexpr (damped) {
                V root = shear_stiffness * effective_mass;
                lane_sqrt(root);
                damping_coefficient = dashpot_factor * root;
            }
            V xx = at(C::spring_x), xy = at(C::spring_y), xz = at(C::spring_z);
            const V length2 = xx * xx + xy * xy + xz * xz;
            const V along = xx * nx + xy * ny + xz * nz;
            const V px = xx - along * nx, py = xy - along * ny, pz = xz - along * nz;
            const V along2 = along * along;
            const V e = along2 / length2;
            const V series = 1.0 + e * (0.5 + e * (0.375 + e * 0.3125));
            const V projected2 = px * px + py * py + pz * pz;
            V restore = length2 / projected2;
            lane_sqrt(restore);
            restore = projected2 > 0.0 ? restore : one;
            const V factor = along2 < 1e-4 * length2 ? series : restore;
            const auto turned = length2 > 0.0;
            xx = turned ? px * factor : xx;
            xy = turned ? py * factor : xy;
            xz = turned ? pz * factor : xz;
            xx = xx + dt * vtx, xy = xy + dt * vty, xz = xz + dt * vtz;
            const V dashpot = -damping_coefficient;
            V ftx = -shear_stiffness * xx + dashpot * vtx;
            V fty = -shear_stiffness * xy + dashpot * vty;
            V ftz = -shear_stiffness * xz + dashpot * vtz;
            const V force2 = ftx * ftx + fty * fty + ftz * ftz;
            const auto sliding = force2 > critical * critical;
            V magnitude = force2;
            lane_sqrt(magnitude);
            const V inverse_slip = 1.0 / (magnitude * shear_stiffness);
            const V onto_limit = critical * shear_stiffness * inverse_slip;
            const V spring_per_force = -(magnitude * inverse_slip);
            ftx = sliding ? ftx * onto_limit : ftx;
            fty = sliding ? fty * onto_limit : fty;
            ftz = sliding ? ftz * onto_limit : ftz;
            xx = sliding ? spring_per_force * ftx : xx;
            xy = sliding ? spring_per_force * fty : xy;
            xz = sliding ? spring_per_force * ftz : xz;
            const V energy = 0.5 * shear_stiffness * (xx * xx + xy * xy + xz * xz);
            const V loss = -(ftx * vtx + fty * vty + ftz * vtz) * dt - (energy - at(C::spring_energy_before));
            at(C::friction_loss) = sliding ? loss : zero;
            at(C::damping_loss) = at(C::damping_loss) + (sliding ? zero : loss);
            at(C::sliding) = sliding ? one : zero;
            at(C::spring_x) = xx, at(C::spring_y) = xy, at(C::spring_z) = xz;
            at(C::spring_energy) = energy;
            at(C::tangential_x) = ftx, at(C::tangential_y) = fty, at(C::tangential_z) = ftz;
            fx = fx + ftx, fy = fy + fty, fz = fz + ftz;
            const V mx = ny * ftz - nz * fty, my = nz * ftx - nx * ftz, mz = nx * fty - ny * ftx;
            const V minus_li = -li, minus_lj = -lj;
            tix = minus_li * mx, tiy = minus_li * my, tiz = minus_li * mz;
            tjx = minus_lj * mx, tjy = minus_lj * my, tjz = minus_lj * mz;
        }

        V rix = zero, riy = zero, riz = zero, rjx = zero, rjy = zero, rjz = zero, rolling_loss = zero;
        if constexpr (rolling) {
            // constant_torque_rolling
            V moment = elastic;
            absolute(moment);
            moment = p.rolling_friction * moment;
            V spin_i = wix * wix + wiy * wiy + wiz * wiz, spin_j = wjx * wjx + wjy * wjy + wjz * wjz;
            lane_sqrt(spin_i);
            lane_sqrt(spin_j);
            const V product = spin_i * spin_j;
            const auto normal_product = (product > 1e-300) & (product < 1e300);
            const V inverse_product = 1.0 / product;
            const auto spins_i = spin_i > 0.0, spins_j = spin_j > 0.0;
            const V alone_i = spins_i ? 1.0 / spin_i : zero, alone_j = spins_j ? 1.0 / spin_j : zero;
            const V inverse_i = normal_product ? spin_j * inverse_product : alone_i;
            const V inverse_j = normal_product ? spin_i * inverse_product : alone_j;
            const V along_i = -moment * ri * inverse_i, along_j = -moment * rj * inverse_j;
            rix = spins_i ? along_i * wix : zero, riy = spins_i ? along_i * wiy : zero;
            riz = spins_i ? along_i * wiz : zero;
            rjx = spins_j ? along_j * wjx : zero, rjy = spins_j ? along_j * wjy : zero;
            rjz = spins_j ? along_j * wjz : zero;
            rolling_loss = spins_i ? rolling_loss + moment * ri * spin_i * dt : rolling_loss;
            rolling_loss = spins_j ? rolling_loss + moment * rj * spin_j * dt : rolling_loss;
            tix = tix + rix, tiy = tiy + riy, tiz = tiz + riz;
            tjx = tjx + rjx, tjy = tjy + rjy, tjz = tjz + rjz;
        }
        at(C::rolling_loss) = rolling_loss;
        at(C::rolling_i_x) = rix, at(C::rolling_i_y) = riy, at(C::rolling_i_z) = riz;
        at(C::rolling_j_x) = rjx, at(C::rolling_j_y) = rjy, at(C::rolling_j_z) = rjz;
        at(C::force_x) = fx, at(C::force_y) = fy, at(C::force_z) = fz;
        at(C::torque_i_x) = tix, at(C::torque_i_y) = tiy, at(C::torque_i_z) = tiz;
        at(C::torque_j_x) = tjx, at(C::torque_j_y) = tjy, at(C::torque_j_z) = tjz;
        at(C::normal_x) = nx, at(C::normal_y) = ny, at(C::normal_z) = nz;
        at(C::lever_i) = li, at(C::lever_j) = lj;
    }
}

#if AGGLO_DETAIL_SIMD_DISPATCH
template <class Law>
[[gnu::target("avx2")]] inline void contact_batch_avx2(const Law& law, const pair_properties& p, double dt,
                                                       contact_batch& b, std::size_t padded) noexcept {
    contact_batch_lanes<lanes4>(law, p, dt, b, padded);
}
template <class Law>
[[gnu::target("avx512f"), AGGLO_DETAIL_NO_FP_CONTRACT]] inline void contact_batch_avx512(
    const Law& law, const pair_properties& p, double dt, contact_batch& b, std::size_t padded) noexcept {
    contact_batch_lanes<lanes8>(law, p, dt, b, padded);
}
#endif

// The law on the b.size pairs of b, in the widest copy the processor runs. The inputs of the lanes up to the next
// multiple of eight are copies of the last pair's, so that every copy reads defined values.
template <class Law>
void contact_batch_kernel(const Law& law, const pair_properties& p, double dt, contact_batch& b) noexcept {
    if (b.size == 0) return;
    const std::size_t padded = (b.size + 7) / 8 * 8;
    const int inputs = is_none_v<typename Law::tangential_type> ? contact_batch::inverse_mass_sum
                                                                : contact_batch::spring_energy_before;
    for (int c = 0; c <= inputs; ++c)
        for (std::size_t k = b.size; k < padded; ++k) b.v[c][k] = b.v[c][b.size - 1];
#if AGGLO_DETAIL_SIMD_DISPATCH
    switch (chosen_simd_isa()) {
        case simd_isa::avx512: return contact_batch_avx512(law, p, dt, b, padded);
        case simd_isa::avx2: return contact_batch_avx2(law, p, dt, b, padded);
        case simd_isa::build: break;
    }
#endif
#if defined(__AVX512F__)
    contact_batch_lanes<lanes8>(law, p, dt, b, padded);
#elif defined(__AVX__)
    contact_batch_lanes<lanes4>(law, p, dt, b, padded);
#else
    contact_batch_lanes<lanes2>(law, p, dt, b, padded);
#endif
}
#endif

}  // namespace agglo::detail

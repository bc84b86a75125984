// The solid bond's law on a chunk of bonds (bonds/solid_bond.hpp; Potyondy & Cundall 2004; physics.md section 4),
// vectorised and branch-free, as solid_bond::evaluate runs it. For d = x_i - x_j (axis n = d / |d|) and the bond
// point at the middle of the centre line:
//   - normal force on i: -k_n (|d| - L0) n (total stretch);
//   - shear: the relative displacement of the bond point over the step is
//         du = [d(t) - d(t - dt)] - dt (w_i + w_j) x d_mid / 2,    d_mid = (d(t) + d(t - dt)) / 2,
//     its part normal to the mid-step axis adds -k_t du_t to the stored shear force;
//   - bending and twisting: the relative rotation dt (w_i - w_j) split about the mid-step axis adds -k_bend and
//     -k_tor times it to the stored moments;
//   - the stored vectors are turned with the bond: by the minimal rotation from the previous axis to the mid-step
//     axis, by the mean axial spin dt (w_i + w_j) . n / 2 about it, incremented there, then turned on to the current
//     axis (a Strang-type split of dF/dt = Omega x F - k_t u_t).
// The shear force acts at the bond point, so particle i gets the torque (-d/2) x F and j the torque (d/2) x (-F): the
// same vector. Total force and total angular momentum are therefore conserved to rounding.
// The velocities and spins are at t - dt/2 (leapfrog), so the translation increment is exact and the spin terms are
// mid-point rules: the undamped bond is second order in dt (tests/unit/bonded_cluster.cpp measures it). Damping
// (damping_time > 0) uses those half-step rates and is first order in the damping term only; it keeps an energy sum
// and is not vectorised. Breaks are a mask: the default criterion (Potyondy & Cundall) is coded in the loop.
// Cost: O(m) with two inverse square roots and three divisions per bond, in SIMD.
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/core/detail/simd_isa.hpp"
#include "agglo/core/error.hpp"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#if defined(__clang__)
#define AGGLO_DETAIL_INDEPENDENT_ITERATIONS _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define AGGLO_DETAIL_INDEPENDENT_ITERATIONS _Pragma("GCC ivdep")
#else
#define AGGLO_DETAIL_INDEPENDENT_ITERATIONS
#endif

namespace agglo::detail {

// The law's constants the kernel reads, taken from the solid_bond once per chunk.
struct solid_bond_constants {
    double youngs_modulus;    // E_b, Pa
    double shear_modulus;     // G_b, Pa
    double tensile_strength;  // sigma_c, Pa
    double shear_strength;    // tau_c, Pa
    double damping_time;      // s
};

// x[k] = 1 / sqrt(x[k]) with IEEE square roots, in the widest SIMD the build targets. A std::sqrt in a loop keeps
// GCC from vectorising it (its errno branch) unless -fno-math-errno is given, which a header cannot impose.
inline void inverse_square_roots(double* x, std::size_t n) noexcept {
    std::size_t k = 0;
#if defined(__AVX512F__)
    // The masked form with every lane set: GCC 12 warns falsely (-Wmaybe-uninitialized) inside _mm512_sqrt_pd.
    for (; k + 8 <= n; k += 8) {
        const __m512d v = _mm512_loadu_pd(x + k);
        _mm512_storeu_pd(x + k, _mm512_div_pd(_mm512_set1_pd(1.0), _mm512_mask_sqrt_pd(v, 0xFF, v)));
    }
#elif defined(__AVX__)
    for (; k + 4 <= n; k += 4)
        _mm256_storeu_pd(x + k, _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(_mm256_loadu_pd(x + k))));
#elif defined(__SSE2__)
    for (; k + 2 <= n; k += 2) _mm_storeu_pd(x + k, _mm_div_pd(_mm_set1_pd(1.0), _mm_sqrt_pd(_mm_loadu_pd(x + k))));
#endif
    for (; k < n; ++k) x[k] = 1.0 / std::sqrt(x[k]);
}

#if AGGLO_DETAIL_SIMD_DISPATCH
[[gnu::target("avx2")]] inline void inverse_square_roots_avx2(double* x, std::size_t n) noexcept {
    std::size_t k = 0;
    for (; k + 4 <= n; k += 4)
        _mm256_storeu_pd(x + k, _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(_mm256_loadu_pd(x + k))));
    for (; k < n; ++k) x[k] = 1.0 / std::sqrt(x[k]);
}
[[gnu::target("avx512f")]] inline void inverse_square_roots_avx512(double* x, std::size_t n) noexcept {
    std::size_t k = 0;
    for (; k + 8 <= n; k += 8) {
        const __m512d v = _mm512_loadu_pd(x + k);
        _mm512_storeu_pd(x + k, _mm512_div_pd(_mm512_set1_pd(1.0), _mm512_mask_sqrt_pd(v, 0xFF, v)));
    }
    for (; k < n; ++k) x[k] = 1.0 / std::sqrt(x[k]);
}
#endif

// Isa: the instruction set of the caller, solid_bond_kernel_avx2 or _avx512 (it is always inlined there).
template <bool Damped, simd_isa Isa>
[[gnu::always_inline]] inline double solid_bond_kernel(const solid_bond_constants& law, const bond_chunk_state& b,
                                                       std::size_t m, bond_chunk& c, double spin_dt, double dt,
                                                       bool& any_break) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    const auto inverse_roots = [](double* x, std::size_t n) {
#if AGGLO_DETAIL_SIMD_DISPATCH
        if constexpr (Isa == simd_isa::avx512) return inverse_square_roots_avx512(x, n);
        if constexpr (Isa == simd_isa::avx2) return inverse_square_roots_avx2(x, n);
#endif
        inverse_square_roots(x, n);
    };
    double* const d0 = c.v[0];
    double* const d1 = c.v[1];
    double* const d2 = c.v[2];
    double* const s0 = c.v[3];
    double* const s1 = c.v[4];
    double* const s2 = c.v[5];
    double* const r0 = c.v[6];
    double* const r1 = c.v[7];
    double* const r2 = c.v[8];
    double* const inv_length_of = c.v[9];
    double* const inv_half_of = c.v[10];
    double* const p0 = b.previous[0];
    double* const p1 = b.previous[1];
    double* const p2 = b.previous[2];
    double* const inv_prev_of = b.inverse_previous_length;
    double* const f0 = b.shear[0];
    double* const f1 = b.shear[1];
    double* const f2 = b.shear[2];
    double* const m0 = b.bend[0];
    double* const m1 = b.bend[1];
    double* const m2 = b.bend[2];
    double* const tw = b.twist;
    const double* const radius = b.radius;
    const double* const length0 = b.length0;
    const double* const area_over_length0 = b.area_over_length0;
    double* const code = b.break_code;

    // The inverse lengths of d and of n + n_prev (|n + n_prev|^2 = 2 + 2 n . n_prev) are taken before the main
    // loop so that it holds no square root (see inverse_square_roots); 1/|d_prev| is kept from the last call.
    AGGLO_DETAIL_INDEPENDENT_ITERATIONS
    for (std::size_t k = 0; k < m; ++k) inv_length_of[k] = d0[k] * d0[k] + d1[k] * d1[k] + d2[k] * d2[k];
    inverse_roots(inv_length_of, m);
    AGGLO_DETAIL_INDEPENDENT_ITERATIONS
    for (std::size_t k = 0; k < m; ++k)
        inv_half_of[k] =
            2.0 + 2.0 * (d0[k] * p0[k] + d1[k] * p1[k] + d2[k] * p2[k]) * inv_length_of[k] * inv_prev_of[k];
    inverse_roots(inv_half_of, m);
    unsigned non_finite = 0;
    AGGLO_DETAIL_INDEPENDENT_ITERATIONS
    for (std::size_t k = 0; k < m; ++k) non_finite |= !(inv_length_of[k] * inv_half_of[k] * 0.0 == 0.0);
    if (non_finite != 0)
        throw numerical_instability(
            "accumulate_bond_forces: a bond's particles coincide or its axis reversed within one step");

    const double youngs = law.youngs_modulus;
    const double shear_modulus = law.shear_modulus;
    const double sigma_pi = law.tensile_strength * std::numbers::pi;
    const double tau_pi = law.shear_strength * std::numbers::pi;
    const double h = spin_dt;
    const double beta_per_dt = law.damping_time / dt;
    double dissipated = 0.0;

    AGGLO_DETAIL_INDEPENDENT_ITERATIONS
    for (std::size_t k = 0; k < m; ++k) {
        const double dx = d0[k], dy = d1[k], dz = d2[k];
        const double px = p0[k], py = p1[k], pz = p2[k];
        const double sx = s0[k], sy = s1[k], sz = s2[k];
        const double inv_length = inv_length_of[k];
        const double length = (dx * dx + dy * dy + dz * dz) * inv_length;
        const double nx = dx * inv_length, ny = dy * inv_length, nz = dz * inv_length;
        const double inv_prev = inv_prev_of[k];
        const double ox = px * inv_prev, oy = py * inv_prev, oz = pz * inv_prev;
        const double inv_half = inv_half_of[k];
        const double ax = (nx + ox) * inv_half, ay = (ny + oy) * inv_half, az = (nz + oz) * inv_half;  // mid-step
        // For v normal to unit a, the minimal rotation taking a to unit b is v - (v.b) (a + b) / (1 + a.b). The
        // mid-step axis bisects n_prev and n, so both half rotations have a.b = |n + n_prev| / 2.
        const double q = 1.0 / (1.0 + 0.5 / inv_half);

        double fx = f0[k], fy = f1[k], fz = f2[k];
        double mx = m0[k], my = m1[k], mz = m2[k];
        const double ex = ox + ax, ey = oy + ay, ez = oz + az;
        const double cf = (fx * ax + fy * ay + fz * az) * q;
        fx -= cf * ex, fy -= cf * ey, fz -= cf * ez;
        const double cm = (mx * ax + my * ay + mz * az) * q;
        mx -= cm * ex, my -= cm * ey, mz -= cm * ez;

        // Mean axial spin: Cayley form of the rotation by phi = h (w_i + w_j) . a / 2, which keeps |F| exact.
        const double t = 0.25 * h * (sx * ax + sy * ay + sz * az);
        const double inv_den = 1.0 / (1.0 + t * t);
        const double co = (1.0 - t * t) * inv_den, si = 2.0 * t * inv_den;
        const double fx1 = co * fx + si * (ay * fz - az * fy);
        const double fy1 = co * fy + si * (az * fx - ax * fz);
        const double fz1 = co * fz + si * (ax * fy - ay * fx);
        const double mx1 = co * mx + si * (ay * mz - az * my);
        const double my1 = co * my + si * (az * mx - ax * mz);
        const double mz1 = co * mz + si * (ax * my - ay * mx);

        // Relative displacement of the bond point: the centres' increment less the spins' sweep of the arm.
        const double gx = dx + px, gy = dy + py, gz = dz + pz;
        const double w = 0.25 * h;
        const double ux = dx - px - w * (sy * gz - sz * gy);
        const double uy = dy - py - w * (sz * gx - sx * gz);
        const double uz = dz - pz - w * (sx * gy - sy * gx);
        const double un = ux * ax + uy * ay + uz * az;
        const double utx = ux - un * ax, uty = uy - un * ay, utz = uz - un * az;
        const double tx = h * r0[k], ty = h * r1[k], tz = h * r2[k];
        const double tn = tx * ax + ty * ay + tz * az;
        const double tbx = tx - tn * ax, tby = ty - tn * ay, tbz = tz - tn * az;

        const double rb = radius[k];
        const double rb_sq = rb * rb;
        const double k_n = youngs * area_over_length0[k];
        const double k_t = shear_modulus * area_over_length0[k];
        const double k_bend = 0.25 * k_n * rb_sq;
        const double k_tor = 0.5 * k_t * rb_sq;

        fx = fx1 - k_t * utx, fy = fy1 - k_t * uty, fz = fz1 - k_t * utz;
        mx = mx1 - k_bend * tbx, my = my1 - k_bend * tby, mz = mz1 - k_bend * tbz;
        const double twist = tw[k] - k_tor * tn;

        const double bx = ax + nx, by = ay + ny, bz = az + nz;
        const double cf2 = (fx * nx + fy * ny + fz * nz) * q;
        fx -= cf2 * bx, fy -= cf2 * by, fz -= cf2 * bz;
        const double cm2 = (mx * nx + my * ny + mz * nz) * q;
        mx -= cm2 * bx, my -= cm2 * by, mz -= cm2 * bz;

        f0[k] = fx, f1[k] = fy, f2[k] = fz;
        m0[k] = mx, m1[k] = my, m2[k] = mz;
        tw[k] = twist;
        p0[k] = dx, p1[k] = dy, p2[k] = dz;
        inv_prev_of[k] = inv_length;

        const double stretch = length - length0[k];
        const double normal = -k_n * stretch;
        double Fx = normal * nx + fx, Fy = normal * ny + fy, Fz = normal * nz + fz;
        double Mx = mx + twist * nx, My = my + twist * ny, Mz = mz + twist * nz;
        if constexpr (Damped) {
            const double dn = -beta_per_dt * k_n * un, ds = -beta_per_dt * k_t;
            Fx += dn * ax + ds * utx, Fy += dn * ay + ds * uty, Fz += dn * az + ds * utz;
            const double db = -beta_per_dt * k_bend, dtw = -beta_per_dt * k_tor * tn;
            Mx += db * tbx + dtw * ax, My += db * tby + dtw * ay, Mz += db * tbz + dtw * az;
            dissipated += beta_per_dt * (k_n * un * un + k_t * (utx * utx + uty * uty + utz * utz) +
                                         k_bend * (tbx * tbx + tby * tby + tbz * tbz) + k_tor * tn * tn);
        }
        d0[k] = Fx, d1[k] = Fy, d2[k] = Fz;
        s0[k] = 0.5 * (Fy * dz - Fz * dy);
        s1[k] = 0.5 * (Fz * dx - Fx * dz);
        s2[k] = 0.5 * (Fx * dy - Fy * dx);
        r0[k] = Mx, r1[k] = My, r2[k] = Mz;

        // Break criteria multiplied through by A R_b (> 0), so they need no division or square root:
        //   tensile: k_n stretch R_b + 4 |M_bend| >= sigma_c A R_b,
        //   shear:   |F_t| R_b + 2 |M_twist| >= tau_c A R_b.
        const double tensile_margin = rb * (sigma_pi * rb_sq - k_n * stretch);
        const double bend_sq = mx * mx + my * my + mz * mz;
        const bool tensile = (tensile_margin <= 0.0) | (16.0 * bend_sq >= tensile_margin * tensile_margin);
        const double shear_margin = tau_pi * rb_sq * rb - 2.0 * std::abs(twist);
        const double shear_sq = fx * fx + fy * fy + fz * fz;
        const bool shear = (shear_margin <= 0.0) | (rb_sq * shear_sq >= shear_margin * shear_margin);
        code[k] = (tensile ? 1.0 : 0.0) + (shear ? 2.0 : 0.0);
    }
    unsigned breaking = 0;
    AGGLO_DETAIL_INDEPENDENT_ITERATIONS
    for (std::size_t k = 0; k < m; ++k) breaking |= code[k] != 0.0;
    any_break |= breaking != 0;
    return dissipated;
}

#if AGGLO_DETAIL_SIMD_DISPATCH
[[gnu::target("avx2")]] inline double solid_bond_kernel_avx2(const solid_bond_constants& law, const bond_chunk_state& b,
                                                             std::size_t m, bond_chunk& c, double spin_dt, double dt,
                                                             bool& any_break) {
    return solid_bond_kernel<false, simd_isa::avx2>(law, b, m, c, spin_dt, dt, any_break);
}
[[gnu::target("avx512f"), AGGLO_DETAIL_NO_FP_CONTRACT]] inline double solid_bond_kernel_avx512(
    const solid_bond_constants& law, const bond_chunk_state& b, std::size_t m, bond_chunk& c, double spin_dt,
    double dt, bool& any_break) {
    return solid_bond_kernel<false, simd_isa::avx512>(law, b, m, c, spin_dt, dt, any_break);
}
#endif

}  // namespace agglo::detail

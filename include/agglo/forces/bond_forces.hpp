// The solid-bond force driver: evaluates every intact bond of a bond_state (bonds/bond_state.hpp) under the
// solid_bond law (bonds/solid_bond.hpp; Potyondy & Cundall 2004; physics.md section 4), adds the forces and torques
// to both particles, decides which bonds break, and only then removes them (two-phase, so the result does not depend
// on the order of the bonds). A bond that breaks at time t still acts at t and is gone from the next step.
//
// Kinematics, for d = x_i - x_j (axis n = d / |d|) and the bond point at the middle of the centre line:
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
//
// Time integration (integrate/leapfrog.hpp): call this inside the force callable with time = integrator.time() and
// dt = integrator.dt(). The positions are at t and the velocities and spins at t - dt/2, so the translation increment
// is exact and the spin terms are mid-point rules: the undamped bond is second order in dt (tests/unit/
// bonded_cluster.cpp measures it). The first call after creation takes no increment, since no time has passed.
// Damping (damping_time > 0) uses those half-step rates and is first order in the damping term only.
//
// Cost: O(intact bonds) per call, no allocation (the break log grows only when bonds break). Chunks of 256 bonds go
// through three passes: gather the particles' kinematics into arrays that stay in L1 cache, evaluate the law on
// them (vectorised and branch-free: breaks are a mask; with AVX2 where the processor has it, bit-identical), scatter
// forces and torques; with a thread pool the first two run on its threads, chunk by chunk, the scatter in chunk order
// on the caller (the same bits for any thread count). The damped variant keeps an
// energy sum and is not vectorised.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <optional>
#include <ranges>
#include <span>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/core/vec.hpp"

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

namespace agglo {

struct bond_forces_result {
    // The bonds that broke in this call, in creation order; i and j tell a contact pair list which pairs may touch
    // again. Valid until the next call on the same bond_state.
    std::span<const bond_break> broken;
    double dissipated_energy = 0.0;  // J, by bond damping in this step
};

namespace detail {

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

// The instruction set a copy of the bond law is compiled for: the build's, or one chosen at run time.
enum class bond_isa { build, avx2, avx512 };

// Release builds for generic x86-64 get SSE2 only, two doubles per instruction; the law's loop is arithmetic-bound,
// so on processors with AVX-512 or AVX2 it runs a copy compiled for that (eight or four doubles), chosen once at
// run time. The copies contract nothing into FMA: every lane does the same IEEE operations in the same order as the
// SSE2 and scalar code, so results are bit for bit the same on every processor.
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(__AVX2__)
#define AGGLO_DETAIL_BOND_DISPATCH 1
#if defined(__clang__)
#define AGGLO_DETAIL_NO_FP_CONTRACT
#else
#define AGGLO_DETAIL_NO_FP_CONTRACT gnu::optimize("fp-contract=off")
#endif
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
[[nodiscard]] inline bond_isa processor_bond_isa() noexcept {
    static const bond_isa isa = [] {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f") != 0) return bond_isa::avx512;
        return __builtin_cpu_supports("avx2") != 0 ? bond_isa::avx2 : bond_isa::build;
    }();
    return isa;
}
// Lets a test run a narrower copy than the processor's best (empty: the best). Not for use while bonds are evaluated.
inline std::optional<bond_isa>& pinned_bond_isa() noexcept {
    static std::optional<bond_isa> pinned;
    return pinned;
}
#else
#define AGGLO_DETAIL_BOND_DISPATCH 0
#endif

// Bonds are processed in chunks whose kinematics and loads stay in L1 cache between the passes (12 arrays of
// 256 doubles = 24 KiB, on the stack).
inline constexpr std::size_t bond_chunk_size = 256;
struct bond_chunk {
    // On gathering: [0..2] d = x_i - x_j, [3..5] w_i + w_j, [6..8] w_i - w_j; after evaluation: [0..2] the force on i,
    // [3..5] its torque about either centre (the same for i and j), [6..8] the bond's moment on i (j gets minus it).
    // [9] 1/|d|, [10] 1/|n + n_prev|, [11] the break code (0 intact, else the bond_break_criterion bits set).
    alignas(64) double v[12][bond_chunk_size];
};

}  // namespace detail

// The buffers of the threaded bond driver (one chunk of kinematics and loads per 256 bonds), kept between calls so
// that a step allocates nothing.
struct bond_thread_workspace {
    std::vector<detail::bond_chunk> chunks;
    std::vector<double> dissipated;
    std::vector<unsigned char> breaking;
};

namespace detail {

struct bond_state_access {
    static const auto& i(const bond_state& b) { return b.i_; }
    static const auto& j(const bond_state& b) { return b.j_; }
    static bool& evaluated(bond_state& b) { return b.evaluated_; }
    static double& dissipated(bond_state& b) { return b.dissipated_energy_; }

    // Logs and removes the bonds whose break code is set (stable, so creation order is kept).
    static std::span<const bond_break> apply_breaks(bond_state& b, const solid_bond& law, double time) {
        const std::size_t n = b.size();
        const std::size_t logged = b.breaks_.size();
        std::size_t kept = 0;
        for (std::size_t k = 0; k < n; ++k) {
            if (b.break_code_[k] != 0.0) {
                const vec3 d(b.previous_[0][k], b.previous_[1][k], b.previous_[2][k]);
                const double shear_sq = b.shear_force(k).squaredNorm();
                const double bend_sq = b.bending_moment(k).squaredNorm();
                const double energy = law.elastic_energy(b.radius_[k], b.length0_[k], d.norm() - b.length0_[k],
                                                         shear_sq, bend_sq, b.twist_[k]);
                const auto criterion = (static_cast<int>(b.break_code_[k]) & 1) != 0 ? bond_break_criterion::tensile
                                                                                     : bond_break_criterion::shear;
                b.breaks_.push_back({time, b.id_[k], b.i_[k], b.j_[k], criterion, energy});
                b.released_energy_ += energy;
                continue;
            }
            if (kept != k) {
                b.i_[kept] = b.i_[k];
                b.j_[kept] = b.j_[k];
                b.id_[kept] = b.id_[k];
                b.radius_[kept] = b.radius_[k];
                b.length0_[kept] = b.length0_[k];
                b.area_over_length0_[kept] = b.area_over_length0_[k];
                b.inverse_previous_length_[kept] = b.inverse_previous_length_[k];
                for (int c = 0; c < 3; ++c) {
                    b.previous_[c][kept] = b.previous_[c][k];
                    b.shear_[c][kept] = b.shear_[c][k];
                    b.bend_[c][kept] = b.bend_[c][k];
                }
                b.twist_[kept] = b.twist_[k];
            }
            ++kept;
        }
        b.i_.resize(kept);
        b.j_.resize(kept);
        b.id_.resize(kept);
        b.radius_.resize(kept);
        b.length0_.resize(kept);
        b.area_over_length0_.resize(kept);
        b.inverse_previous_length_.resize(kept);
        for (int c = 0; c < 3; ++c) {
            b.previous_[c].resize(kept);
            b.shear_[c].resize(kept);
            b.bend_[c].resize(kept);
        }
        b.twist_.resize(kept);
        b.break_code_.resize(kept);
        return std::span<const bond_break>(b.breaks_).subspan(logged);
    }

    // The law on bonds [begin, begin + m) of b, whose kinematics are in c (see bond_chunk). Returns the energy
    // damping dissipated (J) and sets any_break when a bond of the chunk is to break.
    template <bool Damped>
    static double evaluate(bond_state& b, const solid_bond& law, std::size_t begin, std::size_t m, bond_chunk& c,
                           double spin_dt, double dt, bool& any_break) {
        double dissipated = 0.0;
        bool default_break = false;
#if AGGLO_DETAIL_BOND_DISPATCH
        if constexpr (!Damped) {
            const bond_isa isa = pinned_bond_isa().value_or(processor_bond_isa());
            if (isa != bond_isa::build) {
                dissipated = isa == bond_isa::avx512
                                 ? evaluate_avx512(b, law, begin, m, c, spin_dt, dt, default_break)
                                 : evaluate_avx2(b, law, begin, m, c, spin_dt, dt, default_break);
                return finish_breaks(b, law, begin, m, default_break, any_break, dissipated);
            }
        }
#endif
        dissipated = evaluate_kernel<Damped, bond_isa::build>(b, law, begin, m, c, spin_dt, dt, default_break);
        return finish_breaks(b, law, begin, m, default_break, any_break, dissipated);
    }

    // The kernel codes the default criterion; another one recodes the chunk from the springs the kernel has stored
    // (shear force, bending and twisting moments, and 1 / L), so that the default pays nothing for it.
    static double finish_breaks(bond_state& b, const solid_bond& law, std::size_t begin, std::size_t m,
                                bool default_break, bool& any_break, double dissipated) {
        if (law.parameters().failure == bond_failure::potyondy_cundall) {
            any_break |= default_break;
            return dissipated;
        }
        for (std::size_t k = begin; k < begin + m; ++k) {
            const double stretch = 1.0 / b.inverse_previous_length_[k] - b.length0_[k];
            const double shear = std::hypot(b.shear_[0][k], b.shear_[1][k], b.shear_[2][k]);
            const double bend = std::hypot(b.bend_[0][k], b.bend_[1][k], b.bend_[2][k]);
            const int code = law.musen_2020_break_code(b.radius_[k], stretch,
                                                       law.youngs_modulus() * b.area_over_length0_[k], shear, bend,
                                                       std::abs(b.twist_[k]));
            b.break_code_[k] = static_cast<double>(code);
            any_break |= code != 0;
        }
        return dissipated;
    }

#if AGGLO_DETAIL_BOND_DISPATCH
    [[gnu::target("avx2")]] static double evaluate_avx2(bond_state& b, const solid_bond& law, std::size_t begin,
                                                        std::size_t m, bond_chunk& c, double spin_dt, double dt,
                                                        bool& any_break) {
        return evaluate_kernel<false, bond_isa::avx2>(b, law, begin, m, c, spin_dt, dt, any_break);
    }
    // AVX-512F brings FMA with it, which GCC would contract the kernel's products and sums into by default (Clang
    // is told so in the kernel itself).
    [[gnu::target("avx512f"), AGGLO_DETAIL_NO_FP_CONTRACT]] static double evaluate_avx512(
        bond_state& b, const solid_bond& law, std::size_t begin, std::size_t m, bond_chunk& c, double spin_dt,
        double dt, bool& any_break) {
        return evaluate_kernel<false, bond_isa::avx512>(b, law, begin, m, c, spin_dt, dt, any_break);
    }
#endif

    // Isa: the instruction set of the caller, evaluate_avx2 or evaluate_avx512 (it is always inlined there).
    template <bool Damped, bond_isa Isa>
    [[gnu::always_inline]] static double evaluate_kernel(bond_state& b, const solid_bond& law, std::size_t begin,
                                                         std::size_t m, bond_chunk& c, double spin_dt, double dt,
                                                         bool& any_break) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
        const auto inverse_roots = [](double* x, std::size_t n) {
#if AGGLO_DETAIL_BOND_DISPATCH
            if constexpr (Isa == bond_isa::avx512) return inverse_square_roots_avx512(x, n);
            if constexpr (Isa == bond_isa::avx2) return inverse_square_roots_avx2(x, n);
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
        double* const p0 = b.previous_[0].data() + begin;
        double* const p1 = b.previous_[1].data() + begin;
        double* const p2 = b.previous_[2].data() + begin;
        double* const inv_prev_of = b.inverse_previous_length_.data() + begin;
        double* const f0 = b.shear_[0].data() + begin;
        double* const f1 = b.shear_[1].data() + begin;
        double* const f2 = b.shear_[2].data() + begin;
        double* const m0 = b.bend_[0].data() + begin;
        double* const m1 = b.bend_[1].data() + begin;
        double* const m2 = b.bend_[2].data() + begin;
        double* const tw = b.twist_.data() + begin;
        const double* const radius = b.radius_.data() + begin;
        const double* const length0 = b.length0_.data() + begin;
        const double* const area_over_length0 = b.area_over_length0_.data() + begin;
        double* const code = b.break_code_.data() + begin;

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

        const double youngs = law.youngs_modulus();
        const double shear_modulus = law.shear_modulus();
        const double sigma_pi = law.tensile_strength() * std::numbers::pi;
        const double tau_pi = law.shear_strength() * std::numbers::pi;
        const double h = spin_dt;
        const double beta_per_dt = law.damping_time() / dt;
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
};

// The kinematics of bonds [begin, begin + m) into c (see bond_chunk). The views are taken by value and both loops
// always inlined, as the one loop they came from was: as calls taking references, a whole run was 8 % slower.
template <class Positions, class Spins>
[[gnu::always_inline]] inline void gather_bond_chunk(const bond_state& bonds, Positions x, Spins w,
                                                     std::size_t particles, std::size_t begin, std::size_t m,
                                                     bond_chunk& c) {
    const auto& first = bond_state_access::i(bonds);
    const auto& second = bond_state_access::j(bonds);
    for (std::size_t k = 0; k < m; ++k) {
        const std::size_t a = first[begin + k], b = second[begin + k];
        if (a >= particles || b >= particles)
            throw invalid_parameter("state", static_cast<double>(particles), "more particles than the largest bonded index");
        const vec3& xa = x[a];
        const vec3& xb = x[b];
        const vec3& wa = w[a];
        const vec3& wb = w[b];
        for (int d = 0; d < 3; ++d) {
            c.v[d][k] = xa[d] - xb[d];
            c.v[3 + d][k] = wa[d] + wb[d];
            c.v[6 + d][k] = wa[d] - wb[d];
        }
    }
}

// The loads of bonds [begin, begin + m), evaluated into c, added to their particles in bond order. Bonds come
// sorted by their first particle as generated, so the first particle's sums are held in registers while it stays
// the same: added in memory, each bond's sum waits for the last one's store (2.7 % of a whole run). The sums are
// the same, in the same order, since no bond's second particle is its first.
template <class Forces, class Torques>
[[gnu::always_inline]] inline void scatter_bond_chunk(const bond_state& bonds, Forces f, Torques torque,
                                                      std::size_t begin, std::size_t m, const bond_chunk& c) {
    if (m == 0) return;
    const auto& first = bond_state_access::i(bonds);
    const auto& second = bond_state_access::j(bonds);
    std::size_t held = first[begin];
    vec3 held_force = f[held], held_torque = torque[held];
    for (std::size_t k = 0; k < m; ++k) {
        const std::size_t a = first[begin + k], b = second[begin + k];
        if (a != held) {
            f[held] = held_force;
            torque[held] = held_torque;
            held = a;
            held_force = f[a];
            held_torque = torque[a];
        }
        const vec3 force(c.v[0][k], c.v[1][k], c.v[2][k]);
        const vec3 arm(c.v[3][k], c.v[4][k], c.v[5][k]);
        const vec3 moment(c.v[6][k], c.v[7][k], c.v[8][k]);
        held_force += force;
        f[b] -= force;
        held_torque += arm + moment;
        torque[b] += arm - moment;
    }
    f[held] = held_force;
    torque[held] = held_torque;
}

template <RotationalState S>
bond_forces_result accumulate_bond_forces(S& state, bond_state& bonds, const solid_bond& law, double time, double dt,
                                          thread_pool* pool, bond_thread_workspace* workspace) {
    require_positive("dt", dt);
    using access = bond_state_access;
    const std::size_t n = bonds.size();
    auto x = state.positions();
    auto w = state.angular_velocities();
    auto f = state.forces();
    auto torque = state.torques();
    const auto particles = static_cast<std::size_t>(std::ranges::size(x));

    bool& evaluated = access::evaluated(bonds);
    const double spin_dt = evaluated ? dt : 0.0;
    evaluated = true;
    const bool damped = law.damping_time() > 0.0;
    const auto evaluate = [&](std::size_t begin, std::size_t m, bond_chunk& c, bool& any) {
        return damped ? access::evaluate<true>(bonds, law, begin, m, c, spin_dt, dt, any)
                      : access::evaluate<false>(bonds, law, begin, m, c, spin_dt, dt, any);
    };
    double dissipated = 0.0;
    bool any_break = false;
    const std::size_t chunks = (n + bond_chunk_size - 1) / bond_chunk_size;
    if (pool != nullptr && workspace != nullptr && pool->size() > 1 && chunks > 1) {
        // Each chunk's gather and law on some thread into its own buffer (the law touches only its chunk's bonds),
        // then the sums and the scatter in chunk order on this one: the bits of the serial loop below.
        workspace->chunks.resize(chunks);
        workspace->dissipated.assign(chunks, 0.0);
        workspace->breaking.assign(chunks, 0);
        pool->for_each_index(chunks, [&](std::size_t c) {
            const std::size_t begin = c * bond_chunk_size, m = std::min(bond_chunk_size, n - begin);
            gather_bond_chunk(bonds, x, w, particles, begin, m, workspace->chunks[c]);
            bool any = false;
            workspace->dissipated[c] = evaluate(begin, m, workspace->chunks[c], any);
            workspace->breaking[c] = any ? 1 : 0;
        });
        for (std::size_t c = 0; c < chunks; ++c) {
            const std::size_t begin = c * bond_chunk_size, m = std::min(bond_chunk_size, n - begin);
            dissipated += workspace->dissipated[c];
            any_break |= workspace->breaking[c] != 0;
            scatter_bond_chunk(bonds, f, torque, begin, m, workspace->chunks[c]);
        }
    } else {
        bond_chunk chunk;
        for (std::size_t begin = 0; begin < n; begin += bond_chunk_size) {
            const std::size_t m = std::min(bond_chunk_size, n - begin);
            gather_bond_chunk(bonds, x, w, particles, begin, m, chunk);
            bool any = false;
            dissipated += evaluate(begin, m, chunk, any);
            any_break |= any;
            scatter_bond_chunk(bonds, f, torque, begin, m, chunk);
        }
    }
    access::dissipated(bonds) += dissipated;

    bond_forces_result result;
    result.dissipated_energy = dissipated;
    if (any_break) result.broken = access::apply_breaks(bonds, law, time);
    return result;
}

}  // namespace detail

// Adds the forces and torques of every intact bond to `state` (which must have rotation) at time `time` (s) after a
// step of `dt` (s), removes the bonds that broke and reports them. The state's forces() and torques() are added to,
// not overwritten (the integrator zeroes them). With a `pool` of more than one thread and its `workspace`, the
// chunks' gathers and laws run on the pool's threads and the sums and scatters stay in chunk order on the calling
// one: the result is the same, bit for bit, for any number of threads.
template <class S>
bond_forces_result accumulate_bond_forces(S& state, bond_state& bonds, const solid_bond& law, double time, double dt,
                                          thread_pool* pool = nullptr, bond_thread_workspace* workspace = nullptr) {
    static_assert(RotationalState<S>,
                  "agglo::accumulate_bond_forces: solid bonds exert moments, so the particle state must model "
                  "agglo::RotationalState (angular_velocities(), torques(), inverse_inertias()); for "
                  "agglo::particle_state use particle_state<true>");
    if constexpr (RotationalState<S>) return detail::accumulate_bond_forces(state, bonds, law, time, dt, pool, workspace);
    else return {};
}

// Total elastic energy (J) stored in the intact bonds at `positions` (the positions at which they were last
// evaluated, for the stored loads to belong to them). O(bonds).
template <std::ranges::random_access_range Positions>
[[nodiscard]] double bond_elastic_energy(const Positions& positions, const bond_state& bonds, const solid_bond& law) {
    double energy = 0.0;
    for (std::size_t k = 0; k < bonds.size(); ++k) {
        const vec3 d = vec3(positions[bonds.first(k)]) - vec3(positions[bonds.second(k)]);
        energy += law.elastic_energy(bonds.radius(k), bonds.reference_length(k), d.norm() - bonds.reference_length(k),
                                     bonds.shear_force(k).squaredNorm(), bonds.bending_moment(k).squaredNorm(),
                                     bonds.twisting_moment(k));
    }
    return energy;
}

}  // namespace agglo

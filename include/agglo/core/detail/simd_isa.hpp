// Which SIMD copy of a kernel runs: the build's, or one compiled for a wider instruction set and chosen once at
// run time (the bond law, bonds/detail/solid_bond_kernel.hpp; the contact law's batches,
// forces/detail/contact_batch.hpp).
//
// Release builds for generic x86-64 get SSE2 only, two doubles per instruction; the kernels are arithmetic-bound,
// so on processors with AVX-512 or AVX2 they run a copy compiled for that (eight or four doubles). The copies
// contract nothing into FMA (AVX-512F brings FMA with it, which GCC would contract products and sums into by
// default; AGGLO_DETAIL_NO_FP_CONTRACT tells it not to, and Clang is told so in each kernel): every lane does the same
// IEEE operations in the same order as the SSE2 and scalar code, so results are bit for bit the same on every
// processor. Cost: one CPUID query per process.
#pragma once

#include <optional>

namespace agglo::detail {

enum class simd_isa { build, avx2, avx512 };

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(__AVX2__)
#define AGGLO_DETAIL_SIMD_DISPATCH 1
#if defined(__clang__)
#define AGGLO_DETAIL_NO_FP_CONTRACT
#else
#define AGGLO_DETAIL_NO_FP_CONTRACT gnu::optimize("fp-contract=off")
#endif
[[nodiscard]] inline simd_isa processor_simd_isa() noexcept {
    static const simd_isa isa = [] {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f") != 0) return simd_isa::avx512;
        return __builtin_cpu_supports("avx2") != 0 ? simd_isa::avx2 : simd_isa::build;
    }();
    return isa;
}
// Lets a test run a narrower copy than the processor's best (empty: the best). Not for use while a kernel runs.
inline std::optional<simd_isa>& pinned_simd_isa() noexcept {
    static std::optional<simd_isa> pinned;
    return pinned;
}
[[nodiscard]] inline simd_isa chosen_simd_isa() noexcept { return pinned_simd_isa().value_or(processor_simd_isa()); }
#else
#define AGGLO_DETAIL_SIMD_DISPATCH 0
#endif

}  // namespace agglo::detail

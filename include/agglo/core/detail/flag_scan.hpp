// The indices whose byte flag is set, eight flags per load: the per-particle passes that skip idle particles (the
// dissipative sums' reset, the mid-step booking and the rolling cap, forces/midpoint_work.hpp and
// forces/rolling_chatter_mean.hpp) then cost a word per eight idle particles instead of a branch each. Before the
// breakage of a slow compression only a few dozen of the default agglomerate's 1246 particles touch anything, and
// the three byte-by-byte passes took 4.6 % of a two-thread run (docs/benchmarks.md, "Idle flags eight to a word").
// The indices come in ascending order, so a pass visits what the byte loop visited in the same order.
// Cost: O(n / 8) words plus O(1) per set flag.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace agglo::detail {

// f(i) for each i in [0, n) with a[i] != 0 or b[i] != 0 (b may be null), in ascending order.
template <class F>
void for_each_flagged(const unsigned char* a, const unsigned char* b, std::size_t n, F&& f) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        std::uint64_t word = 0, other = 0;
        std::memcpy(&word, a + i, 8);
        if (b != nullptr) std::memcpy(&other, b + i, 8);
        if ((word | other) == 0) continue;
        for (std::size_t k = i; k < i + 8; ++k)
            if (a[k] != 0 || (b != nullptr && b[k] != 0)) f(k);
    }
    for (; i < n; ++i)
        if (a[i] != 0 || (b != nullptr && b[i] != 0)) f(i);
}

}  // namespace agglo::detail

// The CPUs this process may run on: its affinity mask, which taskset, a batch system's cgroup or mpirun's binding
// may have narrowed, where std::thread::hardware_concurrency() counts every CPU of the machine. Sizing a thread pool
// by the mask keeps a job that was given 4 of 64 cores at 4 threads. Linux; elsewhere every CPU counts.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <thread>

#if defined(__linux__)
#include <sched.h>
#endif

namespace agglo::cli {

using cpu_mask = std::array<std::uint64_t, 16>;  // CPUs 0 to 1023, one bit each (glibc's default cpu_set_t)

[[nodiscard]] inline cpu_mask usable_cpus() {
    cpu_mask mask{};
    const auto add = [&](unsigned cpu) { mask[cpu / 64] |= std::uint64_t{1} << (cpu % 64); };
#if defined(__linux__)
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        for (unsigned cpu = 0; cpu < 64 * mask.size() && cpu < CPU_SETSIZE; ++cpu)
            if (CPU_ISSET(cpu, &set)) add(cpu);
        return mask;
    }
#endif
    const unsigned all = std::clamp(std::thread::hardware_concurrency(), 1u, static_cast<unsigned>(64 * mask.size()));
    for (unsigned cpu = 0; cpu < all; ++cpu) add(cpu);
    return mask;
}

[[nodiscard]] inline unsigned cpu_count(const cpu_mask& mask) {
    unsigned n = 0;
    for (const std::uint64_t word : mask) n += static_cast<unsigned>(std::popcount(word));
    return n;
}

}  // namespace agglo::cli

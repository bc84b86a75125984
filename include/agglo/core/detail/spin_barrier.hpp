// What a scene stepped on several threads synchronises with: a barrier that spins (a DEM step takes tens of
// microseconds, a wake-up through the kernel about as long) and sleeps on its atomic only after about a
// millisecond, so that threads left waiting between runs cost no CPU; and buffers on cache lines of their own, so
// that what one thread writes shares no line with anything another thread touches, and a prefetch for writing.
// Cost: a barrier is one atomic addition per thread and the last one's release; bench_decomposition and
// docs/benchmarks.md ("The scene on slabs") measure the steps it serves.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "agglo/core/thread_pool.hpp"

namespace agglo::detail {

class spin_barrier {
public:
    explicit spin_barrier(unsigned count) : count_(count) {}

    // Returns once all `count` threads have called it.
    void arrive_and_wait() {
        const unsigned generation = generation_.load(std::memory_order_acquire);
        if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == count_) {
            arrived_.store(0, std::memory_order_relaxed);
            generation_.fetch_add(1, std::memory_order_release);
            generation_.notify_all();
            return;
        }
        for (std::size_t polls = 0; generation_.load(std::memory_order_acquire) == generation; ++polls)
            if (polls < spin_limit) spin_pause();
            else generation_.wait(generation, std::memory_order_acquire);
    }
    // Returns once every thread but the caller has arrived (they then wait for the caller's arrive_and_wait).
    void wait_for_others() const {
        for (std::size_t polls = 0; arrived_.load(std::memory_order_acquire) + 1 < count_; ++polls)
            if (polls < spin_limit) spin_pause();
            else std::this_thread::yield();
    }

private:
    static constexpr std::size_t spin_limit = 100000;  // about a millisecond of pauses
    unsigned count_;
    alignas(64) std::atomic<unsigned> arrived_{0};
    alignas(64) std::atomic<unsigned> generation_{0};
};

// Asks for the lines of [begin, begin + count) in the state that writing needs: PREFETCHW (0F 0D /1), which
// processors without it execute as a no-op; in assembly, since the compiler takes a prefetch for a statement without
// effect and drops a function of nothing else.
inline void prefetch_for_writing(const double* begin, std::size_t count) noexcept {
#if defined(__x86_64__) || defined(__i386__)
    for (std::size_t k = 0; k < count; k += 8) asm volatile("prefetchw %0" : : "m"(begin[k]));
#else
    for (std::size_t k = 0; k < count; k += 8) __builtin_prefetch(begin + k, 1, 3);
#endif
}

// Doubles on cache lines of their own.
class line_buffer {
public:
    void resize(std::size_t n) {
        storage_.assign(n + 2 * pad, 0.0);
        const auto address = reinterpret_cast<std::uintptr_t>(storage_.data()) + pad * sizeof(double);
        begin_ = storage_.data() + pad + (64 - address % 64) % 64 / sizeof(double);
    }
    [[nodiscard]] double* data() noexcept { return begin_; }
    [[nodiscard]] const double* data() const noexcept { return begin_; }

private:
    static constexpr std::size_t pad = 16;  // two lines: one to align the start, one after the end
    std::vector<double> storage_;
    double* begin_ = nullptr;
};

}  // namespace agglo::detail

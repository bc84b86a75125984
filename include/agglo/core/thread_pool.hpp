// A fixed set of worker threads that runs the items of one loop at a time: for_each_index(count, f) calls f(k) for
// every k in [0, count) and returns when all are done. Thread t of T (the caller's thread is thread 0) runs the
// contiguous items [t count / T, (t + 1) count / T), so a loop run every step keeps each item's data on one core.
// Which thread runs an item never changes what it computes, so a caller that keeps each item's results apart and
// combines them in item order gets the same bits for any thread count. The first exception an item throws is
// rethrown to the caller once every thread has finished.
//
// Cost: a DEM step runs a few loops of tens of microseconds each, and waking a sleeping thread through the kernel
// takes about as long (47 us per loop measured on a 2-core virtual machine, docs/benchmarks.md). So the workers spin
// on an atomic generation counter for up to spin_limit polls (about a millisecond) after each loop, a hand-off of
// about a microsecond (bench_kernels, pool_handoff), and only then sleep on it (std::atomic::wait), so an idle pool
// costs no CPU.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "agglo/core/error.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace agglo {

namespace detail {
inline void spin_pause() noexcept {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
}
}  // namespace detail

class thread_pool {
public:
    // threads in [1, 1024]: the caller's thread and threads - 1 workers.
    explicit thread_pool(unsigned threads) {
        require_closed("threads", threads, 1.0, 1024.0);
        workers_.reserve(threads - 1);
        for (unsigned t = 1; t < threads; ++t) workers_.emplace_back([this, t] { serve(t); });
    }
    thread_pool(const thread_pool&) = delete;
    thread_pool& operator=(const thread_pool&) = delete;
    ~thread_pool() {
        stopping_.store(true, std::memory_order_relaxed);
        generation_.fetch_add(1, std::memory_order_release);
        generation_.notify_all();
        for (std::thread& w : workers_) w.join();
    }

    [[nodiscard]] unsigned size() const noexcept { return static_cast<unsigned>(workers_.size()) + 1; }

    template <class F>
    void for_each_index(std::size_t count, F&& f) {
        if (workers_.empty() || count < 2) {
            for (std::size_t k = 0; k < count; ++k) f(k);
            return;
        }
        const std::function<void(std::size_t)> job = [&f](std::size_t k) { f(k); };
        job_ = &job;
        count_ = count;
        error_ = nullptr;
        pending_.store(workers_.size(), std::memory_order_relaxed);
        generation_.fetch_add(1, std::memory_order_release);
        generation_.notify_all();
        run_share(0);
        for (std::size_t polls = 0;; ++polls) {
            const std::size_t left = pending_.load(std::memory_order_acquire);
            if (left == 0) break;
            if (polls < spin_limit) detail::spin_pause();
            else pending_.wait(left, std::memory_order_acquire);
        }
        job_ = nullptr;
        if (error_) std::rethrow_exception(error_);
    }

private:
    static constexpr std::size_t spin_limit = 1u << 15;

    void serve(unsigned thread) {
        std::uint64_t seen = 0;
        for (;;) {
            for (std::size_t polls = 0; generation_.load(std::memory_order_acquire) == seen; ++polls) {
                if (polls < spin_limit) detail::spin_pause();
                else generation_.wait(seen, std::memory_order_acquire);
            }
            seen = generation_.load(std::memory_order_acquire);
            if (stopping_.load(std::memory_order_relaxed)) return;
            run_share(thread);
            if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
        }
    }

    // This thread's contiguous items; an exception stops its share and is kept if it is the first.
    void run_share(unsigned thread) {
        const std::size_t threads = size();
        const std::size_t begin = count_ * thread / threads, end = count_ * (thread + 1) / threads;
        try {
            for (std::size_t k = begin; k < end; ++k) (*job_)(k);
        } catch (...) {
            const std::lock_guard lock(error_mutex_);
            if (!error_) error_ = std::current_exception();
        }
    }

    std::vector<std::thread> workers_;
    const std::function<void(std::size_t)>* job_ = nullptr;
    std::size_t count_ = 0;
    std::exception_ptr error_;
    std::mutex error_mutex_;
    alignas(64) std::atomic<std::uint64_t> generation_{0};
    alignas(64) std::atomic<std::size_t> pending_{0};
    std::atomic<bool> stopping_{false};
};

}  // namespace agglo

// A fixed set of worker threads that runs the items of one loop at a time: for_each_index(count, f) calls f(k) for
// every k in [0, count), item k on thread k mod size() (the caller's thread is thread 0), and returns when all are
// done. Which thread runs an item never changes what it computes, so a caller that keeps each item's results apart
// and combines them in item order gets the same bits for any thread count. The first exception an item throws is
// rethrown to the caller once every thread has finished. Cost: two condition-variable hand-offs per loop and thread.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo {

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
        {
            const std::lock_guard lock(mutex_);
            stopping_ = true;
        }
        start_.notify_all();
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
        {
            const std::lock_guard lock(mutex_);
            job_ = &job;
            count_ = count;
            pending_ = workers_.size();
            error_ = nullptr;
            ++generation_;
        }
        start_.notify_all();
        run_share(0);
        std::unique_lock lock(mutex_);
        done_.wait(lock, [&] { return pending_ == 0; });
        job_ = nullptr;
        if (error_) std::rethrow_exception(error_);
    }

private:
    void serve(unsigned thread) {
        std::uint64_t seen = 0;
        for (;;) {
            {
                std::unique_lock lock(mutex_);
                start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
                if (stopping_) return;
                seen = generation_;
            }
            run_share(thread);
            const std::lock_guard lock(mutex_);
            if (--pending_ == 0) done_.notify_one();
        }
    }

    // Items thread, thread + size(), ...; an exception stops this thread's share and is kept if it is the first.
    void run_share(unsigned thread) {
        try {
            for (std::size_t k = thread; k < count_; k += size()) (*job_)(k);
        } catch (...) {
            const std::lock_guard lock(mutex_);
            if (!error_) error_ = std::current_exception();
        }
    }

    std::vector<std::thread> workers_;
    std::mutex mutex_;
    std::condition_variable start_, done_;
    const std::function<void(std::size_t)>* job_ = nullptr;
    std::size_t count_ = 0, pending_ = 0;
    std::uint64_t generation_ = 0;
    std::exception_ptr error_;
    bool stopping_ = false;
};

}  // namespace agglo

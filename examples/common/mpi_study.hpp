// agglo-study across the ranks of an MPI job (mpirun -np N agglo-study ...): one study, whose unfinished agglomerates
// rank 0 deals one at a time to whichever rank has a free worker, every rank writing its records into the one --out
// folder (a shared file system). Dealt on demand rather than as fixed shards, because an agglomerate of small
// particles takes several times longer than one of large particles: no rank sits idle while another has a queue.
//
// Every agglomerate still runs through agglo::study::run_study, as the one-index shard {i} of the study, so the
// records, checkpoints, resume and failures are exactly a serial run's, and the library needs no MPI. Which rank ran
// an agglomerate changes nothing in it (its results depend on its index alone), so the results are the same for any
// number of ranks and workers, and a killed job resumes with any number of ranks, or none.
//
// Only the main thread of each rank calls MPI (MPI_THREAD_FUNNELED): the workers ask it for indices, and it polls
// for messages every 10 ms rather than blocking, so that a rank waiting for work or for the others takes no core
// from its neighbours. Rank 0 prints the progress of all ranks and the lines the others send it. An error on any
// rank prints its message and aborts the job (MPI_Abort), so that no rank waits for one that is gone.
// Cost: a few messages of some bytes per agglomerate.
#pragma once

#include <mpi.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include <agglo/core/progress.hpp>
#include <agglo/app/study/study_runner.hpp>

#include "cpus.hpp"

namespace agglo::mpi_study {

// True when an MPI launcher started this process (mpirun or mpiexec of Open MPI, MPICH, Intel MPI or MVAPICH, or
// srun with PMI or PMIx). MPI starts only then, so that a plain run of an MPI build needs no MPI runtime and behaves
// exactly as a build without MPI.
[[nodiscard]] inline bool launched_by_mpi() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
        if (std::getenv(name) != nullptr) return true;
    return false;
}

// MPI from MPI_Init to MPI_Finalize, with this process's place in the job.
class session {
public:
    session(int& argc, char**& argv) {
        int provided = MPI_THREAD_SINGLE;
        MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
        MPI_Comm_size(MPI_COMM_WORLD, &size_);
        MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node_);
        MPI_Comm_size(node_, &node_size_);
        char name[MPI_MAX_PROCESSOR_NAME];
        int length = 0;
        MPI_Get_processor_name(name, &length);
        host_.assign(name, static_cast<std::size_t>(length));
        if (provided < MPI_THREAD_FUNNELED)
            abort("this MPI library does not allow threads beside MPI (MPI_THREAD_FUNNELED); run with --workers 1 "
                  "per rank under another MPI build");
    }
    session(const session&) = delete;
    session& operator=(const session&) = delete;
    ~session() {
        MPI_Comm_free(&node_);
        MPI_Finalize();
    }

    [[nodiscard]] int rank() const noexcept { return rank_; }
    [[nodiscard]] int size() const noexcept { return size_; }
    [[nodiscard]] int node_size() const noexcept { return node_size_; }  // ranks on this node, this one included
    [[nodiscard]] const std::string& host() const noexcept { return host_; }

    // Prints the error, with this rank's name, and ends every rank of the job.
    [[noreturn]] void abort(const std::string& message) const {
        std::fprintf(stderr, "agglo-study: rank %d of %d (%s): %s; stopping all ranks\n", rank_, size_, host_.c_str(),
                     message.c_str());
        std::fflush(stderr);
        MPI_Abort(MPI_COMM_WORLD, 1);
        std::abort();
    }

    // Collective: true on every rank when any rank has a problem (non-empty); the lowest such rank prints it, so
    // that an error every rank meets alike (a bad option) is printed once, and one that a single rank meets (its
    // file system) is printed by that rank. All wait until it is printed: mpirun ends the job as soon as one rank
    // exits with an error.
    [[nodiscard]] bool failed(const std::string& problem) const {
        const int mine = problem.empty() ? size_ : rank_;
        int first = size_;
        MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
        if (first == size_) return false;
        if (first == rank_) {
            if (rank_ == 0) std::fprintf(stderr, "agglo-study: %s\n", problem.c_str());
            else std::fprintf(stderr, "agglo-study: rank %d (%s): %s\n", rank_, host_.c_str(), problem.c_str());
            std::fflush(stderr);
        }
        MPI_Barrier(MPI_COMM_WORLD);
        return true;
    }

    // Collective: rank 0's values on every rank.
    void broadcast(std::vector<std::uint64_t>& values) const {
        std::uint64_t n = values.size();
        MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
        values.resize(static_cast<std::size_t>(n));
        MPI_Bcast(values.data(), static_cast<int>(n), MPI_UINT64_T, 0, MPI_COMM_WORLD);
    }

    // Collective on each node: how many of its ranks may run on exactly these CPUs (this one included). mpirun binds
    // ranks to cores or sockets, or not at all; the ranks bound alike share those CPUs among their workers.
    [[nodiscard]] unsigned ranks_sharing(const cli::cpu_mask& mine) const {
        std::vector<cli::cpu_mask> all(static_cast<std::size_t>(node_size_));
        MPI_Allgather(mine.data(), static_cast<int>(mine.size()), MPI_UINT64_T, all.data(),
                      static_cast<int>(mine.size()), MPI_UINT64_T, node_);
        return static_cast<unsigned>(std::count(all.begin(), all.end(), mine));
    }

private:
    int rank_ = 0, size_ = 1, node_size_ = 1;
    MPI_Comm node_ = MPI_COMM_NULL;
    std::string host_;
};

// What the ranks send each other, one tag, a kind byte first. Ranks > 0 to rank 0: request (a worker wants an
// index), status and done (their counts), text (a line to print), stop (a signal arrived). Rank 0 to the others: index,
// none (nothing left), stop, and ack (the answer to done, the last message a rank receives).
namespace detail {

enum class kind : char { request = 'R', status = 'S', done = 'D', text = 'T', stop = 'X', index = 'I', none = 'N', ack = 'A' };
inline constexpr int message_tag = 0x5354;  // "ST"

struct counts {
    std::uint64_t computed = 0, resumed = 0, failed = 0, running = 0;
    double partial = 0.0;  // sum of the running agglomerates' fractions done
    double carried = 0.0;  // sum over the agglomerates begun here of the fractions earlier sessions did
};
static_assert(std::is_trivially_copyable_v<counts>);

struct message {
    kind what = kind::none;
    int source = 0;
    std::string payload;
};

inline void send(int to, kind what, const void* payload = nullptr, std::size_t bytes = 0) {
    std::string buffer(1, static_cast<char>(what));
    if (bytes > 0) buffer.append(static_cast<const char*>(payload), bytes);
    MPI_Send(buffer.data(), static_cast<int>(buffer.size()), MPI_BYTE, to, message_tag, MPI_COMM_WORLD);
}

inline message receive(int from) {
    MPI_Status status;
    MPI_Probe(from, message_tag, MPI_COMM_WORLD, &status);
    int bytes = 0;
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    std::string buffer(static_cast<std::size_t>(bytes), '\0');
    MPI_Recv(buffer.data(), bytes, MPI_BYTE, status.MPI_SOURCE, message_tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return {static_cast<kind>(buffer.at(0)), status.MPI_SOURCE, buffer.substr(1)};
}

// A message from `from` (or any rank), if one has arrived.
inline std::optional<message> poll(int from) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(from, message_tag, MPI_COMM_WORLD, &arrived, &status);
    if (arrived == 0) return std::nullopt;
    return receive(status.MPI_SOURCE);
}

template <class T>
[[nodiscard]] T decode(const message& m) {
    T value{};
    if (m.payload.size() != sizeof value) throw error(fmt::format("agglo-study: a malformed message from rank {}", m.source));
    std::memcpy(&value, m.payload.data(), sizeof value);
    return value;
}

[[nodiscard]] inline std::string describe(const std::exception_ptr& e) {
    try {
        std::rethrow_exception(e);
    } catch (const std::exception& x) {
        return x.what();
    } catch (...) {
        return "unknown error";
    }
}

}  // namespace detail

struct distributed_plan {
    std::vector<std::uint64_t> pending;  // the same on every rank: the unfinished agglomerates, ascending
    std::size_t finished_before = 0;     // rank 0: the agglomerates of the run finished by earlier sessions
    unsigned workers = 1;                // this rank's worker threads
};

// Runs plan.pending across all ranks; collective. Of `options`: out and checkpoint_interval_s act on every rank;
// stop_requested is asked on every rank, and a stop on any rank stops all; on_message of ranks > 0 sends their
// lines to rank 0, where its own on_message prints them; on_progress is called on rank 0 with the progress of all
// ranks whenever one more agglomerate is finished and at least every progress_interval_s (ranks > 0 send their
// counts when it is set); shard, shards and workers are not used. Returns on rank 0 the counts of all ranks, on the
// others their own.
class distributed_run {
public:
    distributed_run(const session& mpi, const study::study_settings& settings, distributed_plan plan,
                    study::run_options options)
        : mpi_(mpi), settings_(settings), plan_(std::move(plan)), options_(std::move(options)) {}

    [[nodiscard]] study::run_summary run() {
        start_ = clock::now();
        threads_ = std::min<std::size_t>(plan_.workers, plan_.pending.size());
        fraction_ = std::make_unique<std::atomic<double>[]>(std::max<std::size_t>(threads_, 1));
        carried_ = std::make_unique<std::atomic<double>[]>(std::max<std::size_t>(threads_, 1));
        for (std::size_t t = 0; t < threads_; ++t) fraction_[t] = -1.0;
        workers_left_ = threads_;
        std::vector<std::thread> pool;
        for (std::size_t t = 0; t < threads_; ++t) pool.emplace_back([this, t] { work(t); });
        detail::counts all;
        try {
            all = mpi_.rank() == 0 ? lead() : follow();
        } catch (...) {
            mpi_.abort(detail::describe(std::current_exception()));  // never returns: the workers must not be joined
        }
        for (auto& t : pool) t.join();

        study::run_summary summary;
        summary.finished_before = plan_.finished_before;
        summary.shard_total = plan_.finished_before + plan_.pending.size();
        summary.computed = all.computed;
        summary.resumed = all.resumed;
        summary.failed = all.failed;
        summary.interrupted = mpi_.rank() == 0 ? all.computed < plan_.pending.size() : stop_.load();
        summary.elapsed_s = seconds_since(start_);
        return summary;
    }

private:
    using clock = std::chrono::steady_clock;
    static constexpr auto poll_period = std::chrono::milliseconds(10);
    static double seconds_since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

    // A worker thread: agglomerates from next_index() until there are none, or a stop.
    void work(std::size_t slot) {
        try {
            while (const std::optional<std::uint64_t> index = next_index()) {
                study::run_options one = options_;
                one.shard = *index;  // shard_indices(count, i, count) = {i}
                one.shards = settings_.count;
                one.only.clear();
                one.workers = 1;
                one.progress_interval_s = 1.0;
                one.on_progress = [this, slot](const study::study_progress& p) {
                    fraction_[slot] = p.fraction;
                    carried_[slot] = p.carried_fraction;
                };
                if (options_.on_message) one.on_message = [this](const std::string& line) { say(line); };
                one.stop_requested = [this] { return stop_.load(); };
                fraction_[slot] = 0.0;
                carried_[slot] = 0.0;
                const study::run_summary s = study::run_study(settings_, one);
                carried_done_ += carried_[slot].load();
                fraction_[slot] = -1.0;
                computed_ += s.computed;
                resumed_ += s.resumed;
                failed_ += s.failed;
                if (s.interrupted) break;
            }
        } catch (...) {
            const std::lock_guard lock(mutex_);
            if (!error_) error_ = std::current_exception();
        }
        fraction_[slot] = -1.0;
        const std::lock_guard lock(mutex_);
        --workers_left_;
        wake_.notify_all();
    }

    std::optional<std::uint64_t> next_index() {
        std::unique_lock lock(mutex_);
        if (mpi_.rank() == 0) return take();
        ++waiting_;
        wake_.notify_all();
        delivered_.wait(lock, [&] { return !inbox_.empty() || no_more_ || stop_; });
        --waiting_;
        if (stop_ || inbox_.empty()) return std::nullopt;
        const std::uint64_t index = inbox_.front();
        inbox_.pop_front();
        return index;
    }

    // Rank 0, under mutex_: the next agglomerate to deal, to its own workers or another rank's.
    std::optional<std::uint64_t> take() {
        if (stop_ || next_ >= plan_.pending.size()) return std::nullopt;
        return plan_.pending[next_++];
    }

    void say(const std::string& line) {
        const std::lock_guard lock(mutex_);
        if (mpi_.rank() == 0) {
            options_.on_message(line);
        } else {
            lines_.push_back(fmt::format("rank {} ({}): {}", mpi_.rank(), mpi_.host(), line));
            wake_.notify_all();
        }
    }

    void set_stop() {
        {
            const std::lock_guard lock(mutex_);
            stop_ = true;
        }
        delivered_.notify_all();
    }

    [[nodiscard]] detail::counts own_counts() const {
        detail::counts c;
        c.computed = computed_;
        c.resumed = resumed_;
        c.failed = failed_;
        c.carried = carried_done_;
        for (std::size_t t = 0; t < threads_; ++t)
            if (const double f = fraction_[t]; f >= 0.0) {
                ++c.running;
                c.partial += f;
                c.carried += carried_[t];
            }
        return c;
    }

    // Rank 0's main thread: deals indices, collects the counts and lines of the others, prints the progress, and
    // returns once its workers are done and every other rank has said so.
    detail::counts lead() {
        std::vector<detail::counts> remote(static_cast<std::size_t>(mpi_.size()));
        std::vector<bool> done(static_cast<std::size_t>(mpi_.size()), false);
        int remote_left = mpi_.size() - 1;
        bool stop_sent = false;
        const auto stop_everyone = [&] {
            if (stop_sent) return;
            stop_sent = true;
            set_stop();
            for (int r = 1; r < mpi_.size(); ++r)
                if (!done[static_cast<std::size_t>(r)]) detail::send(r, detail::kind::stop);
        };
        const auto total = [&] {
            detail::counts sum = own_counts();
            for (const detail::counts& c : remote) {
                sum.computed += c.computed;
                sum.resumed += c.resumed;
                sum.failed += c.failed;
                sum.running += c.running;
                sum.partial += c.partial;
                sum.carried += c.carried;
            }
            return sum;
        };
        const auto report = [&] {
            if (!options_.on_progress) return;
            const detail::counts sum = total();
            study::study_progress p;
            p.shard_total = plan_.finished_before + plan_.pending.size();
            p.finished_before = plan_.finished_before;
            p.finished = plan_.finished_before + sum.computed;
            p.failed = sum.failed;
            p.running = sum.running;
            p.fraction = plan_.pending.empty()
                             ? 1.0
                             : std::min(1.0, (static_cast<double>(sum.computed) + sum.partial) /
                                                 static_cast<double>(plan_.pending.size()));
            p.elapsed_s = seconds_since(start_);
            // At this session's rate, as a serial run reckons it (core/progress.hpp): the fractions that resumed
            // checkpoints brought were not done in this session's time.
            p.carried_fraction = plan_.pending.empty() ? 0.0 : sum.carried / static_cast<double>(plan_.pending.size());
            p.eta_s = remaining_seconds(p.carried_fraction, p.fraction, p.elapsed_s).value_or(0.0);
            options_.on_progress(p);
        };
        auto last_report = clock::now();
        std::uint64_t reported_computed = 0;
        for (;;) {
            while (const std::optional<detail::message> m = detail::poll(MPI_ANY_SOURCE)) {
                const auto from = static_cast<std::size_t>(m->source);
                switch (m->what) {
                case detail::kind::request: {
                    std::optional<std::uint64_t> index;
                    {
                        const std::lock_guard lock(mutex_);
                        index = take();
                    }
                    if (index) detail::send(m->source, detail::kind::index, &*index, sizeof *index);
                    else detail::send(m->source, detail::kind::none);
                    break;
                }
                case detail::kind::status: remote[from] = detail::decode<detail::counts>(*m); break;
                case detail::kind::done:
                    remote[from] = detail::decode<detail::counts>(*m);
                    done[from] = true;
                    --remote_left;
                    detail::send(m->source, detail::kind::ack);
                    break;
                case detail::kind::text: say(m->payload); break;
                case detail::kind::stop: stop_everyone(); break;
                default: throw error(fmt::format("agglo-study: an unexpected message from rank {}", m->source));
                }
            }
            if (options_.stop_requested && options_.stop_requested()) stop_everyone();
            std::unique_lock lock(mutex_);
            if (error_) mpi_.abort(detail::describe(error_));
            if (workers_left_ == 0 && remote_left == 0) break;
            // On every finished agglomerate, as a serial run, and at least every progress interval.
            if (const std::uint64_t computed = total().computed;
                computed != reported_computed || seconds_since(last_report) >= options_.progress_interval_s) {
                report();  // under the lock, so that it never interleaves with a line
                last_report = clock::now();
                reported_computed = computed;
            }
            wake_.wait_for(lock, poll_period);
        }
        {
            const std::lock_guard lock(mutex_);
            report();
        }
        return total();
    }

    // The main thread of a rank > 0: asks rank 0 for an index for each waiting worker, passes on its lines and
    // counts, and, once its workers are done, says so and waits for rank 0's acknowledgement.
    detail::counts follow() {
        std::size_t requested = 0;  // requests not yet answered
        auto last_status = clock::now();
        for (;;) {
            while (const std::optional<detail::message> m = detail::poll(0)) {
                if (m->what == detail::kind::stop) {
                    set_stop();
                    continue;
                }
                const std::lock_guard lock(mutex_);
                if (m->what == detail::kind::index) inbox_.push_back(detail::decode<std::uint64_t>(*m));
                else if (m->what == detail::kind::none) no_more_ = true;
                else throw error("agglo-study: an unexpected message from rank 0");
                --requested;
                delivered_.notify_all();
            }
            if (!stop_ && options_.stop_requested && options_.stop_requested()) {
                set_stop();
                detail::send(0, detail::kind::stop);
            }
            std::unique_lock lock(mutex_);
            if (error_) mpi_.abort(detail::describe(error_));
            for (const std::string& line : lines_) detail::send(0, detail::kind::text, line.data(), line.size());
            lines_.clear();
            for (; !no_more_ && !stop_ && waiting_ > inbox_.size() + requested; ++requested)
                detail::send(0, detail::kind::request);
            if (workers_left_ == 0) break;
            if (options_.on_progress && seconds_since(last_status) >= 1.0) {
                const detail::counts c = own_counts();
                detail::send(0, detail::kind::status, &c, sizeof c);
                last_status = clock::now();
            }
            wake_.wait_for(lock, poll_period);
        }
        const detail::counts c = own_counts();
        detail::send(0, detail::kind::done, &c, sizeof c);
        // Whatever rank 0 sent before it saw `done` (answers to requests, a stop) comes first: received here, so that
        // no message is left over at MPI_Finalize.
        while (detail::receive(0).what != detail::kind::ack) {}
        return c;
    }

    const session& mpi_;
    const study::study_settings& settings_;
    const distributed_plan plan_;
    const study::run_options options_;
    clock::time_point start_;
    std::size_t threads_ = 0;  // this rank's workers

    std::mutex mutex_;                    // guards everything below but the atomics
    std::condition_variable wake_;        // the main thread's: a worker waits, ended, or has a line
    std::condition_variable delivered_;   // the workers': an index arrived, or none will
    std::deque<std::uint64_t> inbox_;     // ranks > 0: indices from rank 0 for the waiting workers
    std::size_t waiting_ = 0;             // ranks > 0: workers waiting for an index
    bool no_more_ = false;                // ranks > 0: rank 0 has no more indices
    std::size_t next_ = 0;                // rank 0: plan_.pending[next_] is the next to deal
    std::vector<std::string> lines_;      // ranks > 0: lines for rank 0
    std::size_t workers_left_ = 0;
    std::exception_ptr error_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> computed_{0}, resumed_{0}, failed_{0};
    std::unique_ptr<std::atomic<double>[]> fraction_;  // each worker's running agglomerate's fraction; < 0: idle
    std::unique_ptr<std::atomic<double>[]> carried_;   // of that fraction, what its checkpoint brought
    std::atomic<double> carried_done_{0.0};            // the same for the agglomerates finished here
};

}  // namespace agglo::mpi_study

// Runs a study, or one shard of it, on all cores: one agglomerate per worker thread, taken from a shared queue of the
// shard's unfinished agglomerates. Resumable: every finished agglomerate leaves its record file (study_record.hpp),
// written atomically, and the one in progress a checkpoint of its compression every checkpoint_interval_s, so a run
// killed at any moment and started again recomputes nothing that was finished and continues the interrupted
// compressions where their checkpoints left them, with the same results bit for bit. The output folder carries
// the settings' manifest (study.json): a folder of another study is refused.
// A worker's result depends on its agglomerate's index alone (study_plan.hpp), never on the thread that ran it.
// Sharding for batch arrays: shard k of m runs the indices i = k mod m, each shard into its own folder (or one shared
// folder), and merge_study (study_merge.hpp) joins them. A list of indices narrows a run to chosen agglomerates. Under MPI (examples/common/mpi_study.hpp) rank 0 deals
// one-index shards on demand instead.
// Cost: the agglomerates' compressions, spread over the workers; O(count) files.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/core/progress.hpp"
#include "agglo/io/atomic_file.hpp"
#include "agglo/app/study/study_agglomerate.hpp"
#include "agglo/app/study/study_plan.hpp"
#include "agglo/app/study/study_record.hpp"
#include "agglo/app/study/study_settings.hpp"

namespace agglo::study {

struct study_progress {
    std::size_t shard_total = 0;      // agglomerates of this shard
    std::size_t finished_before = 0;  // finished by earlier sessions
    std::size_t finished = 0;         // finished in all, this session's included
    std::size_t failed = 0;           // of those finished in this session, with an error
    std::size_t running = 0;
    double fraction = 0.0;            // of this session's work, [0, 1]: finished plus the running ones' fractions
    double carried_fraction = 0.0;    // of `fraction`, what earlier sessions did (resumed checkpoints)
    double elapsed_s = 0.0;
    double eta_s = 0.0;               // at this session's rate, resumed compressions' earlier work left out
                                      // (core/progress.hpp); 0 until there is a rate
};

struct run_options {
    std::filesystem::path out = "agglo-study-out";
    std::uint64_t shard = 0, shards = 1;      // this run does the indices i with i mod shards = shard
    std::vector<std::uint64_t> only;          // and of those only these (ascending); empty: all
    unsigned workers = 0;                     // threads; 0: std::thread::hardware_concurrency()
    double checkpoint_interval_s = 60.0;      // wall time between checkpoints of each running compression; 0: always
    double progress_interval_s = 2.0;         // between calls of on_progress
    std::function<void(const study_progress&)> on_progress;   // called by the calling thread
    std::function<void(const std::string&)> on_message;       // one line: resumed, failed, ...
    std::function<bool()> stop_requested;     // true: checkpoint the running compressions and return; called by the
                                              // worker threads, so it must be thread-safe
};

struct run_summary {
    std::size_t shard_total = 0, finished_before = 0, computed = 0, resumed = 0, failed = 0;
    bool interrupted = false;
    double elapsed_s = 0.0;
};

// Writes out/study.json, or checks that the one there is this study's: equal values, however the file is spaced. A
// file that is no manifest (truncated, edited, of another version) is reported as such and not as another study's,
// since the way out differs: a folder of another study wants another --out, a damaged manifest of this one a rewrite.
inline void claim_folder(const std::filesystem::path& out, const study_settings& settings) {
    const auto path = out / "study.json";
    const std::string manifest = settings_manifest(settings);
    if (!std::filesystem::exists(path)) {
        io::write_file_atomically(path, manifest);
        return;
    }
    const std::string text = io::read_file(path);
    if (text == manifest) return;
    const std::string damaged = "; if this folder holds the study of these options, delete the file and run again "
                                "to rewrite it, else use another --out folder";
    std::map<std::string, io::json_value> found;
    try {
        found = io::parse_flat_json(text, path.string());
    } catch (const error& e) {
        throw error(fmt::format("{} is corrupt: {}{}", path.string(), e.what(), damaged));
    }
    const auto expected = io::parse_flat_json(manifest);
    if (found.find("format") == found.end() || found.at("format") != expected.at("format"))
        throw error(fmt::format("{} is not an agglo-study manifest of this version (no \"format\": \"{}\"){}",
                                path.string(), std::get<std::string>(expected.at("format")), damaged));
    const auto shown = [](const io::json_value& v) {
        if (const double* d = std::get_if<double>(&v)) return fmt::format("{}", *d);
        if (const bool* b = std::get_if<bool>(&v)) return std::string(*b ? "true" : "false");
        if (const std::string* t = std::get_if<std::string>(&v)) return *t;
        return std::string("null");
    };
    std::vector<std::string> differences;
    for (const auto& [key, value] : expected) {
        const auto it = found.find(key);
        if (it == found.end())
            throw error(fmt::format("{} is corrupt: it has no '{}'{}", path.string(), key, damaged));
        if (it->second != value)
            differences.push_back(fmt::format("{} {} there, {} here", key, shown(it->second), shown(value)));
    }
    if (differences.empty()) return;
    throw study_mismatch(fmt::format("{} belongs to a study with other settings ({}): run it with the same options, "
                                     "or use another --out folder", path.string(), fmt::join(differences, "; ")));
}

[[nodiscard]] inline run_summary run_study(const study_settings& settings, const run_options& options) {
    using clock = std::chrono::steady_clock;
    settings.validate();
    const auto start = clock::now();
    claim_folder(options.out, settings);
    std::filesystem::create_directories(options.out / "agglomerates");

    run_summary summary;
    std::vector<std::uint64_t> pending;
    for (const std::uint64_t i : selected_indices(settings.count, options.shard, options.shards, options.only)) {
        ++summary.shard_total;
        if (std::filesystem::exists(agglomerate_path(options.out, i, "json"))) ++summary.finished_before;
        else pending.push_back(i);
    }
    const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
    const std::size_t threads = std::min<std::size_t>(options.workers ? options.workers : hardware, pending.size());

    std::atomic<std::size_t> next{0}, computed{0}, resumed{0}, failed{0};
    std::atomic<bool> stop{false};
    // Each worker's fraction of its current agglomerate, for the progress; a negative value: idle.
    std::unique_ptr<std::atomic<double>[]> running_fraction(new std::atomic<double>[std::max<std::size_t>(threads, 1)]);
    for (std::size_t t = 0; t < threads; ++t) running_fraction[t] = -1.0;
    // The fractions that resumed compressions had done in earlier sessions: not this session's work, so not in its
    // rate (remaining_seconds).
    std::atomic<double> carried{0.0};
    std::mutex mutex;
    std::condition_variable wake;
    std::exception_ptr first_error;
    std::size_t workers_left = threads;
    const auto message = [&](const std::string& text) {
        if (!options.on_message) return;
        const std::lock_guard lock(mutex);
        options.on_message(text);
    };
    const auto stopping = [&] {
        if (!stop && options.stop_requested && options.stop_requested()) stop = true;
        return stop.load();
    };

    const auto work = [&](std::size_t slot) {
        try {
            for (std::size_t k = next++; k < pending.size() && !stopping(); k = next++) {
                const study_sample sample = plan_sample(settings.master_seed, pending[k]);
                const auto checkpoint_path = agglomerate_path(options.out, sample.index, "checkpoint");
                agglomerate_hooks hooks;
                hooks.checkpoint_interval_s = options.checkpoint_interval_s;
                bool resuming = false;  // the first fraction reported is then mostly the earlier sessions'
                hooks.progress = [&, slot](double f) {
                    if (resuming) carried += f;
                    resuming = false;
                    running_fraction[slot] = f;
                };
                hooks.checkpoint = [&](const std::string& bytes) { io::write_file_atomically(checkpoint_path, bytes); };
                hooks.stop_requested = stopping;
                running_fraction[slot] = 0.0;
                std::optional<agglomerate_outcome> outcome;
                if (std::filesystem::exists(checkpoint_path)) {
                    hooks.resume_from = io::read_file(checkpoint_path);
                    resuming = true;
                    try {
                        message(fmt::format("agglomerate {}: resuming from its checkpoint", sample.index));
                        outcome = study_agglomerate(sample, settings, hooks);
                        ++resumed;
                    } catch (const study_mismatch& e) {
                        resuming = false;
                        message(fmt::format("agglomerate {}: {}; starting it afresh", sample.index, e.what()));
                        hooks.resume_from.clear();
                        outcome = study_agglomerate(sample, settings, hooks);
                    }
                } else {
                    outcome = study_agglomerate(sample, settings, hooks);
                }
                // Busy at nothing yet, not idle: the progress is reported as a worker finishes, and idle then it
                // would show one worker fewer running than there are.
                running_fraction[slot] = 0.0;
                if (!outcome) break;  // stopped; the checkpoint is on disk
                save_result(options.out, outcome->record, outcome->curve);
                std::filesystem::remove(checkpoint_path);
                if (outcome->record.failed()) {
                    ++failed;
                    message(fmt::format("agglomerate {} failed: {}", sample.index, outcome->record.error));
                }
                ++computed;
                wake.notify_all();
            }
        } catch (...) {
            const std::lock_guard lock(mutex);
            if (!first_error) first_error = std::current_exception();
            stop = true;
        }
        running_fraction[slot] = -1.0;
        const std::lock_guard lock(mutex);
        --workers_left;
        wake.notify_all();
    };

    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(work, t);

    const auto report = [&] {
        if (!options.on_progress) return;
        study_progress p;
        p.shard_total = summary.shard_total;
        p.finished_before = summary.finished_before;
        p.finished = summary.finished_before + computed;
        p.failed = failed;
        double partial = 0.0;
        for (std::size_t t = 0; t < threads; ++t)
            if (const double f = running_fraction[t]; f >= 0.0) {
                ++p.running;
                partial += f;
            }
        p.fraction = pending.empty() ? 1.0 : std::min(1.0, (static_cast<double>(computed) + partial) /
                                                               static_cast<double>(pending.size()));
        p.elapsed_s = std::chrono::duration<double>(clock::now() - start).count();
        p.carried_fraction = pending.empty() ? 0.0 : carried / static_cast<double>(pending.size());
        p.eta_s = remaining_seconds(p.carried_fraction, p.fraction, p.elapsed_s).value_or(0.0);
        options.on_progress(p);
    };
    {
        std::unique_lock lock(mutex);
        while (workers_left > 0) {
            wake.wait_for(lock, std::chrono::duration<double>(options.progress_interval_s));
            if (workers_left == 0) break;
            report();  // under the lock, so that it never interleaves with on_message
        }
    }
    for (auto& t : pool) t.join();
    if (first_error) std::rethrow_exception(first_error);
    report();

    summary.computed = computed;
    summary.resumed = resumed;
    summary.failed = failed;
    summary.interrupted = summary.finished_before + summary.computed < summary.shard_total;
    summary.elapsed_s = std::chrono::duration<double>(clock::now() - start).count();
    return summary;
}

}  // namespace agglo::study

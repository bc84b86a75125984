// One agglomerate of a study, end to end: its microstructure by the stochastic model (paper section 2.1) with the
// seed and mixing ratio of its plan, its uniaxial compression with breakage detection (sections 2.2 and 2.3), and
// its record (study_record.hpp). The compression can be checkpointed on the way and resumed from such a checkpoint
// bit for bit (uniaxial_compression::checkpoint); the microstructure is not stored but generated again, which is
// deterministic and takes milliseconds. A failure of one agglomerate (e.g. a numerical instability) becomes a
// failed record instead of ending the study.
// Cost: generation O(N log N); compression O(N + bonds) per step, which dominates.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/experiments/uniaxial_compression.hpp"
#include "agglo/io/binary_archive.hpp"
#include "agglo/io/checksum.hpp"
#include "agglo/microstructure/stochastic_agglomerate.hpp"
#include "agglo/app/model_io/result_fields.hpp"
#include "agglo/app/study/study_plan.hpp"
#include "agglo/app/study/study_record.hpp"
#include "agglo/app/study/study_settings.hpp"

namespace agglo::study {

struct agglomerate_hooks {
    std::function<void(double)> progress;                 // fraction of the compression done, after every sample
    std::function<void(const std::string&)> checkpoint;   // keep these bytes: resume_from takes them back
    double checkpoint_interval_s = 60.0;                  // wall time between checkpoints; 0: after every sample
    std::function<bool()> stop_requested;                 // true: checkpoint now and return without a result
    std::string resume_from;                              // a checkpoint of this agglomerate, or empty
};

struct agglomerate_outcome {
    study_record record;
    study_curve curve;
};

namespace detail {

inline constexpr std::uint64_t checkpoint_magic = 0x61676c6f73747564ULL;  // "aglostud"

struct stop_signal {};

inline void record_microstructure(study_record& r, const stochastic_agglomerate& agg) {
    io::visit_microstructure_fields(agg, [&](std::string_view name, auto value) { r.set(name, static_cast<double>(value)); });
}

template <class Run>
void record_breakage(study_record& r, const Run& run) {
    io::visit_breakage_fields(run, [&](std::string_view name, auto value) { r.set(name, static_cast<double>(value)); });
}

template <class Law>
std::optional<agglomerate_outcome> compress_agglomerate(const study_sample& sample, const study_settings& settings,
                                                        const agglomerate_hooks& hooks) {
    using clock = std::chrono::steady_clock;
    agglomerate_outcome out;
    out.record.index = out.curve.index = sample.index;
    out.record.seed = sample.seed;
    out.record.mixing_ratio = out.curve.mixing_ratio = sample.mixing_ratio;
    const std::string manifest = settings_manifest(settings);

    agglomerate_params p = settings.microstructure;
    p.mixing_ratio = sample.mixing_ratio;
    const stochastic_agglomerate agg = generate_agglomerate(p, sample.seed);
    record_microstructure(out.record, agg);
    // Wall times of earlier sessions of this agglomerate come back with its checkpoint.
    double generation_s = agg.runtime_s, earlier_compression_s = 0.0;

    uniaxial_compression<Law> run(agg.spheres, agg.bonds, settings.compression);
    if (!hooks.resume_from.empty()) {
        std::uint64_t magic = 0, index = 0;
        std::vector<char> written_manifest, state;
        try {
            io::binary_reader a(io::unseal(hooks.resume_from, "it"));
            a(magic, index, written_manifest, generation_s, earlier_compression_s, state);
        } catch (const error& e) {
            throw study_mismatch(fmt::format("the checkpoint of agglomerate {} cannot be read: {}", sample.index, e.what()));
        }
        if (magic != checkpoint_magic || index != sample.index ||
            std::string_view(written_manifest.data(), written_manifest.size()) != manifest)
            throw study_mismatch(fmt::format("the checkpoint of agglomerate {} belongs to another study", sample.index));
        try {
            run.restore(std::string_view(state.data(), state.size()));
        } catch (const error& e) {
            throw study_mismatch(fmt::format("the checkpoint of agglomerate {} cannot be read: {}", sample.index, e.what()));
        }
    }
    const auto compression_start = clock::now();
    const auto compression_s = [&] {
        return earlier_compression_s + std::chrono::duration<double>(clock::now() - compression_start).count();
    };
    const auto save_checkpoint = [&] {
        if (!hooks.checkpoint) return;
        io::binary_writer a;
        const std::string state = run.checkpoint();
        a(checkpoint_magic, sample.index, std::vector<char>(manifest.begin(), manifest.end()), generation_s,
          compression_s(), std::vector<char>(state.begin(), state.end()));
        hooks.checkpoint(io::seal(a.bytes()));
    };

    auto last_checkpoint = clock::now();
    try {
        run.run([&](const uniaxial_compression<Law>& r) {
            if (hooks.progress) hooks.progress(r.progress_fraction());
            if (hooks.stop_requested && hooks.stop_requested()) {
                save_checkpoint();
                throw stop_signal{};
            }
            if (hooks.checkpoint &&
                std::chrono::duration<double>(clock::now() - last_checkpoint).count() >= hooks.checkpoint_interval_s) {
                save_checkpoint();
                last_checkpoint = clock::now();
            }
        });
    } catch (const stop_signal&) {
        return std::nullopt;
    }
    record_breakage(out.record, run);
    for (const auto& s : run.samples()) {
        out.curve.displacement_m.push_back(s.displacement);
        out.curve.force_N.push_back(s.force);
    }
    out.record.set("generation_runtime_s", generation_s)
        .set("compression_runtime_s", compression_s())
        .set("runtime_s", generation_s + compression_s());
    return out;
}

}  // namespace detail

// The agglomerate of `sample` under `settings`; nullopt when hooks.stop_requested() asked it to stop (its checkpoint
// has then been handed to hooks.checkpoint). Errors of the physics (agglo::error) give a failed record; a checkpoint
// of another study throws.
[[nodiscard]] inline std::optional<agglomerate_outcome> study_agglomerate(const study_sample& sample,
                                                                          const study_settings& settings,
                                                                          const agglomerate_hooks& hooks = {}) {
    try {
        return with_rolling_law(settings.rolling, [&]<class Law>(std::type_identity<Law>) {
            return detail::compress_agglomerate<Law>(sample, settings, hooks);
        });
    } catch (const invalid_parameter&) {
        throw;
    } catch (const study_mismatch&) {
        throw;
    } catch (const std::exception& e) {
        agglomerate_outcome failed;
        failed.record.index = failed.curve.index = sample.index;
        failed.record.seed = sample.seed;
        failed.record.mixing_ratio = failed.curve.mixing_ratio = sample.mixing_ratio;
        failed.record.error = e.what();
        return failed;
    }
}

}  // namespace agglo::study

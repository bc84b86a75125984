// The plan of a statistical study (paper section 2.1.4: 300 agglomerates with mixing ratio A ~ U(0, 1)): which
// seed and mixing ratio agglomerate i gets, which agglomerates shard k of m runs, and which of those a list of
// chosen indices keeps (agglo-study --indices: a few agglomerates at costlier settings, paired with a cheaper study).
//
// Every agglomerate draws from streams of its own, derived from the master seed and its index alone: the
// microstructure engine is seeded by derive_seed(master, i), and a_i is the first uniform of a second engine derived
// from that seed. No agglomerate reads a shared sequential stream, so neither the number of worker threads nor the
// split into shards (one per batch-array task) or dealt to MPI ranks can change any agglomerate.
// Shards deal indices round robin (i = k, k + m, k + 2m, ...): a_i is independent of i, so each shard gets a fair
// share of the slow small-particle agglomerates. Cost: O(1) per agglomerate; an index list, O(length log length).
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/core/random.hpp"

namespace agglo::study {

struct study_sample {
    std::uint64_t index = 0;      // position in the study, 0 .. count - 1
    std::uint64_t seed = 0;       // seed of the microstructure engine (generate_agglomerate)
    double mixing_ratio = 0.0;    // a, [0, 1)
};

// Tag of the mixing-ratio stream, so that it never coincides with the microstructure engine of the same seed.
inline constexpr std::uint64_t mixing_ratio_stream = 0x6d6978696e672d61ULL;

[[nodiscard]] inline study_sample plan_sample(std::uint64_t master_seed, std::uint64_t index) {
    study_sample s;
    s.index = index;
    s.seed = derive_seed(master_seed, index);
    rng mixing(derive_seed(s.seed, mixing_ratio_stream));
    s.mixing_ratio = mixing.uniform();
    return s;
}

// Shard `shard` of `shards`: the indices i < count with i mod shards = shard, ascending.
[[nodiscard]] inline std::vector<std::uint64_t> shard_indices(std::uint64_t count, std::uint64_t shard,
                                                             std::uint64_t shards) {
    if (shards < 1) throw invalid_parameter("shards", static_cast<double>(shards), "[1, inf)");
    if (shard >= shards)
        throw invalid_parameter("shard", static_cast<double>(shard), "[0, shards) with shards = " + std::to_string(shards));
    std::vector<std::uint64_t> out;
    for (std::uint64_t i = shard; i < count; i += shards) out.push_back(i);
    return out;
}

// Whether index i belongs to shard `shard` of `shards` and to `only` (ascending; empty: every index).
[[nodiscard]] inline bool is_selected(std::uint64_t i, std::uint64_t shard, std::uint64_t shards,
                                      const std::vector<std::uint64_t>& only) {
    return i % shards == shard && (only.empty() || std::ranges::binary_search(only, i));
}

// The indices of shard `shard` of `shards` that are in `only` too (ascending); an empty `only` keeps them all.
[[nodiscard]] inline std::vector<std::uint64_t> selected_indices(std::uint64_t count, std::uint64_t shard,
                                                                std::uint64_t shards,
                                                                const std::vector<std::uint64_t>& only) {
    std::vector<std::uint64_t> out = shard_indices(count, shard, shards);
    std::erase_if(out, [&](std::uint64_t i) { return !is_selected(i, shard, shards, only); });
    return out;
}

// "3,10-12,40" -> {3, 10, 11, 12, 40}: ascending, each once; every index in [0, count).
[[nodiscard]] inline std::vector<std::uint64_t> parse_index_list(std::string_view text, std::uint64_t count) {
    const auto refuse = [&](std::string_view why) {
        return invalid_parameter("indices", "\"" + std::string(text) + "\": " + std::string(why) +
                                                " (a comma-separated list of indices and ranges LO-HI, e.g. 3,10-12)");
    };
    const auto number = [&](std::string_view digits) {
        std::uint64_t value = 0;
        const auto [end, problem] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (digits.empty() || problem != std::errc() || end != digits.data() + digits.size())
            throw refuse("\"" + std::string(digits) + "\" is not an index");
        if (value >= count)
            throw refuse("index " + std::to_string(value) + " is not in [0, " + std::to_string(count) +
                         "), the study's count");
        return value;
    };
    std::vector<std::uint64_t> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = std::min(text.find(',', start), text.size());
        const std::string_view item = text.substr(start, comma - start);
        const std::size_t dash = item.find('-');
        const std::uint64_t lo = number(item.substr(0, dash));
        const std::uint64_t hi = dash == std::string_view::npos ? lo : number(item.substr(dash + 1));
        if (hi < lo) throw refuse("the range " + std::string(item) + " is empty");
        for (std::uint64_t i = lo; i <= hi; ++i) out.push_back(i);
        start = comma + 1;
    }
    std::ranges::sort(out);
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

}  // namespace agglo::study

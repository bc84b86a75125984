// The plan of a statistical study (paper section 2.1.4: 300 agglomerates with mixing ratio A ~ U(0, 1)): which
// seed and mixing ratio agglomerate i gets, and which agglomerates shard k of m runs.
//
// Every agglomerate draws from streams of its own, derived from the master seed and its index alone: the
// microstructure engine is seeded by derive_seed(master, i), and a_i is the first uniform of a second engine derived
// from that seed. No agglomerate reads a shared sequential stream, so neither the number of worker threads nor the
// split into shards (one per batch-array task) or dealt to MPI ranks can change any agglomerate.
// Shards deal indices round robin (i = k, k + m, k + 2m, ...): a_i is independent of i, so each shard gets a fair
// share of the slow small-particle agglomerates. Cost: O(1) per agglomerate.
#pragma once

#include <cstdint>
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

}  // namespace agglo::study

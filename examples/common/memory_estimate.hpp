// What a request will need, checked before anything is allocated: a request this machine cannot hold is refused
// with the figures, where it would otherwise grow memory until the system ends the program.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include <agglo/core/error.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>

namespace agglo::cli {

// Peak resident memory per particle, rounded up from measurements of the release build (docs/checked-inputs.md):
// agglo-generate 0.90 kB at 279 244 particles, agglo-compress of that agglomerate 1.6 kB.
inline constexpr double generation_bytes_per_particle = 1024.0;
inline constexpr double compression_bytes_per_particle = 2048.0;
// Wall time of agglo-generate per particle, rounded up from the same measurement (279 244 particles in 18.9 s).
inline constexpr double generation_seconds_per_particle = 7e-5;
// A study holds a plan entry and, for its report, a record of some 50 numbers per agglomerate.
inline constexpr double study_bytes_per_agglomerate = 1024.0;

// MemAvailable of /proc/meminfo: what the kernel can give without swapping. Empty where it cannot be read.
[[nodiscard]] inline std::optional<double> available_memory_bytes() {
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    double kilobytes = 0.0;
    std::string unit;
    while (meminfo >> key >> kilobytes >> unit)
        if (key == "MemAvailable:") return kilobytes * 1024.0;
    return std::nullopt;
}

// Refuses `what` when it needs more than this machine has available; `remedy` says what to change.
inline void require_memory(double bytes, std::string_view what, std::string_view remedy) {
    const auto available = available_memory_bytes();
    if (!available || bytes <= *available) return;
    throw error(fmt::format("{} needs about {:.3g} GB of memory, and this machine has {:.3g} GB available: {}", what,
                            bytes / 1e9, *available / 1e9, remedy));
}

// A CSV file is read whole, then parsed into numbers and columns: about three times its size at the peak.
inline void require_file_memory(const std::filesystem::path& path) {
    std::error_code failed;
    const auto size = std::filesystem::file_size(path, failed);
    if (failed) return;  // the reader names what is wrong with it
    require_memory(3.0 * static_cast<double>(size), fmt::format("reading {} ({:.3g} MB)", path.string(), static_cast<double>(size) / 1e6),
                   "read it on a machine with more memory");
}

// Refuses an agglomerate of `params` (validated) whose particles, at `bytes_per_particle` each and `copies` at once,
// need more memory than this machine has.
inline void require_agglomerate_memory(const agglomerate_params& params, double bytes_per_particle,
                                       unsigned copies = 1) {
    const double particles = params.expected_particle_count();
    require_memory(particles * bytes_per_particle * copies,
                   fmt::format("--agglomerate-radius {:g} (about {:.3g} particles{})", params.agglomerate_radius,
                               particles, copies > 1 ? fmt::format(", {} agglomerates at once", copies) : ""),
                   "choose a smaller --agglomerate-radius or larger particle radii");
}

}  // namespace agglo::cli

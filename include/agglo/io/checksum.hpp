// Sealed byte strings for checkpoints: seal() appends the 64-bit FNV-1a hash of the bytes (Fowler, Noll & Vo), and
// unseal() checks it and returns the bytes without it. A checkpoint is read back into raw values (indices, flags,
// counts) that no reader can check one by one, so a damaged file must be caught as a whole before any is used.
// FNV-1a maps each byte through a bijection of its 64-bit state, so a change confined to one byte is detected with
// certainty and other damage (truncation, several bytes) is missed with probability about 2^-64. It is no defence
// against a crafted file. Cost: one multiply per byte.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "agglo/core/error.hpp"

namespace agglo::io {

[[nodiscard]] constexpr std::uint64_t fnv1a_64(std::string_view bytes) noexcept {
    std::uint64_t hash = 0xcbf29ce484222325ULL;
    for (const char c : bytes) {
        hash ^= static_cast<unsigned char>(c);
        hash *= 0x100000001b3ULL;
    }
    return hash;
}

[[nodiscard]] inline std::string seal(std::string bytes) {
    const std::uint64_t hash = fnv1a_64(bytes);
    bytes.append(reinterpret_cast<const char*>(&hash), sizeof hash);
    return bytes;
}

// The bytes that seal() was given; `what` names them in the error ("checkpoint.bin").
[[nodiscard]] inline std::string_view unseal(std::string_view sealed, std::string_view what) {
    std::uint64_t stored = 0;
    if (sealed.size() < sizeof stored)
        throw error(std::string(what) + " is damaged: shorter than its checksum");
    const std::string_view bytes = sealed.substr(0, sealed.size() - sizeof stored);
    std::memcpy(&stored, sealed.data() + bytes.size(), sizeof stored);
    if (stored != fnv1a_64(bytes))
        throw error(std::string(what) + " is damaged (truncated or changed since it was written) or was written by "
                                        "another version of agglo: its checksum does not match");
    return bytes;
}

}  // namespace agglo::io

// agglo version: the one place it is written. CMake parses these three lines.
#pragma once

#define AGGLO_VERSION_MAJOR 0
#define AGGLO_VERSION_MINOR 1
#define AGGLO_VERSION_PATCH 0

namespace agglo {
inline constexpr int version_major = AGGLO_VERSION_MAJOR;
inline constexpr int version_minor = AGGLO_VERSION_MINOR;
inline constexpr int version_patch = AGGLO_VERSION_PATCH;
}  // namespace agglo

// The empty sub-law: fills a slot of contact_law that a scene does not use (no damping, no friction, no rolling
// resistance). The composer recognises it at compile time and emits no code and stores no bytes for it
// ([[no_unique_address]]); a slot's per-contact history is agglo::no_history, which the pair lists do not store.
// Cost: nothing.
#pragma once

#include <type_traits>

#include "agglo/core/no_history.hpp"

namespace agglo {

struct none {
    static constexpr bool needs_rotation = false;
    using history_type = no_history;
    static constexpr double range_extension = 0.0;  // m
};

template <class T>
inline constexpr bool is_none_v = std::is_same_v<std::remove_cvref_t<T>, none>;

}  // namespace agglo

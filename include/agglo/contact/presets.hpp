// Ready-made contact laws (one file for all presets, rather than one header per combination):
//
//   musen_hertz_mindlin     Hertz + restitution damping + Mindlin + constant rolling torque: what MUSEN ran for the
//                           paper (section 2.2; physics.md section 3). Needs a RotationalState.
//   hertz_mindlin           the same without rolling resistance (LIGGGHTS/LAMMPS "hertz + mindlin + tsuji")
//   hertz_mindlin_rolling_c Hertz + damping + Mindlin + the elastic-plastic spring-dashpot rolling (Ai et al. 2011,
//                           model C), for quasi-static loading
//   hertz_damped            Hertz + restitution damping, frictionless
//   hertz_elastic           Hertz alone: conservative, for verification
// Parameters of a preset's sub-laws are members: e.g. law.damping.prevent_attraction = true.
// The paper's law with a choice of rolling resistance is also a run-time value, rolling_model, whose names are the
// ones the programs take (--rolling constant | spring-dashpot | none); with_rolling_law turns it into the preset.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <type_traits>

#include "agglo/contact/contact_law.hpp"
#include "agglo/contact/damping/restitution.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/contact/normal/hertz.hpp"
#include "agglo/contact/rolling/constant_torque.hpp"
#include "agglo/contact/rolling/spring_dashpot.hpp"
#include "agglo/contact/tangential/mindlin.hpp"

namespace agglo {

using musen_hertz_mindlin = contact_law<hertz_normal, restitution_damping, mindlin_tangential, constant_torque_rolling>;
using hertz_mindlin = contact_law<hertz_normal, restitution_damping, mindlin_tangential>;
using hertz_mindlin_rolling_c =
    contact_law<hertz_normal, restitution_damping, mindlin_tangential, spring_dashpot_rolling>;
using hertz_damped = contact_law<hertz_normal, restitution_damping>;
using hertz_elastic = contact_law<hertz_normal>;

enum class rolling_model { constant, spring_dashpot, none };

inline constexpr std::array<std::string_view, 3> rolling_model_names{"constant", "spring-dashpot", "none"};

[[nodiscard]] constexpr std::string_view rolling_model_name(rolling_model m) noexcept {
    return rolling_model_names[static_cast<std::size_t>(m)];
}

[[nodiscard]] constexpr std::optional<rolling_model> parse_rolling_model(std::string_view name) noexcept {
    for (std::size_t k = 0; k < rolling_model_names.size(); ++k)
        if (rolling_model_names[k] == name) return static_cast<rolling_model>(k);
    return std::nullopt;
}

// The preset of `m`: calls f(std::type_identity<Law>{}) with musen_hertz_mindlin, hertz_mindlin_rolling_c or
// hertz_mindlin, and returns what it returns.
template <class F>
decltype(auto) with_rolling_law(rolling_model m, F&& f) {
    switch (m) {
        case rolling_model::spring_dashpot: return f(std::type_identity<hertz_mindlin_rolling_c>{});
        case rolling_model::none: return f(std::type_identity<hertz_mindlin>{});
        case rolling_model::constant: break;
    }
    return f(std::type_identity<musen_hertz_mindlin>{});
}

}  // namespace agglo

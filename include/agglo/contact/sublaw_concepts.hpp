// The contract of each slot of contact_law (contact/contact_law.hpp, "Writing a sub-law") as concepts, so that the
// composer can refuse a malformed sub-law with a message that names the slot and the missing member rather than
// with the template errors of its first use. agglo::none fills every slot but Normal. Cost: compile time only.
#pragma once

#include <concepts>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/core/materials.hpp"

namespace agglo {

// The three static traits every sub-law declares.
template <class T>
concept sublaw_traits = requires {
    { T::needs_rotation } -> std::convertible_to<bool>;
    typename T::history_type;
    { T::range_extension } -> std::convertible_to<double>;
};

template <class T>
concept normal_sublaw = requires(const T& law, const contact_kinematics& k, const pair_properties& p) {
    { law.evaluate(k, p) } -> std::same_as<normal_response>;
};

template <class T>
concept damping_sublaw = requires(const T& law, const contact_kinematics& k, const pair_properties& p,
                                  double stiffness) {
    { law.evaluate(k, p, stiffness) } -> std::convertible_to<double>;
};

template <class T>
concept tangential_sublaw = requires(const T& law, const contact_kinematics& k, const pair_properties& p,
                                     const normal_response& n, const tangential_input& in,
                                     typename T::history_type& h, double dt) {
    { law.stiffness(k, p, n) } -> std::convertible_to<double>;
    { law.evaluate(k, p, in, h, dt) } -> std::same_as<tangential_response>;
};

template <class T>
concept rolling_sublaw = requires(const T& law, const contact_kinematics& k, const pair_properties& p,
                                  const normal_response& n, typename T::history_type& h, double dt) {
    { law.evaluate(k, p, n, h, dt) } -> std::same_as<rolling_response>;
};

}  // namespace agglo

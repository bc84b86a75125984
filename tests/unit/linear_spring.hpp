// A user's normal sub-law that the tests share: a linear spring of its own stiffness k_n, reading no material
// property (and saying so). The stiffness rule must step it by k_n, not by Hertz; the drivers run it without a
// material table.
#pragma once

#include <agglo/contact/contact_law.hpp>
#include <agglo/contact/kinematics.hpp>
#include <agglo/core/no_history.hpp>

namespace agglo_test {

struct linear_spring_normal {
    static constexpr bool needs_rotation = false;
    using history_type = agglo::no_history;
    static constexpr double range_extension = 0.0;
    static constexpr bool reads_pair_properties = false;
    double stiffness = 2e4;  // N/m

    [[nodiscard]] agglo::normal_response evaluate(const agglo::contact_kinematics& k,
                                                  const agglo::pair_properties&) const noexcept {
        agglo::normal_response r;
        r.stiffness = stiffness;
        r.force = stiffness * k.overlap;
        r.energy = 0.5 * r.force * k.overlap;
        return r;
    }
};
using linear_spring_law = agglo::contact_law<linear_spring_normal>;

}  // namespace agglo_test

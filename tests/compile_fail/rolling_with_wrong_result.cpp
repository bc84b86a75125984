// expect: the Rolling sub-law must have rolling_response evaluate
// A rolling sub-law that returns a bare torque: the composer needs both torques, the energy and the loss.
#include <agglo/contact/contact_law.hpp>
#include <agglo/contact/normal/hertz.hpp>

struct torque_only_rolling {
    static constexpr bool needs_rotation = true;
    using history_type = agglo::no_history;
    static constexpr double range_extension = 0.0;
    [[nodiscard]] agglo::vec3 evaluate(const agglo::contact_kinematics&, const agglo::pair_properties&,
                                       const agglo::normal_response&, history_type&, double) const {
        return agglo::vec3::Zero();
    }
};

int main() {
    const agglo::contact_law<agglo::hertz_normal, agglo::none, agglo::none, torque_only_rolling> law;
    (void)law;
}

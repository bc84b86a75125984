// expect: the Tangential sub-law must have double stiffness
// A tangential sub-law without stiffness(): the composer needs it for the dashpot and the time-step rule.
#include <agglo/contact/contact_law.hpp>
#include <agglo/contact/damping/restitution.hpp>
#include <agglo/contact/normal/hertz.hpp>

struct tangential_without_stiffness {
    static constexpr bool needs_rotation = false;
    struct history_type {
        agglo::vec3 displacement = agglo::vec3::Zero();
    };
    static constexpr double range_extension = 0.0;
    [[nodiscard]] agglo::tangential_response evaluate(const agglo::contact_kinematics&, const agglo::pair_properties&,
                                                      const agglo::tangential_input&, history_type&, double) const {
        return {};
    }
};

int main() {
    const agglo::contact_law<agglo::hertz_normal, agglo::restitution_damping, tangential_without_stiffness> law;
    (void)law;
}

// expect: the Damping sub-law must have double evaluate
// A dashpot that returns its force rather than its coefficient for a spring of given stiffness.
#include <agglo/contact/contact_law.hpp>
#include <agglo/contact/normal/hertz.hpp>

struct force_returning_damping {
    static constexpr bool needs_rotation = false;
    using history_type = agglo::no_history;
    static constexpr double range_extension = 0.0;
    [[nodiscard]] agglo::vec3 evaluate(const agglo::contact_kinematics&, const agglo::pair_properties&) const {
        return agglo::vec3::Zero();
    }
};

int main() {
    const agglo::contact_law<agglo::hertz_normal, force_returning_damping> law;
    (void)law;
}

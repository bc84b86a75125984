// expect: every sub-law must declare the static traits needs_rotation
// A sub-law that does not say whether it needs rotation, what history it keeps and how far it reaches cannot be
// composed; the composer names the three traits.
#include <agglo/contact/contact_law.hpp>

struct normal_without_traits {
    [[nodiscard]] agglo::normal_response evaluate(const agglo::contact_kinematics&, const agglo::pair_properties&) const {
        return {};
    }
};

int main() {
    const agglo::contact_law<normal_without_traits> law;
    (void)law;
}

// expect: the Normal sub-law must have normal_response evaluate
// A normal sub-law whose evaluate() takes the overlap alone, not the kinematics and the pair's properties.
#include <agglo/contact/contact_law.hpp>

struct overlap_only_normal {
    static constexpr bool needs_rotation = false;
    using history_type = agglo::no_history;
    static constexpr double range_extension = 0.0;
    [[nodiscard]] agglo::normal_response evaluate(double overlap) const { return {1e5 * overlap, 1e5, 0.0, 0.0}; }
};

int main() {
    const agglo::contact_law<overlap_only_normal> law;
    (void)law;
}

// expect: the pair list's history type must be the law's
// A pair list declared with another law's history would silently lose the tangential springs.
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/contact_forces.hpp>

int main() {
    agglo::particle_state<true> state;
    agglo::material_table materials(agglo::material{6e10, 0.21, 2500}, agglo::interaction{0.2, 0.05, 0.5});
    agglo::pair_list<> pairs(1e-4);
    (void)agglo::accumulate_contact_forces(state, agglo::musen_hertz_mindlin{}, pairs, materials, {1e-8});
}

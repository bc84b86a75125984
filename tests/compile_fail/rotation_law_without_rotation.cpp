// expect: this contact law needs rotation
// A law with a rolling slot on a state that stores no spins must not compile, and must say why.
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/contact_forces.hpp>

int main() {
    agglo::particle_state<false> state;
    agglo::material_table materials(agglo::material{6e10, 0.21, 2500}, agglo::interaction{0.2, 0.05, 0.5});
    agglo::pair_list<agglo::history_of<agglo::musen_hertz_mindlin>> pairs(1e-4);
    (void)agglo::accumulate_contact_forces(state, agglo::musen_hertz_mindlin{}, pairs, materials, {1e-8});
}

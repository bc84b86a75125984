// expect: the contact law must answer law.stiffness
// The stiffness-based step asks each law for its springs; a law that has none to give must be refused by name.
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/integrate/stiffness_timestep.hpp>

struct law_without_stiffness {};

int main() {
    const agglo::particle_state<true> state;
    const agglo::pair_list<> pairs(1e-5);
    const agglo::wall_contact_list<> walls(1e-5);
    (void)agglo::stiffness_time_step(state, law_without_stiffness{}, agglo::bond_state{}, agglo::solid_bond{}, pairs, {},
                                     walls, agglo::material_table{});
}

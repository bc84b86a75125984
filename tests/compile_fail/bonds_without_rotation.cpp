// expect: RotationalState
// Solid bonds carry moments, so a state without spins and torques must be refused with a message.
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>

int main() {
    agglo::particle_state<false> state;
    agglo::bond_state bonds;
    (void)agglo::accumulate_bond_forces(state, bonds, agglo::solid_bond{}, 0.0, 1e-8);
}

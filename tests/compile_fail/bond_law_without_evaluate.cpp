// expect: the bond law must answer double evaluate
// The bond driver hands each chunk of bonds to the law; a law that cannot evaluate a chunk must be refused by name.
#include <agglo/bonds/bond_state.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>

struct bond_law_without_evaluate {
    [[nodiscard]] double elastic_energy(double, double, double, double, double, double) const { return 0.0; }
};

int main() {
    agglo::particle_state<true> state;
    agglo::bond_state bonds;
    (void)agglo::accumulate_bond_forces(state, bonds, bond_law_without_evaluate{}, 0.0, 1e-7);
}

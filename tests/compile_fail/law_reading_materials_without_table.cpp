// expect: this contact law reads the pairs' material properties
// Hertz reads E* and R*: driving it without a material table must be refused by name, not run on placeholders.
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/contact_forces.hpp>

int main() {
    agglo::particle_state<false> state;
    agglo::pair_list<> pairs(1e-5);
    (void)agglo::accumulate_contact_forces(state, agglo::hertz_elastic{}, pairs, agglo::contact_options{1e-7});
}

// The energy account of a DEM scene of particles, contacts, solid bonds and walls, for any loop that steps one:
//   wall work + the initial kinetic energy + the opening balance + the energy of contacts switched on at an overlap
//     = kinetic + elastic (contacts, bonds) + dissipated (contact damping, friction, rolling; bond damping)
//       + the elastic energy broken bonds released.
// The opening balance is the contact energy stored after the first step (overlaps the packing left). The contact
// terms come from the contact drivers (forces/contact_forces.hpp), their losses from the mid-step work of the
// dissipative forces (forces/midpoint_work.hpp); the bond terms from the bond_state and its law. residual() is the
// side left minus the side right: zero to rounding in an exact scheme. Cost: O(1) per step, O(N + bonds) per residual.
#pragma once

#include <cstdint>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"

namespace agglo {

class energy_account {
public:
    // After each step: the sum of that step's contact energies, and the steps taken with it.
    void add_step(const contact_energy& step, std::uint64_t steps_taken) noexcept {
        contacts_.add_step(step);
        if (steps_taken == 1) opening_ = contacts_.stored();
    }
    // The kinetic energy (J) the particles had at the start (0 for a scene at rest).
    void set_initial_kinetic(double energy) noexcept { initial_kinetic_ = energy; }
    // The elastic energy (J) of a contact switched on at an existing overlap, which no wall put in.
    void add_activation(double energy) noexcept { activation_ += energy; }

    [[nodiscard]] const contact_energy_totals& contacts() const noexcept { return contacts_; }
    [[nodiscard]] double opening_balance() const noexcept { return opening_; }
    [[nodiscard]] double activation() const noexcept { return activation_; }
    [[nodiscard]] double initial_kinetic() const noexcept { return initial_kinetic_; }
    // What entered the scene: the opening balance, the wall work (J), the activated contacts and the initial motion.
    [[nodiscard]] double entered(double wall_work) const noexcept {
        return opening_ + wall_work + activation_ + initial_kinetic_;
    }

    // Kinetic energy `kinetic` (J) and the bonds at `positions`, the positions they were last evaluated at.
    template <class Positions, class BondLaw>
    [[nodiscard]] double residual(double kinetic, const Positions& positions, const bond_state& bonds,
                                  const BondLaw& bond_law, double wall_work) const {
        return kinetic + contacts_.stored() + bond_elastic_energy(positions, bonds, bond_law) + contacts_.dissipated() +
               bonds.dissipated_energy() + bonds.released_energy() - wall_work - opening_ - activation_ -
               initial_kinetic_;
    }

    template <class Archive>
    void serialize(Archive& a) {
        a(contacts_, opening_, activation_, initial_kinetic_);
    }

private:
    contact_energy_totals contacts_;
    double opening_ = 0.0, activation_ = 0.0, initial_kinetic_ = 0.0;
};

}  // namespace agglo

// The energy account of a DEM scene of particles, contacts, solid bonds and walls, for any loop that steps one:
//   wall work + the initial kinetic energy + the opening balance + the energy of contacts switched on at an overlap
//     = kinetic + elastic (contacts, bonds) + dissipated (contact damping, friction, rolling; bond damping)
//       + the elastic energy broken bonds released.
// The opening balance is the contact energy stored after the first step (overlaps the packing left). The contact
// terms come from the contact drivers (forces/contact_forces.hpp), their losses from the mid-step work of the
// dissipative forces (forces/midpoint_work.hpp): as sums of the step (add_step), or particle by particle
// (book_step), each particle's running sums added over the particles in index order when read, so that the totals
// are the same whatever order, or thread, the particles were stepped in. The bond terms come from the bond_state and
// its law. residual() is the side left minus the side right: zero to rounding in an exact scheme.
// Cost: O(1) per step with add_step, O(particles in contact) with book_step; O(N + bonds) per residual or contacts().
#pragma once

#include <cstdint>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/forces/midpoint_work.hpp"

namespace agglo {

class energy_account {
public:
    // After each step: the sum of that step's contact energies, and the steps taken with it.
    void add_step(const contact_energy& step, std::uint64_t steps_taken) noexcept {
        contacts_.add_step(step);
        if (steps_taken == 1) opening_ = contacts().stored();
    }
    // Or, after each leapfrog step with its forces still in `state`: the step's contact terms, per particle, with
    // the mid-step velocities (book_contact_losses_midpoint, `kick` the step's kick).
    template <RotationalState S>
    void book_step(S& state, const dissipative_contact_terms& terms, double dt, double kick,
                   std::uint64_t steps_taken) {
        book_contact_losses_midpoint(state, terms, dt, kick, ledger_);
        if (steps_taken == 1) opening_ = contacts().stored();
    }
    // The kinetic energy (J) the particles had at the start (0 for a scene at rest).
    void set_initial_kinetic(double energy) noexcept { initial_kinetic_ = energy; }
    // The elastic energy (J) of a contact switched on at an existing overlap, which no wall put in.
    void add_activation(double energy) noexcept { activation_ += energy; }

    // What add_step booked and the particles' running sums, in index order.
    [[nodiscard]] contact_energy_totals contacts() const noexcept {
        contact_energy_totals t = contacts_;
        double rolling_work = 0.0, rolling_stored = 0.0;
        for (const contact_energy_ledger::entry& e : ledger_.particles) {
            t.normal_elastic += e.normal_elastic;
            t.tangential_elastic += e.tangential_elastic;
            rolling_stored += e.rolling_elastic;
            t.damping += e.damping;
            t.friction += e.slip;
            rolling_work += e.rolling_work;
        }
        // What the rolling torques took and the rolling springs do not hold now.
        t.rolling_elastic += rolling_stored;
        t.rolling += rolling_work - rolling_stored;
        return t;
    }
    [[nodiscard]] const contact_energy_ledger& ledger() const noexcept { return ledger_; }
    // For a scene whose particles are booked by several accounts (one per thread): their entries gathered here, and
    // the opening balance set from them after the first step.
    [[nodiscard]] contact_energy_ledger& ledger() noexcept { return ledger_; }
    void open() noexcept { opening_ = contacts().stored(); }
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
        const contact_energy_totals contacts_now = contacts();
        return kinetic + contacts_now.stored() + bond_elastic_energy(positions, bonds, bond_law) + contacts_now.dissipated() +
               bonds.dissipated_energy() + bonds.released_energy() - wall_work - opening_ - activation_ -
               initial_kinetic_;
    }

    template <class Archive>
    void serialize(Archive& a) {
        a(contacts_, ledger_, opening_, activation_, initial_kinetic_);
    }

private:
    contact_energy_totals contacts_;
    contact_energy_ledger ledger_;
    double opening_ = 0.0, activation_ = 0.0, initial_kinetic_ = 0.0;
};

}  // namespace agglo

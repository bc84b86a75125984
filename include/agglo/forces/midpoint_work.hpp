// The energy the contact dashpots, sliding friction and rolling resistance really took from the particles in one
// leapfrog step: the work of those forces taken with the mid-step velocities v(t) = v(t + dt/2) - (kick/2) F / m
// (and the spins likewise), after the kick.
//
// Why: a contact law books its losses with the velocities it sees, the half-step-old v(t - dt/2). Leapfrog changes
// the kinetic energy by exactly F . v(t) dt for every force, so when a velocity flips sign from one step to the next
// (MUSEN's constant rolling torque makes slowly turning particles' spins do so, and the tangential dashpots follow)
// the booked loss c |v(t - dt/2)|^2 dt is large while the energy really removed, c v(t - dt/2) . v(t) dt, is close
// to zero: in the paper's full compressions the booked dissipation exceeded the wall work by 39 to 112 %.
//
// How: the contact drivers add the dissipative parts of every contact's force and torques to per-particle sums
// (dissipative_contact_terms, handed to them through contact_options), split as
//     damping   normal dashpot, and the whole tangential force of sticking contacts (spring and dashpot)
//     slip      the tangential force of sliding contacts
//     rolling   rolling-resistance torques
// and contact_losses_midpoint() turns the sums into losses: loss = -(sum F . v(t) + M . w(t)) dt + (the same forces
// at wall contacts) . v_wall dt - (the change of the tangential springs' energy). A tangential spring's own force is
// not dissipative, which is why the spring energy change of the contacts in each group is taken off.
// Every term is kept per particle (a pair's springs and stored energies with its first particle, a wall contact's
// with its particle), and book_contact_losses_midpoint() adds each particle's losses to its own running sums in a
// contact_energy_ledger, read as totals over the particles in index order: so the account does not depend on the
// order in which pairs or particles were visited, nor on which thread stepped which particle.
// Cost: O(contacts) additions in the drivers; here a word per eight particles (core/detail/flag_scan.hpp) and
// O(particles in contact) arithmetic.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "agglo/contact/contact_law.hpp"
#include "agglo/contact/kinematics.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/detail/flag_scan.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

// A particle's scalar contact terms of one step: those of the pairs it is the first particle of, and of its wall
// contacts.
struct contact_energy_terms {
    double damping_spring_change = 0.0, slip_spring_change = 0.0;  // J, tangential springs of the group
    double damping_wall_power = 0.0, slip_wall_power = 0.0;        // W, F . v_wall at its wall contacts
    double normal_elastic = 0.0, tangential_elastic = 0.0, rolling_elastic = 0.0;  // J, stored now
};

struct dissipative_contact_terms {
    std::vector<vec3> damping_force, damping_torque;  // N, N m per particle
    std::vector<vec3> slip_force, slip_torque;
    std::vector<vec3> rolling_torque;
    std::vector<contact_energy_terms> energy;  // per particle
    // 1 for a particle whose sums above were added to in this step (add_pair, add_wall, or mark() before writing
    // them directly); the others hold zeros, and the per-particle passes (contact_losses_midpoint, the rolling cap,
    // reset) skip them: adding a zero changes no sum, so the result is that of the full pass, while early in a
    // compression, when few particles touch, a pass costs a byte per particle instead of five vectors.
    std::vector<unsigned char> acted;

    // Empties the sums for a new step, sized for `particles`.
    void reset(std::size_t particles) {
        if (acted.size() != particles) {
            for (auto* field : {&damping_force, &damping_torque, &slip_force, &slip_torque, &rolling_torque})
                field->assign(particles, vec3::Zero());
            energy.assign(particles, contact_energy_terms{});
            acted.assign(particles, 0);
        } else {
            detail::for_each_flagged(acted.data(), nullptr, particles, [&](std::size_t i) {
                damping_force[i].setZero();
                damping_torque[i].setZero();
                slip_force[i].setZero();
                slip_torque[i].setZero();
                rolling_torque[i].setZero();
                energy[i] = contact_energy_terms{};
                acted[i] = 0;
            });
        }
    }

    // Particle i's sums are about to be written directly.
    void mark(std::size_t i) noexcept { acted[i] = 1; }

    [[nodiscard]] std::size_t size() const noexcept { return damping_force.size(); }

    // A particle-particle contact: r.force acts on i, its opposite on j.
    void add_pair(std::size_t i, std::size_t j, const contact_result& r, const contact_kinematics& k) noexcept {
        acted[i] = acted[j] = 1;
        const vec3 moment = k.normal.cross(r.tangential_force);
        std::vector<vec3>& force = r.sliding ? slip_force : damping_force;
        std::vector<vec3>& torque = r.sliding ? slip_torque : damping_torque;
        force[i] += r.tangential_force;
        force[j] -= r.tangential_force;
        torque[i] -= k.lever_i * moment;
        torque[j] -= k.lever_j * moment;
        damping_force[i] += r.normal_damping_force;
        damping_force[j] -= r.normal_damping_force;
        add_energies(energy[i], r);
        rolling_torque[i] += r.rolling_torque_i;
        rolling_torque[j] += r.rolling_torque_j;
    }

    // A contact of particle i with a wall moving at wall_velocity.
    void add_wall(std::size_t i, const contact_result& r, const contact_kinematics& k,
                  const vec3& wall_velocity) noexcept {
        acted[i] = 1;
        const vec3 moment = k.normal.cross(r.tangential_force);
        contact_energy_terms& e = energy[i];
        if (r.sliding) {
            slip_force[i] += r.tangential_force;
            slip_torque[i] -= k.lever_i * moment;
            e.slip_wall_power += r.tangential_force.dot(wall_velocity);
        } else {
            damping_force[i] += r.tangential_force;
            damping_torque[i] -= k.lever_i * moment;
            e.damping_wall_power += r.tangential_force.dot(wall_velocity);
        }
        add_energies(e, r);
        damping_force[i] += r.normal_damping_force;
        e.damping_wall_power += r.normal_damping_force.dot(wall_velocity);
        rolling_torque[i] += r.rolling_torque_i;
    }

    // A separating contact's spring energy (J) of particle i, taken off the stored energy and booked as dissipated.
    void add_separation(std::size_t i, double tangential_energy) noexcept {
        acted[i] = 1;
        energy[i].damping_spring_change -= tangential_energy;
    }

private:
    static void add_energies(contact_energy_terms& e, const contact_result& r) noexcept {
        (r.sliding ? e.slip_spring_change : e.damping_spring_change) += r.tangential_energy_change;
        e.normal_elastic += r.normal_energy;
        e.tangential_elastic += r.tangential_energy;
        e.rolling_elastic += r.rolling_energy;
    }
};

// Per particle: its contact losses summed over the steps (damping, slip, and the rolling torques' work, whose
// rolling springs' stored energy the reader takes off), and its contacts' stored energies at the latest step, J
// (the terms of contact_energy_terms). Summed over the particles in index order when read (energy_account).
struct contact_energy_ledger {
    struct entry {
        double damping = 0.0, slip = 0.0, rolling_work = 0.0;
        double normal_elastic = 0.0, tangential_elastic = 0.0, rolling_elastic = 0.0;
    };
    std::vector<entry> particles;
    std::vector<unsigned char> storing;  // 1 where the stored energies may be non-zero

    template <class Archive>
    void serialize(Archive& a) {
        a(particles, storing);
    }
};

// Losses of one step, J (positive when energy is dissipated).
struct midpoint_losses {
    double damping = 0.0;
    double slip = 0.0;
    double rolling = 0.0;
};

namespace detail {
// acted(i, v(t), w(t)) for each particle the contacts acted on, with its mid-step velocity and spin, and idle(i) for
// the others among those flagged in `also` (null: none).
template <RotationalState S, class Acted, class Idle>
void for_each_midpoint(S& state, const dissipative_contact_terms& terms, double kick, const unsigned char* also,
                       Acted&& acted, Idle&& idle) {
    auto v = state.velocities();
    auto w = state.angular_velocities();
    auto f = state.forces();
    auto t = state.torques();
    auto inverse_mass = state.inverse_masses();
    auto inverse_inertia = state.inverse_inertias();
    for_each_flagged(terms.acted.data(), also, terms.size(), [&](std::size_t i) {
        if (terms.acted[i] == 0) {
            idle(i);
            return;
        }
        acted(i, vec3(vec3(v[i]) - (0.5 * kick * inverse_mass[i]) * vec3(f[i])),
              vec3(vec3(w[i]) - (0.5 * kick * inverse_inertia[i]) * vec3(t[i])));
    });
}
}  // namespace detail

// Call after leapfrog::step with the forces and torques of the step still in the state; `kick` is the step's kick
// (dt, or dt / 2 for the first step) and rolling_energy_change the change of the rolling springs' stored energy.
template <RotationalState S>
[[nodiscard]] midpoint_losses contact_losses_midpoint(S& state, const dissipative_contact_terms& terms, double dt,
                                                      double kick, double rolling_energy_change = 0.0) {
    double damping = 0.0, slip = 0.0, rolling = 0.0;
    contact_energy_terms sums;
    detail::for_each_midpoint(
        state, terms, kick, nullptr,
        [&](std::size_t i, const vec3& velocity, const vec3& spin) {
            damping += terms.damping_force[i].dot(velocity) + terms.damping_torque[i].dot(spin);
            slip += terms.slip_force[i].dot(velocity) + terms.slip_torque[i].dot(spin);
            rolling += terms.rolling_torque[i].dot(spin);
            const contact_energy_terms& e = terms.energy[i];
            sums.damping_spring_change += e.damping_spring_change;
            sums.slip_spring_change += e.slip_spring_change;
            sums.damping_wall_power += e.damping_wall_power;
            sums.slip_wall_power += e.slip_wall_power;
        },
        [](std::size_t) {});
    // The kinetic energy changes by F . v(t) x kick exactly; the walls move by v_wall dt.
    return {sums.damping_wall_power * dt - damping * kick - sums.damping_spring_change,
            sums.slip_wall_power * dt - slip * kick - sums.slip_spring_change, -rolling * kick - rolling_energy_change};
}

// The same losses, particle by particle, added to each particle's running sums in `ledger` (sized here), with the
// step's stored contact energies; the rolling springs' change is left to the reader (their stored energy now is
// what the rolling torques' work over the steps has not dissipated).
template <RotationalState S>
void book_contact_losses_midpoint(S& state, const dissipative_contact_terms& terms, double dt, double kick,
                                  contact_energy_ledger& ledger) {
    const std::size_t n = terms.size();
    if (ledger.particles.size() != n) {
        ledger.particles.resize(n);
        ledger.storing.resize(n, 1);
    }
    // Only a particle still storing energy from an earlier step needs the idle branch.
    detail::for_each_midpoint(
        state, terms, kick, ledger.storing.data(),
        [&](std::size_t i, const vec3& velocity, const vec3& spin) {
            contact_energy_ledger::entry& entry = ledger.particles[i];
            const contact_energy_terms& e = terms.energy[i];
            entry.damping += e.damping_wall_power * dt -
                             (terms.damping_force[i].dot(velocity) + terms.damping_torque[i].dot(spin)) * kick -
                             e.damping_spring_change;
            entry.slip += e.slip_wall_power * dt -
                          (terms.slip_force[i].dot(velocity) + terms.slip_torque[i].dot(spin)) * kick -
                          e.slip_spring_change;
            entry.rolling_work -= terms.rolling_torque[i].dot(spin) * kick;
            entry.normal_elastic = e.normal_elastic;
            entry.tangential_elastic = e.tangential_elastic;
            entry.rolling_elastic = e.rolling_elastic;
            ledger.storing[i] = 1;
        },
        [&](std::size_t i) {
            contact_energy_ledger::entry& entry = ledger.particles[i];
            entry.normal_elastic = entry.tangential_elastic = entry.rolling_elastic = 0.0;
            ledger.storing[i] = 0;
        });
}

}  // namespace agglo

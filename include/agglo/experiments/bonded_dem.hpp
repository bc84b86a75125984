// A DEM scene of bonded spheres and plane walls, and its step: the loop of experiments/uniaxial_compression.hpp on
// its own, so that a scene of the user's (an agglomerate thrown at a wall, a cluster sheared between plates) steps
// the same physics. One step() is one leapfrog step (integrate/leapfrog.hpp) of
//   - the contact law between particles and with the walls (forces/contact_forces.hpp; beside intact bonds or not,
//     bonds/bonded_contact_model.hpp),
//   - for MUSEN's constant rolling torque, the cap at I |w| / tau that keeps it from reversing spins
//     (forces/rolling_chatter_mean.hpp; tau the step's kick unless given),
//   - the bond law (forces/bond_forces.hpp), whose broken bonds it reports,
//   - optional local damping (forces/local_damping.hpp),
// then moves the walls by their velocities and books the step in the energy account (forces/energy_account.hpp),
// the contact losses with the mid-step velocities (forces/midpoint_work.hpp). The scene holds nothing of any one
// experiment: walls move as their velocities say, which the caller may change between steps, and no breakage is
// judged (fragments/breakage_monitor.hpp does that from the bonds and state it exposes).
//
// Energy: wall work + the initial kinetic energy + the opening balance + activated contacts = kinetic + stored +
// dissipated + released (energy_balance_residual(), zero to the scheme's error).
// Cost per step: O(N) integration, O(contacts) and O(bonds) forces; O(N + bonds) in a step where bonds break.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/bonded_contact_model.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/experiments/dem_checkpoint.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/forces/energy_account.hpp"
#include "agglo/forces/local_damping.hpp"
#include "agglo/forces/midpoint_work.hpp"
#include "agglo/forces/rolling_chatter_mean.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/stability_guard.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

struct bonded_dem_options {
    double dt = 0.0;    // s, > 0: the first step (set_dt changes it)
    double skin = 0.0;  // m, > 0: the Verlet skin of the pair lists (the results do not depend on it)
    bonded_contact_model bonded_contacts = bonded_contact_model::parallel;
    double local_damping = 0.0;  // alpha of Cundall's local damping, [0, 1); 0: none
    // Constant-torque rolling only: the cap's tau, s (0: the step's kick), unless rolling_chatter asks for no cap.
    double rolling_cap_time = 0.0;
    bool rolling_chatter = false;
    unsigned threads = 1;  // [1, 1024]: the same bits for any count
};

// Law: the contact law (contact/contact_law.hpp); BondLaw: the bond law (forces/bond_forces.hpp, chunked_bond_law).
template <class Law = musen_hertz_mindlin, class BondLaw = solid_bond>
class bonded_dem {
    static constexpr bool constant_rolling = std::is_same_v<typename Law::rolling_type, constant_torque_rolling>;

public:
    using history = history_of<Law>;

    // Particles at their initial positions and velocities (taken as velocities at t = 0), all of material 0 of
    // `materials`, the walls (each names its material there) and the bonds between the particles.
    bonded_dem(particle_state<true> particles, material_table materials, std::vector<plane_wall> walls,
               bond_state bonds, const bonded_dem_options& options, Law law = Law(), BondLaw bond_law = BondLaw())
        : options_(options),
          law_(std::move(law)),
          bond_law_(std::move(bond_law)),
          materials_(std::move(materials)),
          state_(std::move(particles)),
          walls_(std::move(walls)),
          pairs_(checked_skin(options.skin)),
          wall_contacts_(options.skin),
          bonds_(std::move(bonds)),
          integrator_(options.dt) {
        validate_local_damping(options_.local_damping);
        require_closed("threads", options_.threads, 1.0, 1024.0);
        require_non_negative("rolling_cap_time", options_.rolling_cap_time);
        if (!constant_rolling && options_.rolling_cap_time != 0.0)
            throw invalid_parameter("rolling_cap_time", options_.rolling_cap_time,
                                    "0 (the cap belongs to the constant rolling torque, not to this law)");
        if (!constant_rolling && options_.rolling_chatter)
            throw invalid_parameter("rolling_chatter", "the chatter is the constant rolling torque's, not this law's");
        if (options_.rolling_chatter && options_.rolling_cap_time != 0.0)
            throw invalid_parameter("rolling_cap_time", options_.rolling_cap_time,
                                    "0 with rolling_chatter (the chattering law has no cap)");
        for (std::size_t k = 0; k < bonds_.size(); ++k)
            if (bonds_.first(k) >= state_.size() || bonds_.second(k) >= state_.size())
                throw invalid_parameter("bonds", static_cast<double>(std::max(bonds_.first(k), bonds_.second(k))),
                                        "particle indices below the particle count");
        if (options_.threads > 1) pool_ = std::make_unique<thread_pool>(options_.threads);
        if (excluded())
            for (std::size_t k = 0; k < bonds_.size(); ++k)
                pairs_.exclude(static_cast<std::uint32_t>(bonds_.first(k)),
                               static_cast<std::uint32_t>(bonds_.second(k)));
        account_.set_initial_kinetic(kinetic_energy());
    }

    // One step; the bonds that broke in it (valid until the next step).
    std::span<const bond_break> step() {
        const double kick = integrator_.kick();
        std::span<const bond_break> broken;
        dissipative_.reset(state_.size());
        integrator_.step(state_, [&](particle_state<true>& s) {
            contact_options options{dt()};
            options.dissipative = &dissipative_;
            options.pool = pool_.get();
            options.workspace = &contact_workspace_;
            accumulate_contact_forces(s, law_, pairs_, materials_, options);
            accumulate_wall_forces(s, law_, std::span<plane_wall>(walls_), wall_contacts_, materials_, options);
            if constexpr (constant_rolling)
                if (!options_.rolling_chatter)
                    // At the step itself the cap is the kick, which the spin is advanced by: under a changing step
                    // it differs from the step, and a cap at the step would then reverse spins.
                    cap_rolling_torque_at_chatter_mean(
                        s, options_.rolling_cap_time > 0.0 ? options_.rolling_cap_time : kick, dissipative_);
            broken = accumulate_bond_forces(s, bonds_, bond_law_, integrator_.time(), dt(), pool_.get(),
                                            &bond_workspace_)
                         .broken;
            if (excluded())
                for (const bond_break& b : broken)
                    pairs_.include(static_cast<std::uint32_t>(b.i), static_cast<std::uint32_t>(b.j));
            if (options_.local_damping > 0.0) apply_local_damping(s, options_.local_damping, kick, dissipative_);
        });
        account_.book_step(state_, dissipative_, dt(), kick, integrator_.steps());
        for (plane_wall& w : walls_) w.advance(dt());
        if (!broken.empty() && excluded()) book_contact_activation();
        return broken;
    }

    // Throws numerical_instability when the state is non-finite or holds more kinetic energy than ten times all
    // that entered (integrate/stability_guard.hpp): a blow-up stopped with its cause, never NaN in the outputs.
    void check_stability() const {
        const double available = std::max(0.0, account_.entered(wall_work()));
        stability_guard(stability_guard_params{})
            .check(const_cast<particle_state<true>&>(state_), integrator_.steps(), dt(), available);
    }

    [[nodiscard]] double wall_work() const noexcept {
        double work = 0.0;
        for (const plane_wall& w : walls_) work += w.work();
        return work;
    }
    // Of the stored velocities (integrate/stability_guard.hpp, which only reads them); fixed particles carry none.
    [[nodiscard]] double kinetic_energy() const {
        return agglo::kinetic_energy(const_cast<particle_state<true>&>(state_));
    }
    // Energy now (kinetic, stored, dissipated, released) less what entered (J).
    [[nodiscard]] double energy_balance_residual() const {
        return account_.residual(kinetic_energy(), state_.positions(), bonds_, bond_law_, wall_work());
    }

    // The step the next step() takes, s (the integrator's: the one place it is held).
    [[nodiscard]] double dt() const noexcept { return integrator_.dt(); }
    void set_dt(double dt) { integrator_.set_dt(dt); }
    [[nodiscard]] double kick() const noexcept { return integrator_.kick(); }
    [[nodiscard]] double time() const noexcept { return integrator_.time(); }
    [[nodiscard]] std::uint64_t steps() const noexcept { return integrator_.steps(); }

    [[nodiscard]] const particle_state<true>& state() const noexcept { return state_; }
    // The walls, whose velocities the caller may set between steps.
    [[nodiscard]] std::span<plane_wall> walls() noexcept { return walls_; }
    [[nodiscard]] std::span<const plane_wall> walls() const noexcept { return walls_; }
    [[nodiscard]] const bond_state& bonds() const noexcept { return bonds_; }
    [[nodiscard]] const pair_list<history>& pairs() const noexcept { return pairs_; }
    [[nodiscard]] const wall_contact_list<history>& wall_contacts() const noexcept { return wall_contacts_; }
    [[nodiscard]] const material_table& materials() const noexcept { return materials_; }
    [[nodiscard]] const Law& law() const noexcept { return law_; }
    [[nodiscard]] const BondLaw& bond_law() const noexcept { return bond_law_; }
    [[nodiscard]] const energy_account& account() const noexcept { return account_; }
    [[nodiscard]] const bonded_dem_options& options() const noexcept { return options_; }

    // The scene's whole state through a binary archive (io/binary_archive.hpp), both ways: read into a scene built
    // from the same particles, materials, walls, bonds and options, it continues bit for bit.
    template <class Archive>
    void archive(Archive& a) {
        archive_dem_state(a, state_, integrator_, walls_, bonds_, pairs_, wall_contacts_, excluded());
        a(account_, breaks_booked_);
    }

private:
    static double checked_skin(double skin) {
        require_positive("skin", skin);
        return skin;
    }
    [[nodiscard]] bool excluded() const noexcept {
        return options_.bonded_contacts == bonded_contact_model::excluded;
    }

    // A pair whose bond broke in this step is evaluated as a contact from the next step on, at the positions the
    // integrator has just produced: the elastic energy the law's normal force stores there (Hertz: 8/15 E* sqrt(R*)
    // delta^(5/2)) is what appears.
    void book_contact_activation() {
        const auto x = state_.positions();
        const auto r = state_.radii();
        for (const bond_break& b : bonds_.breaks().subspan(breaks_booked_)) {
            contact_kinematics k;
            k.overlap = r[b.i] + r[b.j] - (x[b.i] - x[b.j]).norm();
            if (k.overlap > 0.0) {
                k.effective_radius = r[b.i] * r[b.j] / (r[b.i] + r[b.j]);
                account_.add_activation(law_.normal_energy(k, materials_(0, 0)));
            }
        }
        breaks_booked_ = bonds_.breaks().size();
    }

    bonded_dem_options options_;
    Law law_;
    BondLaw bond_law_;
    material_table materials_;
    particle_state<true> state_;
    std::vector<plane_wall> walls_;
    pair_list<history> pairs_;
    wall_contact_list<history> wall_contacts_;
    bond_state bonds_;
    leapfrog integrator_;
    energy_account account_;
    dissipative_contact_terms dissipative_;  // this step's dissipative contact forces, per particle
    std::unique_ptr<thread_pool> pool_;      // options_.threads > 1 only
    bond_thread_workspace bond_workspace_;
    contact_thread_workspace contact_workspace_;
    std::size_t breaks_booked_ = 0;
};

}  // namespace agglo

// Watches a bonded agglomerate under load for its primary breakage (paper section 2.3), in any scene: after every
// step, given the bonds and the force on the loading wall, it books the bonds that broke in that step (from the
// bond_state's break log), keeps the largest wall force so far, and after a step with breaks finds the fragments
// over the intact bonds (fragments.hpp) and evaluates the paper's criterion (breakage_criterion.hpp). The first time
// the criterion holds is the primary breakage: recorded with the moment the caller names (the start of the step,
// when the bonds broke, as the break log dates them), the largest force up to it and the bond damage
// (breakage_measures.hpp). Cost: O(new breaks) per step, O(N + bonds) per step with breaks until the breakage.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/bonds/bond_state.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/fragments/breakage_criterion.hpp"
#include "agglo/fragments/breakage_measures.hpp"
#include "agglo/fragments/fragments.hpp"

namespace agglo {

struct primary_breakage {
    bool detected = false;
    double time = 0.0;               // s
    double displacement = 0.0;       // m
    double max_force_before = 0.0;   // N, the largest force on the upper wall up to the breakage
    double force_at_break = 0.0;     // N, on the upper wall in the step of the breakage
    double wall_work = 0.0;          // J, up to the breakage
    std::size_t step = 0;
    breakage_state fragments;        // volume fractions at the breakage
    bond_damage damage;              // broken bonds up to the breakage
};

// The moment a step started, to date a breakage found after it.
struct step_start {
    double time = 0.0;          // s
    double displacement = 0.0;  // m, of the loading wall
    double wall_work = 0.0;     // J, done by the walls up to then
};

class breakage_monitor {
public:
    breakage_monitor() = default;
    // `bonds` as generated (their radii and volumes weigh the damage ratios); `particle_volume` (m^3) is the
    // agglomerate's, which the criterion's fractions refer to; bonds thicker than `thick_bond_radius` (m) count as
    // thick.
    breakage_monitor(const bond_set& bonds, double particle_volume, const breakage_criterion& criterion,
                     double thick_bond_radius)
        : particle_volume_(particle_volume), thick_bond_radius_(thick_bond_radius), criterion_(criterion) {
        criterion_.validate();
        for (const bond& b : bonds) {
            bond_radius_.push_back(b.radius);
            bond_volume_.push_back(b.volume);
        }
        broken_flag_.assign(bonds.size(), 0);
    }

    // After a step: `bonds` the bond_state the monitor's bonds were built into, `spheres` the particles,
    // `wall_force` (N) the loading wall's force now, `start` when the step began, `step` the steps taken.
    template <SphereSet Spheres>
    void after_step(const Spheres& spheres, const bond_state& bonds, double wall_force, const step_start& start,
                    std::uint64_t step) {
        const std::span<const bond_break> log = bonds.breaks();
        const bool any_break = log.size() > breaks_seen_;
        for (const bond_break& b : log.subspan(breaks_seen_)) broken_flag_[b.bond] = 1;
        broken_count_ += log.size() - breaks_seen_;
        breaks_seen_ = log.size();
        if (breakage_.detected) return;
        max_force_ = std::max(max_force_, wall_force);
        if (!any_break) return;
        const breakage_state s = evaluate_breakage(current_fragments(spheres, bonds), particle_volume_, criterion_);
        if (!s.broken) return;
        breakage_.detected = true;
        breakage_.time = start.time;
        breakage_.displacement = start.displacement;
        breakage_.max_force_before = max_force_;
        breakage_.force_at_break = wall_force;
        breakage_.wall_work = start.wall_work;
        breakage_.step = step;
        breakage_.fragments = s;
        breakage_.damage = compute_bond_damage(bond_radius_, bond_volume_, broken_flag_, thick_bond_radius_);
    }

    // Fragments over the bonds intact now.
    template <SphereSet Spheres>
    [[nodiscard]] static fragment_set current_fragments(const Spheres& spheres, const bond_state& bonds) {
        struct pair_ij {
            std::size_t i, j;
        };
        std::vector<pair_ij> intact(bonds.size());
        for (std::size_t k = 0; k < bonds.size(); ++k) intact[k] = {bonds.first(k), bonds.second(k)};
        return find_fragments(spheres, intact);
    }

    [[nodiscard]] const primary_breakage& breakage() const noexcept { return breakage_; }
    [[nodiscard]] std::size_t initial_bonds() const noexcept { return broken_flag_.size(); }
    [[nodiscard]] std::size_t broken_bonds() const noexcept { return broken_count_; }

    // The booked breaks, the largest force and the breakage, for checkpoints (io/binary_archive.hpp).
    template <class Archive>
    void serialize(Archive& a) {
        a(broken_flag_, broken_count_, breaks_seen_, max_force_, breakage_);
    }

private:
    std::vector<double> bond_radius_, bond_volume_;
    std::vector<std::uint8_t> broken_flag_;
    std::size_t broken_count_ = 0, breaks_seen_ = 0;
    double particle_volume_ = 0.0, thick_bond_radius_ = 0.0, max_force_ = 0.0;
    breakage_criterion criterion_{};
    primary_breakage breakage_;
};

}  // namespace agglo

// The bond force driver: evaluates every intact bond of a bond_state (bonds/bond_state.hpp) under a bond law (the
// solid bond of the bonded-particle model, bonds/solid_bond.hpp, or a user's law with the same members), adds the
// forces and torques to both particles, decides which bonds break, and only then removes them (two-phase, so the
// result does not depend on the order of the bonds). A bond that breaks at time t still acts at t and is gone from
// the next step. The physics is the law's: the driver gathers kinematics, hands them to the law chunk by chunk
// (bonds/bond_chunk.hpp) and adds the loads the law leaves, and includes no law.
//
// A bond law answers (the concept chunked_bond_law below):
//   double evaluate(const bond_chunk_state&, std::size_t m, bond_chunk&, double spin_dt, double dt, bool& any_break)
//       the loads of m bonds from their kinematics, the stored state updated, breaks coded (bond_chunk_state's
//       break_code), returning the energy dissipated (J);
//   double elastic_energy(double radius, double reference_length, double stretch, double shear_force_sq,
//       double bending_moment_sq, double twisting_moment)   the energy a bond holds, J (booked when it breaks);
// and, where its physics needs history of its own, static constexpr std::size_t state_columns: that many columns
// per bond (bond_chunk_state::law_state), kept with the bonds through breaks and checkpoints.
//
// Time integration (integrate/leapfrog.hpp): call this inside the force callable with time = integrator.time() and
// dt = integrator.dt(). The positions are at t and the velocities and spins at t - dt/2. The first call after
// creation takes no increment (spin_dt = 0), since no time has passed.
//
// Cost: O(intact bonds) per call, no allocation (the break log grows only when bonds break). Chunks of 256 bonds go
// through three passes: gather the particles' kinematics into arrays that stay in L1 cache, evaluate the law on
// them, scatter forces and torques; with a thread pool the first two run on its threads, chunk by chunk, the scatter
// in chunk order on the caller (the same bits for any thread count).
#pragma once

#include <algorithm>
#include <concepts>
#include <cstddef>
#include <ranges>
#include <span>
#include <vector>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/bonds/bond_state.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/detail/bond_transfer_avx2.hpp"
#include "agglo/forces/detail/held_sums.hpp"

namespace agglo {

template <class Law>
concept chunked_bond_law = requires(const Law& law, const bond_chunk_state& s, std::size_t m, bond_chunk& c,
                                    double h, bool& any_break) {
    { law.evaluate(s, m, c, h, h, any_break) } -> std::convertible_to<double>;
    { law.elastic_energy(h, h, h, h, h, h) } -> std::convertible_to<double>;
};

struct bond_forces_result {
    // The bonds that broke in this call, in creation order; i and j tell a contact pair list which pairs may touch
    // again. Valid until the next call on the same bond_state.
    std::span<const bond_break> broken;
    double dissipated_energy = 0.0;  // J, by bond damping in this step
};

// The buffers of the threaded bond driver (one chunk of kinematics and loads per 256 bonds), kept between calls so
// that a step allocates nothing.
struct bond_thread_workspace {
    std::vector<bond_chunk> chunks;
    std::vector<double> dissipated;
    std::vector<unsigned char> breaking;
};

namespace detail {

struct bond_state_access {
    static const auto& i(const bond_state& b) { return b.i_; }
    static const auto& j(const bond_state& b) { return b.j_; }
    static bool& evaluated(bond_state& b) { return b.evaluated_; }
    static double& dissipated(bond_state& b) { return b.dissipated_energy_; }

    // Logs and removes the bonds whose break code is set (stable, so creation order is kept).
    template <class BondLaw>
    static std::span<const bond_break> apply_breaks(bond_state& b, const BondLaw& law, double time) {
        const std::size_t n = b.size();
        const std::size_t logged = b.breaks_.size();
        for (std::size_t k = 0; k < n; ++k) {
            if (b.break_code_[k] == 0.0) continue;
            const vec3 d(b.previous_[0][k], b.previous_[1][k], b.previous_[2][k]);
            const double shear_sq = b.shear_force(k).squaredNorm();
            const double bend_sq = b.bending_moment(k).squaredNorm();
            const double energy = law.elastic_energy(b.radius_[k], b.length0_[k], d.norm() - b.length0_[k], shear_sq,
                                                     bend_sq, b.twist_[k]);
            const auto criterion = (static_cast<int>(b.break_code_[k]) & 1) != 0 ? bond_break_criterion::tensile
                                                                                 : bond_break_criterion::shear;
            b.breaks_.push_back({time, b.id_[k], b.i_[k], b.j_[k], criterion, energy});
            b.released_energy_ += energy;
        }
        remove_marked(b);
        return std::span<const bond_break>(b.breaks_).subspan(logged);
    }

    // Breaks another bond_state saw (`broken`: its bonds' positions here, ascending, and their log entries with
    // this state's particle indices), logged and removed here in that order.
    static void apply_breaks_from(bond_state& b, std::span<const std::size_t> broken,
                                  std::span<const bond_break> records) {
        for (std::size_t e = 0; e < broken.size(); ++e) {
            b.break_code_[broken[e]] = 1.0;
            b.breaks_.push_back(records[e]);
            b.released_energy_ += records[e].released_energy;
        }
        remove_marked(b);
    }

    // A bond_state of `from`'s bonds at positions `kept` (ascending), every column copied, ends renumbered by
    // `local_of` (the new index of each particle of `from`): the same bonds, evaluated as far as `from` was, for a
    // scene of part of the particles.
    static bond_state subset(const bond_state& from, std::span<const std::size_t> kept,
                             std::span<const std::uint32_t> local_of) {
        bond_state b;
        b.law_state_.resize(from.law_state_.size());
        for (const std::size_t k : kept) {
            b.i_.push_back(local_of[from.i_[k]]);
            b.j_.push_back(local_of[from.j_[k]]);
            b.id_.push_back(from.id_[k]);
            b.radius_.push_back(from.radius_[k]);
            b.length0_.push_back(from.length0_[k]);
            b.area_over_length0_.push_back(from.area_over_length0_[k]);
            b.inverse_previous_length_.push_back(from.inverse_previous_length_[k]);
            for (int c = 0; c < 3; ++c) {
                b.previous_[c].push_back(from.previous_[c][k]);
                b.shear_[c].push_back(from.shear_[c][k]);
                b.bend_[c].push_back(from.bend_[c][k]);
            }
            b.twist_.push_back(from.twist_[k]);
            for (std::size_t c = 0; c < from.law_state_.size(); ++c) b.law_state_[c].push_back(from.law_state_[c][k]);
        }
        b.break_code_.assign(kept.size(), 0.0);
        b.created_ = from.created_;
        b.evaluated_ = from.evaluated_;
        return b;
    }

    // Bond k of `from` into bond `to_k` of `to` (the same bond): its evolving columns.
    static void copy_evolving(const bond_state& from, std::size_t k, bond_state& to, std::size_t to_k) {
        to.inverse_previous_length_[to_k] = from.inverse_previous_length_[k];
        for (int c = 0; c < 3; ++c) {
            to.previous_[c][to_k] = from.previous_[c][k];
            to.shear_[c][to_k] = from.shear_[c][k];
            to.bend_[c][to_k] = from.bend_[c][k];
        }
        to.twist_[to_k] = from.twist_[k];
        for (std::size_t c = 0; c < from.law_state_.size(); ++c) {
            if (to.law_state_.size() <= c) to.law_state_.emplace_back(to.size(), 0.0);
            to.law_state_[c][to_k] = from.law_state_[c][k];
        }
        to.evaluated_ = from.evaluated_;
    }
    static std::uint32_t id(const bond_state& b, std::size_t k) { return b.id_[k]; }
    static std::span<const bond_break> log(const bond_state& b) { return b.breaks_; }

    // Removes the bonds whose break code is set, keeping the others' order.
    static void remove_marked(bond_state& b) {
        const std::size_t n = b.size();
        std::size_t kept = 0;
        for (std::size_t k = 0; k < n; ++k) {
            if (b.break_code_[k] != 0.0) continue;
            if (kept != k) {
                b.i_[kept] = b.i_[k];
                b.j_[kept] = b.j_[k];
                b.id_[kept] = b.id_[k];
                b.radius_[kept] = b.radius_[k];
                b.length0_[kept] = b.length0_[k];
                b.area_over_length0_[kept] = b.area_over_length0_[k];
                b.inverse_previous_length_[kept] = b.inverse_previous_length_[k];
                for (int c = 0; c < 3; ++c) {
                    b.previous_[c][kept] = b.previous_[c][k];
                    b.shear_[c][kept] = b.shear_[c][k];
                    b.bend_[c][kept] = b.bend_[c][k];
                }
                b.twist_[kept] = b.twist_[k];
                for (std::vector<double>& column : b.law_state_) column[kept] = column[k];
            }
            ++kept;
        }
        b.i_.resize(kept);
        b.j_.resize(kept);
        b.id_.resize(kept);
        b.radius_.resize(kept);
        b.length0_.resize(kept);
        b.area_over_length0_.resize(kept);
        b.inverse_previous_length_.resize(kept);
        for (int c = 0; c < 3; ++c) {
            b.previous_[c].resize(kept);
            b.shear_[c].resize(kept);
            b.bend_[c].resize(kept);
        }
        b.twist_.resize(kept);
        for (std::vector<double>& column : b.law_state_) column.resize(kept);
        b.break_code_.assign(kept, 0.0);  // the kept bonds' decision: intact
    }
};

// The kinematics of bonds [begin, begin + m) into c (see bond_chunk). The views are taken by value and both loops
// always inlined, as the one loop they came from was: as calls taking references, a whole run was 8 % slower.
template <class Positions, class Spins>
[[gnu::always_inline]] inline void gather_bond_chunk(const bond_state& bonds, Positions x, Spins w,
                                                     std::size_t particles, std::size_t begin, std::size_t m,
                                                     bond_chunk& c) {
    const auto& first = bond_state_access::i(bonds);
    const auto& second = bond_state_access::j(bonds);
    const auto out_of_range = [&] {
        return invalid_parameter("state", static_cast<double>(particles), "more particles than the largest bonded index");
    };
    std::size_t gathered = 0;
#if AGGLO_DETAIL_AVX2_VEC3
    if constexpr (contiguous_vec3s<Positions> && contiguous_vec3s<Spins>) {
        if (avx2_runs()) {
            gathered = gather_bond_rows_avx2(first.data() + begin, second.data() + begin, std::ranges::data(x)->data(),
                                             std::ranges::data(w)->data(), particles, m, c);
            if (gathered > m) throw out_of_range();
        }
    }
#endif
    for (std::size_t k = gathered; k < m; ++k) {
        const std::size_t a = first[begin + k], b = second[begin + k];
        if (a >= particles || b >= particles) throw out_of_range();
        const vec3& xa = x[a];
        const vec3& xb = x[b];
        const vec3& wa = w[a];
        const vec3& wb = w[b];
        for (int d = 0; d < 3; ++d) {
            c.v[d][k] = xa[d] - xb[d];
            c.v[3 + d][k] = wa[d] + wb[d];
            c.v[6 + d][k] = wa[d] - wb[d];
        }
    }
}

// The loads of bonds [begin, begin + m), evaluated into c, added to their particles in bond order. Bonds come
// sorted by their first particle as generated, whose sums are held in registers while it stays the same
// (detail/held_sums.hpp).
template <class Forces, class Torques>
[[gnu::always_inline]] inline void scatter_bond_chunk(const bond_state& bonds, Forces f, Torques torque,
                                                      std::size_t begin, std::size_t m, const bond_chunk& c) {
    if (m == 0) return;
    const auto& first = bond_state_access::i(bonds);
    const auto& second = bond_state_access::j(bonds);
#if AGGLO_DETAIL_AVX2_VEC3
    if constexpr (contiguous_vec3s<Forces> && contiguous_vec3s<Torques>) {
        if (avx2_runs()) {
            scatter_bond_rows_avx2(first.data() + begin, second.data() + begin, std::ranges::data(f)->data(),
                                   std::ranges::data(torque)->data(), std::ranges::size(f), m, c);
            return;
        }
    }
#endif
    held_sums<Forces, Torques> held(f, torque, first[begin]);
    for (std::size_t k = 0; k < m; ++k) {
        const std::size_t b = second[begin + k];
        held.hold(first[begin + k]);
        const vec3 force(c.v[0][k], c.v[1][k], c.v[2][k]);
        const vec3 arm(c.v[3][k], c.v[4][k], c.v[5][k]);
        const vec3 moment(c.v[6][k], c.v[7][k], c.v[8][k]);
        held.force() += force;
        f[b] -= force;
        held.torque() += arm + moment;
        torque[b] += arm - moment;
    }
    held.store();
}

template <RotationalState S, class BondLaw>
bond_forces_result accumulate_bond_forces(S& state, bond_state& bonds, const BondLaw& law, double time, double dt,
                                          thread_pool* pool, bond_thread_workspace* workspace) {
    require_positive("dt", dt);
    using access = bond_state_access;
    const std::size_t n = bonds.size();
    auto x = state.positions();
    auto w = state.angular_velocities();
    auto f = state.forces();
    auto torque = state.torques();
    const auto particles = static_cast<std::size_t>(std::ranges::size(x));

    if constexpr (requires { BondLaw::state_columns; }) bonds.reserve_law_state(BondLaw::state_columns);
    bool& evaluated = access::evaluated(bonds);
    const double spin_dt = evaluated ? dt : 0.0;
    evaluated = true;
    const auto evaluate = [&](std::size_t begin, std::size_t m, bond_chunk& c, bool& any) {
        return law.evaluate(bonds.chunk_state(begin), m, c, spin_dt, dt, any);
    };
    double dissipated = 0.0;
    bool any_break = false;
    const std::size_t chunks = (n + bond_chunk_size - 1) / bond_chunk_size;
    if (pool != nullptr && workspace != nullptr && pool->size() > 1 && chunks > 1) {
        // Each chunk's gather and law on some thread into its own buffer (the law touches only its chunk's bonds),
        // then the sums and the scatter in chunk order on this one: the bits of the serial loop below.
        workspace->chunks.resize(chunks);
        workspace->dissipated.assign(chunks, 0.0);
        workspace->breaking.assign(chunks, 0);
        pool->for_each_index(chunks, [&](std::size_t c) {
            const std::size_t begin = c * bond_chunk_size, m = std::min(bond_chunk_size, n - begin);
            gather_bond_chunk(bonds, x, w, particles, begin, m, workspace->chunks[c]);
            bool any = false;
            workspace->dissipated[c] = evaluate(begin, m, workspace->chunks[c], any);
            workspace->breaking[c] = any ? 1 : 0;
        });
        for (std::size_t c = 0; c < chunks; ++c) {
            const std::size_t begin = c * bond_chunk_size, m = std::min(bond_chunk_size, n - begin);
            dissipated += workspace->dissipated[c];
            any_break |= workspace->breaking[c] != 0;
            scatter_bond_chunk(bonds, f, torque, begin, m, workspace->chunks[c]);
        }
    } else {
        bond_chunk chunk;
        for (std::size_t begin = 0; begin < n; begin += bond_chunk_size) {
            const std::size_t m = std::min(bond_chunk_size, n - begin);
            gather_bond_chunk(bonds, x, w, particles, begin, m, chunk);
            bool any = false;
            dissipated += evaluate(begin, m, chunk, any);
            any_break |= any;
            scatter_bond_chunk(bonds, f, torque, begin, m, chunk);
        }
    }
    access::dissipated(bonds) += dissipated;

    bond_forces_result result;
    result.dissipated_energy = dissipated;
    if (any_break) result.broken = access::apply_breaks(bonds, law, time);
    return result;
}

}  // namespace detail

// Adds the forces and torques of every intact bond to `state` (which must have rotation) at time `time` (s) after a
// step of `dt` (s), removes the bonds that broke and reports them. The state's forces() and torques() are added to,
// not overwritten (the integrator zeroes them). With a `pool` of more than one thread and its `workspace`, the
// chunks' gathers and laws run on the pool's threads and the sums and scatters stay in chunk order on the calling
// one: the result is the same, bit for bit, for any number of threads.
template <class S, class BondLaw>
bond_forces_result accumulate_bond_forces(S& state, bond_state& bonds, const BondLaw& law, double time, double dt,
                                          thread_pool* pool = nullptr, bond_thread_workspace* workspace = nullptr) {
    static_assert(RotationalState<S>,
                  "agglo::accumulate_bond_forces: bonds exert moments, so the particle state must model "
                  "agglo::RotationalState (angular_velocities(), torques(), inverse_inertias()); for "
                  "agglo::particle_state use particle_state<true>");
    static_assert(chunked_bond_law<BondLaw>,
                  "agglo::accumulate_bond_forces: the bond law must answer double evaluate(const bond_chunk_state&, "
                  "std::size_t m, bond_chunk&, double spin_dt, double dt, bool& any_break) const and double "
                  "elastic_energy(radius, reference_length, stretch, shear_force_sq, bending_moment_sq, "
                  "twisting_moment) const (forces/bond_forces.hpp; agglo::solid_bond is the model)");
    if constexpr (RotationalState<S> && chunked_bond_law<BondLaw>)
        return detail::accumulate_bond_forces(state, bonds, law, time, dt, pool, workspace);
    else
        return {};
}

// Total elastic energy (J) stored in the intact bonds at `positions` (the positions at which they were last
// evaluated, for the stored loads to belong to them). O(bonds).
template <std::ranges::random_access_range Positions, class BondLaw>
[[nodiscard]] double bond_elastic_energy(const Positions& positions, const bond_state& bonds, const BondLaw& law) {
    double energy = 0.0;
    for (std::size_t k = 0; k < bonds.size(); ++k) {
        const vec3 d = vec3(positions[bonds.first(k)]) - vec3(positions[bonds.second(k)]);
        energy += law.elastic_energy(bonds.radius(k), bonds.reference_length(k), d.norm() - bonds.reference_length(k),
                                     bonds.shear_force(k).squaredNorm(), bonds.bending_moment(k).squaredNorm(),
                                     bonds.twisting_moment(k));
    }
    return energy;
}

}  // namespace agglo

// The state of a DEM scene of particles, walls, solid bonds and contacts through a binary archive
// (io/binary_archive.hpp), both ways, for any loop that steps one: positions, velocities and spins (forces are
// recomputed by every step), the integrator's clock and steps, the walls, the bonds, and the contact histories of
// the touching pairs and wall contacts, keyed by their particles. The pair lists themselves are rebuilt on reading:
// which non-touching pairs a list holds never changes a force, and only touching pairs hold history. A scene read
// back into lists and a state built from the same spheres continues bit for bit where the written one was.
// Cost: O(N + bonds + contacts) each way.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/io/binary_archive.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

// Archive is io::binary_writer or io::binary_reader. `exclude_bonded_pairs`: the pair list excludes the pairs of
// intact bonds (bonded_contact_model::excluded), which reading sets again from the bonds read.
template <class Archive, class History>
void archive_dem_state(Archive& a, particle_state<true>& state, leapfrog& integrator, std::vector<plane_wall>& walls,
                       bond_state& bonds, pair_list<History>& pairs, wall_contact_list<History>& wall_contacts,
                       bool exclude_bonded_pairs) {
    constexpr bool reading = std::is_same_v<Archive, io::binary_reader>;
    std::vector<vec3> x(state.positions().begin(), state.positions().end());
    std::vector<vec3> v(state.velocities().begin(), state.velocities().end());
    std::vector<vec3> w(state.angular_velocities().begin(), state.angular_velocities().end());
    double time = integrator.time();
    std::uint64_t steps = integrator.steps();
    double previous_dt = integrator.previous_dt();
    double dt = integrator.dt();
    a(x, v, w, time, steps, dt, previous_dt, walls, bonds);
    struct keyed {
        std::uint32_t i, j;
        History h;
    };
    std::vector<keyed> pair_histories, wall_histories;
    if constexpr (!reading) {
        for (std::size_t k = 0; k < pairs.size(); ++k)
            if (pairs.in_contact(k)) pair_histories.push_back({pairs[k].i, pairs[k].j, pairs.history(k)});
        for (std::size_t wall = 0; wall < wall_contacts.wall_count(); ++wall) {
            const auto particles = wall_contacts.particles(wall);
            for (std::size_t k = 0; k < particles.size(); ++k)
                wall_histories.push_back(
                    {static_cast<std::uint32_t>(wall), particles[k], wall_contacts.history(wall, k)});
        }
    }
    if constexpr (!std::is_empty_v<History>) a(pair_histories, wall_histories);
    if constexpr (reading) {
        if (x.size() != state.size() || v.size() != state.size() || w.size() != state.size())
            throw error("checkpoint: its particle count is not the state's");
        std::copy(x.begin(), x.end(), state.positions().begin());
        std::copy(v.begin(), v.end(), state.velocities().begin());
        std::copy(w.begin(), w.end(), state.angular_velocities().begin());
        integrator.set_dt(dt);
        integrator.restore(time, steps, previous_dt);
        pairs.clear_exclusions();
        if (exclude_bonded_pairs)
            for (std::size_t k = 0; k < bonds.size(); ++k)
                pairs.exclude(static_cast<std::uint32_t>(bonds.first(k)), static_cast<std::uint32_t>(bonds.second(k)));
        pairs.rebuild(state.positions(), state.radii());
        wall_contacts.rebuild(state.positions(), state.radii(), std::span<const plane_wall>(walls));
        if constexpr (!std::is_empty_v<History>) {
            for (const keyed& e : pair_histories) {
                const std::size_t k = pairs.find(e.i, e.j);
                if (k >= pairs.size()) throw error("checkpoint: a contact is missing from the pair list");
                pairs.history(k) = e.h;
                pairs.set_in_contact(k, true);
            }
            for (const keyed& e : wall_histories) {
                const auto particles = wall_contacts.particles(e.i);
                const auto it = std::lower_bound(particles.begin(), particles.end(), e.j);
                if (it != particles.end() && *it == e.j)
                    wall_contacts.history(e.i, static_cast<std::size_t>(it - particles.begin())) = e.h;
            }
        }
    }
}

}  // namespace agglo

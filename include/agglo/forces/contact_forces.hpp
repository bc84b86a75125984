// The contact-force drivers, written once for every contact law (architecture.md, "Laws: composed at compile time"):
//
//   accumulate_contact_forces(state, law, pairs, materials, options)   particle-particle contacts of a pair_list
//   accumulate_wall_forces(state, law, walls, wall_contacts, materials, options)   sphere-plane contacts
//
// A law that reads no material properties (contact_law::reads_pair_properties false: each of its sub-laws says so)
// may be driven without the table, accumulate_contact_forces(state, law, pairs, options) and likewise for walls.
//
// Each refreshes its list (pair_list::update / wall_contact_list::update, an O(N) displacement check that rebuilds
// only when needed), evaluates law.evaluate() for every touching, non-excluded pair, and adds the force to i and
// its opposite to j (Newton's third law once per pair) and, for a RotationalState, the torques to both. A pair that
// is a candidate but not touching has its history reset, so a new contact starts from a relaxed spring. Laws
// without history make the lists store none.
//
// The state must be a ParticleState that also offers radii() (a range of double, m); particle_state does, and a
// user's array of structs does through std::views::transform (examples/user_loop.cpp). A law that needs rotation
// used with a state without rotation fails to compile with a message.
//
// Energy (returned per call, per step): the elastic energy stored in the contacts now (normal (8/15) E* sqrt(R*)
// delta^(5/2), tangential and rolling springs) and what damping, sliding and rolling resistance dissipated in this
// step (power x dt, with the half-step-old velocities the law sees; contact_options::dissipative collects what
// forces/midpoint_work.hpp needs for the exact account). contact_energy_totals adds the steps up. Walls also record
// their force and work.
//
// Two passes over the pair list: the first streams through the non-excluded candidates computing distances only and
// collects the touching ones without a branch on the outcome; the second evaluates the law on those and adds the
// forces, torques and energies in list order. For the paper's law and its subsets with one material, the second
// pass runs the law in SIMD batches of 64 pairs (detail/contact_batch.hpp), whose results are the scalar law's bit
// for bit. With a thread pool (contact_options::pool) the laws of blocks of 64 touching pairs run on its threads (a
// pair's history is its own) and the additions stay in list order on the calling thread, so the results do not
// depend on the thread count. Cost: O(P) per step with a few square roots per
// touching pair; no allocation except when a list or the threads' workspace grows.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <ranges>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "agglo/contact/contact_law.hpp"
#include "agglo/contact/kinematics.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/fixed_point_sum.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/forces/detail/contact_add_avx2.hpp"
#include "agglo/forces/detail/contact_batch.hpp"
#include "agglo/forces/detail/contact_gather_avx2.hpp"
#include "agglo/forces/detail/held_sums.hpp"
#include "agglo/forces/detail/touch_test_avx2.hpp"
#include "agglo/forces/midpoint_work.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

template <class S>
concept ContactState = ParticleState<S> && requires(S& s) {
    { s.radii() } -> ScalarField;
};

// The buffers of the threaded pair pass: each touching pair's kinematics and result, kept between calls so that a
// step allocates nothing once they have grown.
struct contact_thread_workspace {
    std::vector<contact_kinematics> kinematics;
    std::vector<contact_result> results;
    std::vector<unsigned char> evaluated;
    std::vector<detail::contact_batch> batches;
};

struct contact_options {
    double dt = 0.0;  // time step, s, > 0: springs advance by v dt and losses are power x dt
    // Material of each particle (ids into the material_table); empty: every particle is material 0.
    std::span<const material_id> material_ids{};
    // When set (sized for the particles and emptied each step), the dissipative parts of every contact are also
    // added there, so that their work can be taken with the mid-step velocities (forces/midpoint_work.hpp).
    dissipative_contact_terms* dissipative = nullptr;
    // When both are set and the pool has more than one thread, the touching pairs' laws run on its threads in
    // blocks, and their forces, torques and energies are added in pair order on the calling one: the same bits as
    // without (accumulate_contact_forces).
    thread_pool* pool = nullptr;
    contact_thread_workspace* workspace = nullptr;
    // Walls only: when not empty (one flag per particle), only the contacts of particles flagged 1 count towards
    // the walls' force and work, and only theirs are booked in `dissipative` and the energies: a thread's share of
    // a scene (its ghosts' contacts are their owners'). Every particle still feels its wall contacts.
    std::span<const std::uint8_t> wall_force_from{};
};

// Energy terms of one step, J.
struct contact_energy {
    double normal_elastic = 0.0;      // stored now
    double tangential_elastic = 0.0;  // stored now
    double rolling_elastic = 0.0;     // stored now
    double damping_loss = 0.0;        // dissipated in this step
    double friction_loss = 0.0;       // dissipated in this step
    double rolling_loss = 0.0;        // dissipated in this step

    [[nodiscard]] double stored() const noexcept { return normal_elastic + tangential_elastic + rolling_elastic; }
    [[nodiscard]] double dissipated() const noexcept { return damping_loss + friction_loss + rolling_loss; }
    contact_energy& operator+=(const contact_energy& o) noexcept {
        normal_elastic += o.normal_elastic;
        tangential_elastic += o.tangential_elastic;
        rolling_elastic += o.rolling_elastic;
        damping_loss += o.damping_loss;
        friction_loss += o.friction_loss;
        rolling_loss += o.rolling_loss;
        return *this;
    }
    friend contact_energy operator+(contact_energy a, const contact_energy& b) noexcept { return a += b; }
};

// Running account over a simulation: stored energy of the latest step, dissipation summed over all steps, J.
struct contact_energy_totals {
    double normal_elastic = 0.0, tangential_elastic = 0.0, rolling_elastic = 0.0;
    double damping = 0.0, friction = 0.0, rolling = 0.0;

    // `step` is the sum of every driver call of one step.
    void add_step(const contact_energy& step) noexcept {
        normal_elastic = step.normal_elastic;
        tangential_elastic = step.tangential_elastic;
        rolling_elastic = step.rolling_elastic;
        damping += step.damping_loss;
        friction += step.friction_loss;
        rolling += step.rolling_loss;
    }
    [[nodiscard]] double stored() const noexcept { return normal_elastic + tangential_elastic + rolling_elastic; }
    [[nodiscard]] double dissipated() const noexcept { return damping + friction + rolling; }
};

struct contact_forces_result {
    std::size_t contacts = 0;  // touching, non-excluded pairs (or wall contacts) evaluated
    contact_energy energy;
};

namespace detail {
inline void check_contact_options(const contact_options& options, std::size_t particles,
                                  const material_table& materials) {
    require_positive("dt", options.dt);
    if (materials.size() == 0) throw invalid_parameter("materials", "the material table is empty");
    if (!options.material_ids.empty() && options.material_ids.size() != particles)
        throw invalid_parameter("material_ids", static_cast<double>(options.material_ids.size()),
                                "empty or one id per particle (" +
                                    detail::format_number(static_cast<double>(particles)) + ")");
    if (options.dissipative != nullptr && options.dissipative->size() != particles)
        throw invalid_parameter("dissipative", static_cast<double>(options.dissipative->size()),
                                "one entry per particle (" + detail::format_number(static_cast<double>(particles)) +
                                    "): call reset(particles) first");
    for (material_id id : options.material_ids)
        if (id >= materials.size())
            throw invalid_parameter("material id", static_cast<double>(id),
                                    "[0, " + detail::format_number(static_cast<double>(materials.size())) + ")");
}

inline void add_energy(contact_energy& e, const contact_result& r) noexcept {
    e.normal_elastic += r.normal_energy;
    e.tangential_elastic += r.tangential_energy;
    e.rolling_elastic += r.rolling_energy;
    e.damping_loss += r.damping_loss;
    e.friction_loss += r.friction_loss;
    e.rolling_loss += r.rolling_loss;
}

// A contact that separates leaves the energy of its springs behind: booked as dissipated (contact_law.hpp), in the
// dissipative terms with its first particle i.
template <class Law, class History>
void book_separation(const History& h, contact_energy& e, const contact_options& options, std::size_t i) noexcept {
    const double tangential = Law::tangential_energy_in(h), rolling = Law::rolling_energy_in(h);
    e.damping_loss += tangential;
    e.rolling_loss += rolling;
    if (options.dissipative != nullptr) options.dissipative->add_separation(i, tangential);
}

// The second pass of accumulate_contact_forces through the batch law (detail/contact_batch.hpp): the touching pairs
// in blocks of contact_batch_size, each gathered and evaluated (on the pool's threads, when there are some), then
// added in pair order on the calling thread: the forces and torques here, the rest by `add_records` from the
// records the scalar law would have left, or all of it into `out` and the dissipative sums in AVX2 where the arrays
// allow it (detail/contact_gather_avx2.hpp and detail/contact_add_avx2.hpp take the gather and the additions). The
// pairs come sorted by their first particle, whose sums are held in registers while it stays the same
// (detail/held_sums.hpp): the sums of the scalar pass, in its order.
template <class S, class Law, class History, class AddRecords>
void batched_contact_forces(S& state, const Law& law, pair_list<History>& pairs, const pair_properties& properties,
                            const contact_options& options, std::size_t touching_count, contact_forces_result& out,
                            const AddRecords& add_records) {
    using access = pair_list_access<History>;
    using C = contact_batch;
    constexpr bool spring = !is_none_v<typename Law::tangential_type>;
    auto x = state.positions();
    auto v = state.velocities();
    auto w = state.angular_velocities();
    auto inverse_mass = state.inverse_masses();
    auto radius = state.radii();
    const std::span<const index_pair> list = pairs.pairs();
    const std::vector<std::uint32_t>& touching = access::touching(pairs);
    std::uint8_t* const flags = access::flags(pairs);

    // Touching pair t into the batch's next lane, unless both its particles are fixed (the scalar pass skips
    // those too).
    const auto gather_one = [&](std::size_t t, contact_batch& b) {
        const std::uint32_t k = touching[t];
        const std::uint32_t i = list[k].i, j = list[k].j;
        const double inverse_mass_sum = static_cast<double>(inverse_mass[i]) + static_cast<double>(inverse_mass[j]);
        if (inverse_mass_sum == 0.0) return;
        const vec3 separation = x[i] - x[j];
        if (!(separation.squaredNorm() > 0.0))
            throw numerical_instability("accumulate_contact_forces: particles " + std::to_string(i) + " and " +
                                        std::to_string(j) + " have coincident centres");
        const vec3 velocity = vec3(v[i]) - vec3(v[j]);
        const vec3& spin_i = w[i];
        const vec3& spin_j = w[j];
        const std::size_t l = b.size++;
        for (int d = 0; d < 3; ++d) {
            b.v[C::separation_x + d][l] = separation[d];
            b.v[C::velocity_x + d][l] = velocity[d];
            b.v[C::spin_i_x + d][l] = spin_i[d];
            b.v[C::spin_j_x + d][l] = spin_j[d];
        }
        b.v[C::radius_i][l] = radius[i];
        b.v[C::radius_j][l] = radius[j];
        b.v[C::inverse_mass_sum][l] = inverse_mass_sum;
        if constexpr (spring) {
            const auto& h = pairs.history(k).tangential;
            for (int d = 0; d < 3; ++d) b.v[C::spring_x + d][l] = h.displacement[d];
            b.v[C::spring_energy_before][l] = h.energy;
        }
        if constexpr (Law::has_history) flags[k] = static_cast<std::uint8_t>(flags[k] | access::contact_flag);
        b.pair[l] = k;
        b.first[l] = i;
        b.second[l] = j;
    };
    // The block's pairs gathered (four at a time in AVX2 where the arrays allow it), their law, and their springs
    // stored back.
    const auto evaluate = [&](std::size_t block, contact_batch& b) {
        b.size = 0;
        const std::size_t end = std::min(touching_count, (block + 1) * contact_batch_size);
        std::size_t t = block * contact_batch_size;
        while (t < end) {
#if AGGLO_DETAIL_AVX2_VEC3
            if constexpr (contiguous_vec3s<decltype(x)> && contiguous_vec3s<decltype(v)> &&
                          contiguous_vec3s<decltype(w)> && contiguous_doubles<decltype(radius)> &&
                          contiguous_doubles<decltype(inverse_mass)>) {
                if (avx2_runs()) {
                    const contact_gather_arrays arrays{std::ranges::data(x)->data(), std::ranges::data(v)->data(),
                                                       std::ranges::data(w)->data(), std::ranges::data(radius),
                                                       std::ranges::data(inverse_mass),
                                                       static_cast<std::size_t>(std::ranges::size(x))};
                    t = gather_contact_rows_avx2<spring>(
                        touching.data(), list.data(), t, end, arrays, b,
                        [&](auto k) AGGLO_DETAIL_INLINE_LAMBDA { return stored_spring(pairs.history(k).tangential); },
                        [&](auto k) AGGLO_DETAIL_INLINE_LAMBDA {
                            if constexpr (Law::has_history)
                                flags[k] = static_cast<std::uint8_t>(flags[k] | access::contact_flag);
                        });
                    if (t == end) break;
                }
            }
#endif
            gather_one(t++, b);
        }
        contact_batch_kernel(law, properties, options.dt, b);
        if constexpr (spring) {
            std::size_t stored = 0;
#if AGGLO_DETAIL_AVX2_VEC3
            if (avx2_runs())
                stored = store_spring_rows_avx2(b, [&](std::uint32_t k) AGGLO_DETAIL_INLINE_LAMBDA {
                    return stored_spring(pairs.history(k).tangential);
                });
#endif
            for (std::size_t l = stored; l < b.size; ++l) {
                auto& h = pairs.history(b.pair[l]).tangential;
                h.displacement = vec3(b.v[C::spring_x][l], b.v[C::spring_y][l], b.v[C::spring_z][l]);
                h.energy = b.v[C::spring_energy][l];
            }
        }
    };
    const auto column = [](const contact_batch& b, int first, std::size_t l) {
        return vec3(b.v[first][l], b.v[first + 1][l], b.v[first + 2][l]);
    };
    auto f = state.forces();
    auto torque = state.torques();
    const auto add_batch = [&](const contact_batch& b) {
        if (b.size == 0) return;
#if AGGLO_DETAIL_AVX2_VEC3
        if constexpr (contiguous_vec3s<decltype(f)> && contiguous_vec3s<decltype(torque)>) {
            if (avx2_runs()) {
                add_contact_rows_avx2<spring>(b, std::ranges::data(f)->data(),
                                              std::ranges::data(torque)->data(),
                                              static_cast<std::size_t>(std::ranges::size(f)), options.dissipative,
                                              out.energy, out.contacts);
                return;
            }
        }
#endif
        held_sums<decltype(f), decltype(torque)> held(f, torque, b.first[0]);
        for (std::size_t l = 0; l < b.size; ++l) {
            const std::uint32_t i = b.first[l], j = b.second[l];
            held.hold(i);
            const vec3 force = column(b, C::force_x, l);
            held.force() += force;
            f[j] -= force;
            held.torque() += column(b, C::torque_i_x, l);
            torque[j] += column(b, C::torque_j_x, l);
            contact_kinematics kin;
            kin.normal = column(b, C::normal_x, l);
            kin.lever_i = b.v[C::lever_i][l];
            kin.lever_j = b.v[C::lever_j][l];
            contact_result r;
            r.rolling_torque_i = column(b, C::rolling_i_x, l);
            r.rolling_torque_j = column(b, C::rolling_j_x, l);
            r.normal_energy = b.v[C::normal_energy][l];
            r.tangential_energy = b.v[C::spring_energy][l];
            r.damping_loss = b.v[C::damping_loss][l];
            r.friction_loss = b.v[C::friction_loss][l];
            r.rolling_loss = b.v[C::rolling_loss][l];
            r.normal_damping_force = column(b, C::damping_force_x, l);
            r.tangential_force = column(b, C::tangential_x, l);
            if constexpr (spring) r.tangential_energy_change = r.tangential_energy - b.v[C::spring_energy_before][l];
            r.sliding = b.v[C::sliding][l] != 0.0;
            add_records(i, j, kin, r);
        }
        held.store();
    };
    const std::size_t blocks = (touching_count + contact_batch_size - 1) / contact_batch_size;
    if (options.pool != nullptr && options.workspace != nullptr && options.pool->size() > 1 && blocks > 1) {
        std::vector<contact_batch>& batches = options.workspace->batches;
        if (batches.size() < blocks) batches.resize(blocks);
        options.pool->for_each_index(blocks, [&](std::size_t block) { evaluate(block, batches[block]); });
        for (std::size_t block = 0; block < blocks; ++block) add_batch(batches[block]);
    } else {
        contact_batch b;
        for (std::size_t block = 0; block < blocks; ++block) {
            evaluate(block, b);
            add_batch(b);
        }
    }
}

template <class Law, class History>
constexpr void check_history_matches() {
    static_assert(std::is_same_v<History, typename Law::history_type>,
                  "agglo: the pair list's history type must be the law's: declare it as "
                  "agglo::pair_list<agglo::history_of<Law>> (or wall_contact_list<agglo::history_of<Law>>)");
}
}  // namespace detail

template <ContactState S, class Law, class History>
contact_forces_result accumulate_contact_forces(S& state, const Law& law, pair_list<History>& pairs,
                                                const material_table& materials, const contact_options& options) {
    detail::check_history_matches<Law, History>();
    constexpr bool rotation = RotationalState<S>;
    static_assert(rotation || !Law::needs_rotation,
                  "agglo::accumulate_contact_forces: this contact law needs rotation (a rolling-resistance slot acts "
                  "through spins and torques), but the particle state is not a RotationalState: give it "
                  "angular_velocities(), torques() and inverse_inertias(), or put agglo::none in the Rolling slot");
    auto x = state.positions();
    auto v = state.velocities();
    auto f = state.forces();
    auto inverse_mass = state.inverse_masses();
    auto radius = state.radii();
    const std::size_t n = std::ranges::size(x);
    detail::check_contact_options(options, n, materials);
    pairs.update(x, radius);

    const double dt = options.dt;
    const std::span<const material_id> ids = options.material_ids;
    const pair_properties& uniform = materials(0, 0);
    const double reach = Law::range_extension;
    using access = detail::pair_list_access<History>;
    const std::span<const index_pair> active = access::active_pairs(pairs);
    const std::span<const std::uint32_t> list_index = access::active_index(pairs);
    std::vector<std::uint32_t>& touching = access::touching(pairs);
    touching.resize(active.size());
    std::uint8_t* const flags = access::flags(pairs);

    contact_forces_result out;
    // First pass: distances only, no branch on the outcome (touching or not is close to a coin toss in a dense
    // packing); the touching pairs' list indices are collected in list order.
    std::size_t touching_count = 0;
    const auto visit = [&](std::size_t a, bool in_touch) AGGLO_DETAIL_INLINE_LAMBDA {
        const std::uint32_t k = list_index[a];
        touching[touching_count] = k;
        touching_count += in_touch ? 1 : 0;
        if constexpr (Law::has_history) {
            // Only a pair that was touching holds history to reset: rare, so this branch predicts well.
            if (!in_touch && (flags[k] & access::contact_flag) != 0) {
                detail::book_separation<Law>(pairs.history(k), out.energy, options, active[a].i);
                pairs.history(k) = History{};
                flags[k] = static_cast<std::uint8_t>(flags[k] & ~access::contact_flag);
            }
        }
    };
    std::size_t tested = 0;
#if AGGLO_DETAIL_AVX2_VEC3
    if constexpr (detail::contiguous_vec3s<decltype(x)> && detail::contiguous_doubles<decltype(radius)>)
        if (detail::avx2_runs())
            tested = detail::touch_test_avx2(active.data(), active.size(), std::ranges::data(x)->data(),
                                             std::ranges::data(radius), n, reach, visit);
#endif
    for (std::size_t a = tested; a < active.size(); ++a) {
        const std::uint32_t i = active[a].i, j = active[a].j;
        const vec3& xi = x[i];
        const vec3& xj = x[j];
        const double sx = xi[0] - xj[0], sy = xi[1] - xj[1], sz = xi[2] - xj[2];
        const double distance2 = sx * sx + sy * sy + sz * sz;
        const double touch = static_cast<double>(radius[i]) + static_cast<double>(radius[j]) + reach;
        visit(a, distance2 < touch * touch);
    }

    const std::span<const index_pair> list = pairs.pairs();
    // The law of touching pair t (its history is its own), into kin and r; false for two fixed particles.
    const auto evaluate = [&](std::size_t t, contact_kinematics& kin, contact_result& r) {
        const std::uint32_t k = touching[t];
        const std::uint32_t i = list[k].i, j = list[k].j;
        const double inverse_mass_sum = static_cast<double>(inverse_mass[i]) + static_cast<double>(inverse_mass[j]);
        if (inverse_mass_sum == 0.0) return false;  // two fixed particles: nothing can move
        const vec3 separation = x[i] - x[j];
        const double distance = std::sqrt(separation.squaredNorm());
        if (!(distance > 0.0))
            throw numerical_instability("accumulate_contact_forces: particles " + std::to_string(i) + " and " +
                                        std::to_string(j) + " have coincident centres");
        if constexpr (rotation) {
            auto w = state.angular_velocities();
            auto inverse_inertia = state.inverse_inertias();
            kin = pair_kinematics(separation, distance, radius[i], radius[j], v[i], v[j], w[i], w[j],
                                  inverse_mass[i], inverse_mass[j], inverse_inertia[i], inverse_inertia[j]);
        } else {
            kin = pair_kinematics(separation, distance, radius[i], radius[j], v[i], v[j], vec3::Zero(),
                                  vec3::Zero(), inverse_mass[i], inverse_mass[j], 0.0, 0.0);
        }
        const pair_properties& props = ids.empty() ? uniform : materials(ids[i], ids[j]);
        if constexpr (Law::has_history) {
            r = law.template evaluate<rotation>(kin, props, pairs.history(k), dt);
            flags[k] = static_cast<std::uint8_t>(flags[k] | access::contact_flag);
        } else {
            no_history none_kept;
            r = law.template evaluate<rotation>(kin, props, none_kept, dt);
        }
        return true;
    };
    // Inlined, so that the records it reads stay in registers rather than being built in memory for each pair.
    const auto add_records = [&](std::uint32_t i, std::uint32_t j, const contact_kinematics& kin,
                                 const contact_result& r) AGGLO_DETAIL_INLINE_LAMBDA {
        if (options.dissipative != nullptr) options.dissipative->add_pair(i, j, r, kin);
        detail::add_energy(out.energy, r);
        ++out.contacts;
    };
    const auto add = [&](std::size_t t, const contact_kinematics& kin, const contact_result& r) {
        const std::uint32_t k = touching[t];
        const std::uint32_t i = list[k].i, j = list[k].j;
        f[i] += r.force;
        f[j] -= r.force;
        if constexpr (rotation) {
            auto torque = state.torques();
            torque[i] += r.torque_i;
            torque[j] += r.torque_j;
        }
        add_records(i, j, kin, r);
    };
    constexpr std::size_t block = 64;
    const std::size_t blocks = (touching_count + block - 1) / block;
    if constexpr (rotation && detail::has_contact_batch<Law>) {
        if (ids.empty()) {
            detail::batched_contact_forces(state, law, pairs, uniform, options, touching_count, out, add_records);
            return out;
        }
    }
    if (options.pool != nullptr && options.workspace != nullptr && options.pool->size() > 1 && blocks > 1) {
        contact_thread_workspace& ws = *options.workspace;
        ws.kinematics.resize(touching_count);
        ws.results.resize(touching_count);
        ws.evaluated.resize(touching_count);
        options.pool->for_each_index(blocks, [&](std::size_t b) {
            for (std::size_t t = b * block; t < std::min(touching_count, (b + 1) * block); ++t)
                ws.evaluated[t] = evaluate(t, ws.kinematics[t], ws.results[t]) ? 1 : 0;
        });
        for (std::size_t t = 0; t < touching_count; ++t)
            if (ws.evaluated[t] != 0) add(t, ws.kinematics[t], ws.results[t]);
    } else {
        for (std::size_t t = 0; t < touching_count; ++t) {
            contact_kinematics kin;
            contact_result r;
            if (evaluate(t, kin, r)) add(t, kin, r);
        }
    }
    return out;
}

template <ContactState S, class Law, class History>
contact_forces_result accumulate_wall_forces(S& state, const Law& law, std::span<plane_wall> walls,
                                             wall_contact_list<History>& contacts, const material_table& materials,
                                             const contact_options& options) {
    detail::check_history_matches<Law, History>();
    constexpr bool rotation = RotationalState<S>;
    static_assert(rotation || !Law::needs_rotation,
                  "agglo::accumulate_wall_forces: this contact law needs rotation (a rolling-resistance slot acts "
                  "through spins and torques), but the particle state is not a RotationalState: give it "
                  "angular_velocities(), torques() and inverse_inertias(), or put agglo::none in the Rolling slot");
    auto x = state.positions();
    auto v = state.velocities();
    auto f = state.forces();
    auto inverse_mass = state.inverse_masses();
    auto radius = state.radii();
    const std::size_t n = std::ranges::size(x);
    detail::check_contact_options(options, n, materials);
    for (const plane_wall& wall : walls)
        if (wall.material() >= materials.size())
            throw invalid_parameter("wall material", static_cast<double>(wall.material()),
                                    "[0, " + detail::format_number(static_cast<double>(materials.size())) + ")");
    contacts.update(x, radius, std::span<const plane_wall>(walls));

    const double dt = options.dt;
    const std::span<const material_id> ids = options.material_ids;
    const double reach = Law::range_extension;
    contact_forces_result out;
    for (std::size_t w = 0; w < walls.size(); ++w) {
        plane_wall& wall = walls[w];
        const std::span<const std::uint32_t> near = contacts.particles(w);
        // In fixed point, so that the wall's force is the same whatever order, or split between threads, its
        // contacts are taken in (core/fixed_point_sum.hpp).
        std::array<fixed_point_sum, 3> on_particles{};
        for (std::size_t k = 0; k < near.size(); ++k) {
            const std::uint32_t i = near[k];
            const double overlap = static_cast<double>(radius[i]) - wall.signed_distance(x[i]);
            if (overlap <= -reach) {
                if constexpr (Law::has_history) {
                    detail::book_separation<Law>(contacts.history(w, k), out.energy, options, i);
                    contacts.history(w, k) = History{};
                }
                continue;
            }
            if (inverse_mass[i] == 0.0) continue;  // a fixed particle cannot be moved by the wall
            contact_kinematics kin;
            if constexpr (rotation) {
                auto spin = state.angular_velocities();
                auto inverse_inertia = state.inverse_inertias();
                kin = wall_kinematics(wall.normal(), overlap, radius[i], v[i], wall.velocity(), spin[i],
                                      inverse_mass[i], inverse_inertia[i]);
            } else {
                kin = wall_kinematics(wall.normal(), overlap, radius[i], v[i], wall.velocity(), vec3::Zero(),
                                      inverse_mass[i], 0.0);
            }
            const pair_properties& props = materials(ids.empty() ? 0 : ids[i], wall.material());
            contact_result r;
            if constexpr (Law::has_history) {
                r = law.template evaluate<rotation>(kin, props, contacts.history(w, k), dt);
            } else {
                no_history none_kept;
                r = law.template evaluate<rotation>(kin, props, none_kept, dt);
            }
            f[i] += r.force;
            if (!options.wall_force_from.empty() && options.wall_force_from[i] == 0) {
                if constexpr (rotation) {
                    auto torque = state.torques();
                    torque[i] += r.torque_i;
                }
                continue;
            }
            for (int c = 0; c < 3; ++c) {
                if (!fixed_point_sum::is_addable(r.force[c]))
                    throw numerical_instability("accumulate_wall_forces: particle " + std::to_string(i) +
                                                " feels a wall force of " + detail::format_number(r.force[c]) +
                                                " N, beyond " + detail::format_number(fixed_point_sum::max_term) +
                                                " N: the scene has blown up");
                on_particles[c].add(r.force[c]);
            }
            if constexpr (rotation) {
                auto torque = state.torques();
                torque[i] += r.torque_i;
            }
            if (options.dissipative != nullptr) options.dissipative->add_wall(i, r, kin, wall.velocity());
            detail::add_energy(out.energy, r);
            ++out.contacts;
        }
        wall.record_step(on_particles, dt);
    }
    return out;
}

namespace detail {
// What the table-free overloads hand to the drivers: one placeholder material that a law reading no properties
// never looks at.
inline const material_table& unread_materials() {
    static const material_table table(material{1.0, 0.0, 1.0}, interaction{});
    return table;
}
template <class Law>
constexpr void check_reads_no_properties() {
    static_assert(!Law::reads_pair_properties,
                  "agglo: this contact law reads the pairs' material properties (a sub-law does not declare "
                  "static constexpr bool reads_pair_properties = false), so pass a material_table");
}
}  // namespace detail

// For a law that reads no material properties: the drivers above without a material table. Walls must then be of
// material 0 (plane_wall's default).
template <ContactState S, class Law, class History>
contact_forces_result accumulate_contact_forces(S& state, const Law& law, pair_list<History>& pairs,
                                                const contact_options& options) {
    detail::check_reads_no_properties<Law>();
    return accumulate_contact_forces(state, law, pairs, detail::unread_materials(), options);
}
template <ContactState S, class Law, class History>
contact_forces_result accumulate_wall_forces(S& state, const Law& law, std::span<plane_wall> walls,
                                             wall_contact_list<History>& contacts, const contact_options& options) {
    detail::check_reads_no_properties<Law>();
    return accumulate_wall_forces(state, law, walls, contacts, detail::unread_materials(), options);
}

}  // namespace agglo

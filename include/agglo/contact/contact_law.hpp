// The contact-law composer: contact_law<Normal, Damping, Tangential, Rolling> puts sub-laws together at compile
// time and evaluates one contact in LAMMPS's fixed order (granular models; physics.md section 3):
//     kinematics (contact_kinematics, computed by the driver) -> normal -> damping -> critical friction force
//     -> tangential (with history) -> torques -> rolling (with history).
// Each slot holds a small value type or agglo::none. Slots are stored [[no_unique_address]] and every stage sits
// behind `if constexpr`, so an empty slot costs no bytes, no code and no per-contact history.
//
// Writing a sub-law: a value type with parameters as members and three static traits
//     static constexpr bool needs_rotation;          // true if it acts through spins or torques
//     using history_type = ...;                      // per-contact state (agglo::no_history for none)
//     static constexpr double range_extension;       // m of reach beyond touching (0: acts only in overlap)
// and, by slot,
//     Normal:     normal_response evaluate(const contact_kinematics&, const pair_properties&) const
//     Damping:    double evaluate(const contact_kinematics&, const pair_properties&, double stiffness) const
//                 (the dashpot coefficient, N s/m, for a spring of that stiffness; used normally and tangentially;
//                 an optional bool member prevent_attraction clamps the total normal force at zero)
//     Tangential: double stiffness(const contact_kinematics&, const pair_properties&, const normal_response&) const
//                 tangential_response evaluate(const contact_kinematics&, const pair_properties&,
//                                              const tangential_input&, history_type&, double dt) const
//     Rolling:    rolling_response evaluate(const contact_kinematics&, const pair_properties&,
//                                           const normal_response&, history_type&, double dt) const
// (hertz.hpp is the shortest example; sublaw_concepts.hpp states the contract, and the composer refuses a sub-law
// that breaks it by naming the slot). The critical friction force handed to the tangential stage is
// mu |F_n| with F_n the elastic normal force, or the total one (elastic + damping, clamped if asked) where the
// tangential sub-law has a member `limit` set to coulomb_limit::total (tangential/mindlin.hpp says why); the
// tangential force acts at the contact point, giving torques -l_i n x F_t on i and -l_j n x F_t on j.
// Cost: the sum of the sub-laws' costs; no virtual calls, no allocation.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "agglo/contact/kinematics.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/contact/sublaw_concepts.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

// One contact's effect for one step.
struct contact_result {
    vec3 force = vec3::Zero();     // on i (j receives the opposite), N
    vec3 torque_i = vec3::Zero();  // N m
    vec3 torque_j = vec3::Zero();  // N m
    vec3 rolling_torque_i = vec3::Zero();  // the rolling-resistance part of torque_i, N m
    vec3 rolling_torque_j = vec3::Zero();
    double normal_energy = 0.0;      // elastic energy stored in the normal spring, J
    double tangential_energy = 0.0;  // J
    double rolling_energy = 0.0;     // J
    double damping_loss = 0.0;   // dissipated by normal and tangential dashpots in this step, J
    double friction_loss = 0.0;  // dissipated by sliding in this step, J
    double rolling_loss = 0.0;   // dissipated by rolling resistance in this step, J
    // The dissipative parts, for taking their work with mid-step velocities (forces/midpoint_work.hpp).
    vec3 normal_damping_force = vec3::Zero();  // on i, N
    vec3 tangential_force = vec3::Zero();      // on i, N (acting at the contact point)
    double tangential_energy_change = 0.0;     // J, since the previous step
    bool sliding = false;
};

namespace detail {
template <int Slot>
struct empty_history_slot {};

template <class H, int Slot>
using history_slot_t = std::conditional_t<std::is_empty_v<H>, empty_history_slot<Slot>, H>;

template <class Tangential, class Rolling>
struct combined_history {
    [[no_unique_address]] Tangential tangential{};
    [[no_unique_address]] Rolling rolling{};
};

// Each slot gets its own type, so that empty slots may share an address and cost no bytes. An agglo::none slot
// holds no agglo::none subobject at all: two of those could not share an address.
template <int Slot, class Law>
struct law_slot : Law {
    law_slot() = default;
    law_slot(const Law& law) : Law(law) {}  // NOLINT(google-explicit-constructor): slots convert from their law
};
template <int Slot>
struct empty_law_slot {
    empty_law_slot() = default;
    empty_law_slot(const none&) {}  // NOLINT(google-explicit-constructor)
};
template <int Slot, class Law>
using slot_t = std::conditional_t<is_none_v<Law>, empty_law_slot<Slot>, law_slot<Slot, Law>>;

template <class H>
concept history_with_energy = requires(const H& h) {
    { h.energy } -> std::convertible_to<double>;
};

template <class H>
double energy_in(const H& h) noexcept {
    if constexpr (history_with_energy<H>)
        return h.energy;
    else
        return 0.0;
}

template <class T>
concept damping_with_clamp = requires(const T& d) {
    { d.prevent_attraction } -> std::convertible_to<bool>;
};

template <class T>
concept tangential_with_limit_choice = requires(const T& t) {
    { t.limit } -> std::convertible_to<coulomb_limit>;
};

// A sub-law reads the pair's properties unless it says otherwise; none reads nothing.
template <class SubLaw>
constexpr bool reads_pair_properties_v = [] {
    if constexpr (is_none_v<SubLaw>)
        return false;
    else if constexpr (requires { SubLaw::reads_pair_properties; })
        return static_cast<bool>(SubLaw::reads_pair_properties);
    else
        return true;
}();

// The overlap at which a normal sub-law stores `energy` (J), for a sub-law with no closed form of its own: the
// stored energy grows with the overlap, so it is bracketed by doubling from 1e-9 R* and then bisected to a relative
// width of 1e-12 (about 40 halvings). An overlap past R* is no longer a contact of spheres, and is returned as R*:
// the bound it gives is then a bound on a contact that cannot stop the impact. Cost: about 70 evaluations.
template <class Normal>
[[nodiscard]] double impact_overlap_by_energy(const Normal& normal, const pair_properties& p, double effective_radius,
                                              double energy) {
    contact_kinematics k;
    k.effective_radius = effective_radius;
    const auto stored = [&](double overlap) {
        k.overlap = overlap;
        return normal.evaluate(k, p).energy;
    };
    double low = 0.0, high = 1e-9 * effective_radius;
    while (stored(high) < energy) {
        low = high;
        high *= 2.0;
        if (high >= effective_radius) return effective_radius;
    }
    while (high - low > 1e-12 * high) {
        const double middle = 0.5 * (low + high);
        (stored(middle) < energy ? low : high) = middle;
    }
    return high;
}
}  // namespace detail

template <class Normal, class Damping = none, class Tangential = none, class Rolling = none>
struct contact_law {
    static_assert(!is_none_v<Normal>,
                  "agglo::contact_law: the Normal slot needs a normal force law such as agglo::hertz_normal; every "
                  "other stage is derived from the normal force");
    // The slots' contracts (sublaw_concepts.hpp), checked first so that a malformed sub-law is named.
    static_assert(sublaw_traits<Normal> && sublaw_traits<Damping> && sublaw_traits<Tangential> &&
                      sublaw_traits<Rolling>,
                  "agglo::contact_law: every sub-law must declare the static traits needs_rotation (bool), "
                  "history_type (a type) and range_extension (double, m); see 'Writing a sub-law' above");
    static_assert(normal_sublaw<Normal>,
                  "agglo::contact_law: the Normal sub-law must have normal_response evaluate(const "
                  "contact_kinematics&, const pair_properties&) const");
    static_assert(is_none_v<Damping> || damping_sublaw<Damping>,
                  "agglo::contact_law: the Damping sub-law must have double evaluate(const contact_kinematics&, "
                  "const pair_properties&, double stiffness) const, the dashpot coefficient in N s/m");
    static_assert(is_none_v<Tangential> || tangential_sublaw<Tangential>,
                  "agglo::contact_law: the Tangential sub-law must have double stiffness(const contact_kinematics&, "
                  "const pair_properties&, const normal_response&) const and tangential_response evaluate(const "
                  "contact_kinematics&, const pair_properties&, const tangential_input&, history_type&, double dt) "
                  "const");
    static_assert(is_none_v<Rolling> || rolling_sublaw<Rolling>,
                  "agglo::contact_law: the Rolling sub-law must have rolling_response evaluate(const "
                  "contact_kinematics&, const pair_properties&, const normal_response&, history_type&, double dt) "
                  "const");

    [[no_unique_address]] detail::slot_t<0, Normal> normal{};
    [[no_unique_address]] detail::slot_t<1, Damping> damping{};
    [[no_unique_address]] detail::slot_t<2, Tangential> tangential{};
    [[no_unique_address]] detail::slot_t<3, Rolling> rolling{};

    contact_law() = default;
    // contact_law<hertz_normal, restitution_damping>(hertz_normal{}, restitution_damping{.prevent_attraction = true})
    explicit contact_law(const Normal& n, const Damping& d = {}, const Tangential& t = {}, const Rolling& r = {})
        : normal(n), damping(d), tangential(t), rolling(r) {}

    using normal_type = Normal;
    using damping_type = Damping;
    using tangential_type = Tangential;
    using rolling_type = Rolling;

    static constexpr bool needs_rotation =
        Normal::needs_rotation || Damping::needs_rotation || Tangential::needs_rotation || Rolling::needs_rotation;
    static constexpr double range_extension = std::max({Normal::range_extension, Damping::range_extension,
                                                        Tangential::range_extension, Rolling::range_extension});
    // Whether any sub-law reads the pair's material properties: one that reads none declares
    // `static constexpr bool reads_pair_properties = false`, and a law of such sub-laws alone is driven without a
    // material_table (forces/contact_forces.hpp).
    static constexpr bool reads_pair_properties =
        detail::reads_pair_properties_v<Normal> || detail::reads_pair_properties_v<Damping> ||
        detail::reads_pair_properties_v<Tangential> || detail::reads_pair_properties_v<Rolling>;

    static_assert(std::is_empty_v<typename Normal::history_type> && std::is_empty_v<typename Damping::history_type>,
                  "agglo::contact_law: normal and damping sub-laws are evaluated without history; keep per-contact "
                  "state in the tangential or rolling slot");

    using tangential_history = typename Tangential::history_type;
    using rolling_history = typename Rolling::history_type;
    static constexpr bool has_history = !std::is_empty_v<tangential_history> || !std::is_empty_v<rolling_history>;
    // The per-contact state the pair lists keep: agglo::no_history (not stored at all) when no slot needs any.
    using history_type =
        std::conditional_t<has_history,
                           detail::combined_history<detail::history_slot_t<tangential_history, 0>,
                                                    detail::history_slot_t<rolling_history, 1>>,
                           no_history>;

    // Evaluates one contact with k.overlap > 0. `Rotation` says whether the particles can spin: without it spins
    // in `k` must be zero and the returned torques are zero.
    template <bool Rotation>
    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE contact_result evaluate(const contact_kinematics& k, const pair_properties& p, history_type& h,
                                          double dt) const noexcept {
        static_assert(Rotation || !needs_rotation,
                      "agglo::contact_law: this law has a sub-law that needs rotation (rolling resistance acts "
                      "through spins and torques), but the particle state is not a RotationalState (it lacks "
                      "angular_velocities(), torques() or inverse_inertias()); use a rotational state or put "
                      "agglo::none in the Rolling slot");
        contact_result out;

        const normal_response normal_part = normal.evaluate(k, p);
        double normal_force = normal_part.force;
        if constexpr (!is_none_v<Damping>) {
            double damping_force = -damping.evaluate(k, p, normal_part.stiffness) * k.normal_speed;
            if constexpr (detail::damping_with_clamp<Damping>) {
                if (damping.prevent_attraction && normal_force + damping_force < 0.0) damping_force = -normal_force;
            }
            normal_force += damping_force;
            out.damping_loss = -damping_force * k.normal_speed * dt;
            out.normal_damping_force = damping_force * k.normal;
        }
        out.force = normal_force * k.normal;
        out.normal_energy = normal_part.energy;

        if constexpr (!is_none_v<Tangential>) {
            tangential_input in;
            double limiting_force = normal_part.force;
            if constexpr (detail::tangential_with_limit_choice<Tangential>) {
                if (tangential.limit == coulomb_limit::total) limiting_force = normal_force;
            }
            in.critical_force = p.friction * std::abs(limiting_force);
            in.stiffness = tangential.stiffness(k, p, normal_part);
            if constexpr (!is_none_v<Damping>) in.damping_coefficient = damping.evaluate(k, p, in.stiffness);
            tangential_history scratch{};
            tangential_history& th = tangential_slot(h, scratch);
            const tangential_response t = tangential.evaluate(k, p, in, th, dt);
            out.force += t.force;
            out.tangential_energy = t.energy;
            out.friction_loss = t.slip_loss;
            out.damping_loss += t.damping_loss;
            out.tangential_force = t.force;
            out.tangential_energy_change = t.energy_change;
            out.sliding = t.sliding;
            if constexpr (Rotation) {
                const vec3 moment_arm = k.normal.cross(t.force);
                out.torque_i = -k.lever_i * moment_arm;
                out.torque_j = -k.lever_j * moment_arm;
            }
        }

        if constexpr (!is_none_v<Rolling>) {
            rolling_history scratch{};
            rolling_history& rh = rolling_slot(h, scratch);
            const rolling_response r = rolling.evaluate(k, p, normal_part, rh, dt);
            out.torque_i += r.torque_i;
            out.torque_j += r.torque_j;
            out.rolling_torque_i = r.torque_i;
            out.rolling_torque_j = r.torque_j;
            out.rolling_energy = r.energy;
            out.rolling_loss = r.loss;
        }
        return out;
    }

    // The contact's tangent stiffnesses at k.overlap > 0, for the stiffness-based time step: the normal sub-law's
    // S_n and the tangential sub-law's (zero without one). Rolling springs and dashpots are left out, as
    // integrate/stiffness_timestep.hpp explains. Reads k.overlap and k.effective_radius, and what the sub-laws read.
    [[nodiscard]] spring_stiffness stiffness(const contact_kinematics& k, const pair_properties& p) const noexcept {
        const normal_response normal_part = normal.evaluate(k, p);
        spring_stiffness out;
        out.normal = normal_part.stiffness;
        if constexpr (!is_none_v<Tangential>) out.shear = tangential.stiffness(k, p, normal_part);
        return out;
    }

    // The elastic energy (J) the normal force stores at k.overlap > 0 (reads what the normal sub-law reads).
    [[nodiscard]] double normal_energy(const contact_kinematics& k, const pair_properties& p) const noexcept {
        return normal.evaluate(k, p).energy;
    }

    // The deepest overlap (m) of a head-on impact at `speed` (m/s) of bodies of effective radius (m) and mass (kg)
    // under the elastic normal force: 1/2 m* v^2 = U(delta_max). The normal sub-law's impact_overlap where it has one
    // (Hertz: a closed form), else found from the energy its evaluate() reports (detail::impact_overlap_by_energy).
    [[nodiscard]] double impact_overlap(const pair_properties& p, double effective_radius, double effective_mass,
                                        double speed) const {
        if constexpr (requires { normal.impact_overlap(p, effective_radius, effective_mass, speed); })
            return normal.impact_overlap(p, effective_radius, effective_mass, speed);
        else
            return detail::impact_overlap_by_energy(normal, p, effective_radius, 0.5 * effective_mass * speed * speed);
    }

    // Elastic energy (J) that a contact's tangential and rolling springs hold in `h`. A contact that separates has
    // its history reset; the drivers book this energy as dissipated then, which is where the springs' energy goes in
    // the continuous model (their stiffness falls to zero with the overlap).
    [[nodiscard]] static double tangential_energy_in(const history_type& h) noexcept {
        if constexpr (has_history && !std::is_empty_v<tangential_history>)
            return detail::energy_in(h.tangential);
        else
            return 0.0;
    }
    [[nodiscard]] static double rolling_energy_in(const history_type& h) noexcept {
        if constexpr (has_history && !std::is_empty_v<rolling_history>)
            return detail::energy_in(h.rolling);
        else
            return 0.0;
    }

private:
    static tangential_history& tangential_slot(history_type& h, tangential_history& scratch) noexcept {
        if constexpr (std::is_empty_v<tangential_history>)
            return scratch;
        else
            return h.tangential;
    }
    static rolling_history& rolling_slot(history_type& h, rolling_history& scratch) noexcept {
        if constexpr (std::is_empty_v<rolling_history>)
            return scratch;
        else
            return h.rolling;
    }
};

template <class Law>
using history_of = typename Law::history_type;

}  // namespace agglo

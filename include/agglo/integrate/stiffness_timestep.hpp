// Stiffness-based time step: the "global stiffness" rule of PFC (Itasca) and Yade's GlobalStiffnessTimeStepper,
// from the springs acting on each particle now instead of from its material alone (the Rayleigh step, timestep.hpp).
//
// For every particle i and axis x the stiffnesses of the springs on it are summed (n the unit normal of a spring,
// l its lever arm from the particle's centre, here the particle's radius):
//     translation   K_x     = sum (k_n n_x^2 + k_t (1 - n_x^2))
//     rotation      K_rot,x = sum ((k_t l^2 + k_bend) (1 - n_x^2) + k_twist n_x^2)
// and the step is
//     dt_stiffness = min over i and x of  sqrt(m_i / K_x),  sqrt(I_i / K_rot,x).
// Why sqrt(m / K) and not the lone oscillator's 2 sqrt(m / K): neighbours move too. For a network of scalar springs
// Gershgorin's theorem on M^-1 K bounds its largest eigenvalue by max_i 2 K_i / m_i, so leapfrog (stable iff
// omega dt < 2) is stable below sqrt(2) min_i sqrt(m_i / K_i): this rule keeps a margin of sqrt(2) there. In 3-D, with
// the shear-rotation coupling, the per-axis sums are the heuristic of PFC and Yade; tests compare the rule with the
// measured limit of bonded clusters (app/verification/stability.hpp).
//
// The springs are the laws' own: a bond's four stiffnesses from its law (bond_law.stiffness(radius, reference
// length), bonds/solid_bond.hpp), a contact's tangent stiffnesses at its present overlap from its contact law
// (law.stiffness(kinematics, properties), contact/contact_law.hpp: for Hertz-Mindlin S_n = 2 E* a and S_t = 8 G* a
// with a = sqrt(R* delta)), a wall contact likewise, on the particle alone. So a user's law is stepped by its own
// springs. A rolling spring (spring_dashpot_rolling: k_r = 2.25 mu_r^2 R*^2 S_n) is left out: with the paper's
// mu_r = 0.05 it is below 1e-2 of k_t l^2. Dashpots are left out too: a damping ratio zeta lowers the limit by
// sqrt(1 + zeta^2) - zeta (0.82 at the paper's restitution 0.5), which the fraction the user takes of dt_stiffness
// must cover (Yade's default fraction is 0.8).
// The step follows the overlaps, so a caller recomputes it as the load changes; it is +inf where nothing touches.
// A contact that forms between two evaluations has no stiffness in the last one, so a caller also keeps the step
// below that of an impact at the fastest closing speed (impact_time_step, from the law's own springs at the
// impact's deepest overlap), as uniaxial_compression does.
// Cost: O(N + contacts + bonds) per evaluation.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "agglo/contact/kinematics.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

// What the rule asks of the laws, so that a law that cannot answer is named at once.
template <class Law>
concept contact_law_with_stiffness = requires(const Law& law, const contact_kinematics& k, const pair_properties& p) {
    { law.stiffness(k, p) } -> std::convertible_to<spring_stiffness>;
};
template <class BondLaw>
concept bond_law_with_stiffness = requires(const BondLaw& law, double radius, double length) {
    { law.stiffness(radius, length).normal } -> std::convertible_to<double>;
    { law.stiffness(radius, length).shear } -> std::convertible_to<double>;
    { law.stiffness(radius, length).bending } -> std::convertible_to<double>;
    { law.stiffness(radius, length).torsion } -> std::convertible_to<double>;
};

template <class Law>
concept contact_law_with_impact_overlap =
    requires(const Law& law, const pair_properties& p, double radius, double mass, double speed) {
        { law.impact_overlap(p, radius, mass, speed) } -> std::convertible_to<double>;
    };

// The critical step (s) of a contact that forms in a head-on impact at `speed` (m/s) between bodies of effective
// radius R* (m) and mass m* (kg): the law's springs at the impact's deepest overlap (law.impact_overlap, which
// contact_law answers for any normal sub-law), and the smaller of critical_step(m*, S_n) and
// critical_step(m*, 3.5 S_t) (timestep.hpp; 3.5: the coupled sliding-rolling mode of a solid sphere). A rule that
// evaluates the springs now and then keeps its step below this one for the contacts that form in between.
template <class Law>
[[nodiscard]] double impact_time_step(const Law& law, const pair_properties& p, double effective_radius,
                                      double effective_mass, double speed) {
    static_assert(contact_law_with_impact_overlap<Law>,
                  "agglo::impact_time_step: the contact law must answer double impact_overlap(const pair_properties&, "
                  "double effective_radius, double effective_mass, double speed) const, the deepest overlap of a "
                  "head-on impact (agglo::contact_law answers it for any normal sub-law)");
    static_assert(contact_law_with_stiffness<Law>,
                  "agglo::impact_time_step: the contact law must answer spring_stiffness stiffness(const "
                  "contact_kinematics&, const pair_properties&) const, its tangent stiffnesses at an overlap");
    require_positive("effective_radius", effective_radius);
    require_positive("effective_mass", effective_mass);
    require_positive("speed", speed);
    contact_kinematics k;
    k.effective_radius = effective_radius;
    k.effective_mass = effective_mass;
    k.overlap = law.impact_overlap(p, effective_radius, effective_mass, speed);
    const spring_stiffness springs = law.stiffness(k, p);
    const double normal = critical_step(effective_mass, springs.normal);
    return springs.shear > 0.0 ? std::min(normal, critical_step(effective_mass, 3.5 * springs.shear)) : normal;
}

class global_stiffness {
public:
    explicit global_stiffness(std::size_t particles = 0) { reset(particles); }

    void reset(std::size_t particles) {
        translation_.assign(particles, vec3::Zero());
        rotation_.assign(particles, vec3::Zero());
    }
    [[nodiscard]] std::size_t size() const noexcept { return translation_.size(); }

    // A spring on particle i along the unit normal n with lever arm `lever` (m).
    void add(std::size_t i, const vec3& n, const spring_stiffness& k, double lever) {
        const vec3 along = n.cwiseProduct(n);
        const vec3 across = vec3::Ones() - along;
        translation_[i] += k.normal * along + k.shear * across;
        rotation_[i] += (k.shear * lever * lever + k.bending) * across + k.torsion * along;
    }
    // A spring between particles i and j acts on both.
    void add(std::size_t i, std::size_t j, const vec3& n, const spring_stiffness& k, double lever_i,
             double lever_j) {
        add(i, n, k, lever_i);
        add(j, n, k, lever_j);
    }

    // min over particles and axes of sqrt(m / K) and sqrt(I / K_rot) (s); +inf where no spring acts. Fixed particles
    // (inverse mass zero) do not limit the step.
    template <ParticleState S>
    [[nodiscard]] double step(const S& state) const {
        if (std::ranges::size(state.inverse_masses()) != size())
            throw invalid_parameter("particles", static_cast<double>(std::ranges::size(state.inverse_masses())),
                                    "the count the stiffnesses were summed for (" +
                                        detail::format_number(static_cast<double>(size())) + ")");
        double smallest2 = std::numeric_limits<double>::infinity();
        const auto inverse_mass = state.inverse_masses();
        for (std::size_t i = 0; i < size(); ++i) {
            const double largest = translation_[i].maxCoeff() * inverse_mass[i];
            if (largest > 0.0) smallest2 = std::min(smallest2, 1.0 / largest);
        }
        if constexpr (RotationalState<S>) {
            const auto inverse_inertia = state.inverse_inertias();
            for (std::size_t i = 0; i < size(); ++i) {
                const double largest = rotation_[i].maxCoeff() * inverse_inertia[i];
                if (largest > 0.0) smallest2 = std::min(smallest2, 1.0 / largest);
            }
        }
        return std::sqrt(smallest2);
    }

private:
    std::vector<vec3> translation_, rotation_;  // K_x, N/m, and K_rot,x, N m/rad, per particle
};

// dt_stiffness of a bonded packing now: its intact bonds (`bonds`: size(), first(b), second(b), radius(b),
// reference_length(b), as bond_state has them), its touching particle pairs (those a pair_list holds with
// overlap > 0) and its wall contacts, under `law` for contacts and `bond_law` for bonds. Every pair uses the
// properties of materials(0, 0) and every wall contact materials(0, wall.material()) unless `material_ids` gives each
// particle's material. `k` is the workspace, reused by a caller that evaluates the step often (no allocation once it
// has the particle count).
template <class S, class Law, class Bonds, class BondLaw, class History>
[[nodiscard]] double stiffness_time_step(const S& state, const Law& law, const Bonds& bonds, const BondLaw& bond_law,
                                         const pair_list<History>& pairs, std::span<const plane_wall> walls,
                                         const wall_contact_list<History>& wall_contacts,
                                         const material_table& materials, global_stiffness& k,
                                         std::span<const material_id> material_ids = {}) {
    static_assert(contact_law_with_stiffness<Law>,
                  "agglo::stiffness_time_step: the contact law must answer law.stiffness(const contact_kinematics&, "
                  "const pair_properties&) with a spring_stiffness (agglo::contact_law does, from its normal and "
                  "tangential sub-laws); without it use time_step_rule::rayleigh");
    static_assert(bond_law_with_stiffness<BondLaw>,
                  "agglo::stiffness_time_step: the bond law must answer bond_law.stiffness(radius, reference_length) "
                  "with members normal, shear, bending and torsion (agglo::solid_bond does)");
    const auto x = state.positions();
    const auto r = state.radii();
    const std::size_t n = std::ranges::size(x);
    if (!material_ids.empty() && material_ids.size() != n)
        throw invalid_parameter("material_ids", static_cast<double>(material_ids.size()),
                                "empty or one per particle (" + detail::format_number(static_cast<double>(n)) + ")");
    const auto material_of = [&](std::size_t i) { return material_ids.empty() ? material_id{0} : material_ids[i]; };
    k.reset(n);
    for (std::size_t b = 0; b < bonds.size(); ++b) {
        const std::size_t i = bonds.first(b), j = bonds.second(b);
        const vec3 d = vec3(x[j]) - vec3(x[i]);
        const double length = d.norm();
        if (!(length > 0.0)) continue;
        const auto s = bond_law.stiffness(bonds.radius(b), bonds.reference_length(b));
        k.add(i, j, d / length, {s.normal, s.shear, s.bending, s.torsion}, r[i], r[j]);
    }
    for (std::size_t p = 0; p < pairs.size(); ++p) {
        const std::size_t i = pairs[p].i, j = pairs[p].j;
        const vec3 d = vec3(x[j]) - vec3(x[i]);
        // Most listed pairs are near, not touching: they cost a squared distance, no square root.
        const double reach = r[i] + r[j], length2 = d.squaredNorm();
        if (!(length2 < reach * reach) || !(length2 > 0.0)) continue;
        const double length = std::sqrt(length2);
        contact_kinematics c;
        c.normal = d / length;
        c.overlap = reach - length;
        c.effective_radius = r[i] * r[j] / (r[i] + r[j]);
        c.radius_i = c.lever_i = r[i];
        c.radius_j = c.lever_j = r[j];
        k.add(i, j, c.normal, law.stiffness(c, materials(material_of(i), material_of(j))), r[i], r[j]);
    }
    for (std::size_t w = 0; w < wall_contacts.wall_count() && w < walls.size(); ++w)
        for (const std::uint32_t i : wall_contacts.particles(w)) {
            contact_kinematics c;
            c.overlap = r[i] - walls[w].signed_distance(vec3(x[i]));
            if (!(c.overlap > 0.0)) continue;
            c.normal = walls[w].normal();
            c.effective_radius = c.radius_i = c.lever_i = r[i];
            k.add(i, c.normal, law.stiffness(c, materials(material_of(i), walls[w].material())), r[i]);
        }
    return k.step(state);
}

template <class S, class Law, class Bonds, class BondLaw, class History>
[[nodiscard]] double stiffness_time_step(const S& state, const Law& law, const Bonds& bonds, const BondLaw& bond_law,
                                         const pair_list<History>& pairs, std::span<const plane_wall> walls,
                                         const wall_contact_list<History>& wall_contacts,
                                         const material_table& materials,
                                         std::span<const material_id> material_ids = {}) {
    global_stiffness k;
    return stiffness_time_step(state, law, bonds, bond_law, pairs, walls, wall_contacts, materials, k, material_ids);
}

}  // namespace agglo

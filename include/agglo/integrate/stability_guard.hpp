// Blow-up guard for explicit DEM runs: stops a run that has become unphysical, loudly, before it writes NaN.
//
// check(state, step, dt, available_energy) looks, in this order, for
//   1. a non-finite position, velocity or force (and spin or torque for a RotationalState) of any particle;
//   2. a particle farther than escape_radius from escape_centre (off by default: a particle thrown out of an
//      agglomerate at the speed of sound is a symptom of an unstable step long before anything overflows);
//   3. kinetic energy (translational + rotational) above energy_growth_limit * available_energy + energy_floor,
//      where available_energy is what the caller knows entered the system: the initial total energy plus the work
//      done on it by walls and external loads (J). Energy conservation says the kinetic energy can never exceed it;
//      leapfrog's bounded energy error keeps a stable run within a few per cent of it, while an unstable mode grows
//      geometrically (a factor |lambda| per step, e.g. 1.03 at omega dt = 2.0002), so it crosses any fixed multiple
//      within a few hundred steps of becoming unstable and long before any value overflows.
// The first finding throws agglo::numerical_instability whose message names the cause, the step, the particle (for
// the per-particle checks, with the offending value), and a time step to try: a fifth of the critical step estimate
// when the caller gave one (critical_step, e.g. from integrate/timestep.hpp), otherwise a quarter of the current dt.
//
// Cost: one pass over the particles (a few comparisons and two squared norms each), no allocation, nothing when it
// passes; calling it every 100 steps costs well under 1 % of a contact or bond step.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <string>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

struct stability_guard_params {
    // Kinetic energy may not exceed this multiple of the available energy, in (1, inf). 10 is far above what a stable
    // leapfrog run reaches (its energy error is O((omega dt)^2)) and is reached within a few hundred steps by an
    // unstable one.
    double energy_growth_limit = 10.0;
    // J, >= 0: absolute slack added to the bound, for runs that start at rest with no work done yet.
    double energy_floor = 0.0;
    // s, >= 0: the caller's estimate of the critical step (0: unknown); the message suggests a fifth of it.
    double critical_step = 0.0;
    // m, > 0: particles beyond this distance from escape_centre stop the run (infinity: no domain check).
    double escape_radius = std::numeric_limits<double>::infinity();
    vec3 escape_centre = vec3::Zero();
};

// Translational plus rotational kinetic energy (J) of the stored velocities; fixed particles (inverse mass or
// inertia zero) carry none.
template <ParticleState S>
[[nodiscard]] double kinetic_energy(S& state) {
    auto v = state.velocities();
    auto inverse_mass = state.inverse_masses();
    const std::size_t n = std::ranges::size(v);
    double energy = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double im = static_cast<double>(inverse_mass[i]);
        if (im > 0.0) energy += 0.5 * v[i].squaredNorm() / im;
    }
    if constexpr (RotationalState<S>) {
        auto w = state.angular_velocities();
        auto inverse_inertia = state.inverse_inertias();
        for (std::size_t i = 0; i < n; ++i) {
            const double ii = static_cast<double>(inverse_inertia[i]);
            if (ii > 0.0) energy += 0.5 * w[i].squaredNorm() / ii;
        }
    }
    return energy;
}

class stability_guard {
public:
    explicit stability_guard(const stability_guard_params& p = {}) : p_(p) {
        if (!(p.energy_growth_limit > 1.0) || !std::isfinite(p.energy_growth_limit))
            throw invalid_parameter("energy_growth_limit", p.energy_growth_limit, "(1, inf)");
        require_non_negative("energy_floor", p.energy_floor);
        require_non_negative("critical_step", p.critical_step);
        if (!(p.escape_radius > 0.0)) throw invalid_parameter("escape_radius", p.escape_radius, "(0, inf]");
        if (!p.escape_centre.allFinite()) throw invalid_parameter("escape_centre", "must be finite");
    }

    [[nodiscard]] const stability_guard_params& parameters() const noexcept { return p_; }

    // Throws numerical_instability when the state fails a check. step: the step count (for the message); dt: the
    // current time step (s, > 0); available_energy: initial energy plus work put in so far (J, >= 0). Reads the
    // state only (non-const because the particle concepts are stated on mutable access).
    template <ParticleState S>
    void check(S& state, std::uint64_t step, double dt, double available_energy) const {
        require_positive("dt", dt);
        require_non_negative("available_energy", available_energy);
        auto x = state.positions();
        auto v = state.velocities();
        auto f = state.forces();
        const std::size_t n = std::ranges::size(x);
        // One pass that only asks whether anything is non-finite, in integer operations that vectorise; the
        // particle-by-particle pass that names the first offender runs only when it answers yes.
        bool suspect = any_non_finite(x) || any_non_finite(v) || any_non_finite(f);
        if constexpr (RotationalState<S>)
            suspect = suspect || any_non_finite(state.angular_velocities()) || any_non_finite(state.torques());
        if (suspect) {
            for (std::size_t i = 0; i < n; ++i) {
                check_finite(x[i], "position", "m", i, step, dt);
                check_finite(v[i], "velocity", "m/s", i, step, dt);
                check_finite(f[i], "force", "N", i, step, dt);
            }
            if constexpr (RotationalState<S>) {
                auto w = state.angular_velocities();
                auto t = state.torques();
                for (std::size_t i = 0; i < n; ++i) {
                    check_finite(w[i], "angular velocity", "rad/s", i, step, dt);
                    check_finite(t[i], "torque", "N m", i, step, dt);
                }
            }
        }
        if (std::isfinite(p_.escape_radius)) {
            const double limit2 = p_.escape_radius * p_.escape_radius;
            for (std::size_t i = 0; i < n; ++i) {
                const vec3 offset = x[i] - p_.escape_centre;
                if (offset.squaredNorm() > limit2)
                    fail("particle " + std::to_string(i) + " escaped the domain: it is " +
                             detail::format_number(offset.norm()) + " m from the centre, beyond escape_radius = " +
                             detail::format_number(p_.escape_radius) + " m",
                         step, dt);
            }
        }
        const double energy = kinetic_energy(state);
        const double bound = p_.energy_growth_limit * available_energy + p_.energy_floor;
        if (!(energy <= bound))
            fail("kinetic energy " + detail::format_number(energy) + " J exceeds " +
                     detail::format_number(p_.energy_growth_limit) + " x the available energy (" +
                     detail::format_number(available_energy) + " J, initial energy plus work put in) + " +
                     detail::format_number(p_.energy_floor) + " J",
                 step, dt);
    }

    // The step the messages suggest (s).
    [[nodiscard]] double suggested_step(double dt) const noexcept {
        return p_.critical_step > 0.0 ? 0.2 * p_.critical_step : 0.25 * dt;
    }

private:
    // True when a component of a vector of `values` is infinite or NaN: its exponent bits are all set.
    template <class Values>
    [[nodiscard]] static bool any_non_finite(const Values& values) noexcept {
        constexpr std::uint64_t exponent = 0x7ff0000000000000ULL;
        std::uint64_t worst = 0;
        for (const auto& value : values) {
            const vec3 c(value);
            for (int d = 0; d < 3; ++d) worst = std::max(worst, std::bit_cast<std::uint64_t>(c[d]) & exponent);
        }
        return worst == exponent;
    }

    void check_finite(const vec3& value, const char* what, const char* unit, std::size_t i, std::uint64_t step,
                      double dt) const {
        if (value.allFinite()) return;
        fail(std::string("non-finite ") + what + " of particle " + std::to_string(i) + " (" +
                 detail::format_number(value.x()) + ", " + detail::format_number(value.y()) + ", " +
                 detail::format_number(value.z()) + ") " + unit,
             step, dt);
    }

    [[noreturn]] void fail(const std::string& cause, std::uint64_t step, double dt) const {
        std::string advice = "try dt = " + detail::format_number(suggested_step(dt)) + " s";
        if (p_.critical_step > 0.0)
            advice += " (a fifth of the critical step estimate " + detail::format_number(p_.critical_step) + " s)";
        else
            advice += " (a quarter of the current step; no critical step estimate was given)";
        throw numerical_instability("numerical instability at step " + std::to_string(step) + " (dt = " +
                                    detail::format_number(dt) + " s): " + cause + "; the run was stopped; " + advice);
    }

    stability_guard_params p_;
};

}  // namespace agglo

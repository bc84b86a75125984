// Leapfrog (kick-drift) integration of translation and rotation of spheres, as in MUSEN:
//     v(t + dt/2) = v(t - dt/2) + dt F(t) / m,    x(t + dt) = x(t) + dt v(t + dt/2)
// and likewise w += dt M / I for the spin (spheres need no orientation). The very first step kicks by dt/2 only, so
// that velocities given at t = 0 become half-step velocities. Second order in dt for position-dependent forces.
// The step may change between steps (set_dt, for an adaptive rule such as integrate/stiffness_timestep.hpp): the
// kick after a change from dt_old to dt is (dt_old + dt) / 2, which spans from the old half step to the new one and
// keeps the scheme second order (the variable-step Stoermer-Verlet form).
// Velocity-dependent forces (damping, friction increments) see the stored velocities, which lag by dt/2: that is
// the usual DEM choice and is first order in the damping term only.
//
// The integrator knows nothing about forces: step() takes a callable that fills forces() (and torques()) of the
// state for its current positions; it zeroes them first. Fixed particles have inverse mass (and inertia) zero.
// Cost: O(N) per step besides the force call.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ranges>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/integrate/detail/leapfrog_avx2.hpp"

namespace agglo {

class leapfrog {
public:
    explicit leapfrog(double dt) : dt_(dt) { require_positive("dt", dt); }

    [[nodiscard]] double dt() const noexcept { return dt_; }
    // The step the next step() takes; the previous one is kept for its kick.
    void set_dt(double dt) {
        require_positive("dt", dt);
        dt_ = dt;
    }
    // The velocity increment of the next step() is kick() x F / m.
    [[nodiscard]] double kick() const noexcept { return steps_ == 0 ? 0.5 * dt_ : 0.5 * (previous_dt_ + dt_); }
    [[nodiscard]] double time() const noexcept { return time_; }
    [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
    // Continue a run from a checkpoint: the stored velocities are then already half-step ones.
    void restore(double time, std::uint64_t steps) noexcept {
        time_ = time;
        steps_ = steps;
        previous_dt_ = dt_;
    }
    // The same for a run whose step changed: `previous_dt` is the step that produced the stored state.
    void restore(double time, std::uint64_t steps, double previous_dt) {
        require_positive("previous_dt", previous_dt);
        time_ = time;
        steps_ = steps;
        previous_dt_ = previous_dt;
    }
    [[nodiscard]] double previous_dt() const noexcept { return previous_dt_; }

    template <ParticleState S, class ComputeForces>
    void step(S& state, ComputeForces&& compute_forces) {
        auto f = state.forces();
        const std::size_t n = std::ranges::size(f);
        // Translation and rotation in one pass each way (zeroing, then the kick and drift), so that a step reads
        // and writes each particle's state once.
        if constexpr (RotationalState<S>) {
            auto t = state.torques();
            for (std::size_t i = 0; i < n; ++i) {
                f[i].setZero();
                t[i].setZero();
            }
        } else {
            for (std::size_t i = 0; i < n; ++i) f[i].setZero();
        }
        compute_forces(state);

        const double kick = this->kick();
        auto x = state.positions();
        auto v = state.velocities();
        auto inv_m = state.inverse_masses();
        if constexpr (RotationalState<S>) {
            auto w = state.angular_velocities();
            auto t = state.torques();
            auto inv_i = state.inverse_inertias();
            std::size_t done = 0;
#if AGGLO_DETAIL_AVX2_VEC3
            if constexpr (detail::contiguous_vec3s<decltype(x)> && detail::contiguous_vec3s<decltype(v)> &&
                          detail::contiguous_vec3s<decltype(f)> && detail::contiguous_vec3s<decltype(w)> &&
                          detail::contiguous_vec3s<decltype(t)> && detail::contiguous_doubles<decltype(inv_m)> &&
                          detail::contiguous_doubles<decltype(inv_i)>)
                if (detail::avx2_runs())
                    done = detail::kick_drift_avx2<true>(
                        std::ranges::data(x)->data(), std::ranges::data(v)->data(), std::ranges::data(f)->data(),
                        std::ranges::data(inv_m), std::ranges::data(w)->data(), std::ranges::data(t)->data(),
                        std::ranges::data(inv_i), kick, dt_, n);
#endif
            for (std::size_t i = done; i < n; ++i) {
                v[i] += (kick * inv_m[i]) * f[i];
                x[i] += dt_ * v[i];
                w[i] += (kick * inv_i[i]) * t[i];
            }
        } else {
            std::size_t done = 0;
#if AGGLO_DETAIL_AVX2_VEC3
            if constexpr (detail::contiguous_vec3s<decltype(x)> && detail::contiguous_vec3s<decltype(v)> &&
                          detail::contiguous_vec3s<decltype(f)> && detail::contiguous_doubles<decltype(inv_m)>)
                if (detail::avx2_runs())
                    done = detail::kick_drift_avx2<false>(std::ranges::data(x)->data(), std::ranges::data(v)->data(),
                                                          std::ranges::data(f)->data(), std::ranges::data(inv_m),
                                                          nullptr, nullptr, nullptr, kick, dt_, n);
#endif
            for (std::size_t i = done; i < n; ++i) {
                v[i] += (kick * inv_m[i]) * f[i];
                x[i] += dt_ * v[i];
            }
        }
        time_ += dt_;
        previous_dt_ = dt_;
        ++steps_;
    }

private:
    double dt_;
    double previous_dt_ = dt_;
    double time_ = 0.0;
    std::uint64_t steps_ = 0;
};

}  // namespace agglo

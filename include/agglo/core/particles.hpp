// Reference particle containers, structure-of-arrays:
//   sphere_packing             centres and radii: what the microstructure algorithms produce and read (a SphereSet)
//   particle_state<Rotation>   the dynamic fields of a DEM scene (a ParticleState; with Rotation also a
//                              RotationalState). Without rotation it stores no spin, torque or inertia at all.
// Users need neither: every algorithm takes anything that models the concepts in concepts.hpp.
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

[[nodiscard]] constexpr double sphere_volume(double radius) noexcept {
    return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

struct sphere_packing {
    std::vector<vec3> centres;   // m
    std::vector<double> radii;   // m

    [[nodiscard]] std::size_t size() const noexcept { return radii.size(); }
    [[nodiscard]] const vec3& position(std::size_t i) const { return centres[i]; }
    [[nodiscard]] double radius(std::size_t i) const { return radii[i]; }

    void push_back(const vec3& centre, double radius) {
        centres.push_back(centre);
        radii.push_back(radius);
    }
    void reserve(std::size_t n) {
        centres.reserve(n);
        radii.reserve(n);
    }
    [[nodiscard]] double total_volume() const noexcept {
        double v = 0.0;
        for (double r : radii) v += sphere_volume(r);
        return v;
    }
};

namespace detail {
struct no_rotation_fields {};
struct rotation_fields {
    std::vector<vec3> w_;                 // angular velocities, rad/s
    std::vector<vec3> torque_;            // N m
    std::vector<double> inverse_inertia_;  // 1/(kg m^2)
};
}  // namespace detail

template <bool Rotation = true>
class particle_state : private std::conditional_t<Rotation, detail::rotation_fields, detail::no_rotation_fields> {
    using rotation_base = std::conditional_t<Rotation, detail::rotation_fields, detail::no_rotation_fields>;

public:
    static constexpr bool has_rotation = Rotation;

    particle_state() = default;

    // Solid spheres of uniform density (kg/m^3) at rest.
    particle_state(const sphere_packing& spheres, double density) {
        require_positive("density", density);
        resize(spheres.size());
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            x_[i] = spheres.centres[i];
            radius_[i] = spheres.radii[i];
            const double mass = density * sphere_volume(radius_[i]);
            inverse_mass_[i] = 1.0 / mass;
            if constexpr (Rotation) this->inverse_inertia_[i] = 1.0 / (0.4 * mass * radius_[i] * radius_[i]);
        }
    }

    void resize(std::size_t n) {
        x_.assign(n, vec3::Zero());
        v_.assign(n, vec3::Zero());
        f_.assign(n, vec3::Zero());
        inverse_mass_.assign(n, 0.0);
        radius_.assign(n, 0.0);
        if constexpr (Rotation) {
            this->w_.assign(n, vec3::Zero());
            this->torque_.assign(n, vec3::Zero());
            this->inverse_inertia_.assign(n, 0.0);
        }
    }

    [[nodiscard]] std::size_t size() const noexcept { return x_.size(); }

    std::span<vec3> positions() noexcept { return x_; }
    std::span<vec3> velocities() noexcept { return v_; }
    std::span<vec3> forces() noexcept { return f_; }
    std::span<double> inverse_masses() noexcept { return inverse_mass_; }
    std::span<double> radii() noexcept { return radius_; }
    std::span<const vec3> positions() const noexcept { return x_; }
    std::span<const vec3> velocities() const noexcept { return v_; }
    std::span<const vec3> forces() const noexcept { return f_; }
    std::span<const double> inverse_masses() const noexcept { return inverse_mass_; }
    std::span<const double> radii() const noexcept { return radius_; }

    std::span<vec3> angular_velocities() noexcept
        requires Rotation
    {
        return this->w_;
    }
    std::span<vec3> torques() noexcept
        requires Rotation
    {
        return this->torque_;
    }
    std::span<double> inverse_inertias() noexcept
        requires Rotation
    {
        return this->inverse_inertia_;
    }
    std::span<const vec3> angular_velocities() const noexcept
        requires Rotation
    {
        return this->w_;
    }
    std::span<const vec3> torques() const noexcept
        requires Rotation
    {
        return this->torque_;
    }
    std::span<const double> inverse_inertias() const noexcept
        requires Rotation
    {
        return this->inverse_inertia_;
    }

    // Sphere-set view (centres and radii), so geometric algorithms run on a DEM state directly.
    [[nodiscard]] const vec3& position(std::size_t i) const { return x_[i]; }
    [[nodiscard]] double radius(std::size_t i) const { return radius_[i]; }

private:
    std::vector<vec3> x_, v_, f_;
    std::vector<double> inverse_mass_, radius_;
};

static_assert(SphereSet<sphere_packing>);
static_assert(RotationalState<particle_state<true>>);
static_assert(ParticleState<particle_state<false>> && !RotationalState<particle_state<false>>);

}  // namespace agglo

// The concepts through which algorithms see particles, in two tiers.
//
// Geometry (kd-tree, packing input, graphs, calibration, fragments) reads positions and radii one particle at a time
// through agglo::sphere_access (particle_traits.hpp): PointSet, SphereSet.
//
// Dynamics (forces, integration) writes whole fields, so it asks for mutable random-access ranges:
//     positions(), velocities(), forces()         ranges whose elements bind to agglo::vec3&      (m, m/s, N)
//     inverse_masses()                              a range of double, 0 for a fixed particle        (1/kg)
// and RotationalState adds
//     angular_velocities(), torques()              ranges of agglo::vec3&                           (rad/s, N m)
//     inverse_inertias()                            a range of double, 0 for a particle that cannot turn (1/(kg m^2))
// A std::span over structure-of-arrays storage fits, and so does std::views::transform(aos, &grain::velocity) over a
// user's array of structs: no copy is made either way.
#pragma once

#include <concepts>
#include <cstddef>
#include <ranges>
#include <type_traits>

#include "agglo/core/particle_traits.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

template <class T>
concept PointSet = requires(const T& s, std::size_t i) {
    { sphere_access<T>::size(s) } -> std::convertible_to<std::size_t>;
    { sphere_access<T>::position(s, i) } -> std::convertible_to<vec3>;
};

template <class T>
concept SphereSet = PointSet<T> && requires(const T& s, std::size_t i) {
    { sphere_access<T>::radius(s, i) } -> std::convertible_to<double>;
};

template <class R>
concept Vec3Field = std::ranges::random_access_range<R> && std::ranges::sized_range<R> &&
                    std::is_same_v<std::ranges::range_reference_t<R>, vec3&>;

template <class R>
concept ScalarField = std::ranges::random_access_range<R> && std::ranges::sized_range<R> &&
                      std::convertible_to<std::ranges::range_reference_t<R>, double>;

template <class S>
concept ParticleState = requires(S& s) {
    { s.positions() } -> Vec3Field;
    { s.velocities() } -> Vec3Field;
    { s.forces() } -> Vec3Field;
    { s.inverse_masses() } -> ScalarField;
};

template <class S>
concept RotationalState = ParticleState<S> && requires(S& s) {
    { s.angular_velocities() } -> Vec3Field;
    { s.torques() } -> Vec3Field;
    { s.inverse_inertias() } -> ScalarField;
};

// Readable diagnosis for a type that is meant to be a sphere set but is not: call from a static_assert context.
template <class T>
constexpr bool check_sphere_set() {
    static_assert(requires(const T& s) { sphere_access<T>::size(s); },
                  "agglo: this type is not a sphere set: give it a member size() or specialise agglo::sphere_access");
    static_assert(requires(const T& s, std::size_t i) { sphere_access<T>::position(s, i); },
                  "agglo: this type is not a sphere set: sphere_access<T>::position(s, i) must return an agglo::vec3");
    static_assert(requires(const T& s, std::size_t i) { sphere_access<T>::radius(s, i); },
                  "agglo: this type is not a sphere set: sphere_access<T>::radius(s, i) must return the radius (m)");
    return true;
}

}  // namespace agglo

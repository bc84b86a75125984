// The customisation point through which geometric algorithms read a user's spheres, one sphere at a time, without
// copying them (the model is nanoflann's dataset adaptor and ArborX's AccessTraits).
//
// A type is a sphere set when agglo::sphere_access<T> provides
//     static std::size_t size(const T&);
//     static agglo::vec3 position(const T&, std::size_t i);   // centre, m
//     static double      radius(const T&, std::size_t i);     // m
// The primary template below supplies these for any type with members size(), position(i) and radius(i), such as
// agglo::sphere_packing. For anything else (an array of structs, separate x/y/z arrays) specialise sphere_access:
//
//     template <> struct agglo::sphere_access<my_grains> {
//         static std::size_t size(const my_grains& g) { return g.n; }
//         static agglo::vec3 position(const my_grains& g, std::size_t i) { return {g.x[i], g.y[i], g.z[i]}; }
//         static double radius(const my_grains& g, std::size_t i) { return g.r[i]; }
//     };
// A point set needs only size() and position().
#pragma once

#include <cstddef>

#include "agglo/core/vec.hpp"

namespace agglo {

template <class T>
struct sphere_access {
    static std::size_t size(const T& s)
        requires requires { s.size(); }
    {
        return static_cast<std::size_t>(s.size());
    }
    static vec3 position(const T& s, std::size_t i)
        requires requires { s.position(i); }
    {
        return s.position(i);
    }
    static double radius(const T& s, std::size_t i)
        requires requires { s.radius(i); }
    {
        return s.radius(i);
    }
};

template <class T>
[[nodiscard]] std::size_t sphere_count(const T& s) {
    return sphere_access<T>::size(s);
}
template <class T>
[[nodiscard]] vec3 sphere_position(const T& s, std::size_t i) {
    return sphere_access<T>::position(s, i);
}
template <class T>
[[nodiscard]] double sphere_radius(const T& s, std::size_t i) {
    return sphere_access<T>::radius(s, i);
}

}  // namespace agglo

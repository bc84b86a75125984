// The sampling domain W of an agglomerate (paper section 2.1.1): the region in which primary particles are placed
// and into which the packing algorithms push them back.
//
// A type is a Domain when it offers, for a point p (m) and an agglo::rng g,
//     bool   contains(p)   whether p lies in W (the closed set: boundary points are inside)
//     vec3   project(p)    the point of W nearest to p; p itself when contains(p). The result must satisfy
//                          contains() exactly, in floating point, since the packing relies on it
//     double volume()      vol W (m^3)
//     aabb   bounds()      an axis-aligned box enclosing W
//     vec3   sample(g)     a point uniform in W that satisfies contains()
// Containment convention: W constrains sphere CENTRES, not whole spheres. The paper defines the packing density as
// particle volume / vol W; with whole spheres inside W the value eta = 0.56 would be out of reach for r1 = 0.5 mm in
// r = 4 mm, because the shell of width r1 under the surface cannot be filled densely. So spheres near the boundary
// stick out of W by up to their radius, and vol W is the reference volume of every density reported.
//
// ball_domain.hpp models the paper's W = B(o, r). A box, cylinder or ellipsoid drops in as one more small value type
// with these five members; for shapes without a closed-form sampler, rejection from bounds() is the usual choice.
#pragma once

#include <concepts>

#include "agglo/core/random.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

// Axis-aligned box [lo, hi] (m).
struct aabb {
    vec3 lo = vec3::Zero();
    vec3 hi = vec3::Zero();
};

template <class D>
concept Domain = requires(const D& d, const vec3& p, rng& g) {
    { d.contains(p) } -> std::convertible_to<bool>;
    { d.project(p) } -> std::convertible_to<vec3>;
    { d.volume() } -> std::convertible_to<double>;
    { d.bounds() } -> std::convertible_to<aabb>;
    { d.sample(g) } -> std::convertible_to<vec3>;
};

}  // namespace agglo

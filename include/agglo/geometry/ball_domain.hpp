// The ball B(centre, radius): the paper's sampling domain W = B(o, r) of a spherical agglomerate (section 2.1.1).
// A Domain (domain.hpp): sphere centres lie in the ball. Cost: O(1) per call; sample() draws 6/pi ~ 1.9 candidate
// points on average (rejection from the enclosing cube).
#pragma once

#include <cmath>
#include <numbers>

#include "agglo/core/error.hpp"
#include "agglo/core/random.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/geometry/domain.hpp"

namespace agglo {

class ball_domain {
public:
    // centre (m, finite), radius (m, > 0).
    ball_domain(const vec3& centre, double radius) : centre_(centre), radius_(radius), radius_sq_(radius * radius) {
        require_positive("radius", radius);
        if (!centre.allFinite()) throw invalid_parameter("centre", "must be finite");
    }

    [[nodiscard]] const vec3& centre() const noexcept { return centre_; }
    [[nodiscard]] double radius() const noexcept { return radius_; }

    [[nodiscard]] bool contains(const vec3& p) const noexcept { return (p - centre_).squaredNorm() <= radius_sq_; }

    // Radial projection onto the sphere. Rounding may leave the scaled point an ulp outside, so the factor is pulled
    // in until contains() holds; the centre itself is the last resort (only for a centre huge against the radius).
    [[nodiscard]] vec3 project(const vec3& p) const noexcept {
        const vec3 d = p - centre_;
        const double dist_sq = d.squaredNorm();
        if (dist_sq <= radius_sq_) return p;
        double scale = radius_ / std::sqrt(dist_sq);
        for (int attempt = 0; attempt < 8; ++attempt) {
            const vec3 q = centre_ + scale * d;
            if (contains(q)) return q;
            scale *= 1.0 - 0x1.0p-50 * static_cast<double>(1 << (2 * attempt));
        }
        return centre_;
    }

    [[nodiscard]] double volume() const noexcept { return 4.0 / 3.0 * std::numbers::pi * radius_ * radius_ * radius_; }

    [[nodiscard]] aabb bounds() const noexcept {
        return {centre_ - vec3::Constant(radius_), centre_ + vec3::Constant(radius_)};
    }

    // Rejection from the enclosing cube, testing the final point, so the result always satisfies contains().
    [[nodiscard]] vec3 sample(rng& g) const noexcept {
        for (;;) {
            const vec3 q = centre_ + radius_ * vec3(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
            if (contains(q)) return q;
        }
    }

private:
    vec3 centre_;
    double radius_, radius_sq_;
};

static_assert(Domain<ball_domain>);

}  // namespace agglo

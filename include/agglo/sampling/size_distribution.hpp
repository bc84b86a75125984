// Primary-particle radius distributions (paper section 2.1.1).
//
//   two_point_radius_distribution   radius r1 with probability p, r2 otherwise, where p follows from the volume
//                                   mixing ratio a by Eq. (1): a = p v1 / (p v1 + (1 - p) v2), so
//                                   p = a v2 / (a v2 + (1 - a) v1) with v_i = 4/3 pi r_i^3.
//   discrete_radius_distribution    any finite set of radii with number probabilities.
//   sample_mixing_ratio             a ~ U(0, 1), as the paper draws one per agglomerate.
// Every distribution is a callable double(agglo::rng&) (a RadiusSampler) and reports its mean volume.
// Cost: O(1) per draw (O(log k) for k discrete radii).
#pragma once

#include <algorithm>
#include <concepts>
#include <cstddef>
#include <numeric>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/random.hpp"

namespace agglo {

template <class S>
concept RadiusSampler = requires(const S& s, rng& g) {
    { s(g) } -> std::convertible_to<double>;
};

// Eq. (1): volume fraction a of the large spheres from their number fraction p.
[[nodiscard]] inline double mixing_ratio_from_number_fraction(double p, double r1, double r2) {
    require_closed("number_fraction", p, 0.0, 1.0);
    require_positive("r1", r1);
    require_positive("r2", r2);
    const double v1 = sphere_volume(r1), v2 = sphere_volume(r2);
    return p * v1 / (p * v1 + (1.0 - p) * v2);
}

// Eq. (1) inverted: number fraction p of the large spheres from the volume mixing ratio a.
[[nodiscard]] inline double number_fraction_from_mixing_ratio(double a, double r1, double r2) {
    require_closed("mixing_ratio", a, 0.0, 1.0);
    require_positive("r1", r1);
    require_positive("r2", r2);
    const double v1 = sphere_volume(r1), v2 = sphere_volume(r2);
    return a * v2 / (a * v2 + (1.0 - a) * v1);
}

class two_point_radius_distribution {
public:
    // r1 > r2 > 0 (m), a in [0, 1] the volume fraction of r1-spheres.
    two_point_radius_distribution(double r1, double r2, double mixing_ratio) : r1_(r1), r2_(r2), a_(mixing_ratio) {
        require_positive("r2", r2);
        if (!(r1 > r2)) throw invalid_parameter("r1", r1, "(r2, inf) with r2 = " + detail::format_number(r2));
        p_ = number_fraction_from_mixing_ratio(mixing_ratio, r1, r2);
    }

    double operator()(rng& g) const noexcept { return g.uniform() < p_ ? r1_ : r2_; }

    [[nodiscard]] double large_radius() const noexcept { return r1_; }
    [[nodiscard]] double small_radius() const noexcept { return r2_; }
    [[nodiscard]] double mixing_ratio() const noexcept { return a_; }
    [[nodiscard]] double number_fraction_large() const noexcept { return p_; }
    [[nodiscard]] double max_radius() const noexcept { return p_ > 0.0 ? r1_ : r2_; }
    [[nodiscard]] double min_radius() const noexcept { return p_ < 1.0 ? r2_ : r1_; }
    [[nodiscard]] double mean_volume() const noexcept {
        return p_ * sphere_volume(r1_) + (1.0 - p_) * sphere_volume(r2_);
    }

private:
    double r1_, r2_, a_, p_ = 0.0;
};

class discrete_radius_distribution {
public:
    // radii (m, > 0) drawn with the given number probabilities (>= 0, normalised here, not all zero).
    discrete_radius_distribution(std::vector<double> radii, std::vector<double> probabilities)
        : radii_(std::move(radii)), cumulative_(std::move(probabilities)) {
        if (radii_.empty() || radii_.size() != cumulative_.size())
            throw invalid_parameter("probabilities", "needs one probability per radius and at least one radius");
        for (double r : radii_) require_positive("radius", r);
        for (double w : cumulative_) require_non_negative("probability", w);
        std::partial_sum(cumulative_.begin(), cumulative_.end(), cumulative_.begin());
        const double total = cumulative_.back();
        if (!(total > 0.0)) throw invalid_parameter("probabilities", "must not all be zero");
        for (double& c : cumulative_) c /= total;
        cumulative_.back() = 1.0;
    }

    double operator()(rng& g) const noexcept {
        const double u = g.uniform();
        const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), u);
        return radii_[std::min<std::size_t>(static_cast<std::size_t>(it - cumulative_.begin()), radii_.size() - 1)];
    }

    [[nodiscard]] double probability(std::size_t k) const noexcept {
        return cumulative_[k] - (k == 0 ? 0.0 : cumulative_[k - 1]);
    }
    [[nodiscard]] double max_radius() const noexcept { return *std::max_element(radii_.begin(), radii_.end()); }
    [[nodiscard]] double min_radius() const noexcept { return *std::min_element(radii_.begin(), radii_.end()); }
    [[nodiscard]] double mean_volume() const noexcept {
        double v = 0.0;
        for (std::size_t k = 0; k < radii_.size(); ++k) v += probability(k) * sphere_volume(radii_[k]);
        return v;
    }

private:
    std::vector<double> radii_, cumulative_;
};

// The paper's two-stage model draws a ~ U(0, 1) first.
[[nodiscard]] inline double sample_mixing_ratio(rng& g) noexcept { return g.uniform(); }

}  // namespace agglo

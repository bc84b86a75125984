// Running mean and standard deviation by Welford's algorithm (numerically stable in one pass), with count, minimum
// and maximum. The standard deviation is the sample one (n - 1), as for the paper's Figures 4 and 5. Cost: O(1)
// per value.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace agglo {

class summary_statistics {
public:
    void add(double x) noexcept {
        ++n_;
        const double delta = x - mean_;
        mean_ += delta / static_cast<double>(n_);
        m2_ += delta * (x - mean_);
        min_ = std::min(min_, x);
        max_ = std::max(max_, x);
    }

    [[nodiscard]] std::size_t count() const noexcept { return n_; }
    [[nodiscard]] double mean() const noexcept { return n_ ? mean_ : std::numeric_limits<double>::quiet_NaN(); }
    [[nodiscard]] double variance() const noexcept {
        return n_ > 1 ? m2_ / static_cast<double>(n_ - 1) : (n_ == 1 ? 0.0 : std::numeric_limits<double>::quiet_NaN());
    }
    [[nodiscard]] double sd() const noexcept { return std::sqrt(variance()); }
    // Standard error of the mean.
    [[nodiscard]] double sem() const noexcept { return n_ ? sd() / std::sqrt(static_cast<double>(n_)) : variance(); }
    [[nodiscard]] double min() const noexcept { return min_; }
    [[nodiscard]] double max() const noexcept { return max_; }

private:
    std::size_t n_ = 0;
    double mean_ = 0.0, m2_ = 0.0;
    double min_ = std::numeric_limits<double>::infinity(), max_ = -std::numeric_limits<double>::infinity();
};

}  // namespace agglo

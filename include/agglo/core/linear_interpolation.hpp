// y(u) by linear interpolation in a sampled function (x increasing), for recorded force-displacement curves.
// NaN where u lies outside [x.front(), x.back()] or there are no samples, so that a caller decides what a curve that
// does not reach u means. Cost: O(log n).
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

namespace agglo {

[[nodiscard]] inline double interpolate_linear(const std::vector<double>& x, const std::vector<double>& y, double u) {
    if (x.empty() || u < x.front() || u > x.back()) return std::numeric_limits<double>::quiet_NaN();
    const auto k = static_cast<std::size_t>(std::lower_bound(x.begin(), x.end(), u) - x.begin());
    if (x[k] == u) return y[k];
    const double t = (u - x[k - 1]) / (x[k] - x[k - 1]);
    return y[k - 1] + t * (y[k] - y[k - 1]);
}

}  // namespace agglo

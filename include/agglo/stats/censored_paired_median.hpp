// The median of paired differences when some differences are known only to lie in an interval, with the exact sign
// test and a distribution-free confidence interval for the population median.
//
// Why: a compression that does not break by its last deformation F has a deformation at breakage above F (it is
// right-censored). A paired comparison of the runs that both broke then conditions on the outcome: it leaves out
// exactly the pairs in which one setting breaks and the other does not, which is where a bias towards early (or
// late) breakage shows most, and that bias reappears as a separate excess in the share that breaks. With the
// censored values as intervals every pair counts, and the two are one statistic.
//
// Each difference d_i lies in [lo_i, hi_i] (lo_i == hi_i when it is known). Then
//   - the sample median lies between the median of the lo_i and the median of the hi_i;
//   - with k the largest integer such that P(B <= k - 1) <= (1 - confidence) / 2, B ~ Binomial(n, 1/2), the
//     interval [lo_(k), hi_(n-k+1)] of order statistics covers the population median with at least the given
//     confidence whatever the distribution (the classic order-statistic interval, e.g. Conover, "Practical
//     nonparametric statistics", section 3.2; lo_(k) <= d_(k) and hi_(n-k+1) >= d_(n-k+1) keep it conservative);
//   - the sign test counts the differences known to be below and above zero, and gives the exact two-sided
//     p-value of as lopsided a split under a median of zero (pairs whose sign is not known are left out).
// Cost: O(n log n).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo {

// A value known to lie in [lo, hi]; lo == hi when it is known exactly; an infinite end where it is unbounded.
struct value_interval {
    double lo, hi;
};

// The interval of the relative difference c / r - 1 of two positive quantities known to lie in the intervals c
// and r. An unbroken run's deformation at breakage is {F, inf}.
[[nodiscard]] inline value_interval relative_difference(value_interval candidate, value_interval reference) {
    if (!(candidate.lo > 0.0 && reference.lo > 0.0 && candidate.lo <= candidate.hi && reference.lo <= reference.hi))
        throw invalid_parameter("relative_difference interval", candidate.lo <= 0.0 ? candidate.lo : reference.lo,
                                "0 < lo <= hi");
    return {candidate.lo / reference.hi - 1.0, candidate.hi / reference.lo - 1.0};
}

struct censored_median {
    std::size_t count = 0;               // differences
    std::size_t below = 0, above = 0;    // known to be below / above zero
    double median_lo = std::numeric_limits<double>::quiet_NaN(), median_hi = median_lo;  // the sample median's range
    double ci_lo = -std::numeric_limits<double>::infinity(), ci_hi = std::numeric_limits<double>::infinity();
    double sign_test_p = 1.0;            // two-sided, exact
};

namespace detail {

// P(B <= k) for B ~ Binomial(n, 1/2), summed in logarithms so that large n does not underflow 2^-n.
[[nodiscard]] inline double binomial_half_cdf(std::size_t k, std::size_t n) {
    if (k >= n) return 1.0;
    const double log_half_n = static_cast<double>(n) * std::log(0.5);
    const double ln_n_fact = std::lgamma(static_cast<double>(n) + 1.0);
    double sum = 0.0;
    for (std::size_t i = 0; i <= k; ++i)
        sum += std::exp(ln_n_fact - std::lgamma(static_cast<double>(i) + 1.0) -
                        std::lgamma(static_cast<double>(n - i) + 1.0) + log_half_n);
    return std::min(sum, 1.0);
}

[[nodiscard]] inline double sorted_median(const std::vector<double>& v) {
    const std::size_t n = v.size();
    return 0.5 * (v[(n - 1) / 2] + v[n / 2]);
}

}  // namespace detail

// confidence in (0, 1); with too few differences for it (n < 6 at 0.95) the interval is unbounded.
[[nodiscard]] inline censored_median median_of_intervals(const std::vector<value_interval>& differences,
                                                         double confidence = 0.95) {
    if (!(confidence > 0.0 && confidence < 1.0)) throw invalid_parameter("confidence", confidence, "(0, 1)");
    censored_median m;
    m.count = differences.size();
    if (differences.empty()) return m;
    std::vector<double> lo, hi;
    lo.reserve(m.count);
    hi.reserve(m.count);
    for (const auto& d : differences) {
        if (std::isnan(d.lo) || std::isnan(d.hi) || d.lo > d.hi)
            throw invalid_parameter("difference interval", d.lo, "lo <= hi, neither NaN");
        lo.push_back(d.lo);
        hi.push_back(d.hi);
        m.below += d.hi < 0.0;
        m.above += d.lo > 0.0;
    }
    std::sort(lo.begin(), lo.end());
    std::sort(hi.begin(), hi.end());
    m.median_lo = detail::sorted_median(lo);
    m.median_hi = detail::sorted_median(hi);
    const double tail = 0.5 * (1.0 - confidence);
    std::size_t k = 0;  // 1-based rank of the interval's lower end; 0: none reaches the confidence
    while (k + 1 <= m.count / 2 && detail::binomial_half_cdf(k, m.count) <= tail) ++k;
    if (k > 0) {
        m.ci_lo = lo[k - 1];
        m.ci_hi = hi[m.count - k];
    }
    const std::size_t signed_count = m.below + m.above;
    if (signed_count > 0)
        m.sign_test_p = std::min(1.0, 2.0 * detail::binomial_half_cdf(std::min(m.below, m.above), signed_count));
    return m;
}

}  // namespace agglo

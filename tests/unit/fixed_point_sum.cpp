#include <catch2/catch.hpp>

#include <agglo/core/fixed_point_sum.hpp>
#include <agglo/core/random.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace {
// Terms like a wall's contact forces: both signs, over twelve decades (1e-9 to 1e3 N).
std::vector<double> forces(std::size_t n, std::uint64_t seed) {
    agglo::rng g(seed);
    std::vector<double> terms(n);
    for (double& t : terms) t = (g.uniform() < 0.5 ? -1.0 : 1.0) * std::pow(10.0, g.uniform(-9.0, 3.0));
    return terms;
}
double sum_of(const std::vector<double>& terms) {
    agglo::fixed_point_sum s;
    for (const double t : terms) s.add(t);
    return s.value();
}
}  // namespace

TEST_CASE("fixed_point_sum: the same bits in any order and for any split, within 2^-79 per term of the exact sum") {
    std::vector<double> terms = forces(1000, 7);
    const double forward = sum_of(terms);
    // The exact sum to within a few units of 2^-79 per term: in long double (64-bit significand), largest first.
    std::vector<double> by_size = terms;
    std::sort(by_size.begin(), by_size.end(), [](double a, double b) { return std::abs(a) > std::abs(b); });
    long double reference = 0.0L;
    for (const double t : by_size) reference += t;
    // Each term is cut by under 2^-79, the sum read back rounded to half an ulp, and the reference's own error is
    // under 1000 additions of half a long-double ulp of its partial sums (below 2e3 N): 1000 x 2^-64 x 2e3.
    const double tolerance = 1000 * 0x1p-79 + 0.5 * std::abs(forward) * 0x1p-52 + 1000 * 2e3 * 0x1p-64;
    CHECK(std::abs(forward - static_cast<double>(reference)) <= tolerance);
    agglo::rng shuffle(11);
    for (int trial = 0; trial < 5; ++trial) {
        for (std::size_t i = terms.size() - 1; i > 0; --i) std::swap(terms[i], terms[shuffle.below(i + 1)]);
        CHECK(sum_of(terms) == forward);
        // Split at a random point between two partial sums, as threads would, then added.
        const std::size_t cut = shuffle.below(terms.size());
        agglo::fixed_point_sum a, b;
        for (std::size_t i = 0; i < cut; ++i) a.add(terms[i]);
        for (std::size_t i = cut; i < terms.size(); ++i) b.add(terms[i]);
        b.add(a);
        CHECK(b.value() == forward);
    }
    // A double sum of the same terms depends on the order (so the test would fail without the fixed point).
    double ascending = 0.0, descending = 0.0;
    std::sort(terms.begin(), terms.end());
    for (const double t : terms) ascending += t;
    for (auto it = terms.rbegin(); it != terms.rend(); ++it) descending += *it;
    CHECK(ascending != descending);
}

TEST_CASE("fixed_point_sum: a term and its negative cancel exactly, small terms keep 2^-79, and the range is checked") {
    agglo::fixed_point_sum s;
    s.add(1e-20);
    s.add(-1e-20);
    CHECK(s.value() == 0.0);
    s.add(0x1p-70);
    CHECK(s.value() == 0x1p-70);  // a power of two above the unit is exact
    s.clear();
    s.add(-3.0 * 0x1p-79);
    CHECK(s.value() == -3.0 * 0x1p-79);
    CHECK(agglo::fixed_point_sum::is_addable(7e13));
    CHECK_FALSE(agglo::fixed_point_sum::is_addable(7.1e13));
    CHECK_FALSE(agglo::fixed_point_sum::is_addable(std::nan("")));
    CHECK_FALSE(agglo::fixed_point_sum::is_addable(-INFINITY));
}

// The idle-particle and displacement scans (core/detail/flag_scan.hpp, core/detail/displacement_scan.hpp) against
// the loops they stand in for: every index visited, in order; the same answer as the scalar test for displacements
// within an ulp or two of the allowance, for each tail length, with the SIMD copy and without.
#include <catch2/catch.hpp>

#include <agglo/core/detail/displacement_scan.hpp>
#include <agglo/core/detail/flag_scan.hpp>
#include <agglo/core/random.hpp>
#include <agglo/core/vec.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

namespace {
using agglo::vec3;

// The scalar test of every caller: |x - reference|^2 against the particle's own allowance.
bool scalar_any(const std::vector<vec3>& x, const std::vector<vec3>& reference, const std::vector<double>& allowed2) {
    for (std::size_t i = 0; i < x.size(); ++i)
        if ((x[i] - reference[i]).squaredNorm() > allowed2[i]) return true;
    return false;
}

bool scanned_any(const std::vector<vec3>& x, const std::vector<vec3>& reference, const std::vector<double>& allowed2,
                 double common2) {
    return !x.empty() && agglo::detail::any_moved_beyond(x.data()->data(), reference.data()->data(), x.size(), common2,
                                                         [&](std::size_t i) {
                                                             return (x[i] - reference[i]).squaredNorm() > allowed2[i];
                                                         });
}

void pin(std::optional<agglo::detail::simd_isa> copy) {
#if AGGLO_DETAIL_SIMD_DISPATCH
    agglo::detail::pinned_simd_isa() = copy;
#else
    (void)copy;
#endif
}

std::vector<std::optional<agglo::detail::simd_isa>> copies() {
#if AGGLO_DETAIL_SIMD_DISPATCH
    return {agglo::detail::simd_isa::build, std::nullopt};
#else
    return {std::nullopt};
#endif
}
}  // namespace

TEST_CASE("the flag scan visits every index with a flag set in either array, in ascending order") {
    agglo::rng g(5);
    for (std::size_t n : {0, 1, 7, 8, 9, 16, 31, 100, 1001}) {
        for (const double density : {0.0, 0.01, 0.2, 1.0}) {
            std::vector<unsigned char> a(n), b(n);
            for (std::size_t i = 0; i < n; ++i) {
                a[i] = g.uniform() < density ? static_cast<unsigned char>(1 + (i % 255)) : 0;
                b[i] = g.uniform() < density ? 1 : 0;
            }
            std::vector<std::size_t> expected_a, expected_ab, seen_a, seen_ab;
            for (std::size_t i = 0; i < n; ++i) {
                if (a[i] != 0) expected_a.push_back(i);
                if (a[i] != 0 || b[i] != 0) expected_ab.push_back(i);
            }
            agglo::detail::for_each_flagged(a.data(), nullptr, n, [&](std::size_t i) { seen_a.push_back(i); });
            agglo::detail::for_each_flagged(a.data(), b.data(), n, [&](std::size_t i) { seen_ab.push_back(i); });
            CHECK(seen_a == expected_a);
            CHECK(seen_ab == expected_ab);
        }
    }
}

TEST_CASE("the displacement scan answers as the scalar test does, at an ulp from the allowance") {
    // Displacements of the length of the allowance moved by -2 to +2 ulps, in random directions,
    // the rest well inside; some particles with wider allowances of their own. Every n from 0 to 13 covers the
    // groups of four and each scalar tail; the particle that decides is put at each place in turn.
    agglo::rng g(17);
    const double common = 3.7e-6, common2 = common * common;
    std::size_t decided_yes = 0, decided_no = 0;
    for (const auto copy : copies()) {
        pin(copy);
        for (std::size_t n = 0; n <= 13; ++n)
            for (std::size_t at = 0; at < std::max<std::size_t>(n, 1); ++at)
                for (int trial = 0; trial < 40; ++trial) {
                    std::vector<vec3> reference(n), x(n);
                    std::vector<double> allowed2(n, common2);
                    for (std::size_t i = 0; i < n; ++i) {
                        reference[i] = vec3(g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3));
                        if (g.uniform() < 0.2) allowed2[i] = common2 * g.uniform(1.0, 9.0);
                        // Inside, but often past the common allowance over sqrt(3) in one coordinate.
                        const vec3 direction = g.in_unit_ball().normalized();
                        x[i] = reference[i] + g.uniform(0.0, 0.99) * std::sqrt(common2) * direction;
                    }
                    if (n > 0) {
                        // The deciding particle: its squared displacement within ulps of its own allowance.
                        const vec3 direction = g.in_unit_ball().normalized();
                        double length = std::sqrt(allowed2[at]);
                        const int ulps = static_cast<int>(g.uniform(-2.5, 2.5));
                        for (int k = 0; k < std::abs(ulps); ++k)
                            length = std::nextafter(length, ulps > 0 ? 1.0 : 0.0);
                        x[at] = reference[at] + length * direction;
                    }
                    const bool expected = scalar_any(x, reference, allowed2);
                    (expected ? decided_yes : decided_no) += 1;
                    CHECK(scanned_any(x, reference, allowed2, common2) == expected);
                }
        pin(std::nullopt);
    }
    // Both answers occur often: the cases sit on the boundary.
    CHECK(decided_yes > 500);
    CHECK(decided_no > 500);
}

TEST_CASE("the displacement scan, as the scalar test, never reports a NaN displacement") {
    for (const auto copy : copies()) {
        pin(copy);
        for (std::size_t n : {2, 4, 5, 9}) {
            std::vector<vec3> reference(n, vec3::Zero()), x(n, vec3::Zero());
            const std::vector<double> allowed2(n, 1e-12);
            x[n - 1].y() = std::numeric_limits<double>::quiet_NaN();
            CHECK_FALSE(scalar_any(x, reference, allowed2));
            CHECK_FALSE(scanned_any(x, reference, allowed2, 1e-12));
            x[0].x() = 2e-6;  // and one that did move beyond it is still found
            CHECK(scalar_any(x, reference, allowed2));
            CHECK(scanned_any(x, reference, allowed2, 1e-12));
        }
        pin(std::nullopt);
    }
}

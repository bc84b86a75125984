// Per-bond state of solid bonds (bonds/solid_bond.hpp), structure of arrays so that the force loop of
// forces/bond_forces.hpp runs over contiguous doubles and vectorises: the particle pair (i, j), bond radius R_b,
// reference length L0, the centre-to-centre vector at the last evaluation and its inverse length (to turn the stored
// loads with the bond and to take the displacement increment), the stored shear force and bending moment (vectors
// normal to the bond axis) and the twisting moment (a signed scalar about the axis, which is all a moment along the
// axis needs). All loads are those acting on particle i; particle j receives the opposite force and moment.
//
// The arrays hold the intact bonds only, in creation order: broken bonds are removed by a stable compaction after the
// step that broke them, and original_index(k) maps back to the creation index. Every break is logged (breaks()).
// Creation from a point set: L0 = |x_i - x_j| at creation. Cost: O(bonds) to create; O(intact bonds) per compaction.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <ranges>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

enum class bond_break_criterion : std::uint8_t {
    // The normal-stress criterion reached sigma_c (checked first when both are reached): sigma = F_n / A + |M_bend|
    // R_b / I, or with bond_failure::musen_2020 its offset form, which with compressive_break a compressed bond
    // meets too (solid_bond.hpp).
    tensile = 1,
    shear = 2,  // the shear criterion reached tau_c: tau = |F_t| / A + |M_twist| R_b / J, or its musen_2020 form
};

struct bond_break {
    double time;                     // s, the time of the positions at which the bond broke
    std::size_t bond;                // the bond's index in creation order
    std::size_t i, j;                // its particles, as created
    bond_break_criterion criterion;  // which strength was reached
    double released_energy;          // J, the elastic energy the bond stored when it broke
};

namespace detail {
struct bond_state_access;

// The two particle indices of a pair given as a struct with members i and j (agglo::bond), or as anything that
// destructures into two (std::pair, std::array).
template <class Pair>
std::pair<std::size_t, std::size_t> bond_ends(const Pair& pair) {
    if constexpr (requires { pair.i; pair.j; }) {
        return {static_cast<std::size_t>(pair.i), static_cast<std::size_t>(pair.j)};
    } else {
        const auto& [i, j] = pair;
        return {static_cast<std::size_t>(i), static_cast<std::size_t>(j)};
    }
}
}  // namespace detail

class bond_state {
public:
    bond_state() = default;

    // Bonds between the pairs of `points` (each element of `pairs` has members i and j, or destructures into two
    // particle indices as std::pair and std::array do) with radii `bond_radii` (m, one per pair). L0 is the current
    // centre distance.
    template <PointSet P, std::ranges::input_range Pairs, std::ranges::input_range Radii>
    bond_state(const P& points, const Pairs& pairs, const Radii& bond_radii) {
        const std::size_t n = checked_count(points);
        auto radius = std::ranges::begin(bond_radii);
        const auto radius_end = std::ranges::end(bond_radii);
        for (const auto& pair : pairs) {
            if (radius == radius_end) throw invalid_parameter("bond_radii", "fewer radii than pairs");
            const auto [i, j] = detail::bond_ends(pair);
            add(points, n, i, j, static_cast<double>(*radius));
            ++radius;
        }
        if (radius != radius_end) throw invalid_parameter("bond_radii", "more radii than pairs");
        break_code_.resize(size());
    }

    // The paper's rule (section 2.1): R_b = radius_factor * min(r_i, r_j), radius_factor = k_b in (0, 1].
    template <SphereSet S, std::ranges::input_range Pairs>
    bond_state(const S& spheres, const Pairs& pairs, double radius_factor) {
        require_left_open("radius_factor", radius_factor, 0.0, 1.0);
        const std::size_t n = checked_count(spheres);
        for (const auto& pair : pairs) {
            const auto [a, b] = detail::bond_ends(pair);
            check_index("i", a, n);
            check_index("j", b, n);
            const double r = radius_factor * std::min(sphere_radius(spheres, a), sphere_radius(spheres, b));
            add(spheres, n, a, b, r);
        }
        break_code_.resize(size());
    }

    // Bonds as generated (agglo::bond_set, or any range of elements with members i, j and radius in m).
    template <PointSet P, std::ranges::input_range Bonds>
        requires requires(std::ranges::range_reference_t<const Bonds> b) { b.i; b.j; b.radius; }
    bond_state(const P& points, const Bonds& bonds) {
        const std::size_t n = checked_count(points);
        for (const auto& b : bonds)
            add(points, n, static_cast<std::size_t>(b.i), static_cast<std::size_t>(b.j), static_cast<double>(b.radius));
        break_code_.resize(size());
    }

    // Intact bonds; k below runs over [0, size()).
    [[nodiscard]] std::size_t size() const noexcept { return i_.size(); }
    [[nodiscard]] bool empty() const noexcept { return i_.empty(); }
    [[nodiscard]] std::size_t created() const noexcept { return created_; }
    [[nodiscard]] std::size_t broken() const noexcept { return created_ - i_.size(); }

    [[nodiscard]] std::size_t first(std::size_t k) const { return i_[k]; }
    [[nodiscard]] std::size_t second(std::size_t k) const { return j_[k]; }
    [[nodiscard]] std::size_t original_index(std::size_t k) const { return id_[k]; }
    [[nodiscard]] double radius(std::size_t k) const { return radius_[k]; }
    [[nodiscard]] double reference_length(std::size_t k) const { return length0_[k]; }
    // Stored loads on particle i (N, N m); the twisting moment is about the axis from j to i.
    [[nodiscard]] vec3 shear_force(std::size_t k) const { return {shear_[0][k], shear_[1][k], shear_[2][k]}; }
    [[nodiscard]] vec3 bending_moment(std::size_t k) const { return {bend_[0][k], bend_[1][k], bend_[2][k]}; }
    [[nodiscard]] double twisting_moment(std::size_t k) const { return twist_[k]; }

    // Every break so far, in the order they happened (by time, then by creation index).
    [[nodiscard]] std::span<const bond_break> breaks() const noexcept { return breaks_; }
    // J: total elastic energy the broken bonds carried away, and total dissipated by bond damping.
    [[nodiscard]] double released_energy() const noexcept { return released_energy_; }
    [[nodiscard]] double dissipated_energy() const noexcept { return dissipated_energy_; }

    // Gives every bond `columns` (at most max_law_state_columns) columns of a bond law's own state, zero where they
    // are new (bonds/bond_chunk.hpp); the force driver asks for the law's state_columns before evaluating it.
    void reserve_law_state(std::size_t columns) {
        if (columns > max_law_state_columns)
            throw invalid_parameter("state_columns", static_cast<double>(columns),
                                    "[0, " + std::to_string(max_law_state_columns) + "]");
        while (law_state_.size() < columns) law_state_.emplace_back(size(), 0.0);
    }
    [[nodiscard]] std::size_t law_state_columns() const noexcept { return law_state_.size(); }
    [[nodiscard]] double law_state(std::size_t column, std::size_t k) const { return law_state_[column][k]; }

    // The stored state of bonds from `begin` on, for a bond law evaluating a chunk of them (bonds/bond_chunk.hpp).
    [[nodiscard]] bond_chunk_state chunk_state(std::size_t begin) noexcept {
        bond_chunk_state s = chunk_state_of_the_solid_bond(begin);
        for (std::size_t c = 0; c < law_state_.size(); ++c) s.law_state[c] = law_state_[c].data() + begin;
        return s;
    }

    // Every member, for checkpoints (io/binary_archive.hpp): restoring gives back exactly this state.
    template <class Archive>
    void serialize(Archive& a) {
        a(i_, j_, id_, radius_, length0_, area_over_length0_, previous_, inverse_previous_length_, shear_, bend_,
          twist_, law_state_, break_code_, breaks_, created_, evaluated_, released_energy_, dissipated_energy_);
    }

private:
    friend struct detail::bond_state_access;

    [[nodiscard]] bond_chunk_state chunk_state_of_the_solid_bond(std::size_t begin) noexcept {
        return {radius_.data() + begin,
                length0_.data() + begin,
                area_over_length0_.data() + begin,
                {previous_[0].data() + begin, previous_[1].data() + begin, previous_[2].data() + begin},
                inverse_previous_length_.data() + begin,
                {shear_[0].data() + begin, shear_[1].data() + begin, shear_[2].data() + begin},
                {bend_[0].data() + begin, bend_[1].data() + begin, bend_[2].data() + begin},
                twist_.data() + begin,
                break_code_.data() + begin,
                {}};
    }

    template <PointSet P>
    static std::size_t checked_count(const P& points) {
        const std::size_t n = sphere_count(points);
        if (n > std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("particle count", static_cast<double>(n), "[0, 2^32 - 1]");
        return n;
    }

    static void check_index(const char* name, std::size_t index, std::size_t n) {
        if (index >= n)
            throw invalid_parameter(name, static_cast<double>(index),
                                    "[0, " + std::to_string(n == 0 ? 0 : n - 1) + "] (a particle index)");
    }

    template <PointSet P>
    void add(const P& points, std::size_t n, std::size_t i, std::size_t j, double radius) {
        check_index("i", i, n);
        check_index("j", j, n);
        if (i == j) throw invalid_parameter("j", static_cast<double>(j), "any particle index other than i");
        require_positive("bond radius", radius);
        const vec3 d = sphere_position(points, i) - sphere_position(points, j);
        const double length = d.norm();
        if (!(length > 0.0) || !std::isfinite(length))
            throw invalid_parameter("bond length", length, "(0, inf): the particles of a bond must not coincide");
        i_.push_back(static_cast<std::uint32_t>(i));
        j_.push_back(static_cast<std::uint32_t>(j));
        if (created_ >= std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("pairs", static_cast<double>(created_), "[0, 2^32 - 1] bonds");
        id_.push_back(static_cast<std::uint32_t>(created_++));
        radius_.push_back(radius);
        length0_.push_back(length);
        area_over_length0_.push_back(std::numbers::pi * radius * radius / length);
        inverse_previous_length_.push_back(1.0 / length);
        for (int c = 0; c < 3; ++c) {
            previous_[c].push_back(d[c]);
            shear_[c].push_back(0.0);
            bend_[c].push_back(0.0);
        }
        twist_.push_back(0.0);
    }

    std::vector<std::uint32_t> i_, j_, id_;
    std::vector<double> radius_, length0_;
    std::vector<double> area_over_length0_;        // pi R_b^2 / L0, m: the stiffnesses are moduli times it
    std::vector<double> previous_[3];              // x_i - x_j at the last evaluation, m
    std::vector<double> inverse_previous_length_;  // 1 / |previous|, 1/m
    std::vector<double> shear_[3];                 // N
    std::vector<double> bend_[3];                  // N m
    std::vector<double> twist_;                    // N m
    std::vector<std::vector<double>> law_state_;   // a bond law's own columns (reserve_law_state)
    // The force driver's break decision of the last call: 0 intact, else the bond_break_criterion bits that are set.
    std::vector<double> break_code_;
    std::vector<bond_break> breaks_;
    std::size_t created_ = 0;
    bool evaluated_ = false;  // false until the first force evaluation: no time has passed since creation
    double released_energy_ = 0.0;
    double dissipated_energy_ = 0.0;
};

}  // namespace agglo

// Materials and the pair table of contact properties (physics.md section 3; Tsuji et al. 1992, as in MUSEN).
//
// A material is {Young's modulus E, Poisson ratio nu, density rho}. Every pair of material ids (a, b) gets
//     1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b
//     1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b,      G = E / (2 (1 + nu))
// plus the interaction coefficients of the pair (sliding friction, rolling friction, restitution) and the damping
// ratio beta = ln e / sqrt(pi^2 + ln^2 e) derived from the restitution once, here, rather than in every contact.
// An infinite Young's modulus is a rigid body (its compliance terms vanish), which is how Chung & Ooi's rigid
// plane is written; a pair of two rigid materials (two walls) gets E* = G* = inf and must not be evaluated. Cost: O(1) lookup (a dense k x k table for k materials).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo {

using material_id = std::uint32_t;

struct material {
    double youngs_modulus = 0.0;  // Pa, in (0, inf]; inf is rigid
    double poisson_ratio = 0.0;   // in (-1, 0.5]
    double density = 0.0;         // kg/m^3, in (0, inf)
};

// G = E / (2 (1 + nu)), Pa.
[[nodiscard]] inline double shear_modulus(const material& m) noexcept {
    return m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
}

// Coefficients of one pair of materials.
struct interaction {
    double friction = 0.0;          // sliding (static) friction coefficient mu, in [0, inf)
    double rolling_friction = 0.0;  // rolling friction coefficient mu_r (dimensionless), in [0, inf)
    double restitution = 1.0;       // normal coefficient of restitution e, in (0, 1]
};

// Everything a contact law reads about a pair of materials.
struct pair_properties {
    double effective_youngs_modulus = 0.0;  // E*, Pa
    double effective_shear_modulus = 0.0;   // G*, Pa
    double friction = 0.0;                  // mu
    double rolling_friction = 0.0;          // mu_r
    double restitution = 1.0;               // e
    double damping_ratio = 0.0;             // beta = ln e / sqrt(pi^2 + ln^2 e), in (-1, 0]
};

inline void validate(const material& m) {
    if (!(m.youngs_modulus > 0.0) || std::isnan(m.youngs_modulus))
        throw invalid_parameter("youngs_modulus", m.youngs_modulus, "(0, inf] (inf = rigid)");
    require_left_open("poisson_ratio", m.poisson_ratio, -1.0, 0.5);
    require_positive("density", m.density);
}

inline void validate(const interaction& c) {
    require_non_negative("friction", c.friction);
    require_non_negative("rolling_friction", c.rolling_friction);
    require_left_open("restitution", c.restitution, 0.0, 1.0);
}

// beta of the restitution damping model: 0 for e = 1, tending to -1 as e -> 0.
[[nodiscard]] inline double restitution_damping_ratio(double restitution) {
    require_left_open("restitution", restitution, 0.0, 1.0);
    const double log_e = std::log(restitution);
    return log_e / std::sqrt(std::numbers::pi * std::numbers::pi + log_e * log_e);
}

[[nodiscard]] inline pair_properties make_pair_properties(const material& a, const material& b, const interaction& c) {
    validate(a);
    validate(b);
    validate(c);
    const double normal_compliance = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                                     (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus;
    const double shear_compliance =
        (2.0 - a.poisson_ratio) / shear_modulus(a) + (2.0 - b.poisson_ratio) / shear_modulus(b);
    pair_properties p;
    p.effective_youngs_modulus = 1.0 / normal_compliance;
    p.effective_shear_modulus = 1.0 / shear_compliance;
    p.friction = c.friction;
    p.rolling_friction = c.rolling_friction;
    p.restitution = c.restitution;
    p.damping_ratio = restitution_damping_ratio(c.restitution);
    return p;
}

// Dense table of pair properties for materials 0 ... k-1.
class material_table {
public:
    material_table() = default;

    // A table with one material interacting with itself by `self`.
    material_table(const material& m, const interaction& self) { add(m, self); }

    // Adds a material and returns its id. Its pairs with itself and with every material added before get `self`;
    // call set_interaction afterwards for pairs that differ.
    material_id add(const material& m, const interaction& self) {
        validate(m);
        validate(self);
        const std::size_t k = materials_.size();
        std::vector<pair_properties> grown((k + 1) * (k + 1));
        for (std::size_t a = 0; a < k; ++a)
            for (std::size_t b = 0; b < k; ++b) grown[a * (k + 1) + b] = table_[a * k + b];
        materials_.push_back(m);
        table_ = std::move(grown);
        for (std::size_t other = 0; other <= k; ++other) {
            const pair_properties p = make_pair_properties(m, materials_[other], self);
            table_[k * (k + 1) + other] = p;
            table_[other * (k + 1) + k] = p;
        }
        return static_cast<material_id>(k);
    }

    // Sets the coefficients of pair (a, b), symmetric.
    void set_interaction(material_id a, material_id b, const interaction& c) {
        check_id("material a", a);
        check_id("material b", b);
        const pair_properties p = make_pair_properties(materials_[a], materials_[b], c);
        const std::size_t k = materials_.size();
        table_[a * k + b] = p;
        table_[b * k + a] = p;
    }

    [[nodiscard]] const pair_properties& operator()(material_id a, material_id b) const noexcept {
        return table_[a * materials_.size() + b];
    }
    // Checked lookup for code outside the inner loops.
    [[nodiscard]] const pair_properties& at(material_id a, material_id b) const {
        check_id("material a", a);
        check_id("material b", b);
        return (*this)(a, b);
    }
    [[nodiscard]] const material& of(material_id a) const {
        check_id("material", a);
        return materials_[a];
    }
    [[nodiscard]] std::size_t size() const noexcept { return materials_.size(); }

private:
    void check_id(const char* name, material_id a) const {
        if (a >= materials_.size())
            throw invalid_parameter(name, static_cast<double>(a),
                                    "[0, " + detail::format_number(static_cast<double>(materials_.size())) + ")");
    }
    std::vector<material> materials_;
    std::vector<pair_properties> table_;
};

}  // namespace agglo

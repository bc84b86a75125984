// The elastic, breakable solid bond of the bonded-particle model (Potyondy & Cundall 2004, "A bonded-particle model
// for rock", Int. J. Rock Mech. Min. Sci. 41:1329; MUSEN's "elastic bond"; docs: physics.md section 4).
//
// A bond is a cylinder of binder of radius R_b between two particle centres, with reference length L0 (the centre
// distance when it was made). Its cross-section has
//     A = pi R_b^2,   I = pi R_b^4 / 4 (bending),   J = 2 I (polar)
// and, with G_b = E_b / (2 (1 + nu_b)), the stiffnesses
//     normal k_n = E_b A / L0 (N/m),   shear k_t = G_b A / L0 (N/m),
//     torsion k_tor = G_b J / L0 (N m/rad),   bending k_bend = E_b I / L0 (N m/rad).
// The normal force follows the total stretch, F_n = k_n (L - L0) (positive in tension, pulling the particles
// together); the shear force and the bending and twisting moments are incremental (accumulated from the relative
// motion at the bond and turned with it): evaluate() updates them for a chunk of bonds, with the kernel of
// bonds/detail/solid_bond_kernel.hpp, which forces/bond_forces.hpp drives.
// Break criterion (bond_failure::potyondy_cundall, the default: Potyondy & Cundall Eq. 12, as in MUSEN today):
//     sigma = F_n / A + |M_bend| R_b / I >= sigma_c    (tensile; a compressed bond has F_n < 0 here)
//     tau   = |F_t| / A + |M_twist| R_b / J >= tau_c   (shear)
// bond_failure::musen_2020, the elastic bond of MUSEN before 2021, when the paper's runs were made:
//     |-|F_n| / A + |M_bend| R_b / I| >= sigma_c, only while the bond is stretched unless compressive_break,
//     |-|F_t| / A + |M_twist| R_b / J| >= tau_c,
// in which the axial force and the bending moment, and the shear force and the twist, offset each other.
// Elastic energy stored in a bond:
//     U = k_n (L - L0)^2 / 2 + |F_t|^2 / (2 k_t) + M_twist^2 / (2 k_tor) + |M_bend|^2 / (2 k_bend).
// Optional stiffness-proportional damping with time constant beta adds -beta k u for each mode (u its relative
// rate); MUSEN's bond has none, hence the default beta = 0. Every function here is O(1), evaluate() O(bonds).
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>

#include "agglo/bonds/bond_chunk.hpp"
#include "agglo/bonds/detail/solid_bond_kernel.hpp"
#include "agglo/core/error.hpp"

namespace agglo {

// Which stresses break a bond (see above).
enum class bond_failure { potyondy_cundall, musen_2020 };

// The criterion's name in options and output files.
[[nodiscard]] constexpr const char* name_of(bond_failure f) noexcept {
    return f == bond_failure::musen_2020 ? "musen-2020" : "potyondy-cundall";
}

struct solid_bond_parameters {
    double youngs_modulus = 4e8;    // E_b, Pa (the paper's HPMC binder)
    double poisson_ratio = 0.3;     // nu_b, in (-1, 0.5]; not given by the paper, 0.3 chosen (physics.md section 1)
    double tensile_strength = 5e7;  // sigma_c, Pa (the paper's bond strength)
    double shear_strength = 5e7;    // tau_c, Pa
    double damping_time = 0.0;      // beta, s: stiffness-proportional damping; 0 = undamped, as MUSEN
    bond_failure failure = bond_failure::potyondy_cundall;
    bool compressive_break = false;  // musen_2020 only: a compressed bond breaks on the first criterion too
};

struct bond_section {
    double area;           // A, m^2
    double inertia;        // I, m^4 (second moment about a diameter)
    double polar_inertia;  // J = 2 I, m^4
};

struct bond_stiffness {
    double normal;   // k_n, N/m
    double shear;    // k_t, N/m
    double torsion;  // k_tor, N m/rad
    double bending;  // k_bend, N m/rad
};

struct bond_stresses {
    double tensile;  // sigma, Pa (signed: negative when compression outweighs bending)
    double shear;    // tau, Pa
};

class solid_bond {
public:
    explicit solid_bond(const solid_bond_parameters& p = {}) : p_(p) {
        require_positive("youngs_modulus", p.youngs_modulus);
        require_left_open("poisson_ratio", p.poisson_ratio, -1.0, 0.5);
        require_positive("tensile_strength", p.tensile_strength);
        require_positive("shear_strength", p.shear_strength);
        require_non_negative("damping_time", p.damping_time);
        if (p.compressive_break && p.failure != bond_failure::musen_2020)
            throw invalid_parameter("compressive_break", "applies to the musen-2020 bond failure criterion only");
    }

    [[nodiscard]] const solid_bond_parameters& parameters() const noexcept { return p_; }
    [[nodiscard]] double youngs_modulus() const noexcept { return p_.youngs_modulus; }
    [[nodiscard]] double shear_modulus() const noexcept { return p_.youngs_modulus / (2.0 * (1.0 + p_.poisson_ratio)); }
    [[nodiscard]] double tensile_strength() const noexcept { return p_.tensile_strength; }
    [[nodiscard]] double shear_strength() const noexcept { return p_.shear_strength; }
    [[nodiscard]] double damping_time() const noexcept { return p_.damping_time; }

    [[nodiscard]] static bond_section section(double radius) noexcept {
        const double area = std::numbers::pi * radius * radius;
        const double inertia = 0.25 * area * radius * radius;
        return {area, inertia, 2.0 * inertia};
    }

    [[nodiscard]] bond_stiffness stiffness(double radius, double reference_length) const noexcept {
        const bond_section s = section(radius);
        const double e = youngs_modulus() / reference_length;
        const double g = shear_modulus() / reference_length;
        return {e * s.area, g * s.area, g * s.polar_inertia, e * s.inertia};
    }

    // normal_force: F_n, N, positive in tension; shear_force, bending_moment, twisting_moment: magnitudes.
    [[nodiscard]] static bond_stresses stresses(double radius, double normal_force, double shear_force,
                                                double bending_moment, double twisting_moment) noexcept {
        const bond_section s = section(radius);
        return {normal_force / s.area + std::abs(bending_moment) * radius / s.inertia,
                std::abs(shear_force) / s.area + std::abs(twisting_moment) * radius / s.polar_inertia};
    }

    [[nodiscard]] bool breaks_in_tension(const bond_stresses& s) const noexcept {
        return s.tensile >= tensile_strength();
    }
    [[nodiscard]] bool breaks_in_shear(const bond_stresses& s) const noexcept { return s.shear >= shear_strength(); }

    // bond_failure::musen_2020 for a bond of radius R_b (m) with stretch L - L0 (m), normal stiffness k_n (N/m) and
    // the magnitudes of its shear force (N), bending and twisting moments (N m): 1 tensile, 2 shear, 3 both, 0 none.
    // Both sides multiplied by A R_b, as forces/bond_forces.hpp does for the default.
    [[nodiscard]] int musen_2020_break_code(double radius, double stretch, double normal_stiffness, double shear_force,
                                            double bending_moment, double twisting_moment) const noexcept {
        const double area_radius = std::numbers::pi * radius * radius * radius;
        const bool tensile = std::abs(4.0 * bending_moment - normal_stiffness * std::abs(stretch) * radius) >=
                                 tensile_strength() * area_radius &&
                             (p_.compressive_break || stretch > 0.0);
        const bool shear = std::abs(2.0 * twisting_moment - shear_force * radius) >= shear_strength() * area_radius;
        return (tensile ? 1 : 0) + (shear ? 2 : 0);
    }

    // stretch = L - L0 (m); the squared magnitudes of the stored shear force (N^2) and bending moment (N^2 m^2);
    // the twisting moment (N m). Returns J.
    [[nodiscard]] double elastic_energy(double radius, double reference_length, double stretch, double shear_force_sq,
                                        double bending_moment_sq, double twisting_moment) const noexcept {
        const bond_stiffness k = stiffness(radius, reference_length);
        return 0.5 * (k.normal * stretch * stretch + shear_force_sq / k.shear +
                      twisting_moment * twisting_moment / k.torsion + bending_moment_sq / k.bending);
    }

    // The law on m <= bond_chunk_size bonds (bonds/bond_chunk.hpp): their kinematics in c, their stored state in s,
    // `spin_dt` the time since their last evaluation (0 on the first), `dt` the step (s). Leaves the loads in c,
    // updates the stored state and the break codes, sets any_break when one of the bonds is to break, and returns
    // the energy damping dissipated (J). The physics and its order of accuracy: bonds/detail/solid_bond_kernel.hpp.
    double evaluate(const bond_chunk_state& s, std::size_t m, bond_chunk& c, double spin_dt, double dt,
                    bool& any_break) const {
        const detail::solid_bond_constants constants{youngs_modulus(), shear_modulus(), tensile_strength(),
                                                     shear_strength(), damping_time()};
        double dissipated = 0.0;
        bool default_break = false;
        if (damping_time() > 0.0) {
            dissipated = detail::solid_bond_kernel<true, detail::simd_isa::build>(constants, s, m, c, spin_dt, dt,
                                                                                  default_break);
        } else {
#if AGGLO_DETAIL_SIMD_DISPATCH
            const detail::simd_isa isa = detail::chosen_simd_isa();
            if (isa == detail::simd_isa::avx512)
                dissipated = detail::solid_bond_kernel_avx512(constants, s, m, c, spin_dt, dt, default_break);
            else if (isa == detail::simd_isa::avx2)
                dissipated = detail::solid_bond_kernel_avx2(constants, s, m, c, spin_dt, dt, default_break);
            else
#endif
                dissipated = detail::solid_bond_kernel<false, detail::simd_isa::build>(constants, s, m, c, spin_dt, dt,
                                                                                     default_break);
        }
        finish_breaks(s, m, default_break, any_break);
        return dissipated;
    }

private:
    // The kernel codes the default criterion; another one recodes the chunk from the springs the kernel has stored
    // (shear force, bending and twisting moments, and 1 / L), so that the default pays nothing for it.
    void finish_breaks(const bond_chunk_state& s, std::size_t m, bool default_break, bool& any_break) const {
        if (p_.failure == bond_failure::potyondy_cundall) {
            any_break |= default_break;
            return;
        }
        for (std::size_t k = 0; k < m; ++k) {
            const double stretch = 1.0 / s.inverse_previous_length[k] - s.length0[k];
            const double shear = std::hypot(s.shear[0][k], s.shear[1][k], s.shear[2][k]);
            const double bend = std::hypot(s.bend[0][k], s.bend[1][k], s.bend[2][k]);
            const int code = musen_2020_break_code(s.radius[k], stretch, youngs_modulus() * s.area_over_length0[k],
                                                   shear, bend, std::abs(s.twist[k]));
            s.break_code[k] = static_cast<double>(code);
            any_break |= code != 0;
        }
    }

    solid_bond_parameters p_;
};

}  // namespace agglo

// The eight single-contact benchmarks of Chung & Ooi (2011), "Benchmark tests for verifying discrete element
// modelling codes at particle impact level", Granular Matter 13:643-656, run with the library's Hertz-Mindlin
// contact law, drivers and leapfrog (verification/impact.hpp), each compared with theory computed here:
//
//   1  two identical spheres, glass and limestone, r = 10 mm, +-10 m/s, elastic      Hertz (peak force, maximum
//                                                                                      overlap, contact time), e = 1
//   2  sphere on a rigid plane, aluminium and magnesium alloys, r = 0.1 m, 0.2 m/s    Hertz with R* = r, m* = m
//   3  alumina and cast iron on a rigid plane, r = 2.5 mm, 3.9 m/s, e = 0.2 ... 1    rebound e_out = e_in
//   4  oblique impacts on a rigid plane at 3.9 m/s, 5 ... 85 degrees, mu = 0.092,     rigid-body sliding limit,
//      e = 0.98, alumina and aluminium alloy                                          Coulomb bound, contact moments
//   5  constant normal speed 5 m/s, tangential speeds up to 14 mu v_n, steel and      the same, in Maw's normalised
//      polyethylene, r = 10 um, mu = 0.3, e = 1                                       angles psi = v_s / (mu v_n)
//   6  a spinning sphere on a rigid plane (centre without tangential velocity),       the same, for spin-driven slip
//      aluminium alloy and nylon, r = 0.1 m, 0.2 m/s, mu = 0.4, e = 0.5
//   7  two identical spheres, aluminium alloy and copper, r = 0.1 m, +-0.2 m/s,       no slip at the contact: spins
//      equal and opposite spins, mu = 0.4, e = 0.5                                    and tangential speeds unchanged
//   8  a spinning sphere, r = 0.1 m, on a fixed sphere of r = 0.5 m (the limit of     Hertz with R* = r1 r2/(r1+r2),
//      the very dense sphere of the paper), aluminium alloy and nylon, mu = 0.4       rigid-body limits as in 6
//
// Inputs of tests 1-4 are those of physics.md section 7 (the paper's Table 1); those of tests 5-8 follow the
// paper's definitions as reproduced by the Kratos DEM benchmark suite and the PySPH DEM examples (the paper's tables
// were not accessible here). Every expected value is computed from its formula at run time.
//
// Tolerances, with N = t_c / dt steps per contact (the option steps_per_contact):
//   Hertz quantities   100 / N^2: leapfrog's global error is O((dt/t_c)^2) with a constant of order 10 (the force's
//                      second derivative is singular at first contact), plus the sampling of the peak,
//                      (pi / N)^2 / 8; at N = 2000 this allows 2.5e-5 where a wrong coefficient (2.868 instead of
//                      2.9432 in t_c) would show 2.6e-2
//   restitution        e = 1: 10 / N^2 (second order); e < 1: 2 / N. The dashpot reads the half-step-old velocity,
//                      a first-order error whose coefficient tests/unit/impact.cpp measured as 0.9 at e = 0.2
//   sliding limit      the restitution term (J_t = mu J_n carries J_n's error), plus delta_max / (2 r) for spins:
//                      the torque's lever is r - delta/2 during the contact, the theory's r after it
//   Coulomb bound      per step |F_t| <= mu |F_n| to 1e-12 (rounding), F_n the elastic force the law's limit is
//                      taken from (tangential/mindlin.hpp). Over a sliding impact that gives J_t = mu J_n: the
//                      dashpot's impulse, the integral of c(delta) d delta over a contact, vanishes (impulse_ratio
//                      is tabulated; a law limited by the total force exceeds 1 by twice the dashpot's tensile share)
//   contact moments    about the contact point of a sphere on a plane or a fixed sphere, |I dw - r J_t| =
//                      |sum (delta/2) F_t dt| <= (delta_max/2) sum |F_t| dt: tolerance delta_max / (2 r) times
//                      sum |F_t| dt / |J_t| (1 while F_t keeps its sense; larger when the compliance reverses it)
// In the sticking regime the rigid-body limit (the contact point stops) is not a prediction for a compliant
// Mindlin contact (Maw, Barber & Fawcett 1976: the tangential compliance reverses the slip at small angles), so it is
// plotted beside the results but not asserted. Cost: a few hundred thousand steps of one or two particles.
#pragma once

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "agglo/contact/presets.hpp"
#include "agglo/app/verification/impact.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

struct chung_ooi_options {
    double steps_per_contact = 2000.0;  // N = t_c / dt, with t_c from Hertz theory of each case; >= 20
};

namespace detail::chung_ooi {

struct named_material {
    const char* name;
    material mat;
};

inline constexpr double rigid_modulus = std::numeric_limits<double>::infinity();

inline check_inputs material_inputs(const material& m, double radius) {
    return {{"radius_m", radius},
            {"youngs_modulus_Pa", m.youngs_modulus},
            {"poisson_ratio", m.poisson_ratio},
            {"density_kg_per_m3", m.density}};
}

inline double hertz_tolerance(double n) { return 100.0 / (n * n); }
inline double restitution_tolerance(double n, double e) { return e < 1.0 ? 2.0 / n : 10.0 / (n * n); }

inline const char* hertz_source =
    "Hertz impact (Johnson 1985, sec. 11.4): delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), "
    "F_max = 4/3 E* sqrt(R*) delta_max^(3/2), t_c = (4/5) B(2/5, 1/2) delta_max / v";
inline const char* hertz_reason =
    "100 / N^2: leapfrog O((dt/t_c)^2) with an O(10) constant (F'' singular at first contact) plus peak sampling "
    "(pi/N)^2/8";

// Runs one head-on impact and adds the Hertz and rebound checks.
template <class Law>
impact_outcome normal_impact(check_report& report, const std::string& prefix, check_inputs inputs, impact_setup s,
                             const Law& law, double n, bool hertz_checks) {
    const impact_effective eff = effective_parameters(s);
    const hertz_prediction theory = hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius,
                                                 eff.effective_mass, eff.approach_speed);
    s.dt = theory.contact_time / n;
    inputs.emplace_back("speed_m_per_s", eff.approach_speed);
    inputs.emplace_back("restitution", s.coefficients.restitution);
    inputs.emplace_back("steps_per_contact", n);
    inputs.emplace_back("dt_s", s.dt);
    const impact_outcome o = simulate_impact(law, s);
    if (hertz_checks) {
        report.add(evaluate(
            {prefix + ".peak_force", inputs, theory.peak_force, hertz_source, hertz_tolerance(n), hertz_reason},
            o.peak_force));
        report.add(evaluate(
            {prefix + ".max_overlap", inputs, theory.max_overlap, hertz_source, hertz_tolerance(n), hertz_reason},
            o.max_overlap));
        report.add(evaluate(
            {prefix + ".contact_time", inputs, theory.contact_time, hertz_source, hertz_tolerance(n), hertz_reason},
            o.separated ? o.contact_time : std::nan("")));
    }
    const double rebound = s.against_wall ? o.velocity_i.z() : o.velocity_i.z() - o.velocity_j.z();
    const double e = s.coefficients.restitution;
    report.add(
        evaluate({prefix + ".restitution", inputs, e,
                  e < 1.0 ? "rebound / impact speed equals the input restitution (Tsuji et al. 1992 dashpot)"
                          : "elastic impact: rebound speed equals impact speed (energy conservation)",
                  restitution_tolerance(n, e),
                  e < 1.0 ? "2 / N: the dashpot reads half-step-old velocities, a first-order error (coefficient "
                            "0.9 measured at e = 0.2 in tests/unit/impact.cpp)"
                          : "10 / N^2: leapfrog is second order for the conservative Hertz force"},
                 o.separated ? rebound / eff.approach_speed : std::nan("")));
    return o;
}

// What an oblique case measured against the rigid-body theory, for the tables.
struct oblique_point {
    double slip_ratio = 0.0;          // (v_s' . s) / |v_s|: the contact point's slip after over before
    double rigid_slip_ratio = 0.0;    // rigid-body theory (sticking or sliding)
    double sliding_slip_ratio = 0.0;  // if it slid throughout
    double spin_change = 0.0;         // (w_i' - w_i) . (n x s), rad/s
    double rigid_spin_change = 0.0;
    double tangential_velocity_ratio = 0.0;  // v_t' / v_t of i's centre (test 4), NaN without v_t
    double rigid_tangential_velocity_ratio = 0.0;
    double impulse_ratio = 0.0;  // J_t / (mu J_n), measured
};

// Runs one oblique impact and adds the rigid-body and Coulomb checks.
inline oblique_point oblique_impact(check_report& report, const std::string& prefix, check_inputs inputs,
                                    impact_setup s, double n) {
    const impact_effective eff = effective_parameters(s);
    const hertz_prediction theory = hertz_impact(eff.properties.effective_youngs_modulus, eff.effective_radius,
                                                 eff.effective_mass, eff.approach_speed);
    s.dt = theory.contact_time / n;
    const double e = s.coefficients.restitution, mu = s.coefficients.friction;
    inputs.emplace_back("normal_speed_m_per_s", eff.approach_speed);
    inputs.emplace_back("restitution", e);
    inputs.emplace_back("friction", mu);
    inputs.emplace_back("steps_per_contact", n);
    inputs.emplace_back("dt_s", s.dt);
    const hertz_mindlin law;
    const impact_outcome o = simulate_impact(law, s);
    const auto [body_i, body_j] = rigid_bodies(s);
    const vec3 normal = vec3::UnitZ();
    const rigid_impact_result rigid = rigid_body_impact(body_i, body_j, normal, e, mu);

    const vec3 impulse = (o.velocity_i - s.i.velocity) / body_i.inverse_mass;
    const double j_n = impulse.dot(normal);
    const double j_t = (impulse - j_n * normal).norm();
    const vec3 slip_dir = rigid.slip_direction;
    const vec3 turn_axis = normal.cross(slip_dir);
    const double slip_before = (s.i.velocity - s.j.velocity * (s.against_wall ? 0.0 : 1.0) -
                                (s.i.radius * s.i.spin + (s.against_wall ? 0.0 : s.j.radius) * s.j.spin).cross(normal))
                                   .dot(slip_dir);
    const vec3 relative_after = o.velocity_i - o.velocity_j -
                                (s.i.radius * o.spin_i + (s.against_wall ? 0.0 : s.j.radius) * o.spin_j).cross(normal);
    const vec3 rigid_relative_after =
        rigid.velocity_i - rigid.velocity_j -
        (s.i.radius * rigid.spin_i + (s.against_wall ? 0.0 : s.j.radius) * rigid.spin_j).cross(normal);
    const double lever_tolerance = theory.max_overlap / (2.0 * s.i.radius);
    const double rest_tol = restitution_tolerance(n, e);

    oblique_point p;
    p.slip_ratio = relative_after.dot(slip_dir) / slip_before;
    p.rigid_slip_ratio = rigid_relative_after.dot(slip_dir) / slip_before;
    const double tangential_mobility = body_i.inverse_mass + body_j.inverse_mass +
                                       body_i.lever * body_i.lever * body_i.inverse_inertia +
                                       body_j.lever * body_j.lever * body_j.inverse_inertia;
    p.sliding_slip_ratio = 1.0 - mu * rigid.normal_impulse * tangential_mobility / slip_before;
    p.spin_change = (o.spin_i - s.i.spin).dot(turn_axis);
    p.rigid_spin_change = (rigid.spin_i - s.i.spin).dot(turn_axis);
    const double v_t = (s.i.velocity - s.i.velocity.dot(normal) * normal).norm();
    p.tangential_velocity_ratio =
        v_t > 0.0 ? (o.velocity_i - o.velocity_i.dot(normal) * normal).norm() / v_t : std::nan("");
    p.rigid_tangential_velocity_ratio =
        v_t > 0.0 ? (rigid.velocity_i - rigid.velocity_i.dot(normal) * normal).norm() / v_t : std::nan("");
    p.impulse_ratio = mu > 0.0 && j_n > 0.0 ? j_t / (mu * j_n) : 0.0;

    if (!o.separated) {
        report.add(evaluate({prefix + ".separated", inputs, 1.0, "the contact must end within 50 contact times", 0.0,
                             "a contact that never ends is a failure"},
                            0.0));
        return p;
    }
    if (mu > 0.0) {
        report.add(evaluate({prefix + ".friction_ratio_per_step", inputs, 1.0,
                             "Coulomb limit of the Mindlin law: |F_t| <= mu |F_n| in every step", 1e-12,
                             "rounding of the scaled force", comparison::at_most},
                            o.max_friction_ratio));
    }
    if (s.against_wall || s.j.fixed) {
        const double predicted_turn = s.i.radius * body_i.inverse_inertia * j_t;
        const double measured_turn = (o.spin_i - s.i.spin).norm();
        // |I dw - r J_t| = |sum (delta/2) F_t dt| <= (delta_max / 2) sum |F_t| dt.
        if (predicted_turn > 0.0)
            report.add(
                evaluate({prefix + ".contact_point_moment", inputs, predicted_turn,
                          "angular momentum about the contact point: I dw = r J_t (tangential force at the "
                          "contact point, normal force through the centre)",
                          lever_tolerance * o.tangential_impulse_sum / j_t + 1e-9,
                          "the lever is r - delta/2 during contact: delta_max / (2 r) times sum |F_t| dt / |J_t|"},
                         measured_turn));
    }
    const bool clearly_sliding = rigid.sliding && rigid.sticking_impulse > 1.1 * mu * rigid.normal_impulse;
    if (clearly_sliding) {
        const double dv_expected = rigid.tangential_impulse * body_i.inverse_mass;
        const double dv_measured = -(o.velocity_i - s.i.velocity).dot(slip_dir);
        report.add(evaluate({prefix + ".sliding_velocity_change", inputs, dv_expected,
                             "rigid-body gross sliding (Maw et al. 1976; Wu et al. 2009): dv_t = mu (1 + e) u / m "
                             "per unit of J_n",
                             rest_tol + 1e-9, "J_t = mu J_n: the restitution tolerance of J_n"},
                            dv_measured));
        report.add(evaluate({prefix + ".sliding_spin_change", inputs, std::abs(p.rigid_spin_change),
                             "rigid-body gross sliding: dw = r mu J_n / I", rest_tol + lever_tolerance + 1e-9,
                             "restitution tolerance of J_n plus the lever r - delta/2: delta_max / (2 r)"},
                            p.spin_change));
    }
    return p;
}

inline impact_setup on_plane(const material& m, double radius, const vec3& velocity, const vec3& spin,
                             const interaction& c) {
    impact_setup s;
    s.i = {m, radius, velocity, spin, false};
    s.against_wall = true;
    s.wall_material = {rigid_modulus, m.poisson_ratio, m.density};
    s.coefficients = c;
    return s;
}

inline data_table oblique_table(const std::string& name, const std::string& abscissa) {
    return {name,
            {abscissa, "slip_ratio", "rigid_slip_ratio", "sliding_limit_slip_ratio", "sticking_limit_slip_ratio",
             "spin_change_rad_per_s", "rigid_spin_change_rad_per_s", "tangential_velocity_ratio",
             "rigid_tangential_velocity_ratio", "impulse_ratio"},
            {}};
}

inline void add_point(data_table& t, double x, const oblique_point& p) {
    t.add_row({x, p.slip_ratio, p.rigid_slip_ratio, p.sliding_slip_ratio, 0.0, p.spin_change, p.rigid_spin_change,
               p.tangential_velocity_ratio, p.rigid_tangential_velocity_ratio, p.impulse_ratio});
}

}  // namespace detail::chung_ooi

[[nodiscard]] inline check_report chung_ooi_test1(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.01, v = 10.0;
    for (const named_material m :
         {named_material{"glass", {4.8e10, 0.20, 2800.0}}, named_material{"limestone", {2.0e10, 0.25, 2500.0}}}) {
        impact_setup s;
        s.i = {m.mat, r, vec3(0, 0, -v), vec3::Zero(), false};
        s.against_wall = false;
        s.j = {m.mat, r, vec3(0, 0, v), vec3::Zero(), false};
        normal_impact(report, std::string("chung_ooi_1.") + m.name, material_inputs(m.mat, r), s, hertz_elastic{},
                      o.steps_per_contact, true);
    }
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test2(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.1, v = 0.2;
    for (const named_material m : {named_material{"aluminium_alloy", {7.0e10, 0.30, 2699.0}},
                                   named_material{"magnesium_alloy", {4.0e10, 0.35, 1800.0}}})
        normal_impact(report, std::string("chung_ooi_2.") + m.name, material_inputs(m.mat, r),
                      on_plane(m.mat, r, vec3(0, 0, -v), vec3::Zero(), {}), hertz_elastic{}, o.steps_per_contact, true);
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test3(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.0025, v = 3.9;
    data_table table{"chung_ooi_3", {"material", "restitution_in", "restitution_out"}, {}};
    double index = 0.0;
    for (const named_material m :
         {named_material{"alumina", {3.8e11, 0.23, 4000.0}}, named_material{"cast_iron", {1.0e11, 0.25, 7000.0}}}) {
        for (const double e : {0.2, 0.4, 0.6, 0.8, 1.0}) {
            const interaction c{0.0, 0.0, e};
            const impact_outcome out =
                normal_impact(report, std::string("chung_ooi_3.") + m.name + ".e" + ::agglo::detail::format_number(e),
                              material_inputs(m.mat, r), on_plane(m.mat, r, vec3(0, 0, -v), vec3::Zero(), c),
                              hertz_damped{}, o.steps_per_contact, false);
            table.add_row({index, e, out.velocity_i.z() / v});
        }
        index += 1.0;
    }
    report.tables.push_back(std::move(table));
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test4(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.0025, speed = 3.9;
    const interaction c{0.092, 0.0, 0.98};
    for (const named_material m : {named_material{"alumina", {3.8e11, 0.23, 4000.0}},
                                   named_material{"aluminium_alloy", {7.0e10, 0.33, 2700.0}}}) {
        data_table table = oblique_table(std::string("chung_ooi_4_") + m.name, "angle_deg");
        for (int angle = 5; angle <= 85; angle += 5) {
            const double a = angle * std::numbers::pi / 180.0;
            check_inputs in = material_inputs(m.mat, r);
            in.emplace_back("angle_deg", angle);
            const oblique_point p =
                oblique_impact(report, std::string("chung_ooi_4.") + m.name + ".angle" + std::to_string(angle), in,
                               on_plane(m.mat, r, vec3(speed * std::sin(a), 0, -speed * std::cos(a)), vec3::Zero(), c),
                               o.steps_per_contact);
            add_point(table, angle, p);
        }
        report.tables.push_back(std::move(table));
    }
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test5(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 1e-5, v_n = 5.0;
    const interaction c{0.3, 0.0, 1.0};
    for (const named_material m :
         {named_material{"steel", {2.08e11, 0.30, 7850.0}}, named_material{"polyethylene", {1.0e9, 0.40, 1400.0}}}) {
        data_table table = oblique_table(std::string("chung_ooi_5_") + m.name, "psi");
        for (const double psi : {0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 14.0}) {
            check_inputs in = material_inputs(m.mat, r);
            in.emplace_back("psi", psi);
            const double v_t = psi * c.friction * v_n;
            const oblique_point p = oblique_impact(
                report, std::string("chung_ooi_5.") + m.name + ".psi" + ::agglo::detail::format_number(psi), in,
                on_plane(m.mat, r, vec3(v_t, 0, -v_n), vec3::Zero(), c), o.steps_per_contact);
            add_point(table, psi, p);
        }
        report.tables.push_back(std::move(table));
    }
    return report;
}

namespace detail::chung_ooi {
// A sphere spinning about +y so that its contact point (at -r z) slips in -x at speed `slip` (m/s).
inline vec3 spin_for_slip(double slip, double radius) { return vec3(0, -slip / radius, 0); }
inline const std::vector<double>& slip_ratios() {
    static const std::vector<double> values{0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0};
    return values;
}
}  // namespace detail::chung_ooi

[[nodiscard]] inline check_report chung_ooi_test6(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.1, v_n = 0.2;
    const interaction c{0.4, 0.0, 0.5};
    for (const named_material m :
         {named_material{"aluminium_alloy", {7.0e10, 0.33, 2700.0}}, named_material{"nylon", {2.5e9, 0.40, 1000.0}}}) {
        data_table table = oblique_table(std::string("chung_ooi_6_") + m.name, "slip_over_normal_speed");
        for (const double ratio : slip_ratios()) {
            check_inputs in = material_inputs(m.mat, r);
            in.emplace_back("slip_over_normal_speed", ratio);
            const oblique_point p = oblique_impact(
                report, std::string("chung_ooi_6.") + m.name + ".slip" + ::agglo::detail::format_number(ratio), in,
                on_plane(m.mat, r, vec3(0, 0, -v_n), spin_for_slip(ratio * v_n, r), c), o.steps_per_contact);
            add_point(table, ratio, p);
        }
        report.tables.push_back(std::move(table));
    }
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test7(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.1, v = 0.2;
    const interaction c{0.4, 0.0, 0.5};
    for (const named_material m : {named_material{"aluminium_alloy", {7.0e10, 0.33, 2700.0}},
                                   named_material{"copper", {1.2e11, 0.35, 8900.0}}}) {
        for (const double ratio : {0.5, 1.0, 2.0, 4.0, 8.0}) {
            const double spin = ratio * v / r;
            impact_setup s;
            s.i = {m.mat, r, vec3(0, 0, -v), vec3(0, spin, 0), false};
            s.against_wall = false;
            s.j = {m.mat, r, vec3(0, 0, v), vec3(0, -spin, 0), false};
            s.coefficients = c;
            check_inputs in = material_inputs(m.mat, r);
            in.emplace_back("spin_rad_per_s", spin);
            in.emplace_back("friction", c.friction);
            const std::string prefix =
                std::string("chung_ooi_7.") + m.name + ".spin_ratio" + ::agglo::detail::format_number(ratio);
            const impact_outcome out =
                normal_impact(report, prefix, in, s, hertz_mindlin{}, o.steps_per_contact, false);
            // Equal and opposite spins move both contact points together: no slip, no friction, nothing changes.
            const char* why =
                "equal and opposite spins give zero relative slip at the contact (Chung & Ooi 2011, test 7)";
            report.add(evaluate({prefix + ".spin_i", in, spin, why, 1e-12, "no tangential force at all: rounding"},
                                out.spin_i.y()));
            report.add(evaluate({prefix + ".spin_j", in, -spin, why, 1e-12, "no tangential force at all: rounding"},
                                out.spin_j.y()));
            report.add(evaluate({prefix + ".tangential_speed_i", in, 0.0, why, 1e-12,
                                 "relative to the contact-point speed r w; rounding", comparison::relative, r * spin},
                                out.velocity_i.head<2>().norm()));
        }
    }
    return report;
}

[[nodiscard]] inline check_report chung_ooi_test8(const chung_ooi_options& o = {}) {
    using namespace detail::chung_ooi;
    check_report report;
    const double r = 0.1, r_large = 0.5, v_n = 0.2;
    const interaction c{0.4, 0.0, 0.5};
    for (const named_material m :
         {named_material{"aluminium_alloy", {7.0e10, 0.33, 2700.0}}, named_material{"nylon", {2.5e9, 0.40, 1000.0}}}) {
        data_table table = oblique_table(std::string("chung_ooi_8_") + m.name, "slip_over_normal_speed");
        for (const double ratio : slip_ratios()) {
            impact_setup s;
            s.i = {m.mat, r, vec3(0, 0, -v_n), spin_for_slip(ratio * v_n, r), false};
            s.against_wall = false;
            s.j = {m.mat, r_large, vec3::Zero(), vec3::Zero(), true};
            s.coefficients = c;
            check_inputs in = material_inputs(m.mat, r);
            in.emplace_back("large_radius_m", r_large);
            in.emplace_back("slip_over_normal_speed", ratio);
            const oblique_point p = oblique_impact(
                report, std::string("chung_ooi_8.") + m.name + ".slip" + ::agglo::detail::format_number(ratio), in, s,
                o.steps_per_contact);
            add_point(table, ratio, p);
        }
        // Head-on against the fixed large sphere: Hertz with R* = r1 r2 / (r1 + r2) and m* = m1.
        impact_setup head_on;
        head_on.i = {m.mat, r, vec3(0, 0, -v_n), vec3::Zero(), false};
        head_on.against_wall = false;
        head_on.j = {m.mat, r_large, vec3::Zero(), vec3::Zero(), true};
        check_inputs in = material_inputs(m.mat, r);
        in.emplace_back("large_radius_m", r_large);
        normal_impact(report, std::string("chung_ooi_8.") + m.name + ".head_on", in, head_on, hertz_elastic{},
                      o.steps_per_contact, true);
        report.tables.push_back(std::move(table));
    }
    return report;
}

// All eight tests.
[[nodiscard]] inline check_report chung_ooi_tests(const chung_ooi_options& o = {}) {
    if (!(o.steps_per_contact >= 20.0)) throw invalid_parameter("steps_per_contact", o.steps_per_contact, "[20, inf)");
    check_report all;
    all.append(chung_ooi_test1(o));
    all.append(chung_ooi_test2(o));
    all.append(chung_ooi_test3(o));
    all.append(chung_ooi_test4(o));
    all.append(chung_ooi_test5(o));
    all.append(chung_ooi_test6(o));
    all.append(chung_ooi_test7(o));
    all.append(chung_ooi_test8(o));
    return all;
}

}  // namespace agglo::verification

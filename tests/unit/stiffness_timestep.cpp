// The stiffness-based time step (integrate/stiffness_timestep.hpp) and leapfrog with a step that changes: the sums
// against their formula, the contact stiffness against the derivative of the Hertz force, the step against the
// measured stability limit of bonded clusters (brute force: bisection on "bounded over 4000 steps"), and second-order
// convergence of the variable-step leapfrog on an oscillator with an exact solution.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/contact/presets.hpp>
#include <agglo/core/materials.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/stiffness_timestep.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/app/verification/integrator.hpp>
#include <agglo/app/verification/stability.hpp>

#include "linear_spring.hpp"

#include <cmath>
#include <numbers>
#include <span>
#include <vector>

namespace {

namespace ver = agglo::verification;
const agglo::material glass{6e10, 0.21, 2500.0};

double kinetic(const agglo::particle_state<true>& s) {
    double e = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i)
        e += 0.5 * (s.velocities()[i].squaredNorm() / s.inverse_masses()[i] +
                    s.angular_velocities()[i].squaredNorm() / s.inverse_inertias()[i]);
    return e;
}

// A bonded cluster with its spheres pushed towards the centre by the fraction `squeeze` of their distance from it, so
// that close neighbours overlap and Hertz contacts act beside the bonds.
struct squeezed_cluster {
    agglo::sphere_packing spheres;
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
};

squeezed_cluster make_cluster(std::uint64_t seed, double squeeze) {
    const ver::bonded_cluster c = ver::grow_bonded_cluster(20, seed);
    squeezed_cluster out{c.spheres, c.pairs};
    agglo::vec3 centre = agglo::vec3::Zero();
    for (const auto& x : out.spheres.centres) centre += x;
    centre /= static_cast<double>(out.spheres.size());
    for (auto& x : out.spheres.centres) x = centre + (x - centre) * (1.0 - squeeze);
    return out;
}

struct cluster_run {
    const squeezed_cluster& c;
    agglo::solid_bond law{{.tensile_strength = 1e30, .shear_strength = 1e30}};
    agglo::material_table materials{glass, {0.0, 0.0, 1.0}};

    // The stiffness step of the cluster as built.
    [[nodiscard]] double stiffness_step() const {
        const agglo::particle_state<true> s(c.spheres, glass.density);
        const agglo::bond_state bonds(c.spheres, c.pairs, 0.4);
        agglo::pair_list<> pairs(1e-5);
        pairs.rebuild(s.positions(), s.radii());
        const agglo::wall_contact_list<> no_walls(1e-5);
        return agglo::stiffness_time_step(s, agglo::hertz_mindlin{}, bonds, law, pairs, {}, no_walls, materials);
    }

    // Undamped elastic contacts (Hertz) and bonds from a small random stir and the initial overlaps; stable = the
    // kinetic energy stays below 1e3 times all the energy there was at the start (kinetic and Hertz) over 4000 steps:
    // past the limit the growth is geometric, below it energy is conserved to O(dt^2).
    [[nodiscard]] bool stable(double dt) const {
        agglo::particle_state<true> s(c.spheres, glass.density);
        agglo::bond_state bonds(c.spheres, c.pairs, 0.4);
        agglo::pair_list<> pairs(1e-5);
        ver::stir(s, 1e-4, 0.1, 42);
        double e0 = kinetic(s);
        const double e_star = materials(0, 0).effective_youngs_modulus;
        for (std::size_t i = 0; i < s.size(); ++i)
            for (std::size_t j = i + 1; j < s.size(); ++j) {
                const double ri = s.radii()[i], rj = s.radii()[j];
                const double overlap = ri + rj - (s.positions()[i] - s.positions()[j]).norm();
                if (overlap > 0.0) e0 += 8.0 / 15.0 * e_star * std::sqrt(ri * rj / (ri + rj)) * std::pow(overlap, 2.5);
            }
        agglo::leapfrog integrator(dt);
        for (int n = 0; n < 4000; ++n) {
            integrator.step(s, [&](auto& st) {
                agglo::accumulate_contact_forces(st, agglo::hertz_elastic{}, pairs, materials, {dt});
                agglo::accumulate_bond_forces(st, bonds, law, integrator.time(), dt);
            });
            if (!(kinetic(s) < 1e3 * e0)) return false;
        }
        return true;
    }
};

// x(T) of a unit-mass oscillator (k = 4, x0 = 1, v0 = 0) over T = 10 s in `steps` steps whose length swings
// smoothly between 0.5 and 1.5 times T / steps: the grid t_n = t(s_n) of a uniform s_n with
// t(s) = s + 0.5 T / (4 pi) sin(4 pi s / T), which ends on T.
double variable_step_oscillator(int steps) {
    agglo::sphere_packing one;
    one.push_back(agglo::vec3(1, 0, 0), 1.0);
    agglo::particle_state<false> s(one, 1.0);
    s.inverse_masses()[0] = 1.0;
    const double t_end = 10.0, w = 4.0 * std::numbers::pi / t_end;
    const auto grid = [&](int n) {
        const double u = t_end * n / steps;
        return u + 0.5 / w * std::sin(w * u);
    };
    agglo::leapfrog integrator(grid(1));
    for (int n = 0; n < steps; ++n) {
        integrator.set_dt(grid(n + 1) - grid(n));
        integrator.step(s, [&](auto& st) { st.forces()[0] = -4.0 * st.positions()[0]; });
    }
    return s.positions()[0].x();
}

}  // namespace

TEST_CASE("stiffness step: the per-axis sums of one spring, and fixed or untouched particles do not limit it") {
    agglo::sphere_packing one;
    one.push_back(agglo::vec3(0, 0, 0), 1e-3);
    one.push_back(agglo::vec3(5e-3, 0, 0), 1e-3);
    agglo::particle_state<true> s(one, 2500.0);
    const double m = 1.0 / s.inverse_masses()[0], inertia = 1.0 / s.inverse_inertias()[0];
    agglo::global_stiffness k(2);
    CHECK(std::isinf(k.step(s)));
    // Along x: translation K = (k_n, k_t, k_t); rotation (k_twist, k_t l^2 + k_bend, k_t l^2 + k_bend).
    const agglo::spring_stiffness spring{1e5, 3e5, 0.02, 0.01};
    const double lever = 1e-3;
    k.add(0, agglo::vec3::UnitX(), spring, lever);
    const double translation = std::sqrt(m / 3e5);
    const double rotation = std::sqrt(inertia / (3e5 * lever * lever + 0.02));
    CHECK(k.step(s) == Approx(std::min(translation, rotation)).epsilon(1e-12));
    // The same spring along z gives the same step: only the axes swap.
    agglo::global_stiffness kz(2);
    kz.add(0, agglo::vec3::UnitZ(), spring, lever);
    CHECK(kz.step(s) == Approx(k.step(s)).epsilon(1e-12));
    // A fixed particle (inverse mass and inertia zero) does not limit the step.
    s.inverse_masses()[0] = 0.0;
    s.inverse_inertias()[0] = 0.0;
    CHECK(std::isinf(k.step(s)));
    agglo::global_stiffness wrong(3);
    CHECK_THROWS_AS(wrong.step(s), agglo::invalid_parameter);
}

TEST_CASE("stiffness step: a contact's stiffnesses are the derivatives of the Hertz force and Mindlin's 8 G* a") {
    // F = 4/3 E* sqrt(R*) delta^(3/2), so dF/d delta = 2 E* sqrt(R* delta); central difference at h = 1e-4 delta has
    // a relative error ~ h^2 / delta^2 = 1e-8.
    const agglo::pair_properties p = agglo::make_pair_properties(glass, glass, {});
    const double r = 1e-4, delta = 1e-7, h = 1e-11;
    const auto force = [&](double d) { return 4.0 / 3.0 * p.effective_youngs_modulus * std::sqrt(r) * std::pow(d, 1.5); };
    agglo::contact_kinematics c;
    c.effective_radius = r;
    c.overlap = delta;
    const agglo::spring_stiffness k = agglo::musen_hertz_mindlin{}.stiffness(c, p);
    CHECK(k.normal == Approx((force(delta + h) - force(delta - h)) / (2 * h)).epsilon(1e-7));
    CHECK(k.shear == Approx(8.0 * p.effective_shear_modulus * std::sqrt(r * delta)).epsilon(1e-12));
    CHECK(k.bending == 0.0);
}

using agglo_test::linear_spring_law;

TEST_CASE("stiffness step: a user's contact law is stepped by its own springs, between particles and on walls") {
    // Two spheres overlapping by 1 um along x, and the first on a wall below it: with a linear spring and no
    // tangential sub-law, K_x of either sphere is k_n (the shear and rotational sums are zero), so the step is
    // sqrt(m / k_n). Hertz at that overlap would be 2 E* sqrt(R* delta) = 1.4e6 N/m, 70 times stiffer: a step
    // 8.4 times shorter.
    agglo::sphere_packing two;
    const double r = 1e-3, overlap = 1e-6;
    two.push_back(agglo::vec3(0, 0, 0), r);
    two.push_back(agglo::vec3(2 * r - overlap, 0, 0), r);
    const agglo::particle_state<true> s(two, glass.density);
    const double m = 1.0 / s.inverse_masses()[0];
    const agglo::material_table materials(glass, {});
    agglo::pair_list<> pairs(1e-5);
    pairs.rebuild(s.positions(), s.radii());
    const agglo::wall_contact_list<> no_walls(1e-5);
    const agglo::bond_state no_bonds;
    const linear_spring_law law;
    const double step = agglo::stiffness_time_step(s, law, no_bonds, agglo::solid_bond{}, pairs, {}, no_walls, materials);
    CHECK(step == Approx(std::sqrt(m / law.normal.stiffness)).epsilon(1e-12));
    const double hertz = agglo::stiffness_time_step(s, agglo::hertz_elastic{}, no_bonds, agglo::solid_bond{}, pairs, {},
                                                    no_walls, materials);
    CHECK(hertz == Approx(step * std::sqrt(law.normal.stiffness / (2.0 * materials(0, 0).effective_youngs_modulus *
                                                                    std::sqrt(0.5 * r * overlap))))
                       .epsilon(1e-12));

    // A wall at x = -r + delta under the first sphere, pushing along +x: K_x of that sphere doubles.
    const std::vector<agglo::plane_wall> walls{agglo::plane_wall(agglo::vec3(-r + overlap, 0, 0), agglo::vec3::UnitX())};
    agglo::wall_contact_list<> on_walls(1e-5);
    on_walls.rebuild(s.positions(), s.radii(), std::span<const agglo::plane_wall>(walls));
    const double with_wall = agglo::stiffness_time_step(s, law, no_bonds, agglo::solid_bond{}, pairs,
                                                        std::span<const agglo::plane_wall>(walls), on_walls, materials);
    CHECK(with_wall == Approx(std::sqrt(m / (2.0 * law.normal.stiffness))).epsilon(1e-12));
}

namespace {

// Hertz without its closed form, so that the composer must find the impact's overlap from the stored energy.
struct hertz_without_closed_form {
    static constexpr bool needs_rotation = false;
    using history_type = agglo::no_history;
    static constexpr double range_extension = 0.0;

    [[nodiscard]] agglo::normal_response evaluate(const agglo::contact_kinematics& k,
                                                  const agglo::pair_properties& p) const noexcept {
        return agglo::hertz_normal{}.evaluate(k, p);
    }
};

}  // namespace

TEST_CASE("impact step: the deepest overlap of an impact from the law, closed or found, and its springs' step") {
    const agglo::material_table materials(glass, {});
    const agglo::pair_properties& p = materials(0, 0);
    const double r = 1.25e-4, m = glass.density * agglo::sphere_volume(2.5e-4) / 2, v = 0.02;
    // Hertz's closed form, from 1/2 m* v^2 = (8/15) E* sqrt(R*) delta^(5/2) (Johnson 1985, section 11.1).
    const double delta = std::pow(15.0 * m * v * v / (16.0 * p.effective_youngs_modulus * std::sqrt(r)), 0.4);
    const agglo::musen_hertz_mindlin hertz_mindlin;
    CHECK(hertz_mindlin.impact_overlap(p, r, m, v) == Approx(delta).epsilon(1e-14));
    // Found by bisection on the energy, to its relative width of 1e-12.
    const agglo::contact_law<hertz_without_closed_form, agglo::none, agglo::mindlin_tangential> found;
    CHECK(found.impact_overlap(p, r, m, v) == Approx(delta).epsilon(1e-11));
    // The step: the smaller of 2 sqrt(m*/S_n) and 2 sqrt(m*/(3.5 S_t)), S_n = 2 E* a, S_t = 8 G* a, a = sqrt(R* delta).
    const double a = std::sqrt(r * delta);
    const double expected = std::min(2.0 * std::sqrt(m / (2.0 * p.effective_youngs_modulus * a)),
                                     2.0 * std::sqrt(m / (3.5 * 8.0 * p.effective_shear_modulus * a)));
    CHECK(agglo::impact_time_step(hertz_mindlin, p, r, m, v) == Approx(expected).epsilon(1e-12));
    CHECK(agglo::impact_time_step(found, p, r, m, v) == Approx(expected).epsilon(1e-11));
    // For glass the sliding-rolling mode limits it (3.5 S_t / S_n = 3.09), and it is several times the Rayleigh step
    // at these loads (physics.md section 5).
    CHECK(expected == Approx(2.0 * std::sqrt(m / (2.0 * p.effective_youngs_modulus * a)) / 1.7577).epsilon(1e-4));
    CHECK(expected > 3.0 * agglo::rayleigh_time(glass, 2.5e-4));
    // A linear spring stops the impact at v sqrt(m*/k), and with no tangential sub-law its step is 2 sqrt(m*/k).
    const linear_spring_law linear;
    const double k = linear.normal.stiffness;
    CHECK(linear.impact_overlap(p, 1e-3, 1e-6, 0.5) == Approx(0.5 * std::sqrt(1e-6 / k)).epsilon(1e-11));
    CHECK(agglo::impact_time_step(linear, p, 1e-3, 1e-6, 0.5) == Approx(2.0 * std::sqrt(1e-6 / k)).epsilon(1e-14));
    // An impact the spring cannot stop within R* is bounded at R*.
    CHECK(linear.impact_overlap(p, 1e-3, 1.0, 1e3) == 1e-3);
    CHECK_THROWS_AS(agglo::impact_time_step(hertz_mindlin, p, r, m, 0.0), agglo::invalid_parameter);
}

TEST_CASE("stiffness step: below the measured stability limit of bonded clusters, with contacts, and not far below") {
    // Gershgorin bounds the scalar network's limit below by sqrt(2) x the rule's step; in 3-D the rule is PFC's and
    // Yade's heuristic, so the brute force decides: the measured limit (bisection to 1e-3) must lie above the step,
    // and within a factor 3 of it, else the rule would waste steps. Squeezing by 1e-2 and 5e-3 of the distances
    // makes close neighbours overlap by micrometres, and their Hertz contacts shorten the step 2.4 and 5 times.
    for (const auto& [seed, squeeze] : {std::pair{41ull, 0.0}, std::pair{7ull, 1e-2}, std::pair{23ull, 5e-3}}) {
        const squeezed_cluster c = make_cluster(seed, squeeze);
        const cluster_run run{c};
        const double step = run.stiffness_step();
        REQUIRE(std::isfinite(step));
        const double limit = ver::bisect_stability_limit([&](double f) { return run.stable(f * step); }, 0.5, 8.0, 1e-3);
        INFO("seed " << seed << ", squeeze " << squeeze << ": stiffness step " << step << " s, measured limit "
                     << limit << " x the step");
        REQUIRE(std::isfinite(limit));
        CHECK(limit > 1.0);
        CHECK(limit < 3.0);
    }
}

TEST_CASE("stiffness step: leapfrog stays second order when the step changes along the run") {
    // The kick (dt_old + dt) / 2 across a change keeps the variable-step scheme second order for a step that varies
    // smoothly: halving h divides the error by 4 up to O(h^2); [3.6, 4.4] excludes first order (ratio 2).
    const double exact = std::cos(2.0 * 10.0);
    double previous = 0.0;
    for (int steps : {1000, 2000, 4000}) {
        const double error = std::abs(variable_step_oscillator(steps) - exact);
        if (previous > 0.0) {
            INFO("steps " << steps << ", error ratio " << previous / error);
            CHECK(previous / error > 3.6);
            CHECK(previous / error < 4.4);
        }
        previous = error;
    }
    agglo::leapfrog integrator(1e-3);
    CHECK_THROWS_AS(integrator.set_dt(0.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(integrator.set_dt(std::nan("")), agglo::invalid_parameter);
}

// Single-contact impacts against Hertz theory and the input restitution: the Chung & Ooi (2011) benchmarks 1-4
// (physics.md section 7), plus the conservation laws of an isolated frictional collision.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace {

// Hertz theory of a head-on elastic impact at relative speed v (Johnson 1985, section 11.4):
//     delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5),   F_max = (4/3) E* sqrt(R*) delta_max^(3/2),
//     t_c = 2 (delta_max / v) int_0^1 (1 - x^(5/2))^(-1/2) dx = 2 (delta_max / v) (2/5) B(2/5, 1/2)
// which is 2.9432 delta_max / v = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
struct hertz_theory {
    double overlap, force, duration;
};
hertz_theory hertz_impact(double e_star, double r_star, double m_star, double v) {
    const double overlap = std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
    const double beta = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    return {overlap, 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(overlap, 1.5),
            2.0 * overlap / v * 0.4 * beta};
}

struct impact_record {
    double max_overlap = 0.0, max_force = 0.0, duration = 0.0;
    agglo::vec3 v_i_after, v_j_after;
};

// Time at which the sampled overlap crosses zero between two samples, by linear interpolation: near either end of
// the contact the overlap is linear in time (finite approach speed, vanishing force), so this is O(dt^2).
double crossing(double t0, double d0, double t1, double d1) { return t0 + (t1 - t0) * d0 / (d0 - d1); }

template <class Law>
impact_record two_sphere_impact(const Law& law, const agglo::material& m, const agglo::interaction& c, double r_i,
                                double r_j, double speed, double steps_per_contact) {
    agglo::sphere_packing spheres;
    const double gap = 0.01 * std::min(r_i, r_j);
    spheres.push_back(agglo::vec3(r_i + 0.5 * gap, 0, 0), r_i);
    spheres.push_back(agglo::vec3(-r_j - 0.5 * gap, 0, 0), r_j);
    agglo::particle_state<true> state(spheres, m.density);
    const double m_i = 1.0 / state.inverse_masses()[0], m_j = 1.0 / state.inverse_masses()[1];
    const double m_star = m_i * m_j / (m_i + m_j);
    // Equal and opposite momenta: the centre of mass rests at the origin.
    state.velocities()[0] = agglo::vec3(-speed * m_star / m_i, 0, 0);
    state.velocities()[1] = agglo::vec3(speed * m_star / m_j, 0, 0);
    const agglo::material_table table(m, c);
    const auto theory =
        hertz_impact(table(0, 0).effective_youngs_modulus, r_i * r_j / (r_i + r_j), m_star, speed);
    const double dt = theory.duration / steps_per_contact;
    agglo::leapfrog integrator(dt);
    agglo::pair_list<agglo::history_of<Law>> pairs(0.1 * std::min(r_i, r_j));

    impact_record rec;
    double previous_overlap = -1.0, previous_t = 0.0, t_start = -1.0;
    const std::size_t max_steps = static_cast<std::size_t>(10 * steps_per_contact);
    for (std::size_t n = 0; n < max_steps; ++n) {
        const double t = integrator.time();
        const double overlap = r_i + r_j - (state.positions()[0] - state.positions()[1]).norm();
        integrator.step(state, [&](auto& s) { agglo::accumulate_contact_forces(s, law, pairs, table, {dt}); });
        rec.max_overlap = std::max(rec.max_overlap, overlap);
        rec.max_force = std::max(rec.max_force, state.forces()[0].norm());
        if (n > 0 && previous_overlap <= 0.0 && overlap > 0.0) t_start = crossing(previous_t, previous_overlap, t, overlap);
        if (n > 0 && previous_overlap > 0.0 && overlap <= 0.0) {
            rec.duration = crossing(previous_t, previous_overlap, t, overlap) - t_start;
            break;
        }
        previous_overlap = overlap;
        previous_t = t;
    }
    rec.v_i_after = state.velocities()[0];
    rec.v_j_after = state.velocities()[1];
    return rec;
}

struct wall_record {
    double max_overlap = 0.0, max_force = 0.0, min_force = 0.0, duration = 0.0;
    double max_friction_ratio = 0.0;                  // max |F_t| / (mu |F_n|) over the contact
    double normal_impulse = 0.0, tangential_impulse = 0.0;  // N s
    double tensile_impulse = 0.0;                           // N s, of the normal force where it pulls
    agglo::vec3 v_after, w_after;
};

// A sphere (centre at height r + gap) hitting the rigid plane z = 0 with velocity (v_t, 0, -v_n).
template <class Law>
wall_record wall_impact(const Law& law, const agglo::material& m, const agglo::material& wall_material,
                        const agglo::interaction& c, double r, double v_n, double v_t, double dt) {
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0, 0, r * 1.001), r);
    agglo::particle_state<true> state(spheres, m.density);
    state.velocities()[0] = agglo::vec3(v_t, 0, -v_n);
    agglo::material_table table(m, c);
    const agglo::material_id steel = table.add(wall_material, c);
    std::vector<agglo::plane_wall> walls{agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), steel)};
    agglo::leapfrog integrator(dt);
    agglo::wall_contact_list<agglo::history_of<Law>> contacts(0.1 * r);

    wall_record rec;
    double previous_overlap = -1.0, previous_t = 0.0, t_start = -1.0;
    for (std::size_t n = 0; n < 100'000'000; ++n) {
        const double t = integrator.time();
        const double overlap = r - state.positions()[0].z();
        integrator.step(state, [&](auto& s) {
            agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), contacts, table, {dt});
        });
        const agglo::vec3 f = state.forces()[0];
        rec.max_overlap = std::max(rec.max_overlap, overlap);
        rec.max_force = std::max(rec.max_force, f.z());
        rec.min_force = std::min(rec.min_force, f.z());
        rec.normal_impulse += f.z() * dt;
        rec.tangential_impulse += f.x() * dt;
        rec.tensile_impulse += std::max(0.0, -f.z()) * dt;
        if (f.z() != 0.0 && c.friction > 0.0)
            rec.max_friction_ratio =
                std::max(rec.max_friction_ratio, std::hypot(f.x(), f.y()) / (c.friction * std::abs(f.z())));
        if (n > 0 && previous_overlap <= 0.0 && overlap > 0.0) t_start = crossing(previous_t, previous_overlap, t, overlap);
        if (n > 0 && previous_overlap > 0.0 && overlap <= 0.0) {
            rec.duration = crossing(previous_t, previous_overlap, t, overlap) - t_start;
            break;
        }
        previous_overlap = overlap;
        previous_t = t;
    }
    rec.v_after = state.velocities()[0];
    rec.w_after = state.angular_velocities()[0];
    return rec;
}

const agglo::material glass_c1{4.8e10, 0.20, 2800.0};       // Chung & Ooi test 1
const agglo::material aluminium_c2{7.0e10, 0.30, 2699.0};   // test 2
const agglo::material alumina_c3{3.8e11, 0.23, 4000.0};     // tests 3 and 4
const agglo::material rigid{std::numeric_limits<double>::infinity(), 0.30, 7800.0};

}  // namespace

// With T_c / dt = 1000 the sampled peaks lie within (pi dt / T_c)^2 / 8 ~ 1.2e-6 of the sampled curve's true peak
// and the leapfrog's own error is O((dt/T_c)^2) ~ 1e-6 times an O(10) constant, so 1e-4 relative is a safe bound
// that still catches any error in a coefficient (the smallest plausible mistake, e.g. 2.868 vs 2.9432, is 2.6 %).
TEST_CASE("Chung & Ooi test 1: two glass spheres at +-10 m/s follow Hertz theory") {
    const double r = 0.01, v = 20.0;
    const agglo::material_table table(glass_c1, {});
    const double m = glass_c1.density * agglo::sphere_volume(r);
    const auto theory = hertz_impact(table(0, 0).effective_youngs_modulus, r / 2, m / 2, v);
    // The closed form quoted in physics.md.
    CHECK(theory.duration ==
          Approx(2.868 * std::pow((m / 2) * (m / 2) / (r / 2 * std::pow(table(0, 0).effective_youngs_modulus, 2) * v),
                                  0.2))
              .epsilon(2e-4));
    const auto rec = two_sphere_impact(agglo::hertz_elastic{}, glass_c1, {}, r, r, v, 1000);
    CHECK(rec.max_overlap == Approx(theory.overlap).epsilon(1e-4));
    CHECK(rec.max_force == Approx(theory.force).epsilon(1e-4));
    CHECK(rec.duration == Approx(theory.duration).epsilon(1e-4));
    // Elastic: the rebound speed equals the impact speed to O(dt^2) (the force is smooth, F ~ delta^(3/2)).
    CHECK((rec.v_i_after - rec.v_j_after).x() == Approx(v).epsilon(1e-5));
}

TEST_CASE("unequal spheres: the effective radius and mass enter Hertz theory as harmonic means") {
    const double r_i = 0.01, r_j = 0.004, v = 5.0;
    const agglo::material_table table(glass_c1, {});
    const double m_i = glass_c1.density * agglo::sphere_volume(r_i), m_j = glass_c1.density * agglo::sphere_volume(r_j);
    const auto theory =
        hertz_impact(table(0, 0).effective_youngs_modulus, r_i * r_j / (r_i + r_j), m_i * m_j / (m_i + m_j), v);
    const auto rec = two_sphere_impact(agglo::hertz_elastic{}, glass_c1, {}, r_i, r_j, v, 1000);
    CHECK(rec.max_overlap == Approx(theory.overlap).epsilon(1e-4));
    CHECK(rec.max_force == Approx(theory.force).epsilon(1e-4));
    CHECK(rec.duration == Approx(theory.duration).epsilon(1e-4));
}

TEST_CASE("Chung & Ooi test 2: an aluminium sphere on a rigid plane follows Hertz theory with R* = r, m* = m") {
    const double r = 0.1, v = 0.2;
    const double m = aluminium_c2.density * agglo::sphere_volume(r);
    const double e_star = aluminium_c2.youngs_modulus / (1.0 - 0.3 * 0.3);  // rigid plane adds no compliance
    const auto theory = hertz_impact(e_star, r, m, v);
    const auto rec = wall_impact(agglo::hertz_elastic{}, aluminium_c2, rigid, {}, r, v, 0.0, theory.duration / 1000);
    CHECK(rec.max_overlap == Approx(theory.overlap).epsilon(1e-4));
    CHECK(rec.max_force == Approx(theory.force).epsilon(1e-4));
    CHECK(rec.duration == Approx(theory.duration).epsilon(1e-4));
    CHECK(rec.v_after.z() == Approx(v).epsilon(1e-5));
}

// The rebound speed ratio of the Tsuji-type model does not depend on the impact speed, and in the limit dt -> 0 it
// equals the e from which beta was derived (measured: |e_out - e| shrinks 8-fold when dt does, to 1e-4 at
// T_c / dt = 8000). At finite dt the dashpot reads the leapfrog's half-step-old velocity, a first-order error:
// measured 9e-4 relative at e = 0.2 and T_c / dt = 1000. With T_c / dt = 2000 that is 4.5e-4, so we allow 1e-3
// relative, and ask the error to halve (ratio 1.6 ... 2.4) when dt halves, which pins down the first order.
TEST_CASE("Chung & Ooi test 3: restitution out equals restitution in for e = 0.2 ... 0.9") {
    const double r = 0.0025, v = 3.9;
    const double m = alumina_c3.density * agglo::sphere_volume(r);
    const double e_star = alumina_c3.youngs_modulus / (1.0 - 0.23 * 0.23);
    const double contact_time = hertz_impact(e_star, r, m, v).duration;
    for (double e : {0.2, 0.3, 0.5, 0.7, 0.9}) {
        const agglo::interaction c{0.0, 0.0, e};
        const auto coarse = wall_impact(agglo::hertz_damped{}, alumina_c3, rigid, c, r, v, 0.0, contact_time / 2000);
        const auto fine = wall_impact(agglo::hertz_damped{}, alumina_c3, rigid, c, r, v, 0.0, contact_time / 4000);
        const double e_coarse = coarse.v_after.z() / v, e_fine = fine.v_after.z() / v;
        INFO("e_in = " << e << ", e_out = " << e_coarse << " (T_c/dt = 2000), " << e_fine << " (4000)");
        CHECK(e_coarse == Approx(e).epsilon(1e-3));
        // Only where the first-order term dominates: from e = 0.5 on both errors are below 4e-5, where the O(dt^2)
        // term and the model's own residual (about 1e-5) blur the ratio.
        if (e <= 0.3) {
            const double ratio = (e_coarse - e) / (e_fine - e);
            CHECK(ratio > 1.6);
            CHECK(ratio < 2.4);
        }
    }
}

// Speed independence: the same e at 3.9 and 0.39 m/s, each run at T_c / dt = 2000 of its own contact; the two
// differ only by the first-order error above (where the contact starts between grid points), well below 1e-3.
TEST_CASE("restitution does not depend on the impact speed") {
    const double r = 0.0025;
    const double m = alumina_c3.density * agglo::sphere_volume(r);
    const double e_star = alumina_c3.youngs_modulus / (1.0 - 0.23 * 0.23);
    const agglo::interaction c{0.0, 0.0, 0.4};
    std::vector<double> rebound;
    for (double v : {0.39, 3.9, 20.0}) {
        const auto rec = wall_impact(agglo::hertz_damped{}, alumina_c3, rigid, c, r, v, 0.0,
                                     hertz_impact(e_star, r, m, v).duration / 2000);
        rebound.push_back(rec.v_after.z() / v);
    }
    CHECK(rebound[0] == Approx(rebound[1]).epsilon(1e-3));
    CHECK(rebound[2] == Approx(rebound[1]).epsilon(1e-3));
}

// With the total normal force clamped at zero the late, tensile part of the dashpot force is cut off, so the
// sphere leaves faster than requested: e_out > e, by more at low e.
TEST_CASE("clamping the normal force at zero raises the rebound above the requested restitution") {
    const double r = 0.0025, v = 3.9;
    const double m = alumina_c3.density * agglo::sphere_volume(r);
    const double e_star = alumina_c3.youngs_modulus / (1.0 - 0.23 * 0.23);
    agglo::hertz_damped clamped;
    clamped.damping.prevent_attraction = true;
    const agglo::interaction c{0.0, 0.0, 0.2};
    const double dt = hertz_impact(e_star, r, m, v).duration / 2000;
    const auto free_rec = wall_impact(agglo::hertz_damped{}, alumina_c3, rigid, c, r, v, 0.0, dt);
    const auto clamped_rec = wall_impact(clamped, alumina_c3, rigid, c, r, v, 0.0, dt);
    INFO("e_out free " << free_rec.v_after.z() / v << ", clamped " << clamped_rec.v_after.z() / v);
    CHECK(clamped_rec.v_after.z() > free_rec.v_after.z() * 1.01);
    // Without the clamp the wall pulls the sphere back near the end of the contact; with it, never.
    CHECK(free_rec.min_force < 0.0);
    CHECK(clamped_rec.min_force == 0.0);
}

// Chung & Ooi test 4 at a grazing angle: the sphere slides throughout, so every step's tangential force sits on
// the Coulomb limit and never above it, and the tangential impulse is mu times the normal one. Round-off is the
// only slack in the limit (1e-12 relative). The impulse ratio misses mu only in the first step or two, before the
// spring has reached the limit: 1e-3 relative allows that.
TEST_CASE("Chung & Ooi test 4, 80 degrees: sliding friction is capped at mu F_n and gives impulse ratio mu") {
    const double r = 0.0025, speed = 3.9, angle = 80.0 * std::numbers::pi / 180.0, mu = 0.092;
    const double m = alumina_c3.density * agglo::sphere_volume(r);
    const double e_star = alumina_c3.youngs_modulus / (1.0 - 0.23 * 0.23);
    const double v_n = speed * std::cos(angle), v_t = speed * std::sin(angle);
    const double dt = hertz_impact(e_star, r, m, v_n).duration / 2000;
    const agglo::interaction c{mu, 0.0, 1.0};
    const auto rec = wall_impact(agglo::hertz_mindlin{}, alumina_c3, rigid, c, r, v_n, v_t, dt);
    CHECK(rec.max_friction_ratio <= 1.0 + 1e-12);
    CHECK(-rec.tangential_impulse / rec.normal_impulse == Approx(mu).epsilon(1e-3));
    // Impulse balance of the rebound: the normal impulse reverses v_n (elastic: 2 m v_n to O(dt^2), 1e-5), the
    // tangential impulse slows the sliding, and its moment about the centre spins the sphere up
    // (lever r - delta/2, so the spin is within delta_max / r ~ 1e-3 of the rigid-lever value).
    CHECK(rec.normal_impulse == Approx(2.0 * m * v_n).epsilon(1e-5));
    CHECK(rec.v_after.x() == Approx(v_t + rec.tangential_impulse / m).epsilon(1e-12));
    const double inertia = 0.4 * m * r * r;
    CHECK(rec.w_after.y() == Approx(-r * rec.tangential_impulse / inertia).epsilon(2e-3));

    // The same impact damped (e = 0.5; Chung & Ooi test 6 in miniature). With friction on the elastic force (the
    // default, MUSEN's) the tangential impulse is still mu J_n, because the dashpot's impulse over a contact is the
    // integral of c(delta) d delta and vanishes: 1e-3 as above. With friction on the total force (LAMMPS's choice) it
    // also acts on the tensile end of the dashpot, measured 6.7 % more; the check asks for more than 3 %, and for the
    // excess to be twice the tensile share of J_n (to 10 %).
    const agglo::interaction damped{mu, 0.0, 0.5};
    const auto elastic = wall_impact(agglo::hertz_mindlin{}, alumina_c3, rigid, damped, r, v_n, v_t, dt);
    CHECK(-elastic.tangential_impulse / elastic.normal_impulse == Approx(mu).epsilon(1e-3));
    agglo::hertz_mindlin total_law;
    total_law.tangential.limit = agglo::coulomb_limit::total;
    const auto total = wall_impact(total_law, alumina_c3, rigid, damped, r, v_n, v_t, dt);
    const double excess = -total.tangential_impulse / (mu * total.normal_impulse) - 1.0;
    INFO("excess " << excess << ", tensile share of J_n " << total.tensile_impulse / total.normal_impulse);
    CHECK(excess > 0.03);
    CHECK(excess == Approx(2.0 * total.tensile_impulse / total.normal_impulse).epsilon(0.1));
}

// An isolated collision of two unequal, spinning spheres with friction, damping and the spring-dashpot rolling
// resistance (whose torques are equal and opposite): linear momentum and angular momentum about the origin are
// conserved to round-off. Measured after each full leapfrog step (x_{n+1}, v_{n+1/2}, w_{n+1/2}) the discrete
// angular momentum changes by dt sum (x_{n+1} x F + M), which the lever arms l_i + l_j = |x_i - x_j| make vanish;
// 1e-12 relative to the momenta involved is a few hundred ulps over the collision.
TEST_CASE("an isolated frictional collision conserves momentum and angular momentum") {
    const agglo::material glass{6e10, 0.21, 2500.0};
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0.0011, 0.0002, 0.0001), 0.001);
    spheres.push_back(agglo::vec3(-0.0006, -0.0001, 0.0), 0.0005);
    agglo::particle_state<true> state(spheres, glass.density);
    state.velocities()[0] = agglo::vec3(-1.0, 0.3, 0.1);
    state.velocities()[1] = agglo::vec3(2.0, -0.5, 0.2);
    state.angular_velocities()[0] = agglo::vec3(100.0, -300.0, 200.0);
    state.angular_velocities()[1] = agglo::vec3(-500.0, 0.0, 800.0);
    const agglo::material_table table(glass, {0.3, 0.1, 0.5});
    const agglo::hertz_mindlin_rolling_c law;
    const double dt = 1e-8;
    agglo::leapfrog integrator(dt);
    agglo::pair_list<agglo::history_of<agglo::hertz_mindlin_rolling_c>> pairs(1e-4);

    auto momentum = [&] {
        agglo::vec3 p = agglo::vec3::Zero();
        for (std::size_t i = 0; i < 2; ++i) p += state.velocities()[i] / state.inverse_masses()[i];
        return p;
    };
    auto angular_momentum = [&] {
        agglo::vec3 l = agglo::vec3::Zero();
        for (std::size_t i = 0; i < 2; ++i)
            l += state.positions()[i].cross(state.velocities()[i]) / state.inverse_masses()[i] +
                 state.angular_velocities()[i] / state.inverse_inertias()[i];
        return l;
    };
    auto step = [&] {
        integrator.step(state, [&](auto& s) { return agglo::accumulate_contact_forces(s, law, pairs, table, {dt}); });
    };
    step();  // the first, half kick is taken in free flight: the momenta are those of the initial state
    const agglo::vec3 p0 = momentum(), l0 = angular_momentum();
    const double p_scale = 2.0 / state.inverse_masses()[0];
    const double l_scale = 2.0 * 0.001 * p_scale + 1000.0 / state.inverse_inertias()[0];
    bool touched = false;
    for (int n = 0; n < 20000; ++n) {
        step();
        touched = touched || state.forces()[0].squaredNorm() > 0.0;
        REQUIRE((momentum() - p0).norm() <= 1e-12 * p_scale);
        REQUIRE((angular_momentum() - l0).norm() <= 1e-12 * l_scale);
    }
    CHECK(touched);
    // The spins changed (friction and rolling resistance acted), so the check above was not vacuous.
    CHECK((state.angular_velocities()[0] - agglo::vec3(100.0, -300.0, 200.0)).norm() > 1.0);
}

// Energy accounting of a damped frictional impact: after separation the kinetic energy lost equals what the
// driver booked as dissipated (damping + friction + rolling). Each step's booking is the work the contact forces
// did at the half-step-old velocities less the change in stored energy, so the account differs from the kinetic
// energy (which the leapfrog changes at the mid-step velocity) by a first-order error: measured 1.8e-3 at
// T_c/dt = 1000 and 4.5e-4 at 4000 with Mindlin and damping; the constant rolling torque's spin chatter adds about
// +-1e-3. At T_c/dt = 2000 we allow 3e-3.
TEST_CASE("kinetic energy lost in a damped oblique impact equals the booked dissipation") {
    const double r = 0.0025, v_n = 1.0, v_t = 1.5;
    const double m = alumina_c3.density * agglo::sphere_volume(r);
    const double e_star = alumina_c3.youngs_modulus / (1.0 - 0.23 * 0.23);
    const double dt = hertz_impact(e_star, r, m, v_n).duration / 2000;
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0, 0, r * 1.001), r);
    agglo::particle_state<true> state(spheres, alumina_c3.density);
    state.velocities()[0] = agglo::vec3(v_t, 0, -v_n);
    state.angular_velocities()[0] = agglo::vec3(0, 0, 0);
    agglo::material_table table(alumina_c3, {0.3, 0.05, 0.5});
    const agglo::material_id plate = table.add(rigid, {0.3, 0.05, 0.5});
    std::vector<agglo::plane_wall> walls{agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), plate)};
    agglo::leapfrog integrator(dt);
    const agglo::musen_hertz_mindlin law;
    agglo::wall_contact_list<agglo::history_of<agglo::musen_hertz_mindlin>> contacts(0.1 * r);
    agglo::contact_energy_totals totals;
    auto kinetic = [&] {
        const double inertia = 1.0 / state.inverse_inertias()[0];
        return 0.5 * m * state.velocities()[0].squaredNorm() + 0.5 * inertia * state.angular_velocities()[0].squaredNorm();
    };
    const double before = kinetic();
    for (int n = 0; n < 20000; ++n)
        integrator.step(state, [&](auto& s) {
            totals.add_step(agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), contacts,
                                                          table, {dt})
                                .energy);
        });
    REQUIRE(state.positions()[0].z() > r);  // separated
    const double lost = before - kinetic();
    INFO("lost " << lost << ", damping " << totals.damping << ", friction " << totals.friction << ", rolling "
                 << totals.rolling);
    CHECK(totals.stored() == 0.0);
    CHECK(totals.damping > 0.0);
    CHECK(totals.friction > 0.0);
    CHECK(totals.dissipated() == Approx(lost).epsilon(3e-3));
}


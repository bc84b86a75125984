// The contact-law building blocks: pair properties, Hertz's law exactly, the sub-laws' limits, the composer's
// compile-time traits, and the driver's Newton's third law and torque balance.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include "linear_spring.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <type_traits>
#include <vector>

namespace {
const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};

agglo::contact_kinematics touching(double overlap, double r_star, double m_star) {
    agglo::contact_kinematics k;
    k.overlap = overlap;
    k.effective_radius = r_star;
    k.effective_mass = m_star;
    k.normal = agglo::vec3::UnitZ();
    k.radius_i = k.radius_j = 2 * r_star;
    k.lever_i = k.lever_j = 2 * r_star - overlap / 2;
    return k;
}
}  // namespace

TEST_CASE("pair properties follow the series formulas for E* and G*") {
    agglo::material_table table(glass, {0.2, 0.05, 0.5});
    const agglo::material_id wall = table.add(steel, {0.3, 0.1, 0.6});
    const double g_glass = 6e10 / (2 * 1.21), g_steel = 2e11 / (2 * 1.3);
    const auto& gs = table(0, wall);
    CHECK(gs.effective_youngs_modulus == Approx(1.0 / ((1 - 0.21 * 0.21) / 6e10 + (1 - 0.09) / 2e11)).epsilon(1e-15));
    CHECK(gs.effective_shear_modulus == Approx(1.0 / ((2 - 0.21) / g_glass + (2 - 0.3) / g_steel)).epsilon(1e-15));
    CHECK(table(wall, 0).effective_youngs_modulus == gs.effective_youngs_modulus);
    CHECK(table(0, 0).effective_youngs_modulus == Approx(6e10 / (2 * (1 - 0.21 * 0.21))).epsilon(1e-15));
    CHECK(gs.friction == 0.3);  // the added material's coefficients apply to its pairs with earlier ones
    table.set_interaction(0, wall, {0.25, 0.07, 0.4});
    CHECK(table(wall, 0).friction == 0.25);
    CHECK(table(0, 0).friction == 0.2);
    // beta = ln e / sqrt(pi^2 + ln^2 e)
    CHECK(table(0, wall).damping_ratio == Approx(std::log(0.4) / std::hypot(std::numbers::pi, std::log(0.4))).epsilon(1e-15));
    CHECK(agglo::restitution_damping_ratio(1.0) == 0.0);
    // A rigid body contributes no compliance.
    const agglo::material rigid{std::numeric_limits<double>::infinity(), 0.3, 1.0};
    agglo::material_table with_rigid(glass, {});
    const auto plate = with_rigid.add(rigid, {});
    CHECK(with_rigid(0, plate).effective_youngs_modulus == Approx(6e10 / (1 - 0.21 * 0.21)).epsilon(1e-15));

    CHECK_THROWS_AS(agglo::material_table(agglo::material{-1.0, 0.2, 1.0}, {}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::material_table(agglo::material{1e9, 0.6, 1.0}, {}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::material_table(glass, {0.2, 0.0, 0.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::material_table(glass, {-0.1, 0.0, 0.5}), agglo::invalid_parameter);
    CHECK_THROWS_AS(table.at(0, 7), agglo::invalid_parameter);
}

TEST_CASE("Hertz: F = 4/3 E* sqrt(R*) delta^1.5, S_n = dF/d delta, U = integral of F") {
    const agglo::material_table table(glass, {});
    const auto& p = table(0, 0);
    const agglo::hertz_normal hertz;
    for (double r_star : {1e-4, 2.5e-4, 5e-3})
        for (double overlap : {1e-9, 1e-7, 3e-6}) {
            const auto n = hertz.evaluate(touching(overlap, r_star, 1.0), p);
            const double e = p.effective_youngs_modulus;
            // Exact to rounding: a few ulps.
            CHECK(n.force == Approx(4.0 / 3.0 * e * std::sqrt(r_star) * std::pow(overlap, 1.5)).epsilon(1e-14));
            CHECK(n.contact_radius == Approx(std::sqrt(r_star * overlap)).epsilon(1e-15));
            CHECK(n.stiffness == Approx(2.0 * e * std::sqrt(r_star * overlap)).epsilon(1e-14));
            CHECK(n.energy == Approx(8.0 / 15.0 * e * std::sqrt(r_star) * std::pow(overlap, 2.5)).epsilon(1e-14));
            // Stiffness and energy against the force itself: central difference (error ~ (h/delta)^2 = 1e-8) and
            // Simpson's rule on 2000 panels of a delta^(3/2) integrand (error < 1e-9 relative).
            const double h = 1e-4 * overlap;
            const double slope = (hertz.evaluate(touching(overlap + h, r_star, 1.0), p).force -
                                  hertz.evaluate(touching(overlap - h, r_star, 1.0), p).force) /
                                 (2 * h);
            CHECK(n.stiffness == Approx(slope).epsilon(1e-7));
            const int panels = 2000;
            double integral = 0.0;
            for (int s = 0; s <= panels; ++s) {
                const double w = (s == 0 || s == panels) ? 1.0 : (s % 2 ? 4.0 : 2.0);
                integral += w * hertz.evaluate(touching(overlap * s / panels + 1e-300, r_star, 1.0), p).force;
            }
            integral *= overlap / panels / 3.0;
            CHECK(n.energy == Approx(integral).epsilon(1e-6));
        }
}

TEST_CASE("the composer derives traits and history at compile time, empty slots cost nothing") {
    STATIC_REQUIRE(std::is_empty_v<agglo::hertz_elastic>);
    STATIC_REQUIRE(std::is_empty_v<agglo::contact_law<agglo::hertz_normal, agglo::none, agglo::none, agglo::none>>);
    STATIC_REQUIRE(sizeof(agglo::hertz_damped) == sizeof(bool));  // the clamp flag is its only state
    STATIC_REQUIRE(std::is_same_v<agglo::history_of<agglo::hertz_damped>, agglo::no_history>);
    STATIC_REQUIRE(std::is_same_v<agglo::history_of<agglo::hertz_elastic>, agglo::no_history>);
    STATIC_REQUIRE(!agglo::pair_list<agglo::history_of<agglo::hertz_damped>>::stores_history);
    // Mindlin: the spring vector and its energy; rolling model C adds its own; model A adds nothing.
    STATIC_REQUIRE(sizeof(agglo::history_of<agglo::hertz_mindlin>) == sizeof(agglo::vec3) + sizeof(double));
    STATIC_REQUIRE(sizeof(agglo::history_of<agglo::musen_hertz_mindlin>) == sizeof(agglo::vec3) + sizeof(double));
    STATIC_REQUIRE(sizeof(agglo::history_of<agglo::hertz_mindlin_rolling_c>) ==
                   2 * (sizeof(agglo::vec3) + sizeof(double)));
    STATIC_REQUIRE(!agglo::hertz_mindlin::needs_rotation);
    STATIC_REQUIRE(agglo::musen_hertz_mindlin::needs_rotation);
    STATIC_REQUIRE(agglo::hertz_mindlin_rolling_c::needs_rotation);
    STATIC_REQUIRE(agglo::musen_hertz_mindlin::range_extension == 0.0);
}

TEST_CASE("Mindlin: the force never exceeds mu |F_n|, and a slip leaves the spring alone holding the limit force") {
    const agglo::material_table table(glass, {0.2, 0.0, 0.5});
    const auto& p = table(0, 0);
    const agglo::hertz_mindlin law;
    agglo::history_of<agglo::hertz_mindlin> h;
    auto k = touching(1e-7, 2.5e-4, 1e-7);
    const double dt = 1e-8;
    bool slid = false;
    for (int n = 0; n < 2000; ++n) {
        k.tangential_velocity = agglo::vec3(0.5 * std::cos(n * 0.01), 0.5 * std::sin(n * 0.003), 0.0);
        const auto r = law.evaluate<false>(k, p, h, dt);
        const double f_n = r.force.z();
        const agglo::vec3 f_t(r.force.x(), r.force.y(), 0.0);
        REQUIRE(f_t.norm() <= 0.2 * std::abs(f_n) * (1 + 1e-12));
        // Reconstruct the force from the stored spring: -S_t xi - eta_t v_t while sticking; -S_t xi alone after a
        // slip (the dashpot is not folded into the spring).
        const auto normal = law.normal.evaluate(k, p);
        const double s_t = law.tangential.stiffness(k, p, normal);
        const double eta_t = law.damping.evaluate(k, p, s_t);
        const bool sliding = f_t.norm() >= 0.2 * std::abs(f_n) * (1 - 1e-12);
        const agglo::vec3 rebuilt =
            -s_t * h.tangential.displacement - (sliding ? 0.0 : eta_t) * k.tangential_velocity;
        REQUIRE((rebuilt - f_t).norm() <= 1e-9 * f_t.norm() + 1e-300);
        slid = slid || sliding;
    }
    CHECK(slid);
}

TEST_CASE("Mindlin: a stuck spring turns with the contact plane and keeps its length") {
    const agglo::material_table table(glass, {10.0, 0.0, 1.0});  // friction high enough never to slide
    const agglo::hertz_mindlin law;
    agglo::history_of<agglo::hertz_mindlin> h;
    auto k = touching(1e-7, 2.5e-4, 1e-7);
    k.tangential_velocity = agglo::vec3(1.0, 0.0, 0.0);
    (void)law.evaluate<false>(k, table(0, 0), h, 1e-8);
    const double length = h.tangential.displacement.norm();
    REQUIRE(length == Approx(1e-8).epsilon(1e-12));
    // Turn the normal by 30 degrees about y; no further motion.
    const double a = std::numbers::pi / 6;
    k.normal = agglo::vec3(std::sin(a), 0.0, std::cos(a));
    k.tangential_velocity.setZero();
    (void)law.evaluate<false>(k, table(0, 0), h, 1e-8);
    CHECK(h.tangential.displacement.norm() == Approx(length).epsilon(1e-12));
    CHECK(std::abs(h.tangential.displacement.dot(k.normal)) <= 1e-12 * length);
}

TEST_CASE("rolling: the constant torque opposes each spin, the spring-dashpot holds a moment up to mu_r R* F_n") {
    const agglo::material_table table(glass, {0.2, 0.05, 1.0});
    const auto& p = table(0, 0);
    auto k = touching(1e-7, 2.5e-4, 1e-7);
    const auto normal = agglo::hertz_normal{}.evaluate(k, p);
    agglo::no_history none_kept;
    k.spin_i = agglo::vec3(0.0, 3.0, 4.0);
    const auto a = agglo::constant_torque_rolling{}.evaluate(k, p, normal, none_kept, 1e-8);
    CHECK(a.torque_i.norm() == Approx(0.05 * normal.force * k.radius_i).epsilon(1e-14));
    CHECK(a.torque_i.dot(k.spin_i) == Approx(-a.torque_i.norm() * 5.0).epsilon(1e-14));
    CHECK(a.torque_j.isZero());  // w_j = 0: no torque and no NaN

    // Model C: a steady relative spin winds the spring up to the limit, never beyond.
    agglo::spring_dashpot_rolling c;
    c.damping_ratio = 0.0;
    agglo::spring_dashpot_rolling::history_type h;
    k.spin_i = agglo::vec3(0.0, 10.0, 0.0);  // reaches the limit angle F / (2.25 mu_r R* S_n) = 2.4e-3 rad in 2.4e4 steps
    k.inverse_mass_i = k.inverse_mass_j = 1e7;
    k.inverse_inertia_i = k.inverse_inertia_j = 1e15;
    const double limit = 0.05 * k.effective_radius * normal.force;
    const double k_r = 2.25 * std::pow(0.05 * k.effective_radius, 2) * normal.stiffness;
    double previous = 0.0;
    for (int n = 1; n <= 100000; ++n) {
        const auto r = c.evaluate(k, p, normal, h, 1e-8);
        REQUIRE(r.torque_i.norm() <= limit * (1 + 1e-12));
        REQUIRE((r.torque_i + r.torque_j).isZero());
        if (n == 1) CHECK(r.torque_i.y() == Approx(-k_r * 1e-7).epsilon(1e-12));
        previous = r.torque_i.norm();
    }
    CHECK(previous == Approx(limit).epsilon(1e-12));
}

// A random cluster of overlapping, spinning, moving spheres of two materials: every pair force is applied once with
// opposite signs, and the torques are those of forces at the contact points, so the total force and the total
// moment about the origin vanish up to round-off (1e-12 of the largest single contribution).
TEST_CASE("driver: action equals reaction and the moments balance in a random cluster") {
    agglo::rng g(11);
    agglo::sphere_packing spheres;
    for (int i = 0; i < 60; ++i) spheres.push_back(1e-3 * g.in_unit_ball(), g.uniform(2e-4, 4e-4));
    agglo::particle_state<true> state(spheres, 2500.0);
    std::vector<agglo::material_id> ids(60);
    for (std::size_t i = 0; i < 60; ++i) {
        state.velocities()[i] = g.in_unit_ball();
        state.angular_velocities()[i] = 1e3 * g.in_unit_ball();
        ids[i] = static_cast<agglo::material_id>(i % 2);
    }
    agglo::material_table table(glass, {0.3, 0.05, 0.5});
    table.add(steel, {0.2, 0.1, 0.7});
    const agglo::hertz_mindlin_rolling_c law;
    agglo::pair_list<agglo::history_of<agglo::hertz_mindlin_rolling_c>> pairs(1e-4);
    const auto res = agglo::accumulate_contact_forces(state, law, pairs, table, {1e-8, ids});
    REQUIRE(res.contacts > 30);
    agglo::vec3 force = agglo::vec3::Zero(), moment = agglo::vec3::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < 60; ++i) {
        force += state.forces()[i];
        moment += state.positions()[i].cross(state.forces()[i]) + state.torques()[i];
        scale = std::max(scale, state.forces()[i].norm());
    }
    CHECK(force.norm() <= 1e-12 * scale);
    CHECK(moment.norm() <= 1e-12 * scale * 2e-3);
    CHECK(res.energy.normal_elastic > 0.0);
    CHECK(res.energy.damping_loss > 0.0);
}

TEST_CASE("driver: excluded pairs feel no contact force until included again") {
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0, 0, 0), 1e-3);
    spheres.push_back(agglo::vec3(1.9e-3, 0, 0), 1e-3);
    agglo::particle_state<false> state(spheres, 2500.0);
    const agglo::material_table table(glass, {0.3, 0.0, 0.5});
    agglo::pair_list<agglo::history_of<agglo::hertz_mindlin>> pairs(1e-4);
    pairs.exclude(1, 0);
    auto res = agglo::accumulate_contact_forces(state, agglo::hertz_mindlin{}, pairs, table, {1e-8});
    CHECK(res.contacts == 0);
    CHECK(state.forces()[0].isZero());
    CHECK(pairs.is_excluded(0, 1));
    pairs.include(0, 1);
    res = agglo::accumulate_contact_forces(state, agglo::hertz_mindlin{}, pairs, table, {1e-8});
    CHECK(res.contacts == 1);
    CHECK(state.forces()[0].x() < 0.0);
    CHECK(state.forces()[1].x() == -state.forces()[0].x());
    CHECK_THROWS_AS(agglo::accumulate_contact_forces(state, agglo::hertz_mindlin{}, pairs, table, {0.0}),
                    agglo::invalid_parameter);
}


TEST_CASE("a law that reads no material properties is driven without a material table, between spheres and on walls") {
    using agglo_test::linear_spring_law;
    static_assert(!linear_spring_law::reads_pair_properties);
    static_assert(agglo::musen_hertz_mindlin::reads_pair_properties);
    agglo::sphere_packing two;
    const double r = 1e-3, overlap = 2e-6;
    two.push_back(agglo::vec3(0, 0, 0), r);
    two.push_back(agglo::vec3(2 * r - overlap, 0, 0), r);
    agglo::particle_state<false> s(two, 2500.0);
    agglo::pair_list<> pairs(1e-5);
    const linear_spring_law law;
    const double k = law.normal.stiffness;
    const agglo::contact_options options{1e-7};
    const auto between = agglo::accumulate_contact_forces(s, law, pairs, options);
    CHECK(between.contacts == 1);
    // F = k delta on each, apart along x; U = k delta^2 / 2.
    CHECK(s.forces()[0].x() == Approx(-k * overlap).epsilon(1e-9));
    CHECK(s.forces()[1].x() == Approx(k * overlap).epsilon(1e-9));
    CHECK(between.energy.normal_elastic == Approx(0.5 * k * overlap * overlap).epsilon(1e-9));

    std::vector<agglo::plane_wall> walls{agglo::plane_wall(agglo::vec3(-r + overlap, 0, 0), agglo::vec3::UnitX())};
    agglo::wall_contact_list<> on_walls(1e-5);
    const auto at_wall =
        agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), on_walls, options);
    CHECK(at_wall.contacts == 1);
    CHECK(s.forces()[0].x() == Approx(-k * overlap + k * overlap).margin(1e-12));
}

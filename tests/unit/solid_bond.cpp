// One solid bond under prescribed motion: its four stiffnesses, its strengths and its compression behaviour.
//
// The two particles get inverse mass and inertia zero, so the leapfrog keeps their velocities and spins as set and
// the imposed displacement after c steps is exactly c dt times them (up to the rounding of x += dt v).
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <utility>
#include <vector>

namespace {

constexpr double particle_radius = 0.5e-3;  // m
constexpr double length0 = 1.2e-3;          // m, centre distance (a 0.2 mm gap, as the paper's gap bonds)
constexpr double bond_radius = 0.2e-3;      // m, k_b = 0.4
constexpr double dt = 1e-6;                 // s

// What the driver saw on each call: the loads on particle i and the bond's stored state (zero once broken).
struct sample {
    double time;
    double stretch;
    agglo::vec3 force, torque, shear, bend;
    double twist;
};

struct bond_pair {
    agglo::particle_state<true> state;
    agglo::bond_state bonds;
    agglo::solid_bond law;
    agglo::leapfrog integrator{dt};
    std::vector<sample> samples;
    std::vector<agglo::bond_break> breaks;

    explicit bond_pair(const agglo::solid_bond_parameters& p = {}) : law(p) {
        agglo::sphere_packing spheres;
        spheres.push_back(agglo::vec3(length0, 0.0, 0.0), particle_radius);  // i on +x: the axis j -> i is +x
        spheres.push_back(agglo::vec3::Zero(), particle_radius);
        state = agglo::particle_state<true>(spheres, 2500.0);
        for (std::size_t k = 0; k < 2; ++k) {
            state.inverse_masses()[k] = 0.0;
            state.inverse_inertias()[k] = 0.0;
        }
        const std::vector<std::pair<std::size_t, std::size_t>> pairs{{0, 1}};
        bonds = agglo::bond_state(state, pairs, std::vector<double>{bond_radius});
    }

    void run(int steps) {
        for (int c = 0; c < steps; ++c) {
            integrator.step(state, [&](auto& s) {
                const auto result = agglo::accumulate_bond_forces(s, bonds, law, integrator.time(), integrator.dt());
                breaks.insert(breaks.end(), result.broken.begin(), result.broken.end());
                const agglo::vec3 d = s.positions()[0] - s.positions()[1];
                sample x{integrator.time(), d.norm() - length0, s.forces()[0], s.torques()[0],
                         agglo::vec3::Zero(), agglo::vec3::Zero(), 0.0};
                if (!bonds.empty()) {
                    x.shear = bonds.shear_force(0);
                    x.bend = bonds.bending_moment(0);
                    x.twist = bonds.twisting_moment(0);
                }
                samples.push_back(x);
            });
        }
    }

    [[nodiscard]] agglo::bond_stiffness stiffness() const { return law.stiffness(bond_radius, length0); }
};

const agglo::bond_section section = agglo::solid_bond::section(bond_radius);

// The bond length is resolved to a few ulps of L0 (the driver and the test compute it differently, and builds with
// fused multiply-adds round differently): a normal force of k_n * 4 eps L0 (~4e-14 N) is rounding, not response.
double force_rounding(const agglo::bond_stiffness& k) {
    return k.normal * 4.0 * std::numeric_limits<double>::epsilon() * length0;
}

}  // namespace

TEST_CASE("section and stiffness follow the beam formulas") {
    const agglo::solid_bond law;
    const double area = std::numbers::pi * bond_radius * bond_radius;
    CHECK(section.area == Approx(area).epsilon(1e-15));
    CHECK(section.inertia == Approx(area * bond_radius * bond_radius / 4.0).epsilon(1e-15));
    CHECK(section.polar_inertia == Approx(2.0 * section.inertia).epsilon(1e-15));
    const auto k = law.stiffness(bond_radius, length0);
    const double g = 4e8 / (2.0 * 1.3);
    CHECK(k.normal == Approx(4e8 * area / length0).epsilon(1e-15));
    CHECK(k.shear == Approx(g * area / length0).epsilon(1e-15));
    CHECK(k.torsion == Approx(g * section.polar_inertia / length0).epsilon(1e-15));
    CHECK(k.bending == Approx(4e8 * section.inertia / length0).epsilon(1e-15));
    const agglo::bond_stresses s = agglo::solid_bond::stresses(bond_radius, -2.0, 3.0, -5.0, 7.0);
    CHECK(s.tensile == Approx(-2.0 / area + 5.0 * bond_radius / section.inertia).epsilon(1e-15));
    CHECK(s.shear == Approx(3.0 / area + 7.0 * bond_radius / section.polar_inertia).epsilon(1e-15));
    CHECK(law.breaks_in_tension({5e7, 0.0}));
    CHECK_FALSE(law.breaks_in_tension({0.999999 * 5e7, 0.0}));
    CHECK(law.breaks_in_shear({0.0, 5e7}));
    CHECK_FALSE(law.breaks_in_shear({0.0, 0.999999 * 5e7}));
}

TEST_CASE("bad parameters and bonds are rejected by name") {
    CHECK_THROWS_AS(agglo::solid_bond({.poisson_ratio = 0.6}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::solid_bond({.tensile_strength = -1.0}), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::solid_bond({.damping_time = -1e-9}), agglo::invalid_parameter);
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3::Zero(), 1e-3);
    spheres.push_back(agglo::vec3(3e-3, 0, 0), 1e-3);
    using pairs = std::vector<std::array<std::size_t, 2>>;
    CHECK_THROWS_AS(agglo::bond_state(spheres, pairs{{0, 0}}, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_state(spheres, pairs{{0, 2}}, 0.4), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_state(spheres, pairs{{0, 1}}, 0.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::bond_state(spheres, pairs{{0, 1}}, std::vector<double>{}), agglo::invalid_parameter);
    // Bonds given as structs with members i, j and radius (the shape of agglo::bond_set's elements).
    struct generated_bond {
        std::uint32_t i, j;
        double radius;
    };
    const agglo::bond_state generated(spheres, std::vector<generated_bond>{{0, 1, 0.3e-3}});
    REQUIRE(generated.size() == 1);
    CHECK(generated.radius(0) == 0.3e-3);
    CHECK(generated.second(0) == 1);
    const agglo::bond_state ok(spheres, pairs{{1, 0}}, 0.4);
    REQUIRE(ok.size() == 1);
    CHECK(ok.radius(0) == Approx(0.4e-3).epsilon(1e-15));
    CHECK(ok.reference_length(0) == Approx(3e-3).epsilon(1e-15));
}

// Tolerances: tension, bending and torsion keep the bond axis fixed, so the scheme is exact and only rounding
// remains: the stretch is a difference of lengths ~1e-3 m resolving ~1e-7 m (1e-16 * 1e4 = 1e-12 relative), hence
// 1e-9. Shear turns the axis by theta = delta / L0 <= 1e-4; the incremental force then differs from k_t delta by
// O(theta^2) = 1e-8 relative, hence 1e-6.
TEST_CASE("pure tension: F_n = k_n (L - L0), pulling the particles together") {
    bond_pair b;
    b.state.velocities()[0] = agglo::vec3(1e-3, 0, 0);
    b.run(100);
    const double k_n = b.stiffness().normal;
    for (const sample& s : b.samples) {
        CHECK(s.force.x() == Approx(-k_n * s.stretch).epsilon(1e-9).margin(force_rounding(b.stiffness())));
        CHECK(s.force.tail<2>().norm() == 0.0);
        CHECK(s.torque.norm() == 0.0);
    }
    CHECK(b.samples.back().stretch == Approx(99 * 1e-3 * dt).epsilon(1e-9));
}

TEST_CASE("pure shear: |F_t| = k_t delta, with the torque of the force at the bond's middle") {
    bond_pair b;
    b.state.velocities()[0] = agglo::vec3(0, 1e-3, 0);
    b.run(100);
    const double k_t = b.stiffness().shear;
    const sample& s = b.samples.back();
    const double delta = 99 * 1e-3 * dt;
    CHECK(s.shear.norm() == Approx(k_t * delta).epsilon(1e-6));
    CHECK(s.force.y() == Approx(-k_t * delta).epsilon(1e-6));
    // The arm is half the centre line: force -y at arm -x from i gives |F_t| L / 2 about +z, on both particles.
    CHECK(s.torque.z() == Approx(0.5 * length0 * k_t * delta).epsilon(1e-6));
    const agglo::vec3 last_evaluated = b.state.positions()[0] - dt * b.state.velocities()[0];
    const agglo::vec3 axis = (last_evaluated - b.state.positions()[1]).normalized();
    CHECK(std::abs(s.shear.dot(axis)) <= 1e-12 * s.shear.norm());  // stored shear stays normal to the axis
    CHECK(s.bend.norm() == 0.0);
}

TEST_CASE("pure bending: M = k_bend times the relative rotation") {
    bond_pair b;
    const double omega = 0.05;  // rad/s on each particle, opposite senses
    b.state.angular_velocities()[0] = agglo::vec3(0, 0, omega);
    b.state.angular_velocities()[1] = agglo::vec3(0, 0, -omega);
    b.run(100);
    const double k_bend = b.stiffness().bending;
    for (std::size_t c = 0; c < b.samples.size(); ++c) {
        // The first call takes no increment (no time has passed since creation), so call c has c increments.
        const double rotation = 2.0 * omega * dt * static_cast<double>(c);
        CHECK(b.samples[c].torque.z() == Approx(-k_bend * rotation).epsilon(1e-12).margin(1e-30));
        CHECK(b.samples[c].force.norm() <= force_rounding(b.stiffness()));
        CHECK(b.samples[c].twist == 0.0);
    }
}

TEST_CASE("pure torsion: M = k_tor times the relative twist") {
    bond_pair b;
    const double omega = 0.05;
    b.state.angular_velocities()[0] = agglo::vec3(omega, 0, 0);
    b.state.angular_velocities()[1] = agglo::vec3(-omega, 0, 0);
    b.run(100);
    const double k_tor = b.stiffness().torsion;
    for (std::size_t c = 0; c < b.samples.size(); ++c) {
        const double twist = 2.0 * omega * dt * static_cast<double>(c);
        CHECK(b.samples[c].twist == Approx(-k_tor * twist).epsilon(1e-12).margin(1e-30));
        CHECK(b.samples[c].torque.x() == Approx(-k_tor * twist).epsilon(1e-12).margin(1e-30));
        CHECK(b.samples[c].bend.norm() == 0.0);
    }
}

// Breaking: the load grows by a fixed increment per step, and the strength is set at 50.3 increments, so the bond
// must break on call 51 (the first whose load reaches the strength) and act no more afterwards.
namespace {

void check_breaks_on_first_reaching(const bond_pair& b, double increment, double threshold,
                                    agglo::bond_break_criterion criterion, auto load) {
    REQUIRE(b.breaks.size() == 1);
    const agglo::bond_break& event = b.breaks.front();
    CHECK(event.criterion == criterion);
    CHECK(event.i == 0);
    CHECK(event.j == 1);
    CHECK(event.bond == 0);
    CHECK(event.time == Approx(51 * dt).epsilon(1e-12));
    CHECK(b.bonds.empty());
    CHECK(b.bonds.broken() == 1);
    const double at_break = load(b.samples[51]);
    CHECK(at_break >= threshold);
    CHECK(at_break < threshold + increment);  // within one step's load increment
    CHECK(load(b.samples[50]) < threshold);
    for (std::size_t c = 52; c < b.samples.size(); ++c) {
        CHECK(b.samples[c].force.norm() == 0.0);
        CHECK(b.samples[c].torque.norm() == 0.0);
    }
}

}  // namespace

TEST_CASE("slow tension breaks on the step where F_n first reaches sigma_c A") {
    const double speed = 1e-3;
    const agglo::solid_bond reference;
    const double increment = reference.stiffness(bond_radius, length0).normal * speed * dt;
    const double strength = 50.3 * increment / section.area;
    bond_pair b({.tensile_strength = strength, .shear_strength = 1e3 * strength});
    b.state.velocities()[0] = agglo::vec3(speed, 0, 0);
    b.run(60);
    const double k_n = b.stiffness().normal;
    check_breaks_on_first_reaching(b, increment, strength * section.area, agglo::bond_break_criterion::tensile,
                                   [&](const sample& s) { return k_n * s.stretch; });
    // The driver's division-free criterion agrees with the law's stresses.
    auto stress = [&](std::size_t c) {
        return agglo::solid_bond::stresses(bond_radius, k_n * b.samples[c].stretch, 0.0, 0.0, 0.0);
    };
    CHECK(b.law.breaks_in_tension(stress(51)));
    CHECK_FALSE(b.law.breaks_in_tension(stress(50)));
    const double stretch = b.samples[51].stretch;
    CHECK(b.breaks.front().released_energy == Approx(0.5 * k_n * stretch * stretch).epsilon(1e-12));
    CHECK(b.bonds.released_energy() == b.breaks.front().released_energy);
}

TEST_CASE("pure bending breaks at M = sigma_c I / R_b, by the tensile criterion") {
    const double omega = 0.05;
    const agglo::solid_bond reference;
    const double increment = reference.stiffness(bond_radius, length0).bending * 2.0 * omega * dt;
    const double strength = 50.3 * increment * bond_radius / section.inertia;
    bond_pair b({.tensile_strength = strength, .shear_strength = 1e3 * strength});
    b.state.angular_velocities()[0] = agglo::vec3(0, 0, omega);
    b.state.angular_velocities()[1] = agglo::vec3(0, 0, -omega);
    b.run(60);
    check_breaks_on_first_reaching(b, increment, strength * section.inertia / bond_radius,
                                   agglo::bond_break_criterion::tensile,
                                   [](const sample& s) { return s.torque.norm(); });
    const double k_bend = b.stiffness().bending;
    const double moment = b.samples[51].torque.norm();
    CHECK(b.breaks.front().released_energy == Approx(0.5 * moment * moment / k_bend).epsilon(1e-12));
}

TEST_CASE("pure torsion breaks at M = tau_c J / R_b, by the shear criterion") {
    const double omega = 0.05;
    const agglo::solid_bond reference;
    const double increment = reference.stiffness(bond_radius, length0).torsion * 2.0 * omega * dt;
    const double strength = 50.3 * increment * bond_radius / section.polar_inertia;
    bond_pair b({.tensile_strength = 1e3 * strength, .shear_strength = strength});
    b.state.angular_velocities()[0] = agglo::vec3(omega, 0, 0);
    b.state.angular_velocities()[1] = agglo::vec3(-omega, 0, 0);
    b.run(60);
    check_breaks_on_first_reaching(b, increment, strength * section.polar_inertia / bond_radius,
                                   agglo::bond_break_criterion::shear,
                                   [](const sample& s) { return s.torque.norm(); });
}

TEST_CASE("pure compression never breaks the bond, far beyond the tensile strain at failure") {
    // sigma_c / E_b = 0.125 is the tensile strain at failure; compress to a strain of -0.5.
    bond_pair b;
    const double speed = 1.0;
    b.state.velocities()[0] = agglo::vec3(-speed, 0, 0);
    b.run(601);
    CHECK(b.breaks.empty());
    CHECK(b.bonds.size() == 1);
    const double k_n = b.stiffness().normal;
    const sample& s = b.samples.back();
    CHECK(s.stretch == Approx(-0.5 * length0).epsilon(1e-9));
    CHECK(s.force.x() == Approx(-k_n * s.stretch).epsilon(1e-9));  // pushes i away from j
    CHECK(s.force.x() > 0.0);
}

TEST_CASE("MUSEN's criterion before 2021: axial force and bending, shear and twist offset each other") {
    // By hand, on the law, with sigma_c = tau_c = 5e7 Pa: loads given as shares of the strength, in stresses.
    agglo::solid_bond_parameters p;
    p.failure = agglo::bond_failure::musen_2020;
    const agglo::solid_bond law(p);
    const double k_n = law.stiffness(bond_radius, length0).normal;
    const double sigma = p.tensile_strength;
    // Axial force F = s sigma_c A needs a stretch of F / k_n; a bending moment M = s sigma_c I / R_b, a twist
    // M = s tau_c J / R_b and a shear force F = s tau_c A.
    const auto stretch_for = [&](double share) { return share * sigma * section.area / k_n; };
    const auto bending_for = [&](double share) { return share * sigma * section.inertia / bond_radius; };
    const auto twist_for = [&](double share) { return share * sigma * section.polar_inertia / bond_radius; };
    const auto shear_for = [&](double share) { return share * sigma * section.area; };
    const auto code = [&](const agglo::solid_bond& l, double stretch, double shear, double bend, double twist) {
        return l.musen_2020_break_code(bond_radius, stretch, k_n, shear, bend, twist);
    };
    // Pure tension and pure bending break as in Potyondy & Cundall, just above the strength and not below.
    CHECK(code(law, stretch_for(1.001), 0, 0, 0) == 1);
    CHECK(code(law, stretch_for(0.999), 0, 0, 0) == 0);
    CHECK(code(law, stretch_for(1e-9), 0, bending_for(1.001), 0) == 1);
    // 0.6 + 0.6 of the strength: Potyondy & Cundall sum them (1.2, broken); the 2020 criterion takes |-0.6 + 0.6|.
    CHECK(code(law, stretch_for(0.6), 0, bending_for(0.6), 0) == 0);
    CHECK(agglo::solid_bond{}.breaks_in_tension(agglo::solid_bond::stresses(
        bond_radius, k_n * stretch_for(0.6), 0.0, bending_for(0.6), 0.0)));
    CHECK(code(law, stretch_for(0.6), shear_for(0.6), bending_for(0.6), twist_for(0.6)) == 0);
    // Shear: a shear force alone, or a twist alone, breaks; together they offset.
    CHECK(code(law, 0.0, shear_for(1.001), 0, 0) == 2);
    CHECK(code(law, 0.0, 0, 0, twist_for(1.001)) == 2);
    CHECK(code(law, 0.0, shear_for(1.001), 0, twist_for(1.001)) == 0);
    // Compression 1.5 sigma_c A: never a tensile break, unless compressive_break (|-1.5| >= 1).
    CHECK(code(law, -stretch_for(1.5), 0, 0, 0) == 0);
    agglo::solid_bond_parameters q = p;
    q.compressive_break = true;
    CHECK(code(agglo::solid_bond(q), -stretch_for(1.5), 0, 0, 0) == 1);
    CHECK(code(agglo::solid_bond(q), -stretch_for(0.9), 0, 0, 0) == 0);
    // The switch belongs to this criterion only.
    agglo::solid_bond_parameters r;
    r.compressive_break = true;
    CHECK_THROWS_AS(agglo::solid_bond(r), agglo::invalid_parameter);
}

TEST_CASE("through the driver, the 2020 criterion breaks a compressed bond only with compressive_break") {
    // Compression to a strain of -0.5 at 1 m/s (as in the test above): sigma = k_n |stretch| / A passes sigma_c at a
    // strain of sigma_c / E_b = 0.125.
    for (const bool compressive : {false, true}) {
        INFO("compressive_break " << compressive);
        agglo::solid_bond_parameters p;
        p.failure = agglo::bond_failure::musen_2020;
        p.compressive_break = compressive;
        bond_pair b(p);
        b.state.velocities()[0] = agglo::vec3(-1.0, 0, 0);
        b.run(601);
        if (!compressive) {
            CHECK(b.breaks.empty());
            continue;
        }
        REQUIRE(b.breaks.size() == 1);
        CHECK(b.breaks.front().criterion == agglo::bond_break_criterion::tensile);
        // The break is dated by the positions it broke on: the sample of that step is the first past 0.125.
        std::size_t at = 0;
        while (at < b.samples.size() && b.samples[at].time != b.breaks.front().time) ++at;
        REQUIRE(at > 0);
        REQUIRE(at < b.samples.size());
        CHECK(-b.samples[at].stretch / length0 >= 0.125);
        CHECK(-b.samples[at - 1].stretch / length0 < 0.125);
    }
}

#if AGGLO_DETAIL_SIMD_DISPATCH
TEST_CASE("every instruction set's copy of the bond law gives the same bits, partial chunks and breaks included") {
    // 150 particles on a jittered cubic grid with random spins and velocities, bonded to their grid neighbours and
    // one diagonal (461 bonds: a full chunk of 256 and a partial one of 205, which leaves a tail for 2, 4 and 8
    // lanes), run for 40 steps at a tensile strength low enough that some bonds break on the way.
    agglo::sphere_packing spheres;
    agglo::rng random(7);
    std::uniform_real_distribution<double> jitter(-0.02e-3, 0.02e-3);
    const int side = 5, layers = 6;
    for (int z = 0; z < layers; ++z)
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x)
                spheres.push_back(agglo::vec3(x * 1.1e-3 + jitter(random), y * 1.1e-3 + jitter(random),
                                              z * 1.1e-3 + jitter(random)),
                                  0.5e-3);
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    const auto index = [&](int x, int y, int z) { return static_cast<std::size_t>((z * side + y) * side + x); };
    for (int z = 0; z < layers; ++z)
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x) {
                if (x + 1 < side) pairs.emplace_back(index(x, y, z), index(x + 1, y, z));
                if (y + 1 < side) pairs.emplace_back(index(x, y, z), index(x, y + 1, z));
                if (z + 1 < layers) pairs.emplace_back(index(x, y, z), index(x, y, z + 1));
                if (x + 1 < side && y + 1 < side) pairs.emplace_back(index(x, y, z), index(x + 1, y + 1, z));
            }
    REQUIRE(pairs.size() == 461);
    std::normal_distribution<double> speed(0.0, 0.05), spin(0.0, 50.0);
    agglo::particle_state<true> start(spheres, 2500.0);
    for (std::size_t k = 0; k < start.size(); ++k) {
        start.velocities()[k] = agglo::vec3(speed(random), speed(random), speed(random));
        start.angular_velocities()[k] = agglo::vec3(spin(random), spin(random), spin(random));
    }
    agglo::solid_bond_parameters weak;
    weak.tensile_strength = weak.shear_strength = 2e5;
    const agglo::solid_bond law(weak);

    struct outcome {
        std::vector<agglo::vec3> positions, spins;
        std::vector<std::size_t> broken;
    };
    const auto run = [&](std::optional<agglo::detail::simd_isa> isa) {
        agglo::detail::pinned_simd_isa() = isa;
        agglo::particle_state<true> state = start;
        agglo::bond_state bonds(state, pairs, std::vector<double>(pairs.size(), 0.2e-3));
        agglo::leapfrog integrator(1e-7);
        outcome out;
        for (int step = 0; step < 40; ++step)
            integrator.step(state, [&](auto& s) {
                for (const agglo::bond_break& b : agglo::accumulate_bond_forces(s, bonds, law, integrator.time(),
                                                                                integrator.dt())
                                                      .broken)
                    out.broken.push_back(b.bond);
            });
        agglo::detail::pinned_simd_isa().reset();
        out.positions.assign(state.positions().begin(), state.positions().end());
        out.spins.assign(state.angular_velocities().begin(), state.angular_velocities().end());
        return out;
    };
    const outcome reference = run(agglo::detail::simd_isa::build);
    REQUIRE(!reference.broken.empty());
    REQUIRE(reference.broken.size() < pairs.size() / 2);
    const agglo::detail::simd_isa best = agglo::detail::processor_simd_isa();
    for (const agglo::detail::simd_isa isa : {agglo::detail::simd_isa::avx2, agglo::detail::simd_isa::avx512}) {
        if (static_cast<int>(isa) > static_cast<int>(best)) {
            WARN("this processor lacks instruction set " << static_cast<int>(isa) << ": its copy is not tested");
            continue;
        }
        INFO("instruction set " << static_cast<int>(isa));
        const outcome wide = run(isa);
        CHECK(wide.broken == reference.broken);
        CHECK(wide.positions == reference.positions);
        CHECK(wide.spins == reference.spins);
    }
}
#endif

// Free clusters of glass spheres held by solid bonds, integrated by leapfrog: conservation laws (momentum, angular
// momentum, energy, with released energy at breaks), the order of accuracy, and independence of the bond order.
#include <catch2/catch.hpp>

#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>

#include <Eigen/Geometry>  // cross products

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using pair_list = std::vector<std::pair<std::size_t, std::size_t>>;

constexpr double density = 2500.0;  // kg/m^3, glass
constexpr double small_radius = 0.25e-3;
constexpr double large_radius = 0.5e-3;
constexpr double paper_dt = 2.7e-8;  // s, 10 % of the Rayleigh time of the paper's small glass spheres

// A random cluster grown particle by particle, each new sphere placed at a small random gap from a random earlier
// one (rejecting overlaps); then every pair closer than 0.3 small radii is bonded, which includes the growth tree,
// so the cluster is connected.
struct cluster {
    agglo::sphere_packing spheres;
    pair_list pairs;
};

cluster grow_cluster(std::size_t n, std::uint64_t seed) {
    agglo::rng g(seed);
    cluster c;
    c.spheres.push_back(agglo::vec3::Zero(), large_radius);
    while (c.spheres.size() < n) {
        const std::size_t parent = g.below(c.spheres.size());
        const double r = g.uniform() < 0.5 ? small_radius : large_radius;
        agglo::vec3 direction = g.in_unit_ball();
        if (direction.norm() < 1e-3) continue;
        direction.normalize();
        const double gap = g.uniform(0.0, 0.2) * small_radius;
        const agglo::vec3 x = c.spheres.centres[parent] + (c.spheres.radii[parent] + r + gap) * direction;
        bool overlaps = false;
        for (std::size_t k = 0; k < c.spheres.size(); ++k)
            overlaps |= (x - c.spheres.centres[k]).norm() < c.spheres.radii[k] + r;
        if (!overlaps) c.spheres.push_back(x, r);
    }
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
            if ((c.spheres.centres[i] - c.spheres.centres[j]).norm() - c.spheres.radii[i] - c.spheres.radii[j] <=
                0.3 * small_radius)
                c.pairs.emplace_back(i, j);
    return c;
}

// Velocities (m/s) and spins (rad/s) of the given scales, uniform in balls.
void stir(agglo::particle_state<true>& s, double speed, double spin, std::uint64_t seed) {
    agglo::rng g(seed);
    for (std::size_t k = 0; k < s.size(); ++k) {
        s.velocities()[k] = speed * g.in_unit_ball();
        s.angular_velocities()[k] = spin * g.in_unit_ball();
    }
}

struct totals {
    agglo::vec3 momentum, angular_momentum;
    double momentum_scale, scale;  // sums of the magnitudes entering each, for relative comparisons
};

// After a leapfrog step positions are at t + dt and velocities at t + dt/2: x(t + dt) x v(t + dt/2) = x(t) x
// v(t + dt/2), so this sum changes by dt sum(x x F + torque) per step, which the bonds make zero.
totals sum_momenta(const agglo::particle_state<true>& s) {
    totals t{agglo::vec3::Zero(), agglo::vec3::Zero(), 0.0, 0.0};
    for (std::size_t k = 0; k < s.size(); ++k) {
        const double m = 1.0 / s.inverse_masses()[k];
        const double inertia = 1.0 / s.inverse_inertias()[k];
        t.momentum += m * s.velocities()[k];
        t.momentum_scale += m * s.velocities()[k].norm();
        const agglo::vec3 orbital = m * s.positions()[k].cross(s.velocities()[k]);
        const agglo::vec3 spin = inertia * s.angular_velocities()[k];
        t.angular_momentum += orbital + spin;
        t.scale += orbital.norm() + spin.norm();
    }
    return t;
}

// Kinetic energy at the time of the last force evaluation t: the half-step velocities less half a kick
// (v(t) = v(t + dt/2) - dt/2 F(t)/m), which makes leapfrog's energy that of velocity Verlet.
double kinetic_energy(const agglo::particle_state<true>& s, double dt) {
    double e = 0.0;
    for (std::size_t k = 0; k < s.size(); ++k) {
        const agglo::vec3 v = s.velocities()[k] - 0.5 * dt * s.inverse_masses()[k] * s.forces()[k];
        const agglo::vec3 w = s.angular_velocities()[k] - 0.5 * dt * s.inverse_inertias()[k] * s.torques()[k];
        e += 0.5 * v.squaredNorm() / s.inverse_masses()[k] + 0.5 * w.squaredNorm() / s.inverse_inertias()[k];
    }
    return e;
}

struct bonded_scene {
    agglo::particle_state<true> state;
    agglo::bond_state bonds;
    agglo::solid_bond law;
    agglo::leapfrog integrator;
    double elastic_energy = 0.0;  // J, of the bonds at the last force evaluation
    std::vector<agglo::bond_break> reported;  // as returned step by step

    bonded_scene(const cluster& c, const pair_list& pairs, const agglo::solid_bond_parameters& p, double dt)
        : state(c.spheres, density), bonds(c.spheres, pairs, 0.4), law(p), integrator(dt) {}

    void step(bool measure_energy) {
        integrator.step(state, [&](auto& s) {
            const auto r = agglo::accumulate_bond_forces(s, bonds, law, integrator.time(), integrator.dt());
            reported.insert(reported.end(), r.broken.begin(), r.broken.end());
            if (measure_energy) elastic_energy = agglo::bond_elastic_energy(s.positions(), bonds, law);
        });
    }
    [[nodiscard]] double total_energy() const {
        return kinetic_energy(state, integrator.dt()) + elastic_energy + bonds.released_energy() +
               bonds.dissipated_energy();
    }
};

const agglo::solid_bond_parameters unbreakable{.tensile_strength = 1e30, .shear_strength = 1e30};

}  // namespace

TEST_CASE("a bonded cluster conserves momentum and angular momentum, and the bond forces sum to zero") {
    const cluster c = grow_cluster(30, 11);
    REQUIRE(c.pairs.size() >= 29);
    bonded_scene scene(c, c.pairs, unbreakable, paper_dt);
    stir(scene.state, 0.05, 200.0, 12);
    const totals before = sum_momenta(scene.state);
    double worst_force_sum = 0.0, worst_moment_sum = 0.0;
    for (int step = 0; step < 3000; ++step) {
        scene.step(false);
        agglo::vec3 force = agglo::vec3::Zero(), moment = agglo::vec3::Zero();
        double force_scale = 0.0, moment_scale = 0.0;
        for (std::size_t k = 0; k < scene.state.size(); ++k) {
            // Positions have moved on by dt v since the forces were evaluated; take them back.
            const agglo::vec3 x = scene.state.positions()[k] - paper_dt * scene.state.velocities()[k];
            const agglo::vec3& f = scene.state.forces()[k];
            force += f;
            force_scale += f.norm();
            moment += x.cross(f) + scene.state.torques()[k];
            moment_scale += x.norm() * f.norm() + scene.state.torques()[k].norm();
        }
        worst_force_sum = std::max(worst_force_sum, force.norm() / force_scale);
        worst_moment_sum = std::max(worst_moment_sum, moment.norm() / moment_scale);
    }
    // Each bond adds +F and -F and the same arm torque to both ends, so the sums cancel to rounding: a few ulps of
    // the summed magnitudes (1e-16 each over ~30 terms), bounded here by 1e-13.
    CHECK(worst_force_sum < 1e-13);
    CHECK(worst_moment_sum < 1e-13);
    const totals after = sum_momenta(scene.state);
    // Conserved exactly by the scheme (see sum_momenta); rounding accumulates over 3000 steps as sqrt(3000) ulps of
    // each term at most, far below 1e-12 of the summed magnitudes.
    CHECK((after.momentum - before.momentum).norm() <= 1e-12 * before.momentum_scale);
    CHECK((after.angular_momentum - before.angular_momentum).norm() <= 1e-12 * before.scale);
    CHECK(scene.bonds.broken() == 0);
}

TEST_CASE("the energy of an undamped bonded cluster is conserved over 1e5 steps") {
    const cluster c = grow_cluster(30, 21);
    bonded_scene scene(c, c.pairs, unbreakable, paper_dt);
    stir(scene.state, 0.05, 200.0, 22);
    scene.step(true);
    const double e0 = scene.total_energy();
    double worst = 0.0, early = 0.0, late = 0.0;
    const int steps = 100000, every = 50, window = steps / 10;
    for (int step = 1; step < steps; ++step) {
        const bool measure = step % every == 0;
        scene.step(measure);
        if (!measure) continue;
        const double error = (scene.total_energy() - e0) / e0;
        worst = std::max(worst, std::abs(error));
        if (step < window) early += error;
        if (step >= steps - window) late += error;
    }
    early /= window / every;
    late /= window / every;
    // Leapfrog's energy error oscillates with amplitude ~(omega dt)^2 / 8 about a nearby conserved quantity; the
    // stiffest bond mode here has omega <= ~1.5e6 rad/s (k_n ~ 2e4 N/m on 1.6e-7 kg with up to ~8 bonds), so
    // omega dt <= 0.04 and the amplitude is <= 2e-4: bound 1e-3. A secular drift (a scheme of first order in the
    // rotational terms, or a stored load not turned with the bond) would show as a mean shift between the first and
    // last tenth of the run; the second-order scheme must keep it below a tenth of the oscillation bound, 1e-4.
    CHECK(worst < 1e-3);
    CHECK(std::abs(late - early) < 1e-4);
    INFO("worst relative energy error " << worst << ", drift of the mean " << late - early);
    CHECK(scene.bonds.broken() == 0);
}

TEST_CASE("the bonded cluster converges at second order in dt") {
    const cluster c = grow_cluster(20, 31);
    const double t_end = 1.6e-5;  // s, several periods of the bond modes
    auto run = [&](int steps) {
        bonded_scene scene(c, c.pairs, unbreakable, t_end / steps);
        stir(scene.state, 0.05, 200.0, 32);
        for (int k = 0; k < steps; ++k) scene.step(false);
        // Positions at t_end, and spins moved on from t_end - dt/2 to t_end by half a kick with the last torque
        // (O(dt^2) off), so that all runs are compared at the same time.
        const auto& s = scene.state;
        std::vector<double> out;
        for (std::size_t k = 0; k < s.size(); ++k) {
            const double half_kick = 0.5 * (t_end / steps) * s.inverse_inertias()[k];
            const agglo::vec3 w = s.angular_velocities()[k] + half_kick * s.torques()[k];
            for (int d = 0; d < 3; ++d) out.push_back(s.positions()[k][d]);
            for (int d = 0; d < 3; ++d) out.push_back(w[d] * small_radius);
        }
        return out;
    };
    const std::vector<double> reference = run(3200);
    auto error = [&](int steps) {
        const std::vector<double> x = run(steps);
        double e = 0.0;
        for (std::size_t k = 0; k < x.size(); ++k) e = std::max(e, std::abs(x[k] - reference[k]));
        return e;
    };
    const double e1 = error(200), e2 = error(400), e3 = error(800);
    INFO("errors " << e1 << " " << e2 << " " << e3);
    // Second order: halving dt divides the error by 4 (log2 ratio 2). The reference (dt/16 of the coarsest) adds at
    // most 1/64 of e3 to e3, and the coarsest step is still in the asymptotic range (omega dt ~ 0.1), so the observed
    // order must lie in [1.8, 2.2]; first order would give 1.
    CHECK(std::log2(e1 / e2) == Approx(2.0).margin(0.2));
    CHECK(std::log2(e2 / e3) == Approx(2.0).margin(0.2));
}

namespace {

// A cluster flying apart: a radial velocity field stretches every bond at a strain rate of 1.5e3 /s, and random
// velocities (0.2 m/s) and spins (1e4 rad/s) shear, bend and twist them, so that the bonds break, by both criteria,
// within the run: the fastest after ~40 steps of loading.
struct breakup_result {
    std::vector<std::tuple<double, std::size_t, std::size_t, int>> events;  // time, smaller index, larger, criterion
    std::vector<agglo::vec3> positions;
    double worst_energy_error = 0.0;
    std::size_t broken = 0, reported = 0;
    double released_fraction = 0.0;
};

breakup_result break_up(const cluster& c, const pair_list& pairs) {
    bonded_scene scene(c, pairs, {.tensile_strength = 2e6, .shear_strength = 0.7e6}, paper_dt);
    stir(scene.state, 0.2, 1e4, 42);
    agglo::vec3 centre = agglo::vec3::Zero();
    for (const agglo::vec3& x : c.spheres.centres) centre += x;
    centre /= static_cast<double>(c.spheres.size());
    for (std::size_t k = 0; k < scene.state.size(); ++k)
        scene.state.velocities()[k] += 1.5e3 * (scene.state.positions()[k] - centre);
    breakup_result r;
    scene.step(true);
    const double e0 = scene.total_energy();
    for (int step = 1; step < 1500; ++step) {
        scene.step(true);
        r.worst_energy_error = std::max(r.worst_energy_error, std::abs(scene.total_energy() - e0) / e0);
    }
    for (const agglo::bond_break& b : scene.bonds.breaks())
        r.events.emplace_back(b.time, std::min(b.i, b.j), std::max(b.i, b.j), static_cast<int>(b.criterion));
    std::sort(r.events.begin(), r.events.end());
    r.positions.assign(scene.state.positions().begin(), scene.state.positions().end());
    r.broken = scene.bonds.broken();
    r.released_fraction = scene.bonds.released_energy() / e0;
    r.reported = scene.reported.size();
    return r;
}

}  // namespace

TEST_CASE("breaking does not depend on the order of the bonds or of their ends, and the energy balance closes") {
    const cluster c = grow_cluster(40, 51);
    const breakup_result original = break_up(c, c.pairs);

    pair_list shuffled = c.pairs;
    agglo::rng g(52);
    for (std::size_t k = shuffled.size(); k > 1; --k) std::swap(shuffled[k - 1], shuffled[g.below(k)]);
    for (std::size_t k = 0; k < shuffled.size(); k += 2) std::swap(shuffled[k].first, shuffled[k].second);
    const breakup_result permuted = break_up(c, shuffled);

    INFO("bonds " << c.pairs.size() << ", broken " << original.broken);
    REQUIRE(original.broken > c.pairs.size() / 2);
    CHECK(original.reported == original.broken);
    std::size_t tensile = 0;
    for (const auto& e : original.events)
        tensile += std::get<3>(e) == static_cast<int>(agglo::bond_break_criterion::tensile);
    INFO("tensile breaks " << tensile << " released " << original.released_fraction);
    CHECK(tensile > 0);
    CHECK(tensile < original.events.size());
    // The same bonds break at the same steps by the same criterion.
    CHECK(original.events == permuted.events);
    // The positions differ only by the rounding of the force sums taken in another order: 1e-16 relative per step,
    // grown over 1500 steps by the (mildly chaotic) dynamics to far less than 1e-12 of the cluster size (3e-3 m).
    double worst = 0.0;
    for (std::size_t k = 0; k < original.positions.size(); ++k)
        worst = std::max(worst, (original.positions[k] - permuted.positions[k]).norm());
    CHECK(worst < 1e-12 * 3e-3);
    // Kinetic + stored + released energy is constant up to leapfrog's oscillation (2e-4, as above) plus what each
    // break leaves: the bond still acts on the step it breaks, so the trapezoidal work of velocity Verlet counts half
    // its last force over one more step, about U / n for a bond loaded to failure over n steps. With n >= 20 here,
    // the bound is 2e-4 + (released energy / E0) / 20.
    CHECK(original.worst_energy_error < 2e-4 + original.released_fraction / 20.0);
}

TEST_CASE("bond damping dissipates energy and accounts for it") {
    const cluster c = grow_cluster(20, 61);
    const double period = 2.0 * std::numbers::pi / 1.5e6;  // s, of the stiffest bond mode
    bonded_scene scene(c, c.pairs, {.tensile_strength = 1e30, .shear_strength = 1e30, .damping_time = 0.02 * period},
                       paper_dt);
    stir(scene.state, 0.05, 200.0, 62);
    scene.step(true);
    const double e0 = scene.total_energy();
    double worst = 0.0;
    for (int step = 1; step < 20000; ++step) {
        scene.step(true);
        worst = std::max(worst, std::abs(scene.total_energy() - e0) / e0);
    }
    const double mechanical = scene.total_energy() - scene.bonds.dissipated_energy();
    INFO("dissipated fraction " << scene.bonds.dissipated_energy() / e0 << ", worst balance error " << worst);
    CHECK(scene.bonds.dissipated_energy() > 0.2 * e0);
    CHECK(mechanical < 0.8 * e0);
    // The damping force uses the rates at t - dt/2, so the dissipation it books is first order: off by at most
    // omega dt (<= 0.04, as above) of the energy dissipated, on top of leapfrog's 2e-4.
    CHECK(worst < 2e-4 + 0.04 * scene.bonds.dissipated_energy() / e0);
}

TEST_CASE("many bonds at once (several chunks) act as each bond alone") {
    // A 7^3 lattice of small spheres bonded to face neighbours: 882 bonds, more than the driver's chunk of 256.
    const int side = 7;
    const double spacing = 2.2 * small_radius;
    cluster c;
    auto index = [&](int a, int b, int d) { return static_cast<std::size_t>((a * side + b) * side + d); };
    for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
            for (int d = 0; d < side; ++d) {
                c.spheres.push_back(spacing * agglo::vec3(a, b, d), small_radius);
                if (a > 0) c.pairs.emplace_back(index(a, b, d), index(a - 1, b, d));
                if (b > 0) c.pairs.emplace_back(index(a, b, d), index(a, b - 1, d));
                if (d > 0) c.pairs.emplace_back(index(a, b, d), index(a, b, d - 1));
            }
    REQUIRE(c.pairs.size() == 882);
    const agglo::solid_bond_parameters weak{.tensile_strength = 2e6, .shear_strength = 1e6};

    bonded_scene together(c, c.pairs, weak, paper_dt);
    stir(together.state, 0.5, 1e4, 71);
    agglo::particle_state<true> alone_state(c.spheres, density);
    stir(alone_state, 0.5, 1e4, 71);
    std::vector<agglo::bond_state> alone;
    for (const auto& p : c.pairs) alone.emplace_back(c.spheres, pair_list{p}, 0.4);
    const agglo::solid_bond law(weak);
    agglo::leapfrog integrator(paper_dt);

    for (int step = 0; step < 300; ++step) {
        together.step(false);
        integrator.step(alone_state, [&](auto& s) {
            for (agglo::bond_state& b : alone) agglo::accumulate_bond_forces(s, b, law, integrator.time(), paper_dt);
        });
    }
    std::size_t broken_alone = 0;
    for (const agglo::bond_state& b : alone) broken_alone += b.broken();
    INFO("broken " << together.bonds.broken() << " of " << c.pairs.size());
    CHECK(together.bonds.broken() > 0);
    CHECK(together.bonds.broken() < c.pairs.size());
    CHECK(broken_alone == together.bonds.broken());
    // Forces are added in the same bond order both ways; only the SIMD and scalar code paths may differ in the
    // last bits (fused multiply-adds), hence 1e-12 of the lattice size.
    double worst = 0.0;
    for (std::size_t k = 0; k < alone_state.size(); ++k)
        worst = std::max(worst, (alone_state.positions()[k] - together.state.positions()[k]).norm());
    CHECK(worst < 1e-12 * side * spacing);
}

// The reusable scene and step (experiments/bonded_dem.hpp) on a scene of its own, not the compression: the small
// agglomerate thrown at a fixed wall. Conservation laws decide: the particles' momentum changes by the wall's
// impulse alone, and the energy account closes with the initial kinetic energy as what entered.
#include <catch2/catch.hpp>

#include <agglo/experiments/bonded_dem.hpp>
#include <agglo/fragments/fragments.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/io/binary_archive.hpp>

#include "linear_spring.hpp"
#include "small_agglomerate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace {

using agglo_test::small_agglomerate;

const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};
const agglo::interaction friction{0.2, 0.05, 0.5};

double smallest_radius() {
    const auto& r = small_agglomerate().spheres.radii;
    return *std::min_element(r.begin(), r.end());
}

// The agglomerate at `speed` (m/s) down and slightly sideways, towards a fixed steel floor a tenth of its smallest
// radius below it, with bonds of strength `strength` (Pa).
template <class Law = agglo::musen_hertz_mindlin>
agglo::bonded_dem<Law> thrown_at_floor(double speed, double strength, Law law = {}) {
    const auto& agg = small_agglomerate();
    agglo::particle_state<true> particles(agg.spheres, glass.density);
    for (auto& v : particles.velocities()) v = agglo::vec3(0.1 * speed, 0.0, -speed);
    double z_lo = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < agg.spheres.size(); ++i)
        z_lo = std::min(z_lo, agg.spheres.centres[i].z() - agg.spheres.radii[i]);
    agglo::material_table materials(glass, friction);
    const agglo::material_id floor = materials.add(steel, friction);
    materials.set_interaction(0, floor, friction);
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3(0, 0, z_lo - 0.1 * smallest_radius()), agglo::vec3::UnitZ(), floor)};
    agglo::solid_bond_parameters binder;
    binder.tensile_strength = binder.shear_strength = strength;
    agglo::bonded_dem_options options;
    options.dt = 0.1 * agglo::rayleigh_time(glass, smallest_radius());
    options.skin = 0.4 * smallest_radius();
    return agglo::bonded_dem<Law>(std::move(particles), std::move(materials), std::move(walls),
                                  agglo::bond_state(agg.spheres, agg.bonds), options, law, agglo::solid_bond(binder));
}

agglo::vec3 momentum(const agglo::particle_state<true>& s) {
    agglo::vec3 p = agglo::vec3::Zero();
    for (std::size_t i = 0; i < s.size(); ++i) p += s.velocities()[i] / s.inverse_masses()[i];
    return p;
}

struct thrown_record {
    agglo::vec3 impulse = agglo::vec3::Zero();  // N s, of the floor on the particles
    agglo::vec3 momentum_change = agglo::vec3::Zero();
    double largest_residual = 0.0;  // J
    double initial_kinetic = 0.0;   // J
    std::size_t broken = 0;
    double rebound_speed = 0.0;  // m/s, of the centre of mass, up
};

// Steps the scene through its impact and rebound: until the centre of mass has moved up for 2000 steps.
template <class Scene>
thrown_record throw_and_rebound(Scene& scene) {
    thrown_record r;
    r.initial_kinetic = scene.kinetic_energy();
    const agglo::vec3 p0 = momentum(scene.state());
    std::size_t rising = 0;
    while (rising < 2000 && scene.steps() < 200000) {
        const double kick = scene.kick();
        r.broken += scene.step().size();
        // The floor's force at this step's positions, by which the step's kick changed the velocities.
        r.impulse -= kick * scene.walls()[0].force();
        const agglo::vec3 p = momentum(scene.state());
        rising = p.z() > 0.0 ? rising + 1 : 0;
        if (scene.steps() % 500 == 0)
            r.largest_residual = std::max(r.largest_residual, std::abs(scene.energy_balance_residual()));
    }
    r.momentum_change = momentum(scene.state()) - p0;
    double mass = 0.0;
    for (const double im : scene.state().inverse_masses()) mass += 1.0 / im;
    r.rebound_speed = momentum(scene.state()).z() / mass;
    return r;
}

}  // namespace

TEST_CASE("bonded_dem: an agglomerate thrown at a wall changes momentum by the wall's impulse alone") {
    // Contacts and bonds add equal and opposite forces, so only the floor changes the total momentum: by the sum of
    // its forces times the kicks, to rounding. The momentum is about 1e-6 kg m/s; rounding over some 1e4 steps of
    // 70 particles' sums is near 1e-14 of it, so 1e-9 of the initial momentum would catch any force added to one
    // particle and not taken from another (a lost bond reaction is 1e-3 of it or more).
    auto scene = thrown_at_floor(2.0, 5e7);
    const agglo::vec3 p0 = momentum(scene.state());
    const thrown_record r = throw_and_rebound(scene);
    REQUIRE(r.rebound_speed > 0.0);
    CHECK((r.momentum_change - r.impulse).norm() < 1e-9 * p0.norm());
    // The floor stopped the fall and sent it back up, and through friction pushed against the sideways motion.
    CHECK(r.impulse.z() > std::abs(p0.z()));
    CHECK(r.impulse.x() < 0.0);
}

TEST_CASE("bonded_dem: the energy account of a thrown agglomerate closes with its initial kinetic energy") {
    // What entered is the initial kinetic energy (the floor is fixed and does no work); leapfrog's energy error
    // at 0.1 T_R and the bonds that act on the step they break leave a residual of the order of the compression's
    // (2.8e-4 to 4.1e-4 of the input there), hence the same 2e-3. Left out, the initial kinetic energy would be the
    // whole of the residual; at 8 m/s bonds ten times weaker than the paper's break, and their released energy
    // must be booked for the balance to close.
    for (const auto& [speed, strength] : {std::pair{2.0, 5e7}, std::pair{8.0, 5e6}}) {
        auto scene = thrown_at_floor(speed, strength);
        const thrown_record r = throw_and_rebound(scene);
        INFO("speed " << speed << " m/s, bond strength " << strength << " Pa, " << r.broken << " bonds broken");
        CHECK(scene.account().initial_kinetic() == r.initial_kinetic);
        CHECK(scene.wall_work() == 0.0);
        CHECK(r.largest_residual < 2e-3 * r.initial_kinetic);
        CHECK(std::abs(scene.energy_balance_residual()) < 2e-3 * r.initial_kinetic);
        // Restitution 0.5 and the bonds' vibration keep the rebound well below the impact speed.
        CHECK(r.rebound_speed < 0.8 * speed);
        if (strength < 1e7) {
            CHECK(r.broken > 0);
            CHECK(scene.bonds().released_energy() > 0.0);
        }
    }
}

TEST_CASE("bonded_dem: a fixed particle carries no kinetic energy, and the account still closes") {
    // One particle held (inverse mass and inertia zero, at rest), the rest thrown past it: a held particle does no
    // work, so the balance closes as before, and its kinetic energy is zero, not 0/0.
    const auto& agg = small_agglomerate();
    agglo::particle_state<true> particles(agg.spheres, glass.density);
    for (auto& v : particles.velocities()) v = agglo::vec3(0, 0, -2.0);
    particles.velocities()[0] = agglo::vec3::Zero();
    particles.inverse_masses()[0] = 0.0;
    particles.inverse_inertias()[0] = 0.0;
    agglo::bonded_dem_options options;
    options.dt = 0.1 * agglo::rayleigh_time(glass, smallest_radius());
    options.skin = 0.4 * smallest_radius();
    agglo::bonded_dem<> scene(std::move(particles), agglo::material_table(glass, friction), {},
                              agglo::bond_state(agg.spheres, agg.bonds), options);
    const double initial = scene.kinetic_energy();
    REQUIRE(std::isfinite(initial));
    for (int k = 0; k < 5000; ++k) (void)scene.step();
    CHECK(scene.state().positions()[0] == agg.spheres.centres[0]);
    CHECK(std::isfinite(scene.energy_balance_residual()));
    CHECK(std::abs(scene.energy_balance_residual()) < 2e-3 * initial);
}

TEST_CASE("bonded_dem: a scene read back from its archive continues bit for bit") {
    auto whole = thrown_at_floor(8.0, 5e6);
    for (int k = 0; k < 3000; ++k) (void)whole.step();
    agglo::io::binary_writer out;
    whole.archive(out);
    for (int k = 0; k < 3000; ++k) (void)whole.step();

    auto resumed = thrown_at_floor(8.0, 5e6);
    agglo::io::binary_reader in(out.bytes());
    resumed.archive(in);
    CHECK(in.at_end());
    for (int k = 0; k < 3000; ++k) (void)resumed.step();
    REQUIRE(resumed.steps() == whole.steps());
    CHECK(whole.bonds().breaks().size() > 0);
    CHECK(resumed.bonds().size() == whole.bonds().size());
    bool same = true;
    for (std::size_t i = 0; i < whole.state().size(); ++i)
        same = same && whole.state().positions()[i] == resumed.state().positions()[i] &&
               whole.state().angular_velocities()[i] == resumed.state().angular_velocities()[i];
    CHECK(same);
    CHECK(resumed.energy_balance_residual() == whole.energy_balance_residual());
}

TEST_CASE("bonded_dem: a user's own contact law steps the same scene") {
    // A linear spring with no damping and no friction: the floor's impulse still equals the momentum change, and
    // the scene bounces back with all but the energy the bonds keep vibrating with.
    agglo_test::linear_spring_normal spring;
    spring.stiffness = 5e4;
    auto scene = thrown_at_floor(0.5, 5e7, agglo_test::linear_spring_law{spring});
    const agglo::vec3 p0 = momentum(scene.state());
    const thrown_record r = throw_and_rebound(scene);
    CHECK((r.momentum_change - r.impulse).norm() < 1e-9 * p0.norm());
    CHECK(std::abs(scene.energy_balance_residual()) < 2e-3 * r.initial_kinetic);
    CHECK(r.impulse.x() == 0.0);
}

TEST_CASE("bonded_dem: bad input names the parameter") {
    const auto& agg = small_agglomerate();
    const auto build = [&](agglo::bonded_dem_options o, const agglo::bond_set& bonds) {
        agglo::material_table materials(glass, friction);
        return agglo::bonded_dem<>(agglo::particle_state<true>(agg.spheres, glass.density), materials, {},
                                   agglo::bond_state(agg.spheres, bonds), o);
    };
    agglo::bonded_dem_options good;
    good.dt = 1e-8;
    good.skin = 1e-5;
    CHECK_NOTHROW(build(good, agg.bonds));
    auto o = good;
    o.skin = 0.0;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("skin"));
    o = good;
    o.dt = -1.0;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("dt"));
    o = good;
    o.threads = 0;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("threads"));
    o = good;
    o.rolling_cap_time = -1.0;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("rolling_cap_time"));
    o = good;
    o.rolling_chatter = true;
    o.rolling_cap_time = 1e-7;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("rolling_cap_time"));
    o = good;
    o.local_damping = 1.0;
    CHECK_THROWS_WITH(build(o, agg.bonds), Catch::Contains("local_damping"));

    // Bonds made for more particles than the scene holds.
    agglo::sphere_packing few;
    for (std::size_t i = 0; i < 5; ++i) few.push_back(agg.spheres.centres[i], agg.spheres.radii[i]);
    CHECK_THROWS_WITH(agglo::bonded_dem<>(agglo::particle_state<true>(few, glass.density),
                                          agglo::material_table(glass, friction), {},
                                          agglo::bond_state(agg.spheres, agg.bonds), good),
                      Catch::Contains("bonds"));
}

// Plane walls: the force a wall reports is minus the sum of its contact forces; the work a moving wall does matches
// the kinetic energy it gives a sphere (an elastic bounce off a moving wall); the wall skin list never misses a
// contact of a moving wall with moving particles (brute force each step) and keeps contact history over rebuilds.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <cmath>
#include <set>
#include <span>
#include <vector>

namespace {
const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};

void zero_forces(agglo::particle_state<true>& s) {
    for (auto& f : s.forces()) f.setZero();
    for (auto& t : s.torques()) t.setZero();
}
}  // namespace

TEST_CASE("the force on a wall is minus the sum of its contact forces on the particles") {
    agglo::rng g(5);
    agglo::sphere_packing spheres;
    for (int i = 0; i < 80; ++i)
        spheres.push_back(agglo::vec3(g.uniform(0, 2e-3), g.uniform(0, 2e-3), g.uniform(-5e-5, 1e-3)), 2.5e-4);
    agglo::particle_state<true> state(spheres, glass.density);
    for (std::size_t i = 0; i < 80; ++i) {
        state.velocities()[i] = 0.1 * g.in_unit_ball();
        state.angular_velocities()[i] = 100.0 * g.in_unit_ball();
    }
    agglo::material_table table(glass, {0.2, 0.05, 0.5});
    const auto plate = table.add(steel, {0.2, 0.05, 0.5});
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), plate, agglo::vec3(0, 0, 0.02)),
        agglo::plane_wall(agglo::vec3(2e-3, 0, 0), -agglo::vec3::UnitX(), plate)};
    const agglo::musen_hertz_mindlin law;
    const agglo::contact_options options{2.7e-8};

    // Each wall alone: the particles' total force is the wall's reaction reversed (one addition per contact, in
    // the same order, so equal to round-off: 1e-12 relative).
    std::vector<agglo::vec3> alone;
    for (std::size_t w = 0; w < 2; ++w) {
        zero_forces(state);
        agglo::wall_contact_list<agglo::history_of<agglo::musen_hertz_mindlin>> contacts(1e-4);
        const auto res = agglo::accumulate_wall_forces(state, law, std::span<agglo::plane_wall>(&walls[w], 1),
                                                       contacts, table, options);
        REQUIRE(res.contacts > 3);
        agglo::vec3 sum = agglo::vec3::Zero();
        for (const auto& f : state.forces()) sum += f;
        CHECK((sum + walls[w].force()).norm() <= 1e-12 * sum.norm());
        alone.push_back(walls[w].force());
    }
    // Both together: each wall reports only its own contacts.
    zero_forces(state);
    for (auto& w : walls) w.reset_work();
    agglo::wall_contact_list<agglo::history_of<agglo::musen_hertz_mindlin>> contacts(1e-4);
    (void)agglo::accumulate_wall_forces(state, law, std::span<agglo::plane_wall>(walls), contacts, table, options);
    agglo::vec3 sum = agglo::vec3::Zero();
    for (const auto& f : state.forces()) sum += f;
    CHECK((walls[0].force() - alone[0]).norm() <= 1e-12 * alone[0].norm());
    CHECK((walls[1].force() - alone[1]).norm() <= 1e-12 * alone[1].norm());
    CHECK((sum + walls[0].force() + walls[1].force()).norm() <= 1e-12 * sum.norm());
    // The moving floor does work at the rate F . v_wall; the fixed wall none.
    CHECK(walls[0].work() == Approx(-walls[0].force().z() * 0.02 * options.dt).epsilon(1e-14));
    CHECK(walls[1].work() == 0.0);
}

// A wall moving at V hits a sphere at rest. In the wall's frame it is an elastic impact at speed V, so the sphere
// leaves at 2V and the wall has done work 2 m V^2 = the sphere's kinetic energy. Leapfrog at T_c/dt ~ 1000 keeps the
// elastic rebound to O((dt/T_c)^2) ~ 1e-6 times an O(10) constant; the work sums F(t_n) V dt, a quadrature of the
// same order. 1e-4 relative.
TEST_CASE("the work of a moving wall equals the kinetic energy it gives an elastically bouncing sphere") {
    const double r = 2.5e-4, speed = 0.5;
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0, 0, r + 1e-6), r);
    agglo::particle_state<true> state(spheres, glass.density);
    const double m = 1.0 / state.inverse_masses()[0];
    agglo::material_table table(glass, {});
    const auto plate = table.add(steel, {});
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), plate, agglo::vec3(0, 0, speed))};
    const double dt = 1e-9;  // T_c is about 1.1e-6 s here
    agglo::leapfrog integrator(dt);
    agglo::wall_contact_list<> contacts(2e-6);  // small, so the approaching wall forces rebuilds
    const agglo::hertz_elastic law;
    bool touched = false;
    for (int n = 0; n < 10000; ++n) {
        integrator.step(state, [&](auto& s) {
            const auto res =
                agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), contacts, table, {dt});
            touched = touched || res.contacts > 0;
        });
        walls[0].advance(dt);
    }
    REQUIRE(touched);
    REQUIRE(walls[0].signed_distance(state.positions()[0]) > r);  // separated
    CHECK(state.velocities()[0].z() == Approx(2 * speed).epsilon(1e-4));
    CHECK(walls[0].work() == Approx(0.5 * m * state.velocities()[0].squaredNorm()).epsilon(1e-4));
    CHECK(walls[0].work() == Approx(2 * m * speed * speed).epsilon(1e-4));
    CHECK(contacts.rebuilds() > 2);  // the moving wall forced rebuilds on the way
}

TEST_CASE("wall_contact_list_vs_bruteforce: a moving wall through a shaken cloud misses no contact") {
    agglo::rng g(77);
    const std::size_t n = 300;
    std::vector<agglo::vec3> x(n), v(n);
    std::vector<double> r(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = agglo::vec3(g.uniform(0, 3e-3), g.uniform(0, 3e-3), g.uniform(0, 3e-3));
        r[i] = g.uniform(1e-4, 2e-4);
        v[i] = g.in_unit_ball();
    }
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3(0, 0, -3e-4), agglo::vec3(0.1, 0.2, 1.0), 0, agglo::vec3(0, 0, 1.0)),
        agglo::plane_wall(agglo::vec3(3e-3, 0, 0), agglo::vec3(-1, 0, 0))};
    agglo::wall_contact_list<int> contacts(4e-5);
    const double dt = 1e-6;
    std::size_t seen = 0;
    std::vector<std::set<std::uint32_t>> before(walls.size());
    for (int step = 0; step < 1500; ++step) {
        contacts.update(x, r, std::span<const agglo::plane_wall>(walls));
        for (std::size_t w = 0; w < walls.size(); ++w) {
            std::set<std::uint32_t> touching, listed;
            for (std::uint32_t i = 0; i < n; ++i)
                if (walls[w].signed_distance(x[i]) < r[i]) touching.insert(i);
            const auto near = contacts.particles(w);
            for (std::size_t k = 0; k < near.size(); ++k) {
                const bool touches = walls[w].signed_distance(x[near[k]]) < r[near[k]];
                int& h = contacts.history(w, k);
                if (touches) {
                    listed.insert(near[k]);
                    ++h;  // counts the steps of this contact, so it must survive rebuilds
                    if (before[w].count(near[k])) REQUIRE(h >= 2);
                } else {
                    h = 0;
                }
            }
            REQUIRE(listed == touching);
            seen += touching.size();
            before[w] = touching;
        }
        for (std::size_t i = 0; i < n; ++i) {
            v[i] = 0.8 * v[i] + 0.2 * g.in_unit_ball();
            x[i] += dt * v[i];
        }
        for (auto& w : walls) w.advance(dt);
    }
    CHECK(seen > 1000);
    INFO("rebuilds " << contacts.rebuilds());
    CHECK(contacts.rebuilds() < 1500 / 5);
    CHECK_THROWS_AS(agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::Zero()), agglo::invalid_parameter);
}

TEST_CASE("a wall force beyond the fixed-point sum's range is a numerical_instability naming the particle") {
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0, 0, 1e-4), 2.5e-4);  // 150 um into the floor
    agglo::particle_state<true> state(spheres, glass.density);
    state.velocities()[0] = agglo::vec3(0, 0, -1e30);  // a blown-up scene: its dashpot force is astronomical
    agglo::material_table table(glass, {0.2, 0.05, 0.5});
    std::vector<agglo::plane_wall> walls{agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), 0)};
    agglo::wall_contact_list<agglo::history_of<agglo::musen_hertz_mindlin>> contacts(1e-4);
    const auto step = [&] {
        (void)agglo::accumulate_wall_forces(state, agglo::musen_hertz_mindlin{}, std::span<agglo::plane_wall>(walls),
                                            contacts, table, agglo::contact_options{1e-8});
    };
    CHECK_THROWS_AS(step(), agglo::numerical_instability);
    CHECK_THROWS_WITH(step(), Catch::Matchers::Contains("particle 0") && Catch::Matchers::Contains("blown up"));
}

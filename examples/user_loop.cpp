// agglo-user-loop: agglo's contact machinery driven from a user's own time loop, the way another DEM code would
// include it. The particles are the user's array of structs; agglo sees them through std::views::transform
// projections (no copy), and supplies the contact law, the pair list, plane walls and the leapfrog integrator.
// A few hundred soft spheres settle under gravity in a box; the energy account is printed as it goes:
// kinetic + potential + stored elastic + dissipated stays equal to the initial energy up to the integrator's
// first-order error in the velocity-dependent forces (about 2 % of the energy dissipated at dt = 0.2 T_R), because
// the walls are fixed and do no work.
//
// Usage: agglo-user-loop [--particles N] [--time T] [--every K] [--help]
#include <agglo/contact/presets.hpp>
#include <agglo/core/error.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <ranges>
#include <span>
#include <string>
#include <vector>

namespace {

// The user's particle record: whatever their code already has.
struct grain {
    agglo::vec3 x, v, f, w, torque;
    double inverse_mass, inverse_inertia, radius;
};

// What agglo needs: field ranges projected out of the records (ParticleState, RotationalState, and radii()).
struct grain_state {
    std::vector<grain>* grains;
    auto positions() { return *grains | std::views::transform(&grain::x); }
    auto velocities() { return *grains | std::views::transform(&grain::v); }
    auto forces() { return *grains | std::views::transform(&grain::f); }
    auto inverse_masses() { return *grains | std::views::transform(&grain::inverse_mass); }
    auto angular_velocities() { return *grains | std::views::transform(&grain::w); }
    auto torques() { return *grains | std::views::transform(&grain::torque); }
    auto inverse_inertias() { return *grains | std::views::transform(&grain::inverse_inertia); }
    auto radii() { return *grains | std::views::transform(&grain::radius); }
};
static_assert(agglo::RotationalState<grain_state> && agglo::ContactState<grain_state>);

void usage() {
    std::puts("usage: agglo-user-loop [--particles N] [--time T] [--every K] [--help]\n"
              "  --particles N  number of spheres (default 300, at most 5000)\n"
              "  --time T       simulated time, s (default 0.15)\n"
              "  --every K      print the energy account every K steps (default 2000)");
}

}  // namespace

int main(int argc, char** argv) {
    long particles = 300, every = 2000;
    double duration = 0.15;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if (arg == "--help" || arg == "-h") {
            usage();
            return 0;
        }
        if (arg != "--particles" && arg != "--time" && arg != "--every") {
            std::fprintf(stderr, "agglo-user-loop: unknown option '%s' (try --help)\n", arg.c_str());
            return 2;
        }
        if (a + 1 >= argc) {
            std::fprintf(stderr, "agglo-user-loop: %s needs a value\n", arg.c_str());
            return 2;
        }
        const std::string value = argv[++a];
        char* end = nullptr;
        if (arg == "--time") {
            duration = std::strtod(value.c_str(), &end);
        } else {
            (arg == "--particles" ? particles : every) = std::strtol(value.c_str(), &end, 10);
        }
        if (end == value.c_str() || *end != '\0') {
            std::fprintf(stderr, "agglo-user-loop: %s: '%s' is not a number\n", arg.c_str(), value.c_str());
            return 2;
        }
    }
    try {
        agglo::require_closed("--particles", static_cast<double>(particles), 1, 5000);
        agglo::require_positive("--time", duration);
        agglo::require_positive("--every", static_cast<double>(every));

        // Soft spheres (a rubber-like material), so that settling takes thousands of steps, not millions.
        const agglo::material rubber{1e7, 0.4, 1000.0};
        const agglo::material steel{2e11, 0.3, 7850.0};
        const double r = 1e-3, box = 12e-3, g = 9.81;
        agglo::material_table materials(rubber, {0.3, 0.02, 0.6});
        const agglo::material_id wall_material = materials.add(steel, {0.3, 0.02, 0.6});

        // Spheres on a loose jittered lattice above the floor.
        std::vector<grain> grains;
        agglo::rng random(7);
        const int per_row = static_cast<int>(box / (2.5 * r));
        for (long i = 0; i < particles; ++i) {
            const long layer = i / (per_row * per_row), cell = i % (per_row * per_row);
            const agglo::vec3 x((static_cast<double>(cell % per_row) + 0.5) * 2.5 * r,
                                (static_cast<double>(cell / per_row) + 0.5) * 2.5 * r,
                                (static_cast<double>(layer) + 0.5) * 2.5 * r + r);
            const double radius = r * random.uniform(0.8, 1.0);
            const double mass = rubber.density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
            grains.push_back({x + 0.1 * r * random.in_unit_ball(), 0.05 * random.in_unit_ball(), agglo::vec3::Zero(),
                              agglo::vec3::Zero(), agglo::vec3::Zero(), 1.0 / mass,
                              1.0 / (0.4 * mass * radius * radius), radius});
        }
        grain_state state{&grains};

        std::vector<agglo::plane_wall> walls{
            agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), wall_material),
            agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitX(), wall_material),
            agglo::plane_wall(agglo::vec3(box, 0, 0), -agglo::vec3::UnitX(), wall_material),
            agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitY(), wall_material),
            agglo::plane_wall(agglo::vec3(0, box, 0), -agglo::vec3::UnitY(), wall_material)};

        const agglo::musen_hertz_mindlin law;
        using history = agglo::history_of<agglo::musen_hertz_mindlin>;
        agglo::pair_list<history> pairs(0.2 * r);
        agglo::wall_contact_list<history> wall_contacts(0.2 * r);
        const double dt = 0.2 * agglo::rayleigh_time(rubber, 0.8 * r);
        agglo::leapfrog integrator(dt);
        agglo::contact_energy_totals energy;

        auto mechanical = [&] {
            double kinetic = 0.0, potential = 0.0;
            for (const grain& p : grains) {
                kinetic += 0.5 * p.v.squaredNorm() / p.inverse_mass + 0.5 * p.w.squaredNorm() / p.inverse_inertia;
                potential += g * p.x.z() / p.inverse_mass;
            }
            return std::pair{kinetic, potential};
        };
        const auto [kinetic0, potential0] = mechanical();
        const double initial = kinetic0 + potential0;
        std::printf("%zu spheres, dt = %.3e s, %.0f steps\n", grains.size(), dt, std::ceil(duration / dt));
        std::printf("%10s %12s %12s %12s %12s %12s %10s\n", "time_s", "kinetic_J", "potential_J", "stored_J",
                    "dissipated_J", "balance_J", "contacts");
        std::size_t contacts = 0;
        const auto steps = static_cast<long>(std::ceil(duration / dt));
        for (long n = 0; n <= steps; ++n) {
            if (n % every == 0 || n == steps) {
                const auto [kinetic, potential] = mechanical();
                std::printf("%10.5f %12.5e %12.5e %12.5e %12.5e %12.5e %10zu\n", integrator.time(), kinetic,
                            potential, energy.stored(), energy.dissipated(),
                            kinetic + potential + energy.stored() + energy.dissipated() - initial, contacts);
            }
            if (n == steps) break;
            integrator.step(state, [&](grain_state& s) {
                const agglo::contact_options options{dt};
                const auto between = agglo::accumulate_contact_forces(s, law, pairs, materials, options);
                const auto on_walls =
                    agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), wall_contacts,
                                                  materials, options);
                energy.add_step(between.energy + on_walls.energy);
                contacts = between.contacts + on_walls.contacts;
                for (grain& p : *s.grains) p.f.z() -= g / p.inverse_mass;
            });
        }
        return 0;
    } catch (const agglo::error& e) {
        std::fprintf(stderr, "agglo-user-loop: %s\n", e.what());
        return 1;
    }
}

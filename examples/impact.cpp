// agglo-impact: one agglomerate of the paper's model (or DIR/particles.csv and DIR/bonds.csv) thrown at a fixed
// steel wall, the impact test of agglomerate breakage. The scene and its physics are agglo-compress's
// (experiments/bonded_dem.hpp: the paper's contact law and solid bonds, its materials), built here by the program
// itself, as a user's own scene would be; the paper's breakage criterion is watched after every step
// (fragments/breakage_monitor.hpp). The run ends when the agglomerate has left the wall (no wall contact for 0.1 of
// the time in contact, at least 2000 steps) or at --max-time. Writes impact.json and wall_force.csv.
#include <agglo/experiments/bonded_dem.hpp>
#include <agglo/experiments/compression_params.hpp>
#include <agglo/fragments/breakage_monitor.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/io/json.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/model_io/agglomerate_files.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common/cli.hpp"
#include "common/memory_estimate.hpp"

namespace fs = std::filesystem;

namespace {

struct options {
    double speed = 5.0;          // m/s
    double angle = 0.0;          // degrees from the wall's normal
    double dt_fraction = 0.1;    // of the smallest Rayleigh time
    double max_time = 2e-3;      // s
    double bond_strength = 5e7;  // Pa, tensile and shear
    double mixing_ratio = 0.5;
    double agglomerate_radius = 4e-3;  // m
    std::uint64_t seed = 1;
    fs::path in, out = "agglo-impact-out";
    bool quiet = false;
};

agglo::vec3 centre_of_mass_velocity(const agglo::particle_state<true>& s) {
    agglo::vec3 p = agglo::vec3::Zero();
    double mass = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        p += s.velocities()[i] / s.inverse_masses()[i];
        mass += 1.0 / s.inverse_masses()[i];
    }
    return p / mass;
}

}  // namespace

int main(int argc, char** argv) {
    options o;
    agglo::cli::parser cli("agglo-impact",
                           "Throws one agglomerate of the paper's model at a fixed steel wall and reports its\n"
                           "breakage: the scene of agglo-compress (the paper's contact law, solid bonds and\n"
                           "materials) with the wall still and the agglomerate moving. SI units.");
    cli.option("--speed", "V", "impact speed, m/s, (0, 1000]", &o.speed);
    cli.option("--angle", "DEG", "angle of the velocity from the wall's normal, degrees, [0, 90)", &o.angle);
    cli.option("--mixing-ratio", "A", "volume fraction a of large particles, [0, 1]", &o.mixing_ratio);
    cli.option("--seed", "N", "random seed of the agglomerate", &o.seed);
    cli.option("--agglomerate-radius", "M", "radius r of the agglomerate, m", &o.agglomerate_radius);
    cli.option("--in", "DIR", "throw DIR/particles.csv and DIR/bonds.csv (as agglo-generate writes) instead", &o.in);
    cli.option("--bond-strength", "PA", "tensile and shear strength of the bonds, Pa", &o.bond_strength);
    cli.option("--dt-fraction", "F", "time step / smallest Rayleigh time, (0, 1]", &o.dt_fraction);
    cli.option("--max-time", "S", "simulated time at most, s", &o.max_time);
    cli.option("--out", "DIR", "output folder", &o.out);
    cli.flag("--quiet", "print nothing but errors", &o.quiet);
    try {
        if (!cli.parse(argc, argv)) return 0;
        agglo::require_left_open("--speed", o.speed, 0.0, 1000.0);
        agglo::require_right_open("--angle", o.angle, 0.0, 90.0);
        agglo::require_left_open("--dt-fraction", o.dt_fraction, 0.0, 1.0);
        agglo::require_positive("--max-time", o.max_time);
        agglo::require_positive("--bond-strength", o.bond_strength);

        agglo::stochastic_agglomerate agg;
        if (o.in.empty()) {
            agglo::agglomerate_params g;
            g.mixing_ratio = o.mixing_ratio;
            g.agglomerate_radius = o.agglomerate_radius;
            agglo::cli::with_flag_names(
                {{"mixing_ratio", "--mixing-ratio"}, {"agglomerate_radius", "--agglomerate-radius"}},
                [&] { g.validate(); });
            agglo::cli::require_agglomerate_memory(g, agglo::cli::generation_bytes_per_particle);
            agg = agglo::generate_agglomerate(g, o.seed);
        } else {
            cli.refuse_given({"--mixing-ratio", "--seed", "--agglomerate-radius"},
                             "with --in: the agglomerate is read from DIR, not generated");
            agglo::cli::require_file_memory(o.in / "particles.csv");
            agg.spheres = agglo::io::load_particles_csv(o.in / "particles.csv");
            agg.bonds = agglo::io::load_bonds_csv(o.in / "bonds.csv", agg.spheres);
        }
        const auto& spheres = agg.spheres;
        if (spheres.size() < 2) throw agglo::error("the agglomerate needs at least 2 particles");

        // The paper's materials and binder (compression_params' defaults), the bonds at --bond-strength.
        const agglo::compression_params paper;
        agglo::solid_bond_parameters binder = paper.binder;
        binder.tensile_strength = binder.shear_strength = o.bond_strength;
        agglo::material_table materials(paper.particle, paper.particle_particle);
        const agglo::material_id steel = materials.add(paper.wall, paper.particle_wall);
        materials.set_interaction(0, steel, paper.particle_wall);

        double r_min = std::numeric_limits<double>::infinity(), z_lo = r_min, volume = 0.0;
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            r_min = std::min(r_min, spheres.radii[i]);
            z_lo = std::min(z_lo, spheres.centres[i].z() - spheres.radii[i]);
            volume += agglo::sphere_volume(spheres.radii[i]);
        }
        // The wall a tenth of the smallest radius below the agglomerate, which moves at once towards it.
        std::vector<agglo::plane_wall> walls{
            agglo::plane_wall(agglo::vec3(0, 0, z_lo - 0.1 * r_min), agglo::vec3::UnitZ(), steel)};
        const double theta = o.angle * std::numbers::pi / 180.0;
        const agglo::vec3 velocity(o.speed * std::sin(theta), 0.0, -o.speed * std::cos(theta));
        agglo::particle_state<true> particles(spheres, paper.particle.density);
        for (auto& v : particles.velocities()) v = velocity;

        agglo::bonded_dem_options scene_options;
        const double rayleigh = agglo::rayleigh_time(paper.particle, r_min);
        scene_options.dt = o.dt_fraction * rayleigh;
        scene_options.skin = paper.skin_fraction * r_min;
        agglo::bonded_dem<> scene(std::move(particles), std::move(materials), std::move(walls),
                                  agglo::bond_state(spheres, agg.bonds), scene_options, agglo::musen_hertz_mindlin{},
                                  agglo::solid_bond(binder));
        agglo::breakage_monitor monitor(agg.bonds, volume, paper.criterion, paper.thick_bond_radius);

        const auto start = std::chrono::steady_clock::now();
        fs::create_directories(o.out);
        std::ofstream curve(o.out / "wall_force.csv");
        curve << "time_s,wall_force_N,broken_bonds\n";
        const double initial_kinetic = scene.kinetic_energy();
        // The force the particles press the wall with, along its normal, N.
        const auto wall_force = [&] { return -scene.walls()[0].force().dot(scene.walls()[0].normal()); };
        double first_contact = -1.0, last_contact = -1.0, max_force = 0.0;
        std::uint64_t steps_since_contact = 0;
        const std::uint64_t samples_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(1e-7 / scene.dt()));
        while (scene.time() < o.max_time) {
            const double time_before = scene.time();
            (void)scene.step();
            const double force = wall_force();
            monitor.after_step(scene.state(), scene.bonds(), force, {time_before, 0.0, 0.0}, scene.steps());
            if (scene.steps() % 10 == 0) scene.check_stability();
            max_force = std::max(max_force, force);
            if (scene.walls()[0].force().squaredNorm() > 0.0) {
                if (first_contact < 0.0) first_contact = time_before;
                last_contact = scene.time();
                steps_since_contact = 0;
            } else {
                ++steps_since_contact;
            }
            if (scene.steps() % samples_every == 0)
                curve << fmt::format("{:.9e},{:.9e},{}\n", scene.time(), force, monitor.broken_bonds());
            const double in_contact = last_contact - first_contact;
            if (first_contact >= 0.0 && steps_since_contact >= 2000 &&
                scene.time() - last_contact >= 0.1 * in_contact)
                break;
        }
        curve.close();
        const double runtime = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

        const agglo::breakage_state now = agglo::evaluate_breakage(
            agglo::breakage_monitor::current_fragments(scene.state(), scene.bonds()), volume, paper.criterion);
        const agglo::vec3 rebound = centre_of_mass_velocity(scene.state());
        const bool left_wall = first_contact >= 0.0 && scene.time() < o.max_time;
        const double balance_error = std::abs(scene.energy_balance_residual()) / initial_kinetic;
        agglo::io::json_object j;
        j.add("impact_speed_m_per_s", o.speed)
            .add("impact_angle_deg", o.angle)
            .add("mixing_ratio", o.in.empty() ? o.mixing_ratio : std::nan(""))
            .add("seed", o.seed)
            .add("bond_strength_Pa", o.bond_strength)
            .add("n_particles", static_cast<std::uint64_t>(spheres.size()))
            .add("n_bonds", static_cast<std::uint64_t>(agg.bonds.size()))
            .add("broken_bonds", static_cast<std::uint64_t>(monitor.broken_bonds()))
            .add("broken_bond_fraction", static_cast<double>(monitor.broken_bonds()) /
                                             static_cast<double>(std::max<std::size_t>(1, agg.bonds.size())))
            .add("breakage_detected", monitor.breakage().detected)
            .add("broken_now_by_the_criterion", now.broken)
            .add("breakage_time_s", monitor.breakage().detected ? monitor.breakage().time : std::nan(""))
            .add("largest_fragment_volume_fraction", now.largest_fragment_volume_fraction)
            .add("second_fragment_volume_fraction", now.second_fragment_volume_fraction)
            .add("rest_volume_fraction", now.rest_volume_fraction)
            .add("n_fragments", static_cast<std::uint64_t>(now.n_fragments))
            .add("max_wall_force_N", max_force)
            .add("contact_duration_s", first_contact >= 0.0 ? last_contact - first_contact : 0.0)
            .add("left_the_wall", left_wall)
            .add("rebound_normal_speed_m_per_s", rebound.z())
            .add("normal_restitution", rebound.z() / (o.speed * std::cos(theta)))
            .add("initial_kinetic_energy_J", initial_kinetic)
            .add("energy_balance_error", balance_error)
            .add("steps", static_cast<std::uint64_t>(scene.steps()))
            .add("dt_s", scene.dt())
            .add("runtime_s", runtime)
            .add("particle_steps_per_s",
                 static_cast<double>(scene.steps()) * static_cast<double>(spheres.size()) / runtime);
        agglo::io::write_file_atomically(o.out / "impact.json", j.str() + "\n");
        if (!o.quiet)
            fmt::print("{} particles at {:g} m/s, {:g} degrees: {} of {} bonds broken, largest fragment {:.3f} of the "
                       "volume, breakage by the paper's criterion: {}; rebound {:.3g} m/s{}; energy balance error "
                       "{:.1e}; {} steps in {:.1f} s; wrote {}\n",
                       spheres.size(), o.speed, o.angle, monitor.broken_bonds(), agg.bonds.size(),
                       now.largest_fragment_volume_fraction,
                       monitor.breakage().detected ? "yes" : "no", rebound.z(),
                       left_wall ? "" : " (still at the wall at --max-time)", balance_error, scene.steps(), runtime,
                       o.out.string());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "agglo-impact: %s\n", e.what());
        return 1;
    }
}

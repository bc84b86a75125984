// Throughput of the contact machinery (pair list, contact law, walls, leapfrog) on the peers' scenes
// (/work/shared/peers/README.md), in particle-steps per second and ns per contact per step:
//   A   2300 glass spheres (r = 0.25 mm) in a loose cloud in an 8 x 8 mm box of five plane walls, gravity on,
//       no contacts: the per-particle overhead (integration, list checks, wall lists)
//   B0  an unbonded dense agglomerate of 2315 spheres between two plates, the top one moving down at 0.02 m/s,
//       with the full law (Hertz + restitution damping + Mindlin + constant rolling torque) and with empty slots
//   K   the contact kernel alone on B0's frozen initial packing (4261 overlaps): exact ns per contact per law
// Both at dt = 10 % of the Rayleigh time, skin 0.125 mm by default (as the peers' decks), particles sorted by cell
// once.
// Input files (x y z r per line, m) are the peers' (--loose FILE, --dense FILE; defaults in /work/shared/peers/common);
// when absent, synthetic scenes of the same size are generated (a random cloud; a jittered close packing).
//
// Usage: bench_contacts [--smoke] [--out DIR] [--steps N] [--repeats N] [--skin S] [--loose FILE] [--dense FILE]
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/cell_list.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};
const agglo::interaction glass_pair{0.2, 0.05, 0.5};

agglo::sphere_packing read_spheres(const std::string& path) {
    std::ifstream in(path);
    agglo::sphere_packing s;
    double x, y, z, r;
    while (in >> x >> y >> z >> r) s.push_back(agglo::vec3(x, y, z), r);
    return s;
}

// A random non-overlapping cloud of n spheres in [0, 8 mm]^2 x [0, 22 mm] (what the peers' loose cloud is like).
agglo::sphere_packing synthetic_cloud(std::size_t n, double r) {
    agglo::rng g(1);
    agglo::sphere_packing s;
    while (s.size() < n) {
        const agglo::vec3 p(g.uniform(r, 8e-3 - r), g.uniform(r, 8e-3 - r), g.uniform(r, 22e-3));
        bool free = true;
        for (const auto& c : s.centres) free = free && (c - p).squaredNorm() > 4.4 * r * r;
        if (free) s.push_back(p, r);
    }
    return s;
}

// A face-centred cubic packing with spacing slightly below 2r (small overlaps), cut to a ball holding about n.
agglo::sphere_packing synthetic_agglomerate(std::size_t n, double r) {
    const double a = 2.0 * r * 0.9995 * std::sqrt(2.0);  // cube edge of the fcc cell
    const double radius = r * std::cbrt(static_cast<double>(n) / 0.74);
    const agglo::vec3 centre = agglo::vec3::Constant(radius + r);
    agglo::sphere_packing s;
    const int cells = static_cast<int>(std::ceil(2 * radius / a)) + 1;
    const agglo::vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int i = -cells; i <= cells; ++i)
        for (int j = -cells; j <= cells; ++j)
            for (int k = -cells; k <= cells; ++k)
                for (const auto& b : basis) {
                    const agglo::vec3 p = a * (agglo::vec3(i, j, k) + b);
                    if (p.norm() <= radius) s.push_back(centre + p, r);
                }
    return s;
}

// Particles renumbered in cell order, so that neighbours are close in memory.
agglo::sphere_packing sorted_by_cell(const agglo::sphere_packing& in) {
    double r_max = 0.0;
    for (double r : in.radii) r_max = std::max(r_max, r);
    agglo::cell_list cells;
    cells.build(in.centres, 2.0 * r_max);
    agglo::sphere_packing out;
    for (std::uint32_t i : cells.cell_order()) out.push_back(in.centres[i], in.radii[i]);
    return out;
}

struct run_result {
    double seconds = 0.0;
    double contacts = 0.0;  // summed over steps
    double checksum = 0.0;
};

struct scene {
    std::string name;
    agglo::sphere_packing spheres;
    std::vector<agglo::plane_wall> walls;
    bool gravity = false;
};

double skin = 1.25e-4;  // m: the peers' neighbour skin (0.5 r)

template <class Law, bool Rotation>
run_result run(const scene& sc, const Law& law, long steps) {
    agglo::particle_state<Rotation> state(sc.spheres, glass.density);
    agglo::material_table table(glass, glass_pair);
    table.add(steel, glass_pair);
    std::vector<agglo::plane_wall> walls = sc.walls;
    const double dt = 0.1 * agglo::rayleigh_time(glass, sc.spheres.radii);
    agglo::pair_list<agglo::history_of<Law>> pairs(skin);
    agglo::wall_contact_list<agglo::history_of<Law>> wall_contacts(skin);
    std::vector<double> weight(state.size());
    for (std::size_t i = 0; i < state.size(); ++i) weight[i] = sc.gravity ? 9.81 / state.inverse_masses()[i] : 0.0;
    agglo::leapfrog integrator(dt);
    const agglo::contact_options options{dt};
    std::size_t contacts = 0;
    const auto start = std::chrono::steady_clock::now();
    for (long n = 0; n < steps; ++n) {
        integrator.step(state, [&](auto& s) {
            contacts += agglo::accumulate_contact_forces(s, law, pairs, table, options).contacts;
            contacts += agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), wall_contacts,
                                                      table, options)
                            .contacts;
            if (sc.gravity) {
                auto f = s.forces();
                for (std::size_t i = 0; i < weight.size(); ++i) f[i].z() -= weight[i];
            }
        });
        for (auto& w : walls) w.advance(dt);
    }
    const auto stop = std::chrono::steady_clock::now();
    run_result r;
    r.seconds = std::chrono::duration<double>(stop - start).count();
    r.contacts = static_cast<double>(contacts);
    for (const auto& v : state.velocities()) r.checksum += v.squaredNorm();
    return r;
}

struct row {
    std::string scene, law;
    std::size_t particles;
    long steps;
    double seconds, particle_steps_per_s, contacts_per_particle, ns_per_contact_step;
};

template <class Law, bool Rotation>
row measure(const scene& sc, const std::string& label, const Law& law, long steps, int repeats) {
    std::vector<run_result> runs;
    for (int k = 0; k < repeats; ++k) runs.push_back(run<Law, Rotation>(sc, law, steps));
    std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.seconds < b.seconds; });
    const run_result& median = runs[runs.size() / 2];
    const double n = static_cast<double>(sc.spheres.size());
    row out{sc.name, label, sc.spheres.size(), steps, median.seconds, n * static_cast<double>(steps) / median.seconds,
            median.contacts / (n * static_cast<double>(steps)),
            median.contacts > 0 ? 1e9 * median.seconds / median.contacts : 0.0};
    fmt::print("{:<3} {:<40} N={:<5} steps={:<6} {:8.3f} s  {:9.3e} particle-steps/s  {:5.2f} contacts/particle  "
               "{:6.2f} ns/contact-step  (checksum {:.3e})\n",
               out.scene, out.law, out.particles, out.steps, out.seconds, out.particle_steps_per_s,
               out.contacts_per_particle, out.ns_per_contact_step, median.checksum);
    return out;
}

// The contact kernel alone: accumulate_contact_forces repeated on the frozen initial packing of B0 (its 4261
// overlaps, random velocities and spins), so every evaluation is a real contact and ns per contact is exact.
template <class Law, bool Rotation>
row measure_kernel(const scene& sc, const std::string& label, const Law& law, long calls, int repeats) {
    agglo::particle_state<Rotation> state(sc.spheres, glass.density);
    agglo::rng g(3);
    for (auto& v : state.velocities()) v = 0.05 * g.in_unit_ball();
    if constexpr (Rotation)
        for (auto& w : state.angular_velocities()) w = 200.0 * g.in_unit_ball();
    const agglo::material_table table(glass, glass_pair);
    agglo::pair_list<agglo::history_of<Law>> pairs(skin);
    const agglo::contact_options options{0.1 * agglo::rayleigh_time(glass, sc.spheres.radii)};
    std::vector<double> seconds;
    std::size_t contacts = 0;
    double checksum = 0.0;
    for (int k = 0; k < repeats; ++k) {
        contacts = 0;
        const auto start = std::chrono::steady_clock::now();
        for (long n = 0; n < calls; ++n) {
            for (auto& f : state.forces()) f.setZero();  // as the integrator does before each force call
            if constexpr (Rotation)
                for (auto& t : state.torques()) t.setZero();
            contacts += agglo::accumulate_contact_forces(state, law, pairs, table, options).contacts;
        }
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        for (const auto& f : state.forces()) checksum += f.squaredNorm();
    }
    std::sort(seconds.begin(), seconds.end());
    const double t = seconds[seconds.size() / 2];
    const double n = static_cast<double>(sc.spheres.size());
    row out{"K", label, sc.spheres.size(), calls, t, n * static_cast<double>(calls) / t,
            static_cast<double>(contacts) / (n * static_cast<double>(calls)), 1e9 * t / static_cast<double>(contacts)};
    fmt::print("{:<3} {:<40} N={:<5} calls={:<6} {:8.3f} s  {:9.3e} particle-steps/s  {:5.2f} contacts/particle  "
               "{:6.2f} ns/contact  (checksum {:.3e})\n",
               out.scene, out.law, out.particles, out.steps, out.seconds, out.particle_steps_per_s,
               out.contacts_per_particle, out.ns_per_contact_step, checksum);
    return out;
}

void usage() {
    std::puts("usage: bench_contacts [--smoke] [--out DIR] [--steps N] [--repeats N] [--skin S] [--loose FILE] [--dense FILE]\n"
              "  --smoke       a tiny run (a few hundred steps), as ctest runs it\n"
              "  --out DIR     write contacts.csv there (the directory is created)\n"
              "  --steps N     steps per timed run (default 20000)\n"
              "  --repeats N   timed runs per case; the median is reported (default 3)\n"
              "  --skin S      pair-list skin, m (default 1.25e-4, the peers' 0.5 r)\n"
              "  --loose FILE  scene A spheres, 'x y z r' per line (default: the peers' loose_cloud.txt)\n"
              "  --dense FILE  scene B0 spheres (default: the peers' agglomerate425.txt)");
}

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::string out_dir, loose_file = "/work/shared/peers/common/loose_cloud.txt",
                         dense_file = "/work/shared/peers/common/agglomerate425.txt";
    long steps = 20000;
    int repeats = 3;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        auto value = [&]() -> std::string {
            if (a + 1 >= argc) {
                std::fprintf(stderr, "bench_contacts: %s needs a value\n", arg.c_str());
                std::exit(2);
            }
            return argv[++a];
        };
        if (arg == "--smoke") smoke = true;
        else if (arg == "--out") out_dir = value();
        else if (arg == "--steps") steps = std::stol(value());
        else if (arg == "--repeats") repeats = std::stoi(value());
        else if (arg == "--skin") skin = std::stod(value());
        else if (arg == "--loose") loose_file = value();
        else if (arg == "--dense") dense_file = value();
        else if (arg == "--help" || arg == "-h") {
            usage();
            return 0;
        } else {
            std::fprintf(stderr, "bench_contacts: unknown option %s (try --help)\n", arg.c_str());
            return 2;
        }
    }
    if (steps < 1 || repeats < 1 || !(skin > 0.0)) {
        std::fprintf(stderr, "bench_contacts: --steps and --repeats must be >= 1, --skin > 0\n");
        return 2;
    }
    if (smoke) {
        steps = 200;
        repeats = 1;
    }

    scene a{"A", {}, {}, true};
    a.spheres = std::filesystem::exists(loose_file) ? read_spheres(loose_file) : synthetic_cloud(2300, 2.5e-4);
    a.spheres = sorted_by_cell(a.spheres);
    a.walls = {agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitZ(), 0),
               agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitX(), 0),
               agglo::plane_wall(agglo::vec3(8e-3, 0, 0), -agglo::vec3::UnitX(), 0),
               agglo::plane_wall(agglo::vec3::Zero(), agglo::vec3::UnitY(), 0),
               agglo::plane_wall(agglo::vec3(0, 8e-3, 0), -agglo::vec3::UnitY(), 0)};

    scene b{"B0", {}, {}, false};
    const bool peers_dense = std::filesystem::exists(dense_file);
    b.spheres = peers_dense ? read_spheres(dense_file) : synthetic_agglomerate(2315, 2.5e-4);
    b.spheres = sorted_by_cell(b.spheres);
    double z_low = 1e300, z_high = -1e300;
    for (std::size_t i = 0; i < b.spheres.size(); ++i) {
        z_low = std::min(z_low, b.spheres.centres[i].z() - b.spheres.radii[i]);
        z_high = std::max(z_high, b.spheres.centres[i].z() + b.spheres.radii[i]);
    }
    // The peers' plate positions for their agglomerate; otherwise plates just touching the synthetic one.
    const double z_bottom = peers_dense ? 1.8320831390e-04 : z_low, z_top = peers_dense ? 8.4621421500e-03 : z_high;
    const agglo::material_id plate = 1;
    b.walls = {agglo::plane_wall(agglo::vec3(0, 0, z_bottom), agglo::vec3::UnitZ(), plate),
               agglo::plane_wall(agglo::vec3(0, 0, z_top), -agglo::vec3::UnitZ(), plate, agglo::vec3(0, 0, -0.02))};

    fmt::print("bench_contacts: {} steps per run, median of {}; dt = {:.6e} s; skin {:.3e} m; scene A from {}, B0 from "
               "{}\n",
               steps, repeats, 0.1 * agglo::rayleigh_time(glass, b.spheres.radii), skin,
               std::filesystem::exists(loose_file) ? loose_file : "synthetic", peers_dense ? dense_file : "synthetic");
    std::vector<row> rows;
    rows.push_back(measure<agglo::musen_hertz_mindlin, true>(a, "full (Hertz+damping+Mindlin+rolling A)",
                                                             agglo::musen_hertz_mindlin{}, steps, repeats));
    rows.push_back(measure<agglo::musen_hertz_mindlin, true>(b, "full (Hertz+damping+Mindlin+rolling A)",
                                                             agglo::musen_hertz_mindlin{}, steps, repeats));
    rows.push_back(measure<agglo::hertz_mindlin, true>(b, "Hertz+damping+Mindlin, rolling none",
                                                       agglo::hertz_mindlin{}, steps, repeats));
    rows.push_back(measure<agglo::hertz_damped, true>(b, "Hertz+damping, tangential+rolling none",
                                                      agglo::hertz_damped{}, steps, repeats));
    rows.push_back(measure<agglo::hertz_damped, false>(b, "Hertz+damping, no rotation in the state",
                                                       agglo::hertz_damped{}, steps, repeats));
    rows.push_back(measure<agglo::hertz_mindlin_rolling_c, true>(b, "Hertz+damping+Mindlin+rolling C",
                                                                 agglo::hertz_mindlin_rolling_c{}, steps, repeats));

    const long calls = smoke ? 20 : steps / 10;
    rows.push_back(measure_kernel<agglo::musen_hertz_mindlin, true>(b, "full (Hertz+damping+Mindlin+rolling A)",
                                                                    agglo::musen_hertz_mindlin{}, calls, repeats));
    rows.push_back(measure_kernel<agglo::hertz_mindlin, true>(b, "Hertz+damping+Mindlin, rolling none",
                                                              agglo::hertz_mindlin{}, calls, repeats));
    rows.push_back(measure_kernel<agglo::hertz_damped, true>(b, "Hertz+damping, tangential+rolling none",
                                                             agglo::hertz_damped{}, calls, repeats));
    rows.push_back(measure_kernel<agglo::hertz_elastic, false>(b, "Hertz alone, no rotation in the state",
                                                               agglo::hertz_elastic{}, calls, repeats));
    rows.push_back(measure_kernel<agglo::hertz_mindlin_rolling_c, true>(b, "Hertz+damping+Mindlin+rolling C",
                                                                        agglo::hertz_mindlin_rolling_c{}, calls,
                                                                        repeats));

    if (!out_dir.empty()) {
        std::filesystem::create_directories(out_dir);
        const std::string path = out_dir + "/contacts.csv", temporary = path + ".tmp";
        {
            std::ofstream csv(temporary);
            csv << "scene,law,particles,steps,seconds,particle_steps_per_s,contacts_per_particle,ns_per_contact_step\n";
            for (const row& r : rows)
                csv << r.scene << ",\"" << r.law << "\"," << r.particles << ',' << r.steps << ',' << r.seconds << ','
                    << r.particle_steps_per_s << ',' << r.contacts_per_particle << ',' << r.ns_per_contact_step
                    << '\n';
        }
        std::filesystem::rename(temporary, path);
        fmt::print("wrote {}\n", path);
    }
    return 0;
}

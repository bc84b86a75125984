// Throughput of a whole DEM step on the paper's workload (section 2.2): the bonded agglomerate of the peers' data
// set (/work/shared/peers/common/agglomerate425.txt, 2315 glass spheres, with the 6471 bonds of
// agglomerate425.bonds.txt) compressed between two steel plates, the upper one moving down at 0.02 m/s:
//   particles   glass, rho 2500 kg/m^3, E 6e10 Pa, nu 0.21
//   bonds       binder solid bonds, E 4e8 Pa, nu 0.3, tensile and shear strength 5e7 Pa, R_b = 0.4 min(r_i, r_j)
//   contacts    musen_hertz_mindlin (friction 0.2, rolling friction 0.05, restitution 0.5), excluded across intact
//               bonds (a broken bond's pair is included again), walls steel (E 2e11, nu 0.3)
//   time        leapfrog, dt = 10 % of the Rayleigh time of the glass spheres, pair-list skin 0.125 mm
// The walls touch the lowest and the highest particle at the start. The particles are renumbered in cell order
// once and the bonds sorted by their first particle, so that the gathers of both drivers walk memory forwards.
// Reports particle-steps per second of the whole step (the figure the peers' decks measure: LAMMPS runs a
// comparable scene with harmonic bonds at 6.3e6 to 6.6e6, Yade at 8.7e5), ns per bond-step, ns per evaluated
// contact-step and per candidate pair, the share of each driver, and what the mechanics did (broken bonds, contacts,
// plate force, the fastest particle), so that a fast but exploding run is seen as one.
//
// usage: bench_bonded_agglomerate [--smoke] [--out DIR] [--data PREFIX] [--steps N] [--repeats N] [--skin S]
//   PREFIX.txt: "x y z r" per particle (m); PREFIX.bonds.txt: "i j" per bond (0-based). --smoke: 500 steps, once.
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/cell_list.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace {

const agglo::material glass{6e10, 0.21, 2500.0};
const agglo::material steel{2e11, 0.3, 7850.0};
const agglo::interaction coefficients{0.2, 0.05, 0.5};  // friction, rolling friction, restitution (every pair)
const agglo::solid_bond_parameters binder{
    .youngs_modulus = 4e8, .poisson_ratio = 0.3, .tensile_strength = 5e7, .shear_strength = 5e7};
constexpr double bond_radius_factor = 0.4;
constexpr double plate_speed = 0.02;  // m/s

struct workload {
    agglo::sphere_packing spheres;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds;
};

workload load(const std::string& prefix) {
    workload w;
    std::ifstream particles(prefix + ".txt"), bonds(prefix + ".bonds.txt");
    if (!particles || !bonds)
        throw std::runtime_error("cannot read " + prefix + ".txt and " + prefix + ".bonds.txt");
    double x, y, z, r;
    while (particles >> x >> y >> z >> r) w.spheres.push_back(agglo::vec3(x, y, z), r);
    std::uint32_t i, j;
    while (bonds >> i >> j) {
        if (i >= w.spheres.size() || j >= w.spheres.size() || i == j)
            throw std::runtime_error("bad bond " + std::to_string(i) + " " + std::to_string(j));
        w.bonds.emplace_back(std::min(i, j), std::max(i, j));
    }
    return w;
}

// Particles renumbered in cell order (neighbours close in memory), bonds renumbered with them and sorted.
workload sorted_by_cell(const workload& in) {
    double r_max = 0.0;
    for (double r : in.spheres.radii) r_max = std::max(r_max, r);
    agglo::cell_list cells;
    cells.build(in.spheres.centres, 2.0 * r_max);
    const auto order = cells.cell_order();
    std::vector<std::uint32_t> new_index(in.spheres.size());
    workload out;
    for (std::size_t k = 0; k < order.size(); ++k) {
        new_index[order[k]] = static_cast<std::uint32_t>(k);
        out.spheres.push_back(in.spheres.centres[order[k]], in.spheres.radii[order[k]]);
    }
    for (const auto& [i, j] : in.bonds) {
        const std::uint32_t a = new_index[i], b = new_index[j];
        out.bonds.emplace_back(std::min(a, b), std::max(a, b));
    }
    std::sort(out.bonds.begin(), out.bonds.end());
    return out;
}

struct run_result {
    double seconds = 0.0, contact_seconds = 0.0, wall_seconds = 0.0, bond_seconds = 0.0;
    double contacts = 0.0, candidates = 0.0, bond_steps = 0.0;  // summed over steps
    std::size_t broken = 0, final_contacts = 0;
    double plate_force = 0.0, max_speed = 0.0, plate_work = 0.0;
    std::uint64_t rebuilds = 0;
};

run_result run(const workload& w, long steps, double skin) {
    using law_type = agglo::musen_hertz_mindlin;
    using clock = std::chrono::steady_clock;
    const law_type law{};
    agglo::particle_state<true> state(w.spheres, glass.density);
    agglo::material_table table(glass, coefficients);
    const agglo::material_id plate = table.add(steel, coefficients);
    agglo::bond_state bonds(w.spheres, w.bonds, bond_radius_factor);
    const agglo::solid_bond bond_law(binder);
    agglo::pair_list<agglo::history_of<law_type>> pairs(skin);
    for (const auto& [i, j] : w.bonds) pairs.exclude(i, j);
    agglo::wall_contact_list<agglo::history_of<law_type>> wall_contacts(skin);

    double z_low = 1e300, z_high = -1e300;
    for (std::size_t i = 0; i < w.spheres.size(); ++i) {
        z_low = std::min(z_low, w.spheres.centres[i].z() - w.spheres.radii[i]);
        z_high = std::max(z_high, w.spheres.centres[i].z() + w.spheres.radii[i]);
    }
    std::vector<agglo::plane_wall> walls{
        agglo::plane_wall(agglo::vec3(0, 0, z_low), agglo::vec3::UnitZ(), plate),
        agglo::plane_wall(agglo::vec3(0, 0, z_high), -agglo::vec3::UnitZ(), plate, agglo::vec3(0, 0, -plate_speed))};

    const double dt = 0.1 * agglo::rayleigh_time(glass, w.spheres.radii);
    agglo::leapfrog integrator(dt);
    const agglo::contact_options options{dt};
    run_result r;
    clock::duration in_contacts{}, in_walls{}, in_bonds{};
    const auto start = clock::now();
    for (long n = 0; n < steps; ++n) {
        integrator.step(state, [&](auto& s) {
            const auto t0 = clock::now();
            r.contacts += static_cast<double>(agglo::accumulate_contact_forces(s, law, pairs, table, options).contacts);
            const auto t1 = clock::now();
            r.contacts += static_cast<double>(
                agglo::accumulate_wall_forces(s, law, std::span<agglo::plane_wall>(walls), wall_contacts, table,
                                              options)
                    .contacts);
            const auto t2 = clock::now();
            r.bond_steps += static_cast<double>(bonds.size());
            const agglo::bond_forces_result b =
                agglo::accumulate_bond_forces(s, bonds, bond_law, integrator.time(), integrator.dt());
            for (const agglo::bond_break& broken : b.broken)
                pairs.include(static_cast<std::uint32_t>(broken.i), static_cast<std::uint32_t>(broken.j));
            const auto t3 = clock::now();
            in_contacts += t1 - t0;
            in_walls += t2 - t1;
            in_bonds += t3 - t2;
        });
        r.candidates += static_cast<double>(pairs.size());
        for (auto& wall : walls) wall.advance(dt);
    }
    r.seconds = std::chrono::duration<double>(clock::now() - start).count();
    r.contact_seconds = std::chrono::duration<double>(in_contacts).count();
    r.wall_seconds = std::chrono::duration<double>(in_walls).count();
    r.bond_seconds = std::chrono::duration<double>(in_bonds).count();
    r.broken = bonds.broken();
    r.rebuilds = pairs.rebuilds();
    r.final_contacts = agglo::accumulate_contact_forces(state, law, pairs, table, options).contacts;
    r.plate_force = walls[1].force().z();
    r.plate_work = walls[1].work();
    for (const agglo::vec3& v : state.velocities()) r.max_speed = std::max(r.max_speed, v.norm());
    return r;
}

void usage() {
    std::puts("usage: bench_bonded_agglomerate [--smoke] [--out DIR] [--data PREFIX] [--steps N] [--repeats N] "
              "[--skin S]\n"
              "  --smoke        500 steps, once (as ctest runs it)\n"
              "  --out DIR      write bonded_agglomerate.csv there (the directory is created)\n"
              "  --data PREFIX  PREFIX.txt (x y z r, m) and PREFIX.bonds.txt (i j, 0-based); default the peers'\n"
              "                 /work/shared/peers/common/agglomerate425\n"
              "  --steps N      steps per timed run (default 20000)\n"
              "  --repeats N    timed runs, each from the initial state; the median is reported (default 3)\n"
              "  --skin S       pair-list and wall-list skin, m (default 1.25e-4, the peers' 0.5 r)");
}

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::string out_dir, data = "/work/shared/peers/common/agglomerate425";
    long steps = 20000;
    int repeats = 3;
    double skin = 1.25e-4;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        auto value = [&]() -> std::string {
            if (a + 1 >= argc) {
                std::fprintf(stderr, "bench_bonded_agglomerate: %s needs a value\n", arg.c_str());
                std::exit(2);
            }
            return argv[++a];
        };
        if (arg == "--smoke") smoke = true;
        else if (arg == "--out") out_dir = value();
        else if (arg == "--data") data = value();
        else if (arg == "--steps") steps = std::stol(value());
        else if (arg == "--repeats") repeats = std::stoi(value());
        else if (arg == "--skin") skin = std::stod(value());
        else if (arg == "--help" || arg == "-h") {
            usage();
            return 0;
        } else {
            std::fprintf(stderr, "bench_bonded_agglomerate: unknown option %s (try --help)\n", arg.c_str());
            return 2;
        }
    }
    if (steps < 1 || repeats < 1 || !(skin > 0.0)) {
        std::fprintf(stderr, "bench_bonded_agglomerate: --steps and --repeats must be >= 1, --skin > 0\n");
        return 2;
    }
    if (smoke) {
        steps = 500;
        repeats = 1;
    }
    try {
        const workload w = sorted_by_cell(load(data));
        const double dt = 0.1 * agglo::rayleigh_time(glass, w.spheres.radii);
        fmt::print("bench_bonded_agglomerate: {} particles, {} bonds from {}; dt = {:.6e} s, skin {:.3e} m, {} steps "
                   "per run, median of {}\n",
                   w.spheres.size(), w.bonds.size(), data, dt, skin, steps, repeats);
        std::vector<run_result> runs;
        for (int k = 0; k < repeats; ++k) runs.push_back(run(w, steps, skin));
        std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.seconds < b.seconds; });
        const run_result& m = runs[runs.size() / 2];
        const double particle_steps = static_cast<double>(w.spheres.size()) * static_cast<double>(steps);
        const double other = m.seconds - m.contact_seconds - m.wall_seconds - m.bond_seconds;
        const double rate = particle_steps / m.seconds;
        const double ns_bond = m.bond_steps > 0 ? 1e9 * m.bond_seconds / m.bond_steps : 0.0;
        const double ns_contact = m.contacts > 0 ? 1e9 * m.contact_seconds / m.contacts : 0.0;
        const double ns_candidate = m.candidates > 0 ? 1e9 * m.contact_seconds / m.candidates : 0.0;
        fmt::print("whole step          : {:.3f} s, {:.3e} particle-steps/s ({:.1f} ns per particle-step)\n",
                   m.seconds, rate, 1e9 / rate);
        fmt::print("bond driver         : {:5.1f} %, {:6.2f} ns per bond-step ({:.0f} bonds at the end)\n",
                   100 * m.bond_seconds / m.seconds, ns_bond, m.bond_steps / static_cast<double>(steps));
        fmt::print("contact driver      : {:5.1f} %, {:6.2f} ns per evaluated contact-step, {:5.2f} ns per candidate "
                   "pair-step ({:.0f} candidates, {:.0f} touching per step on average, {} list builds)\n",
                   100 * m.contact_seconds / m.seconds, ns_contact, ns_candidate,
                   m.candidates / static_cast<double>(steps), m.contacts / static_cast<double>(steps), m.rebuilds);
        fmt::print("wall driver         : {:5.1f} %\n", 100 * m.wall_seconds / m.seconds);
        fmt::print("integration + timers: {:5.1f} %, {:.2f} ns per particle-step\n", 100 * other / m.seconds,
                   1e9 * other / particle_steps);
        fmt::print("mechanics           : {} bonds broken, {} unbonded contacts at the end, upper plate force {:.4e} N, "
                   "plate work {:.4e} J, fastest particle {:.4e} m/s\n",
                   m.broken, m.final_contacts, m.plate_force, m.plate_work, m.max_speed);
        if (!out_dir.empty()) {
            std::filesystem::create_directories(out_dir);
            const std::filesystem::path file = std::filesystem::path(out_dir) / "bonded_agglomerate.csv";
            const std::filesystem::path part = file.string() + ".part";
            {
                std::ofstream csv(part);
                csv << "particles,bonds,steps,repeats,seconds,particle_steps_per_s,ns_per_bond_step,"
                       "ns_per_contact_step,ns_per_candidate_step,bond_share,contact_share,wall_share,broken_bonds,"
                       "fastest_particle_m_per_s\n";
                csv << fmt::format("{},{},{},{},{:.6f},{:.6g},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{},{:.6g}\n",
                                   w.spheres.size(), w.bonds.size(), steps, repeats, m.seconds, rate, ns_bond,
                                   ns_contact, ns_candidate, m.bond_seconds / m.seconds,
                                   m.contact_seconds / m.seconds, m.wall_seconds / m.seconds, m.broken, m.max_speed);
            }
            std::filesystem::rename(part, file);
            fmt::print("wrote {}\n", file.string());
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_bonded_agglomerate: %s\n", e.what());
        return 1;
    }
}

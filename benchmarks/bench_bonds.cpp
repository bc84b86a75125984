// Throughput of the solid-bond force driver (forces/bond_forces.hpp) on the paper's workload: an agglomerate of
// ~2300 glass spheres with ~6500 bonds (the peers' agglomerate425 data set), HPMC binder (E_b = 4e8 Pa, nu_b = 0.3,
// strengths 5e7 Pa), R_b = 0.4 min(r_i, r_j), small random velocities and spins so that every bond is loaded but none
// breaks, dt = 10 % of the Rayleigh time of the small glass spheres. Measures ns per bond-step and bond-steps per
// second for the driver alone and for a whole leapfrog step with bond forces, by wall clock and by processor time;
// the minimum and the median over the repeats are printed and written to DIR/bench_bonds.csv.
//
// usage: bench_bonds [--smoke] [--out DIR] [--data PREFIX] [--steps N] [--repeats N]
//   PREFIX.txt holds "x y z r" per particle (m), PREFIX.bonds.txt "i j" per bond (0-based); without them a simple
//   cubic lattice of similar size is used instead (and said so).
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <charconv>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace {

struct options {
    bool smoke = false;
    std::string out;
    std::string data = "/work/shared/peers/common/agglomerate425";
    int steps = 2000;
    int repeats = 7;
};

struct workload {
    agglo::sphere_packing spheres;
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    std::string source;
};

workload load(const std::string& prefix) {
    workload w;
    std::ifstream particles(prefix + ".txt"), bonds(prefix + ".bonds.txt");
    if (particles && bonds) {
        double x, y, z, r;
        while (particles >> x >> y >> z >> r) w.spheres.push_back(agglo::vec3(x, y, z), r);
        std::size_t i, j;
        while (bonds >> i >> j) w.pairs.emplace_back(i, j);
        w.source = prefix;
        return w;
    }
    // 13^3 spheres of 0.25 mm on a 0.55 mm cubic lattice, bonded to their face neighbours.
    const int side = 13;
    const double spacing = 0.55e-3;
    auto index = [&](int a, int b, int c) { return static_cast<std::size_t>((a * side + b) * side + c); };
    for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
            for (int c = 0; c < side; ++c) {
                w.spheres.push_back(spacing * agglo::vec3(a, b, c), 0.25e-3);
                if (a > 0) w.pairs.emplace_back(index(a, b, c), index(a - 1, b, c));
                if (b > 0) w.pairs.emplace_back(index(a, b, c), index(a, b - 1, c));
                if (c > 0) w.pairs.emplace_back(index(a, b, c), index(a, b, c - 1));
            }
    w.source = "cubic lattice (" + prefix + ".txt/.bonds.txt not readable)";
    return w;
}

double rayleigh_dt() {
    const double density = 2500.0, youngs = 6e10, poisson = 0.21, radius = 0.25e-3;
    const double shear = youngs / (2.0 * (1.0 + poisson));
    const double rayleigh = std::numbers::pi * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
    return 0.1 * rayleigh;
}

// ns per bond-step, one entry per repeat: wall-clock (steady_clock) and processor time (std::clock), which stays
// meaningful when other jobs share the cores.
struct timing {
    std::vector<double> driver_ns, step_ns, driver_cpu_ns, step_cpu_ns;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    options opt;
    const char* const usage = "usage: bench_bonds [--smoke] [--out DIR] [--data PREFIX] [--steps N] [--repeats N]";
    for (int k = 1; k < argc; ++k) {
        const std::string arg = argv[k];
        // A count of steps or repeats: an integer in [1, 1e9].
        auto count = [&](const std::string& text) {
            int n = 0;
            const auto [end, problem] = std::from_chars(text.data(), text.data() + text.size(), n);
            if (problem != std::errc() || end != text.data() + text.size() || n < 1 || n > 1000000000) {
                fmt::print(stderr, "bench_bonds: {} = {} is invalid; valid range: [1, 1e9]\n", arg, text);
                std::exit(2);
            }
            return n;
        };
        auto value = [&]() -> std::string {
            if (k + 1 >= argc) {
                fmt::print(stderr, "bench_bonds: {} needs a value\n", arg);
                std::exit(2);
            }
            return argv[++k];
        };
        if (arg == "--smoke") opt.smoke = true;
        else if (arg == "--out") opt.out = value();
        else if (arg == "--data") opt.data = value();
        else if (arg == "--steps") opt.steps = count(value());
        else if (arg == "--repeats") opt.repeats = count(value());
        else if (arg == "--help") {
            fmt::print("{}\n", usage);
            return 0;
        } else {
            fmt::print(stderr, "bench_bonds: unknown option '{}'\n{}\n", arg, usage);
            return 2;
        }
    }
    if (opt.smoke) {
        opt.steps = 50;
        opt.repeats = 1;
    }

    try {
        const workload w = load(opt.data);
        agglo::particle_state<true> state(w.spheres, 2500.0);
        agglo::bond_state bonds(w.spheres, w.pairs, 0.4);
        const agglo::solid_bond law({.youngs_modulus = 4e8, .poisson_ratio = 0.3, .tensile_strength = 5e7,
                                     .shear_strength = 5e7});
        agglo::rng g(2024);
        for (std::size_t k = 0; k < state.size(); ++k) {
            state.velocities()[k] = 1e-3 * g.in_unit_ball();       // m/s
            state.angular_velocities()[k] = 4.0 * g.in_unit_ball();  // rad/s, ~ v / r
        }
        agglo::leapfrog integrator(rayleigh_dt());
        const auto bond_count = static_cast<double>(bonds.size());
        fmt::print("bench_bonds: {} particles, {} bonds from {}\n", state.size(), bonds.size(), w.source);
        fmt::print("dt = {:.4g} s, {} steps x {} repeats\n", integrator.dt(), opt.steps, opt.repeats);

        using clock = std::chrono::steady_clock;
        timing t;
        for (int r = 0; r < opt.repeats; ++r) {
            clock::duration in_driver{};
            std::clock_t in_driver_cpu = 0;
            const auto start = clock::now();
            const std::clock_t start_cpu = std::clock();
            for (int s = 0; s < opt.steps; ++s) {
                integrator.step(state, [&](auto& st) {
                    const auto before = clock::now();
                    const std::clock_t before_cpu = std::clock();
                    agglo::accumulate_bond_forces(st, bonds, law, integrator.time(), integrator.dt());
                    in_driver_cpu += std::clock() - before_cpu;
                    in_driver += clock::now() - before;
                });
            }
            const double total = std::chrono::duration<double, std::nano>(clock::now() - start).count();
            const double total_cpu = 1e9 * static_cast<double>(std::clock() - start_cpu) / CLOCKS_PER_SEC;
            const double driver = std::chrono::duration<double, std::nano>(in_driver).count();
            const double driver_cpu = 1e9 * static_cast<double>(in_driver_cpu) / CLOCKS_PER_SEC;
            const double bond_steps = bond_count * opt.steps;
            t.step_ns.push_back(total / bond_steps);
            t.driver_ns.push_back(driver / bond_steps);
            t.step_cpu_ns.push_back(total_cpu / bond_steps);
            t.driver_cpu_ns.push_back(driver_cpu / bond_steps);
        }

        double checksum = 0.0;
        for (const agglo::vec3& x : state.positions()) checksum += x.sum();
        struct row {
            const char* what;
            const std::vector<double>& ns;
        };
        const row rows[] = {{"driver_wall", t.driver_ns},
                            {"driver_cpu", t.driver_cpu_ns},
                            {"leapfrog_step_wall", t.step_ns},
                            {"leapfrog_step_cpu", t.step_cpu_ns}};
        for (const row& r : rows) {
            const double best = *std::min_element(r.ns.begin(), r.ns.end());
            fmt::print("{:<19}: {:7.2f} ns per bond-step (median {:7.2f}), {:.3g} bond-steps/s\n", r.what, best,
                       median(r.ns), 1e9 / best);
        }
        fmt::print("broken bonds {} (expected 0), checksum {:.9e}\n", bonds.broken(), checksum);

        if (!opt.out.empty()) {
            std::filesystem::create_directories(opt.out);
            const std::filesystem::path file = std::filesystem::path(opt.out) / "bench_bonds.csv";
            const std::filesystem::path part = file.string() + ".part";
            {
                std::ofstream csv(part);
                csv << "what,particles,bonds,steps,repeats,ns_per_bond_step_min,ns_per_bond_step_median,"
                       "bond_steps_per_s\n";
                for (const row& r : rows) {
                    const double best = *std::min_element(r.ns.begin(), r.ns.end());
                    csv << fmt::format("{},{},{},{},{},{:.4f},{:.4f},{:.6g}\n", r.what, state.size(), bonds.size(),
                                       opt.steps, opt.repeats, best, median(r.ns), 1e9 / best);
                }
            }
            std::filesystem::rename(part, file);
        }
        return bonds.broken() == 0 ? 0 : 1;
    } catch (const std::exception& e) {
        fmt::print(stderr, "bench_bonds: {}\n", e.what());
        return 1;
    }
}

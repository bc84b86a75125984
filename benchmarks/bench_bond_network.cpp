// Bond network and binder calibration (paper section 2.1.3) against the number of spheres: the candidate search
// (cell list, and the kd-tree for comparison), the network G(l) (Kruskal; and the paper's RNG route), and the whole
// calibrate_bonds call. Packings: jittered FCC lattices of equal spheres at volume fraction 0.56 in a ball, the
// paper's end members (a = 1: r = 0.5 mm, about 287 spheres; a = 0: r = 0.25 mm, about 2294 spheres in a 4 mm ball)
// and a 100000-sphere ball. Each timing is the minimum over repeats (median also printed), one thread.
//
//   bench_bond_network [--smoke] [--out DIR]     writes DIR/bench_bond_network.csv; --smoke skips 100000 spheres
#include <agglo/bonds/volume_calibration.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/graph/bond_network.hpp>
#include <agglo/spatial/kdtree.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

namespace {

// FCC sites of lattice constant a (4 spheres per a^3, so a = cbrt(4 v / eta) gives volume fraction eta) inside the
// ball, so that the count is eta times the ball volume over the sphere volume as in the paper, each moved by up to 10 % of r in a random direction: the nearest-neighbour gaps
// (0.19 r on the lattice) then spread over [-0.01 r, 0.39 r], with near-contacts and a few slight overlaps, roughly
// what a relaxed packing shows.
agglo::sphere_packing jittered_fcc_ball(double r, double ball_radius, double eta, std::uint64_t seed) {
    agglo::rng g(seed);
    const double a = std::cbrt(4.0 * agglo::sphere_volume(r) / eta);
    const int cells = static_cast<int>(std::ceil(ball_radius / a)) + 1;
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    agglo::sphere_packing s;
    for (int x = -cells; x <= cells; ++x)
        for (int y = -cells; y <= cells; ++y)
            for (int z = -cells; z <= cells; ++z)
                for (const auto& b : basis) {
                    const agglo::vec3 site = a * agglo::vec3(x + b[0], y + b[1], z + b[2]);
                    if (site.norm() > ball_radius) continue;
                    s.push_back(site + 0.1 * r * g.in_unit_ball(), r);
                }
    return s;
}

struct timing {
    double min_ms, median_ms;
};

template <class F>
timing time_it(int repeats, F&& f) {
    std::vector<double> ms;
    for (int k = 0; k < repeats; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        const auto t1 = std::chrono::steady_clock::now();
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    return {ms.front(), ms[ms.size() / 2]};
}

// The candidate search done with the kd-tree instead of the cell list, for comparison.
std::vector<agglo::weighted_edge> pairs_by_kdtree(const agglo::sphere_packing& s, double max_gap) {
    const double r_max = *std::max_element(s.radii.begin(), s.radii.end());
    const agglo::kdtree<agglo::sphere_packing> tree(s);
    std::vector<agglo::weighted_edge> pairs;
    for (std::uint32_t i = 0; i < s.size(); ++i)
        tree.for_each_within(s.centres[i], s.radii[i] + r_max + max_gap, [&](std::size_t j, double) {
            if (j <= i) return;
            const double g = agglo::surface_gap(s.centres[i], s.radii[i], s.centres[j], s.radii[j]);
            if (g <= max_gap) pairs.push_back({i, static_cast<std::uint32_t>(j), g});
        });
    return pairs;
}

volatile double sink = 0.0;

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::string out_dir = ".";
    for (int k = 1; k < argc; ++k) {
        if (std::strcmp(argv[k], "--smoke") == 0) {
            smoke = true;
        } else if (std::strcmp(argv[k], "--out") == 0 && k + 1 < argc) {
            out_dir = argv[++k];
        } else if (std::strcmp(argv[k], "--help") == 0) {
            std::printf("usage: bench_bond_network [--smoke] [--out DIR]\n");
            return 0;
        } else {
            std::fprintf(stderr, "bench_bond_network: unknown option or missing value '%s'\n"
                                 "usage: bench_bond_network [--smoke] [--out DIR]\n", argv[k]);
            return 2;
        }
    }
    std::filesystem::create_directories(out_dir);
    const std::string path = out_dir + "/bench_bond_network.csv";
    std::FILE* csv = std::fopen((path + ".tmp").c_str(), "w");
    if (!csv) {
        std::fprintf(stderr, "cannot write %s\n", path.c_str());
        return 1;
    }
    std::fprintf(csv,
                 "n,radius_m,volume_fraction,candidate_gap_m,candidates,t_candidates_cell_list_ms,"
                 "t_candidates_kdtree_ms,t_network_ms,t_network_rng_ms,t_calibration_ms,t_calibration_median_ms,"
                 "bonds,threshold_l_m,binder_ratio,target_reached,mean_coordination\n");

    struct scene {
        double r, ball_radius;
    };
    std::vector<scene> scenes{{5e-4, 4e-3}, {2.5e-4, 4e-3}};
    if (!smoke) scenes.push_back({2.5e-4, 2.5e-4 * std::cbrt(100000 / 0.56)});

    std::printf("%8s %6s %10s %10s %10s %10s %10s %10s %8s %10s %8s\n", "spheres", "eta", "cand_cell", "cand_kd", "network",
                "net_rng", "calib", "calib_med", "bonds", "l*/r", "b");
    for (const scene& sc : scenes) {
        const agglo::sphere_packing s = jittered_fcc_ball(sc.r, sc.ball_radius, 0.56, 2024);
        const std::size_t n = s.size();
        const int repeats = smoke ? 3 : (n > 10000 ? 5 : 50);
        const double fraction = s.total_volume() / (4.0 / 3.0 * std::numbers::pi * std::pow(sc.ball_radius, 3));

        const agglo::bond_calibration calibrated = agglo::calibrate_bonds(s, {});
        const auto& report = calibrated.report;
        const double g_c = report.candidate_gap;

        const timing cand_cell = time_it(repeats, [&] { sink = sink + double(agglo::sphere_pairs_within_gap(s, g_c).size()); });
        const timing cand_kd = time_it(repeats, [&] { sink = sink + double(pairs_by_kdtree(s, g_c).size()); });
        const auto candidates = agglo::sphere_pairs_within_gap(s, g_c);
        if (pairs_by_kdtree(s, g_c).size() != candidates.size()) {
            std::fprintf(stderr, "kd-tree and cell list disagree on the candidates\n");
            return 1;
        }
        const timing network = time_it(repeats, [&] {
            sink = sink + double(agglo::bond_network(n, candidates, report.threshold_l).edges.size());
        });
        const timing network_rng = time_it(repeats, [&] {
            sink = sink + double(agglo::bond_network_via_rng(s, candidates, report.threshold_l).edges.size());
        });
        const timing calibration = time_it(repeats, [&] { sink = sink + agglo::calibrate_bonds(s, {}).report.bond_volume; });

        const double mean_z = 2.0 * double(report.n_bonds) / double(n);
        std::printf("%8zu %6.3f %10.3f %10.3f %10.3f %10.3f %10.3f %10.3f %8zu %10.3f %8.4f\n", n, fraction, cand_cell.min_ms,
                    cand_kd.min_ms, network.min_ms, network_rng.min_ms, calibration.min_ms, calibration.median_ms,
                    report.n_bonds, report.threshold_l / sc.r, report.binder_ratio);
        std::fprintf(csv, "%zu,%.6g,%.4f,%.6g,%zu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%zu,%.6g,%.6f,%d,%.4f\n", n, sc.r,
                     fraction, g_c, candidates.size(), cand_cell.min_ms, cand_kd.min_ms, network.min_ms,
                     network_rng.min_ms, calibration.min_ms, calibration.median_ms, report.n_bonds,
                     report.threshold_l, report.binder_ratio, report.target_reached ? 1 : 0, mean_z);
    }
    std::fclose(csv);
    std::filesystem::rename(path + ".tmp", path);
    std::printf("times in ms (minimum over repeats); wrote %s\n", path.c_str());
    return 0;
}

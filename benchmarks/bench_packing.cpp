// Random packing of primary particles (paper section 2.1.2): time of the initial placement and of the force-biased
// rearrangement, both schemes (contracting outer radii, the default, and fixed radii), against the number of
// spheres (eta and radii fixed, the domain radius scaled) and against the overlap tolerance. Each configuration
// runs several seeds (each a different packing); times are medians per packing on one core.
//
//     bench_packing [--smoke] [--out DIR]     (writes DIR/bench_packing.csv)
#include <agglo/core/random.hpp>
#include <agglo/geometry/ball_domain.hpp>
#include <agglo/io/csv.hpp>
#include <agglo/packing/force_biased.hpp>
#include <agglo/packing/initial_placement.hpp>
#include <agglo/sampling/size_distribution.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace {

constexpr double paper_radius = 4e-3, r1 = 0.5e-3, r2 = 0.25e-3, eta = 0.56;
constexpr double paper_count_a0 = 2294.0;  // eta vol W / v2 for the paper's agglomerate at a = 0

struct config {
    std::string sweep;
    agglo::force_biased_scheme scheme;
    double mixing_ratio;
    double domain_radius;  // m
    double tolerance;
    int seeds;
};

struct outcome {
    double n = 0, iterations_median = 0, iterations_max = 0, builds_median = 0, max_overlap_rel = 0;
    int converged = 0;
    double placement_ms = 0, fba_ms = 0;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

double checksum = 0.0;  // printed at the end, so the optimiser cannot drop the packings

outcome run(const config& c) {
    using clock = std::chrono::steady_clock;
    const agglo::ball_domain domain(agglo::vec3::Zero(), c.domain_radius);
    const agglo::two_point_radius_distribution radii(r1, r2, c.mixing_ratio);
    agglo::force_biased_params params;
    params.overlap_tolerance = c.tolerance;
    params.scheme = c.scheme;
    std::vector<double> place_ms, fba_ms, iterations, builds, counts;
    outcome out;
    for (int s = 0; s < c.seeds; ++s) {
        agglo::rng g(agglo::derive_seed(2024, static_cast<std::uint64_t>(s)));
        const auto t0 = clock::now();
        const agglo::sphere_packing initial = agglo::initial_placement(domain, radii, g, {eta});
        const auto t1 = clock::now();
        const agglo::force_biased_result res = agglo::force_biased(initial, domain, params);
        const auto t2 = clock::now();
        place_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        fba_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
        iterations.push_back(static_cast<double>(res.iterations));
        builds.push_back(static_cast<double>(res.pair_list_builds));
        counts.push_back(static_cast<double>(initial.size()));
        out.max_overlap_rel = std::max(out.max_overlap_rel, res.max_overlap_rel);
        out.converged += res.converged ? 1 : 0;
        checksum += res.packing.centres.back().sum();
    }
    out.n = median(counts);
    out.iterations_median = median(iterations);
    out.iterations_max = *std::max_element(iterations.begin(), iterations.end());
    out.builds_median = median(builds);
    out.placement_ms = median(place_ms);
    out.fba_ms = median(fba_ms);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::filesystem::path out_dir;
    for (int k = 1; k < argc; ++k) {
        const std::string_view arg = argv[k];
        if (arg == "--smoke") {
            smoke = true;
        } else if (arg == "--out" && k + 1 < argc) {
            out_dir = argv[++k];
        } else if (arg == "--help") {
            std::printf("usage: bench_packing [--smoke] [--out DIR]\n");
            return 0;
        } else {
            std::fprintf(stderr, "bench_packing: unknown option or missing value '%s'\n"
                                 "usage: bench_packing [--smoke] [--out DIR]\n", argv[k]);
            return 2;
        }
    }
    try {
        const int seeds = smoke ? 3 : 21;
        // Same eta and radii, domain radius scaled so that eta vol W / v2 is the wanted count at a = 0.
        const auto radius_for = [](double n) { return paper_radius * std::cbrt(n / paper_count_a0); };
        std::vector<config> configs;
        for (const auto scheme : {agglo::force_biased_scheme::contracting, agglo::force_biased_scheme::fixed_radius}) {
            for (const double n : {300.0, paper_count_a0, 100000.0}) {
                if (smoke && n > 10000.0) continue;
                configs.push_back({"n", scheme, 0.0, radius_for(n), 1e-3, n > 10000.0 ? 3 : seeds});
            }
            for (const double a : {0.5, 1.0}) configs.push_back({"mixing_ratio", scheme, a, paper_radius, 1e-3, seeds});
            for (const double tol : {1e-1, 1e-2, 1e-3, 1e-4, 1e-5})
                configs.push_back({"tolerance", scheme, 0.0, paper_radius, tol, seeds});
        }

        agglo::io::csv_writer csv({"sweep", "scheme", "mixing_ratio", "domain_radius_mm", "n", "tolerance", "seeds",
                                   "iterations_median", "iterations_max", "builds_median", "converged",
                                   "max_overlap_rel", "placement_ms", "fba_ms", "total_ms"});
        fmt::print("random packing: eta = {}, r1 = {} mm, r2 = {} mm; medians over seeds, one core\n", eta, r1 * 1e3,
                   r2 * 1e3);
        fmt::print("{:>12} {:>12} {:>4} {:>7} {:>7} {:>7} {:>6} {:>6} {:>6} {:>7} {:>10} {:>10} {:>10} {:>10}\n",
                   "sweep", "scheme", "a", "R_mm", "n", "tol", "seeds", "it_med", "it_max", "builds", "conv", "max_ovl", "place_ms",
                   "fba_ms");
        for (const config& c : configs) {
            const outcome o = run(c);
            fmt::print("{:>12} {:>12} {:>4} {:>7.3f} {:>7.0f} {:>7.0e} {:>6} {:>6.0f} {:>6.0f} {:>7.0f} {:>7}/{:<2} {:>10.2e} "
                       "{:>10.3f} {:>10.3f}\n",
                       c.sweep, agglo::name_of(c.scheme), c.mixing_ratio, c.domain_radius * 1e3, o.n, c.tolerance, c.seeds, o.iterations_median,
                       o.iterations_max, o.builds_median, o.converged, c.seeds, o.max_overlap_rel, o.placement_ms,
                       o.fba_ms);
            csv.row(c.sweep, agglo::name_of(c.scheme), c.mixing_ratio, c.domain_radius * 1e3, o.n, c.tolerance, c.seeds, o.iterations_median,
                    o.iterations_max, o.builds_median, o.converged, o.max_overlap_rel, o.placement_ms, o.fba_ms,
                    o.placement_ms + o.fba_ms);
        }
        fmt::print("(checksum {:.6e})\n", checksum);
        if (!out_dir.empty()) {
            std::filesystem::create_directories(out_dir);
            csv.save(out_dir / "bench_packing.csv");
            fmt::print("wrote {}\n", (out_dir / "bench_packing.csv").string());
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_packing: %s\n", e.what());
        return 1;
    }
    return 0;
}

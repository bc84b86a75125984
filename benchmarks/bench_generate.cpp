// The whole stochastic microstructure model (paper section 2.1) end to end, generate_agglomerate: placement,
// force-biased packing, bond network and calibration, statistics. Time per agglomerate on one core against the
// mixing ratio (a = 0 is the paper's largest agglomerate, about 2294 spheres) and against the agglomerate size,
// over several seeds, for both force-biased schemes; the median is reported with the packing's iterations and
// overlap reached and the bond network's coordination.
//
//     bench_generate [--smoke] [--out DIR]     (writes DIR/bench_generate.csv)
#include <agglo/io/csv.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string_view>
#include <vector>

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}
}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::filesystem::path out = ".";
    for (int k = 1; k < argc; ++k) {
        const std::string_view arg = argv[k];
        if (arg == "--smoke") {
            smoke = true;
        } else if (arg == "--out" && k + 1 < argc) {
            out = argv[++k];
        } else if (arg == "--help") {
            std::printf("usage: bench_generate [--smoke] [--out DIR]\n");
            return 0;
        } else {
            std::fprintf(stderr, "bench_generate: unknown option or missing value '%s'\n"
                                 "usage: bench_generate [--smoke] [--out DIR]\n", argv[k]);
            return 2;
        }
    }
    struct config {
        agglo::force_biased_scheme scheme;
        double mixing_ratio, agglomerate_radius;
    };
    std::vector<config> configs;
    for (const auto scheme : {agglo::force_biased_scheme::contracting, agglo::force_biased_scheme::fixed_radius}) {
        for (const double a : {0.0, 0.5, 0.7, 1.0}) configs.push_back({scheme, a, 4e-3});
        configs.push_back({scheme, 0.0, 2.03e-3});
        if (!smoke) configs.push_back({scheme, 0.0, 14.08e-3});
    }
    const int seeds = smoke ? 2 : 15;
    agglo::io::csv_writer csv({"scheme", "mixing_ratio", "agglomerate_radius_m", "n_particles", "n_bonds",
                               "fba_iterations_median", "max_overlap_rel", "coordination_mean", "coordination_sd",
                               "binder_ratio", "median_ms", "min_ms", "seeds"});
    fmt::print("{:>12} {:>6} {:>10} {:>8} {:>8} {:>8} {:>12} {:>7} {:>7} {:>10} {:>10} {:>10}\n", "scheme", "a", "r_mm",
               "N", "bonds", "fba_it", "max_overlap", "coord", "sd", "binder", "median_ms", "min_ms");
    double checksum = 0.0;
    for (const config& c : configs) {
        agglo::agglomerate_params p;
        p.mixing_ratio = c.mixing_ratio;
        p.agglomerate_radius = c.agglomerate_radius;
        p.packing.scheme = c.scheme;
        const int runs = c.agglomerate_radius > 10e-3 ? std::min(seeds, 3) : seeds;
        std::vector<double> ms, iterations;
        agglo::stochastic_agglomerate last;
        double worst_overlap = 0.0, coordination = 0.0, coordination_sd = 0.0;
        for (int s = 1; s <= runs; ++s) {
            const auto t0 = std::chrono::steady_clock::now();
            last = agglo::generate_agglomerate(p, static_cast<std::uint64_t>(s));
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            worst_overlap = std::max(worst_overlap, last.packing_report.max_overlap_rel);
            iterations.push_back(static_cast<double>(last.packing_report.iterations));
            coordination += last.statistics.coordination.mean() / runs;
            coordination_sd += last.statistics.coordination.sd() / runs;
            checksum += last.bond_report.threshold_l;
        }
        const double med = median(ms), lo = *std::min_element(ms.begin(), ms.end());
        const double it = median(iterations);
        fmt::print("{:>12} {:6.2f} {:10.2f} {:8} {:8} {:8.0f} {:12.3e} {:7.2f} {:7.2f} {:10.5f} {:10.2f} {:10.2f}\n",
                   agglo::name_of(c.scheme), c.mixing_ratio, 1e3 * c.agglomerate_radius, last.spheres.size(),
                   last.bonds.size(), it, worst_overlap, coordination, coordination_sd, last.statistics.binder_ratio,
                   med, lo);
        csv.row(agglo::name_of(c.scheme), c.mixing_ratio, c.agglomerate_radius, last.spheres.size(),
                last.bonds.size(), it, worst_overlap, coordination, coordination_sd, last.statistics.binder_ratio,
                med, lo, runs);
    }
    std::filesystem::create_directories(out);
    csv.save(out / "bench_generate.csv");
    fmt::print("checksum {:.6e}\n", checksum);
    return 0;
}

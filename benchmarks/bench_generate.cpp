// The whole stochastic microstructure model (paper section 2.1) end to end, generate_agglomerate: placement,
// force-biased packing, bond network and calibration, statistics. Time per agglomerate on one core against the
// mixing ratio (a = 0 is the paper's largest agglomerate, about 2294 spheres) and against the agglomerate size,
// over several seeds; the median is reported with the packing's overlap reached.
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
        } else {
            std::fprintf(stderr, "usage: bench_generate [--smoke] [--out DIR]\n");
            return arg == "--help" ? 0 : 2;
        }
    }
    struct config {
        double mixing_ratio, agglomerate_radius;
    };
    std::vector<config> configs{{0.0, 4e-3}, {0.5, 4e-3}, {1.0, 4e-3}, {0.0, 2.03e-3}};
    if (!smoke) configs.push_back({0.0, 14.08e-3});
    const int seeds = smoke ? 2 : 15;
    agglo::io::csv_writer csv({"mixing_ratio", "agglomerate_radius_m", "n_particles", "n_bonds", "max_overlap_rel",
                               "binder_ratio", "median_ms", "min_ms", "seeds"});
    fmt::print("{:>6} {:>10} {:>8} {:>8} {:>12} {:>10} {:>10} {:>10}\n", "a", "r_mm", "N", "bonds", "max_overlap",
               "binder", "median_ms", "min_ms");
    double checksum = 0.0;
    for (const config& c : configs) {
        agglo::agglomerate_params p;
        p.mixing_ratio = c.mixing_ratio;
        p.agglomerate_radius = c.agglomerate_radius;
        const int runs = c.agglomerate_radius > 10e-3 ? std::min(seeds, 3) : seeds;
        std::vector<double> ms;
        agglo::stochastic_agglomerate last;
        double worst_overlap = 0.0;
        for (int s = 1; s <= runs; ++s) {
            const auto t0 = std::chrono::steady_clock::now();
            last = agglo::generate_agglomerate(p, static_cast<std::uint64_t>(s));
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            worst_overlap = std::max(worst_overlap, last.packing_report.max_overlap_rel);
            checksum += last.bond_report.threshold_l;
        }
        const double med = median(ms), lo = *std::min_element(ms.begin(), ms.end());
        fmt::print("{:6.2f} {:10.2f} {:8} {:8} {:12.3e} {:10.5f} {:10.2f} {:10.2f}\n", c.mixing_ratio,
                   1e3 * c.agglomerate_radius, last.spheres.size(), last.bonds.size(), worst_overlap,
                   last.statistics.binder_ratio, med, lo);
        csv.row(c.mixing_ratio, c.agglomerate_radius, last.spheres.size(), last.bonds.size(), worst_overlap,
                last.statistics.binder_ratio, med, lo, runs);
    }
    std::filesystem::create_directories(out);
    csv.save(out / "bench_generate.csv");
    fmt::print("checksum {:.6e}\n", checksum);
    return 0;
}

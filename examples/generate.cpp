// agglo-generate: one random agglomerate of the paper's stochastic microstructure model (section 2.1), or the bond
// network of an existing packing (--packing). Writes particles.csv, bonds.csv, agglomerate.vtk and summary.json.
#include <agglo/io/json.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/model_io/agglomerate_files.hpp>
#include <agglo/app/model_io/result_fields.hpp>

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "common/agglomerate_options.hpp"
#include "common/cli.hpp"
#include "common/memory_estimate.hpp"
#include "common/packing_options.hpp"

namespace {

agglo::io::json_object summarise(const agglo::stochastic_agglomerate& agg, const agglo::agglomerate_params& p,
                                 std::uint64_t seed, bool generated) {
    agglo::io::json_object j;
    agglo::io::visit_microstructure_fields(agg, [&](std::string_view name, auto value) { j.add(name, value); });
    j.add("runtime_s", agg.runtime_s)
        .add("generated", generated)
        .add("seed", seed)
        .add("mixing_ratio", p.mixing_ratio)
        .add("agglomerate_radius_m", p.agglomerate_radius)
        .add("large_radius_m", p.large_radius)
        .add("small_radius_m", p.small_radius)
        .add("target_packing_density", p.packing_density)
        .add("target_binder_ratio", p.binder_ratio)
        .add("bond_radius_factor", p.bond_radius_factor)
        .add("overlap_tolerance", p.packing.overlap_tolerance)
        .add("packing_scheme", generated ? agglo::name_of(p.packing.scheme) : "file")
        .add("packing_iterations", static_cast<std::uint64_t>(agg.packing_report.iterations))
        .add("packing_outer_scale", agg.packing_report.outer_scale);
    return j;
}

}  // namespace

int main(int argc, char** argv) {
    agglo::agglomerate_params p;
    std::uint64_t seed = 1;
    std::filesystem::path out = "agglo-out";
    std::filesystem::path packing_file;
    bool quiet = false, allow_unconverged = false;
    std::uint64_t max_iterations = p.packing.max_iterations;
    agglo::cli::parser cli("agglo-generate",
                           "Generates one random agglomerate of the stochastic microstructure model (paper section 2.1):\n"
                           "two-point radii by mixing ratio, random placement, force-biased packing, bond network\n"
                           "(RNG, MST, near pairs) calibrated to the binder volume. Lengths in metres.");
    cli.option("--mixing-ratio", "A", "volume fraction a of large particles, [0, 1]", &p.mixing_ratio);
    cli.option("--seed", "N", "random seed (same seed, same agglomerate)", &seed);
    cli.option("--out", "DIR", "output folder", &out);
    cli.option("--agglomerate-radius", "M", "radius r of the sampling ball W, m", &p.agglomerate_radius);
    cli.option("--large-radius", "M", "radius r1 of large particles, m (> r2)", &p.large_radius);
    cli.option("--small-radius", "M", "radius r2 of small particles, m", &p.small_radius);
    cli.option("--packing-density", "ETA", "particle volume / vol W, (0, 0.74)", &p.packing_density);
    cli.option("--binder-ratio", "B", "bond volume / particle volume, > 0", &p.binder_ratio);
    cli.option("--bond-radius-factor", "KB", "bond radius / smaller particle radius, (0, 1]", &p.bond_radius_factor);
    cli.option("--overlap-tolerance", "TOL", "force-biased stop: max overlap / smaller radius, (0, 1)",
               &p.packing.overlap_tolerance);
    cli.option("--max-iterations", "N", "force-biased iteration limit", &max_iterations);
    agglo::cli::bind_packing_options(cli, p.packing);
    cli.option("--packing", "FILE", "skip the packing: bond the spheres of this particles.csv (x,y,z,radius)",
               &packing_file);
    cli.flag("--allow-unconverged",
             "write the agglomerate even when the packing did not reach --overlap-tolerance within --max-iterations",
             &allow_unconverged);
    cli.flag("--quiet", "print nothing but errors", &quiet);
    try {
        if (!cli.parse(argc, argv)) return 0;
        p.packing.max_iterations = static_cast<std::size_t>(max_iterations);
        const bool generated = packing_file.empty();
        agglo::stochastic_agglomerate agg;
        if (generated) {
            agglo::cli::with_flag_names(agglo::cli::agglomerate_flag_names(), [&] { p.validate(); });
            agglo::cli::require_agglomerate_memory(p, agglo::cli::generation_bytes_per_particle);
            if (const double expected_s = p.expected_particle_count() * agglo::cli::generation_seconds_per_particle;
                !quiet && expected_s > 30.0)
                fmt::print("about {:.3g} particles: expect the generation to take about {:.0f} s\n",
                           p.expected_particle_count(), expected_s);
            std::fflush(stdout);
            agg = agglo::cli::with_flag_names(agglo::cli::agglomerate_flag_names(),
                                              [&] { return agglo::generate_agglomerate(p, seed); });
            const auto& packing = agg.packing_report;
            if (!packing.converged) {
                const std::string what =
                    !(packing.max_overlap_rel > p.packing.overlap_tolerance)
                        ? fmt::format("the packing did not converge: after {} iterations (--max-iterations {}) the "
                                      "outer radii, at {:.4g} times the true ones, had not met the inner ones "
                                      "(--contraction-rate {:g} needs about that many iterations or more)",
                                      packing.iterations, max_iterations, packing.outer_scale,
                                      p.packing.contraction_rate)
                        : fmt::format("the packing did not converge: after {} iterations (--max-iterations {}) pairs "
                                      "overlap by up to {:.3g} of the smaller radius, above --overlap-tolerance {:g}",
                                      packing.iterations, max_iterations, packing.max_overlap_rel,
                                      p.packing.overlap_tolerance);
                if (!allow_unconverged)
                    throw agglo::error(what + "; raise --max-iterations or --overlap-tolerance, or write it anyway "
                                              "with --allow-unconverged");
                std::fprintf(stderr, "agglo-generate: warning: %s; written as --allow-unconverged asks\n", what.c_str());
            }
        } else {
            cli.refuse_given({"--mixing-ratio", "--seed", "--packing-density", "--overlap-tolerance", "--max-iterations",
                              "--allow-unconverged", "--packing-scheme", "--contraction-rate",
                              "--initial-nominal-density", "--packing-relaxation"},
                             "with --packing: the spheres are read from the file, not generated");
            agglo::cli::with_flag_names(agglo::cli::agglomerate_flag_names(), [&] { p.validate(); });
            agglo::cli::require_file_memory(packing_file);
            auto spheres = agglo::io::load_particles_csv(packing_file);
            agglo::cli::require_memory(static_cast<double>(spheres.size()) * agglo::cli::generation_bytes_per_particle,
                                       fmt::format("{} ({} particles)", packing_file.string(), spheres.size()),
                                       "bond a smaller packing");
            const agglo::io::overlap_summary overlaps = agglo::io::measure_overlaps(spheres);
            agg = agglo::bond_agglomerate(std::move(spheres), agglo::sphere_volume(p.agglomerate_radius), p);
            agg.packing_report.max_overlap_rel = overlaps.max_overlap_rel;
            agg.packing_report.mean_overlap_rel = overlaps.mean_overlap_rel;
            agg.packing_report.overlapping_pairs = overlaps.overlapping_pairs;
        }
        std::filesystem::create_directories(out);
        agglo::io::save_particles_csv(out / "particles.csv", agg.spheres);
        agglo::io::save_bonds_csv(out / "bonds.csv", agg.spheres, agg.bonds);
        agglo::io::save_agglomerate_vtk(out / "agglomerate.vtk", agg.spheres, agg.bonds);
        agglo::io::write_file_atomically(out / "summary.json", summarise(agg, p, seed, generated).str() + "\n");
        if (!quiet) {
            const auto& s = agg.statistics;
            fmt::print("agglomerate: {} particles ({} large, {} small), packing density {:.4f}, max overlap {:.2e}\n",
                       s.n_particles, s.n_large, s.n_small, s.packing_density, agg.packing_report.max_overlap_rel);
            fmt::print("bonds: {} ({} spanning tree), coordination {:.3f} +- {:.3f}, threshold l* = {:.4e} m, "
                       "binder ratio {:.5f}{}\n",
                       s.n_bonds, agg.bond_report.n_spanning_tree_bonds, s.coordination.mean(), s.coordination.sd(),
                       agg.bond_report.threshold_l, s.binder_ratio,
                       agg.bond_report.target_reached ? "" : " (target NOT reachable: the spanning tree alone exceeds it)");
            fmt::print("generated in {:.1f} ms; wrote {}\n", 1e3 * agg.runtime_s, out.string());
        }
        if (!agg.bond_report.connected) {
            std::fprintf(stderr, "agglo-generate: the bond network is not connected\n");
            return 2;
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "agglo-generate: %s\n", e.what());
        return 1;
    }
}

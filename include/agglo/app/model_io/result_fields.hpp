// The named results of one agglomerate, written once for every program that reports them: the microstructure
// fields of agglo-generate's summary.json and the breakage fields of agglo-compress's breakage.json, which
// agglo-study also puts into its results.csv under the same names. visit(name, value) is called for each, with a
// double, a bool or a std::uint64_t; a measure that does not exist (no breakage detected) is NaN.
#pragma once

#include <cmath>
#include <cstdint>

#include "agglo/microstructure/stochastic_agglomerate.hpp"

namespace agglo::io {

template <class Visit>
void visit_microstructure_fields(const stochastic_agglomerate& agg, Visit&& visit) {
    const auto& s = agg.statistics;
    visit("n_particles", static_cast<std::uint64_t>(s.n_particles));
    visit("n_large", static_cast<std::uint64_t>(s.n_large));
    visit("n_small", static_cast<std::uint64_t>(s.n_small));
    visit("packing_density", s.packing_density);
    visit("max_overlap_rel", agg.packing_report.max_overlap_rel);
    visit("mean_overlap_rel", agg.packing_report.mean_overlap_rel);
    visit("fba_iterations", static_cast<std::uint64_t>(agg.packing_report.iterations));
    visit("fba_converged", agg.packing_report.converged);
    visit("n_bonds", static_cast<std::uint64_t>(s.n_bonds));
    visit("n_spanning_tree_bonds", static_cast<std::uint64_t>(agg.bond_report.n_spanning_tree_bonds));
    visit("coordination_mean", s.coordination.mean());
    visit("coordination_sd", s.coordination.sd());
    visit("particle_radius_mean_m", s.particle_radius.mean());
    visit("particle_radius_sd_m", s.particle_radius.sd());
    visit("bond_radius_mean_m", s.bond_radius.mean());
    visit("bond_radius_sd_m", s.bond_radius.sd());
    visit("threshold_l", agg.bond_report.threshold_l);
    visit("bond_volume_ratio", s.binder_ratio);
    visit("bond_volume_target_reached", agg.bond_report.target_reached);
    visit("connected", agg.bond_report.connected);
}

// `run` is an agglo::uniaxial_compression after (or during) its run.
template <class Run, class Visit>
void visit_breakage_fields(const Run& run, Visit&& visit) {
    const auto& b = run.breakage();
    const auto measure = [&](double value) { return b.detected ? value : std::nan(""); };
    visit("breakage_detected", b.detected);
    visit("breakage_time_s", measure(b.time));
    visit("breakage_displacement_m", measure(b.displacement));
    visit("max_force_before_break_N", measure(b.max_force_before));
    visit("breakage_energy_J_per_kg", measure(run.breakage_energy_per_mass()));
    visit("deformation_at_break", measure(run.deformation_at_break()));
    visit("damage_ratio", measure(b.damage.damage_ratio));
    visit("damage_ratio_volume", measure(b.damage.damage_ratio_volume));
    visit("thin_broken_bond_volume_fraction", measure(b.damage.thin_broken_volume_fraction));
    visit("thick_broken_bond_volume_fraction", measure(b.damage.thick_broken_volume_fraction));
    visit("largest_fragment_volume_fraction", measure(b.fragments.largest_fragment_volume_fraction));
    visit("second_fragment_volume_fraction", measure(b.fragments.second_fragment_volume_fraction));
    visit("rest_volume_fraction", measure(b.fragments.rest_volume_fraction));
    visit("n_fragments_at_break", static_cast<std::uint64_t>(b.fragments.n_fragments));
    visit("n_broken_bonds_end", static_cast<std::uint64_t>(run.broken_bonds()));
    visit("steps", static_cast<std::uint64_t>(run.steps()));
    visit("dt_s", run.dt());
    visit("simulated_time_s", run.time());
    visit("final_deformation", run.displacement() / run.initial_height());
    visit("initial_height_m", run.initial_height());
    visit("agglomerate_mass_kg", run.mass());
    visit("energy_balance_error", run.energy_balance_error());
    visit("wall_work_J", run.wall_work());
}

}  // namespace agglo::io

// The standard verification suite as a list of named check groups, which agglo-verify runs in order and the unit
// tests run in part (each group returns a check_report: records plus data tables).
//
//   chung_ooi        the eight single-impact benchmarks (verification/chung_ooi.hpp)
//   bonds            stiffnesses, break loads, cantilevers, axial wave speed (verification/bonds.hpp)
//   integrator       orders of convergence, energy drift of a bonded agglomerate (verification/integrator.hpp)
//   stability        measured stability limits, the blow-up guard (verification/stability.hpp)
//   stress           parameters far outside the paper's (verification/stability.hpp)
//   work_precision   run time against error per kernel (verification/work_precision.hpp): tables only
//
// Extension point: checks of a whole agglomerate under compression (the paper's experiment) go in their own header
// under verification/, as a function check_report(const suite_options&), and are appended to the list returned by
// standard_check_groups() as one more group; agglo-verify, its JSON, CSV and Markdown outputs pick it up unchanged.
// Cost: about ten seconds for the default options, a few minutes with long_runs.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "agglo/app/verification/bonds.hpp"
#include "agglo/app/verification/chung_ooi.hpp"
#include "agglo/app/verification/integrator.hpp"
#include "agglo/app/verification/record.hpp"
#include "agglo/app/verification/stability.hpp"
#include "agglo/app/verification/work_precision.hpp"

namespace agglo::verification {

struct suite_options {
    bool long_runs = false;                // 1e6-step energy drift and fine work-precision sweeps
    double steps_per_contact = 2000.0;     // Chung & Ooi: t_c / dt
    std::uint64_t energy_steps = 100'000;  // energy drift run (long_runs: 1'000'000)
};

struct check_group {
    std::string name;
    std::string description;
    std::function<check_report(const suite_options&)> run;
};

[[nodiscard]] inline std::vector<check_group> standard_check_groups() {
    std::vector<check_group> groups;
    groups.push_back({"chung_ooi", "Chung & Ooi (2011) tests 1-8 against Hertz and rigid-body impact theory",
                      [](const suite_options& o) { return chung_ooi_tests({o.steps_per_contact}); }});
    groups.push_back({"bonds", "solid bond stiffnesses, break loads, cantilevers against beam theory, axial wave speed",
                      [](const suite_options&) {
                          check_report r = bond_stiffness_checks();
                          r.append(bond_break_checks());
                          bond_chain_params slender;
                          slender.bonds = 20;
                          r.append(cantilever_checks(slender, "slender").report);
                          bond_chain_params stubby;
                          stubby.bonds = 4;
                          stubby.spacing = 1.0e-3;
                          stubby.bond_radius = 0.5e-3;
                          r.append(cantilever_checks(stubby, "stubby").report);
                          bond_chain_params wave;
                          wave.bonds = 50;
                          r.append(axial_wave_checks(wave));
                          return r;
                      }});
    groups.push_back({"integrator", "observed orders of convergence; energy drift of an undamped bonded agglomerate",
                      [](const suite_options& o) {
                          check_report r = convergence_order_checks();
                          energy_drift_options e;
                          e.steps = o.long_runs ? std::max<std::uint64_t>(o.energy_steps, 1'000'000) : o.energy_steps;
                          r.append(energy_drift_check(e));
                          return r;
                      }});
    groups.push_back({"stability", "measured stability limits against 2 / omega; the blow-up guard",
                      [](const suite_options&) { return stability_limit_checks(); }});
    groups.push_back({"stress", "stiffness contrasts, 1 um and 10 cm particles, initial overlaps, escaping particles",
                      [](const suite_options&) { return stress_checks(); }});
    groups.push_back(
        {"work_precision", "run time against error for the contact, bond and packing kernels",
         [](const suite_options& o) {
             check_report r;
             const std::vector<double> contact =
                 o.long_runs ? std::vector<double>{1.0,  0.7,  0.5,   0.3,   0.2,   0.1,   0.07,  0.05,  0.03,
                                                   0.02, 0.01, 0.007, 0.005, 0.003, 0.002, 0.001, 0.0005}
                             : std::vector<double>{1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002};
             r.tables.push_back(contact_work_precision(contact));
             const std::vector<double> bond =
                 o.long_runs ? std::vector<double>{6.0, 4.0, 3.0, 2.0, 1.5, 1.0, 0.7, 0.5, 0.3, 0.2, 0.1, 0.05, 0.025}
                             : std::vector<double>{4.0, 2.0, 1.0, 0.5, 0.2, 0.1};
             r.tables.push_back(bond_work_precision(bond));
             const std::vector<double> packing =
                 o.long_runs ? std::vector<double>{0.3, 0.1, 0.05, 0.03, 0.01, 5e-3, 3e-3, 1e-3, 5e-4, 3e-4, 1e-4, 5e-5}
                             : std::vector<double>{0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4};
             r.tables.push_back(packing_work_precision(packing));
             return r;
         }});
    return groups;
}

}  // namespace agglo::verification

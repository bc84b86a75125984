// The command-line options of the compression experiment, shared by agglo-compress and agglo-study so that both
// accept the same names, ranges and help texts.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <agglo/experiments/uniaxial_compression.hpp>

#include "cli.hpp"

namespace agglo::cli {

// What the command line chooses beyond compression_params: the rolling model, which picks the contact law's type.
struct compression_choices {
    rolling_model rolling = rolling_model::constant;
};

// The rolling models by their names, for the parser.
[[nodiscard]] inline std::vector<std::pair<std::string, rolling_model>> named_rolling_models() {
    std::vector<std::pair<std::string, rolling_model>> named;
    for (const auto name : rolling_model_names) named.emplace_back(std::string(name), *parse_rolling_model(name));
    return named;
}

inline void bind_compression_options(parser& cli, compression_params& c, compression_choices& choice) {
    cli.option("--wall-speed", "V", "speed of the upper wall, m/s", &c.wall_speed);
    cli.option("--max-deformation", "F", "stop at this displacement / initial height, (0, 1)", &c.max_deformation);
    cli.option("--dt-fraction", "F", "time step / smallest Rayleigh time (or / stiffness step), (0, 1]",
               &c.dt_fraction);
    cli.choice("--time-step", {time_step_rule::rayleigh, time_step_rule::stiffness},
               "what --dt-fraction is a fraction of: the smallest Rayleigh time (the paper), or the stiffness-based "
               "step of the bonds and contacts acting now, recomputed as the load changes",
               &c.time_step);
    cli.option("--output-interval", "S", "time between force samples, s", &c.output_interval);
    cli.flag("--stop-after-break", "stop --stop-margin after the primary breakage", &c.stop_after_break);
    cli.option("--stop-margin", "F", "extra displacement / initial height after the breakage", &c.stop_margin);
    cli.option("--collapse-wall-speed", "V",
               "speed of the upper wall once the force has collapsed (fallen below --collapse-force-fraction of "
               "its largest sample, after a bond broke), m/s; 0: --wall-speed throughout. A fast wall to the "
               "collapse and a slow one after it breaks the agglomerate where a slow wall throughout does "
               "(docs/benchmarks.md, \"A wall that slows at the collapse\")",
               &c.collapse_wall_speed);
    cli.option("--collapse-force-fraction", "F", "the force's collapse for --collapse-wall-speed: a sample below this "
               "share of the largest before, (0, 1)", &c.collapse_force_fraction);
    cli.option("--restitution", "E", "restitution coefficient of all contacts, (0, 1]", &c.particle_particle.restitution);
    cli.option("--friction", "MU", "sliding friction of all contacts", &c.particle_particle.friction);
    cli.option("--rolling-friction", "MU", "rolling friction of all contacts", &c.particle_particle.rolling_friction);
    cli.choice("--rolling", named_rolling_models(), "rolling resistance model", &choice.rolling);
    cli.choice("--bonded-contacts", {bonded_contact_model::parallel, bonded_contact_model::excluded},
               "contact between bonded particles: in parallel with the bond, or none until it breaks",
               &c.bonded_contacts);
    cli.option("--particle-youngs-modulus", "PA", "Young's modulus of the particles", &c.particle.youngs_modulus);
    cli.option("--particle-poisson", "NU", "Poisson ratio of the particles", &c.particle.poisson_ratio);
    cli.option("--particle-density", "KG_M3", "density of the particles", &c.particle.density);
    cli.option("--wall-youngs-modulus", "PA", "Young's modulus of the walls", &c.wall.youngs_modulus);
    cli.option("--wall-poisson", "NU", "Poisson ratio of the walls", &c.wall.poisson_ratio);
    cli.option("--binder-youngs-modulus", "PA", "Young's modulus of the bonds", &c.binder.youngs_modulus);
    cli.option("--binder-poisson", "NU", "Poisson ratio of the bonds", &c.binder.poisson_ratio);
    cli.option("--tensile-strength", "PA", "tensile strength of the bonds", &c.binder.tensile_strength);
    cli.option("--shear-strength", "PA", "shear strength of the bonds", &c.binder.shear_strength);
    cli.choice("--bond-failure", {bond_failure::potyondy_cundall, bond_failure::musen_2020},
               "bond break criterion: Potyondy & Cundall's (MUSEN today), or MUSEN's elastic bond before 2021, in "
               "which axial force and bending, shear force and twist offset each other (docs/physics.md)",
               &c.binder.failure);
    cli.flag("--compressive-break", "with --bond-failure musen-2020: compressed bonds break on the first criterion too",
             &c.binder.compressive_break);
    cli.option("--bond-damping-time", "S", "stiffness-proportional bond damping time (0: none, as MUSEN)",
               &c.binder.damping_time);
    cli.option("--local-damping", "ALPHA",
               "Cundall's local damping of every particle's resultant force and torque, [0, 1) (0: none, as MUSEN; "
               "PFC loads bonded rock with 0.7)",
               &c.local_damping);
    cli.option("--rolling-chatter-step", "F",
               "constant rolling only: cap each particle's rolling torque at I |w| / tau, tau = F Rayleigh times, so "
               "that it never reverses a spin; 0 or at least --dt-fraction (0, the default: tau is the step, which "
               "is how MUSEN's runs behave; --fast in agglo-study sets the paper's 0.1 scaled with the wall's "
               "speed-up over 0.02 m/s, 5 at its 1 m/s; docs/design.md, \"Rolling\")",
               &c.rolling_chatter_step);
    cli.flag("--rolling-chatter",
             "constant rolling only: no cap, the torque as integrated, whose slowly turning spins flip sign every "
             "step, which MUSEN does not follow (docs/accuracy.md)",
             &c.rolling_chatter);
    cli.option("--largest-fraction", "F", "breakage when the largest fragment holds less than this share",
               &c.criterion.largest_fraction);
    cli.option("--debris-particles", "N", "fragments with fewer particles are debris", &c.criterion.min_fragment_particles);
    cli.choice("--breakage-volume", {breakage_volume_basis::initial, breakage_volume_basis::non_debris},
               "what --largest-fraction is a share of: the initial volume, or the volume outside debris (the paper's "
               "words; docs/design.md)",
               &c.criterion.basis);
    cli.option("--thick-bond-radius", "M", "bonds thicker than this count as thick", &c.thick_bond_radius);
    cli.option("--skin-fraction", "F", "Verlet skin / smallest particle radius", &c.skin_fraction);
}

// The flags of the compression's parameters other than the materials' (whose names each material shares).
inline const flag_names& compression_flag_names() {
    static const flag_names names{{"wall_speed", "--wall-speed"},
                                  {"max_deformation", "--max-deformation"},
                                  {"dt_fraction", "--dt-fraction"},
                                  {"output_interval", "--output-interval"},
                                  {"stop_margin", "--stop-margin"},
                                  {"collapse_wall_speed", "--collapse-wall-speed"},
                                  {"collapse_force_fraction", "--collapse-force-fraction"},
                                  {"friction", "--friction"},
                                  {"rolling_friction", "--rolling-friction"},
                                  {"restitution", "--restitution"},
                                  {"local_damping", "--local-damping"},
                                  {"rolling_chatter_step", "--rolling-chatter-step"},
                                  {"rolling_chatter", "--rolling-chatter"},
                                  {"largest_fraction", "--largest-fraction"},
                                  {"min_fragment_particles", "--debris-particles"},
                                  {"thick_bond_radius", "--thick-bond-radius"},
                                  {"skin_fraction", "--skin-fraction"}};
    return names;
}

// Checks the options as parsed and finished, before any work; every error names the flag the user typed, and for a
// material's parameter, which material.
inline void validate_compression_options(const compression_params& c, const compression_choices& choice) {
    with_flag_names({{"youngs_modulus", "--particle-youngs-modulus (particles)"},
                     {"poisson_ratio", "--particle-poisson (particles)"},
                     {"density", "--particle-density (particles)"}},
                    [&] { agglo::validate(c.particle); });
    with_flag_names({{"youngs_modulus", "--wall-youngs-modulus (walls)"}, {"poisson_ratio", "--wall-poisson (walls)"}},
                    [&] { agglo::validate(c.wall); });
    with_flag_names({{"youngs_modulus", "--binder-youngs-modulus (binder)"},
                     {"poisson_ratio", "--binder-poisson (binder)"},
                     {"tensile_strength", "--tensile-strength (binder)"},
                     {"shear_strength", "--shear-strength (binder)"},
                     {"damping_time", "--bond-damping-time (binder)"},
                     {"compressive_break", "--compressive-break (binder)"}},
                    [&] { (void)solid_bond(c.binder); });
    const std::string rolling(rolling_model_name(choice.rolling));
    if (choice.rolling != rolling_model::constant && c.rolling_chatter_step != 0.0)
        throw invalid_parameter("--rolling-chatter-step", c.rolling_chatter_step,
                                "0 with --rolling " + rolling + " (the cap belongs to the constant rolling torque)");
    if (choice.rolling != rolling_model::constant && c.rolling_chatter)
        throw invalid_parameter("--rolling-chatter",
                                "the chatter belongs to --rolling constant, not to --rolling " + rolling);
    with_flag_names(compression_flag_names(), [&] { c.validate(); });
}

// After parsing: the same coefficients at the walls as between particles.
inline void finish_compression_options(compression_params& c) { c.particle_wall = c.particle_particle; }

}  // namespace agglo::cli

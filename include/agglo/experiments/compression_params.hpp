// The inputs and records of a uniaxial compression (experiments/uniaxial_compression.hpp): its parameters, with the
// paper's values as defaults and their ranges checked by validate(), the rows of its force-displacement record and
// its primary breakage. Kept apart from the run so that a program can read, check and write them (options,
// manifests, result files) without the run's machinery. Cost: nothing at run time.
#pragma once

#include <cstddef>

#include "agglo/bonds/bonded_contact_model.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/forces/local_damping.hpp"
#include "agglo/fragments/breakage_criterion.hpp"
#include "agglo/fragments/breakage_measures.hpp"

namespace agglo {

// What dt_fraction is a fraction of: the smallest Rayleigh time of the particles (the paper's rule, fixed for the
// run), or the stiffness-based step of the springs acting now (PFC's and Yade's rule, follows the load).
enum class time_step_rule { rayleigh, stiffness };
// The rule's name in options and output files.
[[nodiscard]] constexpr const char* name_of(time_step_rule r) noexcept {
    return r == time_step_rule::stiffness ? "stiffness" : "rayleigh";
}

// Defaults: the paper's Tables 1 and 3 and section 2.2; restitution and binder Poisson ratio are not in the paper
// (physics.md section 1).
struct compression_params {
    material particle{6e10, 0.21, 2500.0};                 // glass: E (Pa), nu, density (kg/m^3)
    material wall{2e11, 0.3, 7850.0};                      // steel
    interaction particle_particle{0.2, 0.05, 0.5};         // friction, rolling friction, restitution
    interaction particle_wall{0.2, 0.05, 0.5};
    solid_bond_parameters binder{4e8, 0.3, 5e7, 5e7, 0.0};  // HPMC: E, nu, tensile and shear strength (Pa), damping
    double wall_speed = 0.02;          // m/s, > 0
    double max_deformation = 0.35;     // stop at this wall displacement / initial height, (0, 1)
    double dt_fraction = 0.1;          // time step / smallest Rayleigh time (or / stiffness step), (0, 1]
    time_step_rule time_step = time_step_rule::rayleigh;
    double output_interval = 0.4e-3;   // s between recorded samples of the force curve, > 0
    bool stop_after_break = false;     // stop stop_margin after the primary breakage instead of at max_deformation
    double stop_margin = 0.02;         // extra displacement / initial height after the breakage, >= 0
    // The upper wall's speed once the force has collapsed, m/s, >= 0; 0 (the default): wall_speed throughout.
    // Collapsed: a recorded force below collapse_force_fraction of the largest recorded before it, once a bond has
    // broken (earlier dips are the first contacts settling). The load path up to the collapse hardly depends on the
    // wall's speed, but the pieces of a collapsed agglomerate part within a time of their own, so a fast wall has
    // compressed them further by then; a slow wall from the collapse on brings the breakage back to where a slow
    // wall throughout has it (docs/benchmarks.md, "A wall that slows at the collapse"). The samples keep their
    // spacing in displacement: the output interval scales with the speed; the step and the rolling cap's time
    // (rolling_chatter_step) stay as they are.
    double collapse_wall_speed = 0.0;
    double collapse_force_fraction = 0.8;  // (0, 1)
    // Verlet skin / smallest particle radius, > 0. The results do not depend on it, bit for bit (the lists hold
    // every touching pair whatever the skin, in (i, j) order); 0.15 is the fastest of 0.07 to 0.4 measured, 8 %
    // faster than 0.4 (docs/benchmarks.md, "The Verlet skin").
    double skin_fraction = 0.15;
    double thick_bond_radius = 0.15e-3;  // m: bonds thicker than this count as thick (k_b (r1 + r2) / 2 in the paper)
    breakage_criterion criterion{};
    bonded_contact_model bonded_contacts = bonded_contact_model::parallel;
    // alpha of Cundall's local damping (forces/local_damping.hpp), [0, 1); 0: none, as the paper (MUSEN).
    double local_damping = 0.0;
    // Threads of the run, [1, 1024]: the bond law and the contact law between particles run on them, in chunks
    // (forces/bond_forces.hpp, forces/contact_forces.hpp), and the results are the same bits for any count.
    unsigned threads = 1;
    // Constant-torque rolling only: each particle's rolling torque capped at I |w| / tau with tau this many smallest
    // Rayleigh times (forces/rolling_chatter_mean.hpp); 0: tau is the step itself (the default; uniaxial_compression.hpp
    // says why). At least the step: a cap with tau below the step reverses the spin it holds within one step, and
    // chatters itself (under time_step_rule::stiffness the step is held at tau or below instead).
    double rolling_chatter_step = 0.0;
    // Constant-torque rolling only: no cap, the law as integrated, whose slowly turning spins flip sign every step
    // (kept to reproduce results made with it; docs/accuracy.md). rolling_chatter_step must then be 0.
    bool rolling_chatter = false;

    void validate() const {
        agglo::validate(particle);
        agglo::validate(wall);
        agglo::validate(particle_particle);
        agglo::validate(particle_wall);
        (void)solid_bond(binder);
        require_positive("wall_speed", wall_speed);
        require_open("max_deformation", max_deformation, 0.0, 1.0);
        require_left_open("dt_fraction", dt_fraction, 0.0, 1.0);
        require_positive("output_interval", output_interval);
        require_non_negative("stop_margin", stop_margin);
        require_non_negative("collapse_wall_speed", collapse_wall_speed);
        require_open("collapse_force_fraction", collapse_force_fraction, 0.0, 1.0);
        require_positive("skin_fraction", skin_fraction);
        require_positive("thick_bond_radius", thick_bond_radius);
        criterion.validate();
        validate_local_damping(local_damping);
        require_closed("threads", threads, 1.0, 1024.0);
        // Far above any step the cap removes the rolling resistance altogether: 1e6 is 4 decades beyond --fast's 5.
        require_closed("rolling_chatter_step", rolling_chatter_step, 0.0, 1e6);
        if (rolling_chatter && rolling_chatter_step != 0.0)
            throw invalid_parameter("rolling_chatter_step", rolling_chatter_step,
                                    "0 with rolling_chatter (the chattering law has no cap)");
        if (time_step == time_step_rule::rayleigh && rolling_chatter_step > 0.0 && rolling_chatter_step < dt_fraction)
            throw invalid_parameter("rolling_chatter_step", rolling_chatter_step,
                                    "0, or at least dt_fraction = " + detail::format_number(dt_fraction) +
                                        " (a cap below the step reverses the spins it holds, and chatters)");
    }
};

// One row of the force-displacement record.
struct compression_sample {
    double time = 0.0;              // s
    double displacement = 0.0;      // m, of the upper wall
    double force = 0.0;             // N, compressive force on the upper wall
    double force_lower = 0.0;       // N, compressive force on the lower wall
    double wall_work = 0.0;         // J, work done by the walls on the particles
    double kinetic_energy = 0.0;    // J
    std::size_t broken_bonds = 0;
};

}  // namespace agglo

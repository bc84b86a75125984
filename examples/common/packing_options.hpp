// The command-line options of the force-biased packing (packing/force_biased.hpp) beyond its tolerance and
// iteration limit, shared by agglo-generate and agglo-study so that both accept the same names and help texts.
#pragma once

#include <agglo/packing/force_biased.hpp>

#include "cli.hpp"

namespace agglo::cli {

inline void bind_packing_options(parser& cli, force_biased_params& p) {
    cli.choice("--packing-scheme", {force_biased_scheme::contracting, force_biased_scheme::fixed_radius},
               "force-biased scheme: outer radii that shrink to the true ones (Moscinski & Bargiel, the paper's "
               "algorithm), or true radii throughout (stops when the overlaps are gone)",
               &p.scheme);
    cli.option("--contraction-rate", "TAU", "contracting only: iterations for the outer radii to shrink at full rate, >= 1",
               &p.contraction_rate);
    cli.option("--initial-nominal-density", "ETA0",
               "contracting only: density of the first outer spheres, above --packing-density, <= 8",
               &p.initial_nominal_density);
    cli.option("--packing-relaxation", "OMEGA",
               "force-biased step factor, (0, 2); 0: the scheme's own (1 contracting, 1.8 fixed-radius)",
               &p.relaxation);
}

}  // namespace agglo::cli

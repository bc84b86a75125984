// What the bond driver (forces/bond_forces.hpp) and a bond law exchange, chunk by chunk: the driver gathers the
// kinematics of up to bond_chunk_size bonds into a bond_chunk, the law turns them into loads in place and keeps the
// bonds' stored state up to date through a bond_chunk_state (pointers into the bond_state's arrays), and the driver
// adds the loads to the particles. A law whose physics needs more history than the solid bond's (a damage variable,
// a plastic strain) declares static constexpr std::size_t state_columns and finds its columns in law_state. Chunks
// are sized so that a chunk's kinematics and loads stay in L1 cache between the passes (11 arrays of 256 doubles =
// 22 KiB, on the stack). Cost: none; these are the interface's types.
#pragma once

#include <cstddef>

namespace agglo {

inline constexpr std::size_t bond_chunk_size = 256;
// The most columns of its own per-bond state a bond law may declare (static constexpr std::size_t state_columns).
inline constexpr std::size_t max_law_state_columns = 8;

struct bond_chunk {
    // On gathering: [0..2] d = x_i - x_j, [3..5] w_i + w_j, [6..8] w_i - w_j; after evaluation: [0..2] the force on i,
    // [3..5] its torque about either centre (the same for i and j), [6..8] the bond's moment on i (j gets minus it).
    // [9] and [10] are the law's scratch.
    alignas(64) double v[11][bond_chunk_size];
};

// The stored state of bonds [begin, begin + m) of a bond_state: each pointer is at bond `begin` of its array.
struct bond_chunk_state {
    const double* radius;             // R_b, m
    const double* length0;            // L0, m
    const double* area_over_length0;  // pi R_b^2 / L0, m
    double* previous[3];              // x_i - x_j at the last evaluation, m
    double* inverse_previous_length;  // 1 / |previous|, 1/m
    double* shear[3];                 // stored shear force on i, N
    double* bend[3];                  // stored bending moment on i, N m
    double* twist;                    // stored twisting moment, N m, about the axis from j to i
    double* break_code;               // the law's decision: 0 intact, else the bond_break_criterion bits set
    // The law's own state: column c of the state_columns it declares (zero when a bond is made, kept with the bond
    // through breaks and checkpoints); null beyond them.
    double* law_state[max_law_state_columns];
};

}  // namespace agglo

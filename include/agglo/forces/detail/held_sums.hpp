// The force and torque sums of one particle held in registers while consecutive loads act on it first: the bond
// driver's scatter and the contact batches' additions, whose loads come sorted by their first particle. Added in
// memory, each load's sum would wait for the last one's store (2.7 % of a whole run for the bonds). The sums are
// those of adding in memory, in the same order, as long as no load's second particle is the held one (no bond or
// pair joins a particle to itself). Cost: a load and a store of two vectors per change of the first particle.
#pragma once

#include <cstddef>

#include "agglo/core/vec.hpp"

namespace agglo::detail {

template <class Forces, class Torques>
class held_sums {
public:
    [[gnu::always_inline]] held_sums(Forces f, Torques t, std::size_t first)
        : f_(f), t_(t), held_(first), force_(f[first]), torque_(t[first]) {}

    // Holds particle i's sums, storing the last one's back if i is another.
    [[gnu::always_inline]] void hold(std::size_t i) {
        if (i == held_) return;
        store();
        held_ = i;
        force_ = f_[i];
        torque_ = t_[i];
    }
    [[gnu::always_inline]] vec3& force() noexcept { return force_; }
    [[gnu::always_inline]] vec3& torque() noexcept { return torque_; }
    // Stores the held sums back; call once the last load is added.
    [[gnu::always_inline]] void store() {
        f_[held_] = force_;
        t_[held_] = torque_;
    }

private:
    Forces f_;
    Torques t_;
    std::size_t held_;
    vec3 force_, torque_;
};

}  // namespace agglo::detail

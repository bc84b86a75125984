// Ready-made contact laws (one file for all presets, rather than one header per combination):
//
//   musen_hertz_mindlin     Hertz + restitution damping + Mindlin + constant rolling torque: what MUSEN ran for the
//                           paper (section 2.2; physics.md section 3). Needs a RotationalState.
//   hertz_mindlin           the same without rolling resistance (LIGGGHTS/LAMMPS "hertz + mindlin + tsuji")
//   hertz_mindlin_rolling_c Hertz + damping + Mindlin + the elastic-plastic spring-dashpot rolling (Ai et al. 2011,
//                           model C), for quasi-static loading
//   hertz_damped            Hertz + restitution damping, frictionless
//   hertz_elastic           Hertz alone: conservative, for verification
// Parameters of a preset's sub-laws are members: e.g. law.damping.prevent_attraction = true.
#pragma once

#include "agglo/contact/contact_law.hpp"
#include "agglo/contact/damping/restitution.hpp"
#include "agglo/contact/none.hpp"
#include "agglo/contact/normal/hertz.hpp"
#include "agglo/contact/rolling/constant_torque.hpp"
#include "agglo/contact/rolling/spring_dashpot.hpp"
#include "agglo/contact/tangential/mindlin.hpp"

namespace agglo {

using musen_hertz_mindlin = contact_law<hertz_normal, restitution_damping, mindlin_tangential, constant_torque_rolling>;
using hertz_mindlin = contact_law<hertz_normal, restitution_damping, mindlin_tangential>;
using hertz_mindlin_rolling_c =
    contact_law<hertz_normal, restitution_damping, mindlin_tangential, spring_dashpot_rolling>;
using hertz_damped = contact_law<hertz_normal, restitution_damping>;
using hertz_elastic = contact_law<hertz_normal>;

}  // namespace agglo

// Umbrella header: everything agglo offers. Include single headers instead to keep compile times down.
#pragma once

#include "agglo/version.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particle_traits.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/random.hpp"
#include "agglo/core/vec.hpp"

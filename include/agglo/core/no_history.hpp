// The per-contact history of a law that keeps none. The pair lists and wall contact lists (spatial/, walls/) store
// a law's history only when it is not this type, so they name it without knowing any law. Cost: nothing.
#pragma once

namespace agglo {

struct no_history {};

}  // namespace agglo

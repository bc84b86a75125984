// Whether the contact law acts between two particles joined by an intact bond: a choice of the bonded-particle
// model that the pair lists, the bond driver's loop and the energy account must agree on. Cost: none.
#pragma once

namespace agglo {

// `parallel` (default): wherever their surfaces touch, the contact law acts in parallel with the bond, as in Potyondy
// & Cundall's bonded-particle model and in MUSEN, whose model manager computes contacts between bonded particles
// unless told not to (docs/design.md, "Contact across intact bonds"). `excluded`: no contact while the bond holds;
// contact resumes when it breaks. Under compression bonded spheres then pass into each other, and a bond that breaks
// there switches on a Hertz contact at that overlap, whose elastic energy appears from nothing (booked as contact
// activation energy, so that the energy balance still closes): in the paper's default agglomerate this sets off a
// chain reaction that breaks every bond within a few per cent of deformation.
enum class bonded_contact_model { parallel, excluded };
// The model's name in options and output files.
[[nodiscard]] constexpr const char* name_of(bonded_contact_model m) noexcept {
    return m == bonded_contact_model::excluded ? "excluded" : "parallel";
}

}  // namespace agglo

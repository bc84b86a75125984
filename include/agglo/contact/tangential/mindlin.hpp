// Mindlin's no-slip tangential stiffness with a Coulomb limit (Mindlin 1949; Tsuji, Tanaka & Ishida 1992; the
// tangential sub-law of MUSEN and of LAMMPS's "tangential mindlin"; physics.md section 3):
//     S_t = 8 G* a,   spring displacement xi stored per contact,   F_t = -S_t xi - eta_t v_t,   |F_t| <= mu |F_n|,
// F_n the elastic (Hertz) normal force by default, as MUSEN takes it; coulomb_limit = total takes the total force with
// the dashpot's, as LAMMPS does. Why elastic: the restitution dashpot's coefficient depends on the overlap alone, so
// its impulse over a whole contact, the integral of c(delta) d delta, is zero, and friction on the elastic force gives
// a sliding impact the tangential impulse mu J_n of rigid-body theory (Chung & Ooi tests 6 and 8). On the total
// force friction also acts on the tensile end of an unclamped dashpot: 6.7 % more at e = 0.5.
// Each step xi is first turned into the current contact plane (its normal component removed and its length kept),
// then advanced by v_t dt. When the trial force exceeds the Coulomb limit the contact slides: the force is scaled
// onto the limit and xi is reset to the displacement whose spring force alone is that limit force, xi = -F_t / S_t.
// (Resetting it so that spring and dashpot together give the limit, as LAMMPS does, leaves the spring pointing along
// the slip whenever the dashpot alone exceeds the limit; as the contact grows the spring then outgrows the dashpot
// and friction pushes the slip on for many steps: agglo-verify's Chung & Ooi tests 6 and 8 showed friction impulses
// 4-10 % below mu J_n that way.)
//
// Energy: the spring stores U = S_t |xi|^2 / 2. Each step books as dissipated what the tangential force took from
// the relative motion, -F_t . v_t dt, less what U gained since the previous step (U is kept in the history), so
// the account closes: stored + dissipated = work done on the contact. A sliding step books it as slip (steady
// sliding: mu |F_n| |v_t| dt), a sticking one as damping (eta_t |v_t|^2 dt plus two effects of the model that no
// separate term describes: U is not a potential, since S_t follows the overlap, and the slip reset leaves the
// spring loaded to the full limit; in a damped oblique impact they make the sticking share differ from the dashpot's
// own eta_t |v_t|^2 dt by tens of per cent, while the total still closes against the kinetic energy lost).
// Cost: one division per contact and step, and a square root and a division more when sliding (the spring's turn
// takes a square root only when the contact plane turned by more than about half a degree in one step).
#pragma once

#include <cmath>

#include "agglo/contact/kinematics.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

struct mindlin_tangential {
    static constexpr bool needs_rotation = false;  // friction acts on translation too; torques follow with rotation
    struct history_type {
        vec3 displacement = vec3::Zero();  // tangential spring xi, m
        double energy = 0.0;               // S_t |xi|^2 / 2 at the end of the previous step, J
    };
    static constexpr double range_extension = 0.0;  // m

    coulomb_limit limit = coulomb_limit::elastic;

    // S_t = 8 G* a, N/m.
    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE double stiffness(const contact_kinematics&, const pair_properties& p,
                                   const normal_response& n) const noexcept {
        return 8.0 * p.effective_shear_modulus * n.contact_radius;
    }

    [[nodiscard]] AGGLO_DETAIL_FORCE_INLINE tangential_response evaluate(const contact_kinematics& k, const pair_properties&,
                                               const tangential_input& in, history_type& h,
                                               double dt) const noexcept {
        vec3& xi = h.displacement;
        const double length2 = xi.squaredNorm();
        if (length2 > 0.0) {
            const double along = xi.dot(k.normal);
            xi -= along * k.normal;
            // The length is restored by sqrt(|xi|^2 / |xi_t|^2) = (1 - e)^(-1/2), e = (xi . n)^2 / |xi|^2. The contact
            // plane turns little per step, so e is tiny and four terms of the series give it to below half an ulp
            // (the first omitted one is 35 e^4 / 128 < 3e-17): a division instead of a division and a square root.
            const double along2 = along * along;
            if (along2 < 1e-4 * length2) {
                const double e = along2 / length2;
                xi *= 1.0 + e * (0.5 + e * (0.375 + e * 0.3125));
            } else {
                const double projected2 = xi.squaredNorm();
                if (projected2 > 0.0) xi *= std::sqrt(length2 / projected2);
            }
        }
        xi += dt * k.tangential_velocity;
        const vec3 dashpot = -in.damping_coefficient * k.tangential_velocity;
        vec3 force = -in.stiffness * xi + dashpot;

        tangential_response r;
        const double force2 = force.squaredNorm();
        const bool sliding = force2 > in.critical_force * in.critical_force;
        if (sliding) {
            // mu |F_n| / |F| and 1 / S_t from one division.
            const double magnitude = std::sqrt(force2);
            const double inverse = 1.0 / (magnitude * in.stiffness);
            force *= in.critical_force * in.stiffness * inverse;
            xi = -(magnitude * inverse) * force;
        }
        r.energy = 0.5 * in.stiffness * xi.squaredNorm();
        const double loss = -force.dot(k.tangential_velocity) * dt - (r.energy - h.energy);
        (sliding ? r.slip_loss : r.damping_loss) = loss;
        r.energy_change = r.energy - h.energy;
        r.sliding = sliding;
        h.energy = r.energy;
        r.force = force;
        return r;
    }
};

}  // namespace agglo

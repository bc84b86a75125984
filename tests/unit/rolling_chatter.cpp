// MUSEN's constant rolling torque (contact/rolling/constant_torque.hpp) under leapfrog, on a sphere whose spin is
// driven at a steady rate w_s through a stiff torsional spring (as its neighbours drive a particle of a compressed
// agglomerate). The continuum law resists with the full M = mu_r F_n r. Integrated explicitly, one step's torque
// impulse M dt changes the spin by M dt / I, far more than w_s in a slow compression, so the spin flips sign from
// step to step and the torque's mean is only what stops the drift: I w_s / dt. The law is then a viscous one with
// a coefficient I / dt, which depends on the step and makes the resistance grow with the loading rate:
//     mean torque = min(M, I w_s / dt).
// In the paper's compression (0.02 m/s, dt = 0.1 T_R) that is below 1 % of M for a typical particle; at 1 m/s it
// is 50 times more (docs/accuracy.md, "The rolling torque's chatter").
#include <catch2/catch.hpp>

#include <agglo/contact/kinematics.hpp>
#include <agglo/contact/materials.hpp>
#include <agglo/contact/rolling/constant_torque.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace {

// Mean torque of the spring (the resistance the law puts up), N m, over the second half of `steps` steps.
double mean_resistance(double spin_rate, double dt, double moment, double inertia, int steps) {
    const agglo::constant_torque_rolling law;
    agglo::pair_properties p;
    p.rolling_friction = 0.05;
    agglo::normal_response n;
    const double radius = 2.5e-4;
    n.force = moment / (p.rolling_friction * radius);
    // Stiff enough that the lag behind the anchor stays small: full M at a lag of 1e-3 rad.
    const double spring = moment / 1e-3;
    agglo::no_history h;
    double angle = 0.0, spin = 0.0, time = 0.0, sum = 0.0;
    int counted = 0;
    for (int s = 0; s < steps; ++s) {
        agglo::contact_kinematics k;
        k.spin_i = agglo::vec3(0, 0, spin);  // the half-step spin, as the contact drivers pass it
        k.radius_i = radius;
        const double drive = -spring * (angle - spin_rate * time);
        const double rolling = law.evaluate(k, p, n, h, dt).torque_i.z();
        spin += (drive + rolling) * dt / inertia;
        angle += spin * dt;
        time += dt;
        if (s >= steps / 2) {
            sum += drive;
            ++counted;
        }
    }
    return sum / counted;
}

}  // namespace

TEST_CASE("the constant rolling torque chatters into a viscous one: mean torque min(M, I w / dt)", "[rolling]") {
    // A small glass sphere (r = 0.25 mm) at the paper's step and at a quarter of it, with a contact force of 10 N.
    const double radius = 2.5e-4;
    const double mass = 2500.0 * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    const double inertia = 0.4 * mass * radius * radius;
    const double moment = 0.05 * 10.0 * radius;
    for (const double dt : {2.74e-8, 0.25 * 2.74e-8}) {
        const double viscous = inertia / dt;  // N m s/rad
        for (const double share : {0.02, 0.05, 0.1, 0.25, 0.5, 0.8}) {
            const double measured = mean_resistance(share * moment / viscous, dt, moment, inertia, 200000);
            INFO("dt " << dt << " s, I w / (dt M) = " << share << ": mean torque / M = " << measured / moment);
            // The spin's signs repeat in a limit cycle of a few to some twenty steps, so the mean torque is M times a
            // ratio of small integers near I w / (dt M): a scan of shares 0.005 to 0.8 (and of a ten times softer
            // spring) put it within 0.06 M of the formula. 0.07 M holds that; the continuum law would give M.
            CHECK(std::abs(measured / moment - share) < 0.07);
        }
        // A spin fast enough for one step's impulse never to reverse it gets the full torque of the continuum law.
        CHECK(mean_resistance(3.0 * moment / viscous, dt, moment, inertia, 200000) == Approx(moment).epsilon(1e-3));
    }
}

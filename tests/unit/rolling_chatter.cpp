// MUSEN's constant rolling torque (contact/rolling/constant_torque.hpp) under leapfrog, on a sphere whose spin is
// driven at a steady rate w_s through a stiff torsional spring (as its neighbours drive a particle of a compressed
// agglomerate). The continuum law resists with the full M = mu_r F_n r. Integrated explicitly, one step's torque
// impulse M dt changes the spin by M dt / I, far more than w_s in a slow compression, so the spin flips sign from
// step to step and the torque's mean is only what stops the drift: I w_s / dt. The law is then a viscous one with
// a coefficient I / dt, which depends on the step and makes the resistance grow with the loading rate:
//     mean torque = min(M, I w_s / dt).
// In the paper's compression (0.02 m/s, dt = 0.1 T_R) that is below 1 % of M for a typical particle; at 1 m/s it
// is 50 times more (docs/accuracy.md, "The rolling torque's chatter"). The second case checks the remedy
// (forces/rolling_chatter_mean.hpp): capped at that mean for the paper's step scaled with the wall speed, the fast
// run's torque equals the slow run's, smoothly.
#include <catch2/catch.hpp>

#include <agglo/contact/kinematics.hpp>
#include <agglo/contact/rolling/constant_torque.hpp>
#include <agglo/core/materials.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/forces/midpoint_work.hpp>
#include <agglo/forces/rolling_chatter_mean.hpp>
#include <agglo/integrate/leapfrog.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace {

// The sphere of every drive here: glass (2500 kg/m^3), r = 0.25 mm, and the law's rolling moment M at a contact
// force of 10 N with mu_r = 0.05.
constexpr double sphere_radius = 2.5e-4;
constexpr double sphere_mass = 2500.0 * 4.0 / 3.0 * std::numbers::pi * sphere_radius * sphere_radius * sphere_radius;
constexpr double sphere_inertia = 0.4 * sphere_mass * sphere_radius * sphere_radius;
constexpr double sphere_moment = 0.05 * 10.0 * sphere_radius;

// Mean torque of the spring (the resistance the law puts up), N m, over the second half of `steps` steps.
double mean_resistance(double spin_rate, double dt, int steps) {
    const agglo::constant_torque_rolling law;
    agglo::pair_properties p;
    p.rolling_friction = 0.05;
    agglo::normal_response n;
    n.force = sphere_moment / (p.rolling_friction * sphere_radius);
    // Stiff enough that the lag behind the anchor stays small: full M at a lag of 1e-3 rad.
    const double spring = sphere_moment / 1e-3;
    agglo::no_history h;
    double angle = 0.0, spin = 0.0, time = 0.0, sum = 0.0;
    int counted = 0;
    for (int s = 0; s < steps; ++s) {
        agglo::contact_kinematics k;
        k.spin_i = agglo::vec3(0, 0, spin);  // the half-step spin, as the contact drivers pass it
        k.radius_i = sphere_radius;
        const double drive = -spring * (angle - spin_rate * time);
        const double rolling = law.evaluate(k, p, n, h, dt).torque_i.z();
        spin += (drive + rolling) * dt / sphere_inertia;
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
    for (const double dt : {2.74e-8, 0.25 * 2.74e-8}) {
        const double viscous = sphere_inertia / dt;  // N m s/rad
        for (const double share : {0.02, 0.05, 0.1, 0.25, 0.5, 0.8}) {
            const double measured = mean_resistance(share * sphere_moment / viscous, dt, 200000);
            INFO("dt " << dt << " s, I w / (dt M) = " << share << ": mean torque / M = " << measured / sphere_moment);
            // The spin's signs repeat in a limit cycle of a few to some twenty steps, so the mean torque is M times a
            // ratio of small integers near I w / (dt M): a scan of shares 0.005 to 0.8 (and of a ten times softer
            // spring) put it within 0.06 M of the formula. 0.07 M holds that; the continuum law would give M.
            CHECK(std::abs(measured / sphere_moment - share) < 0.07);
        }
        // A spin fast enough for one step's impulse never to reverse it gets the full torque of the continuum law.
        CHECK(mean_resistance(3.0 * sphere_moment / viscous, dt, 200000) == Approx(sphere_moment).epsilon(1e-3));
    }
}

namespace {

// The same drive as mean_resistance, with the law's torque capped at its chatter mean for a step tau
// (forces/rolling_chatter_mean.hpp) and integrated by leapfrog. Returns the mean resistance, N m, and whether the
// spin ever turned against the drive in the second half.
struct capped_run {
    double resistance = 0.0;
    bool reversed = false;
};

// The sphere of the drives, alone, and the law's rolling torque on it at its current spin from one contact whose
// elastic force gives the moment sphere_moment.
struct one_sphere {
    agglo::particle_state<true> state;
    agglo::constant_torque_rolling law;
    agglo::pair_properties p;
    agglo::normal_response n;
    agglo::no_history h;

    one_sphere() {
        agglo::sphere_packing one;
        one.push_back(agglo::vec3::Zero(), sphere_radius);
        state = agglo::particle_state<true>(one, 2500.0);
        p.rolling_friction = 0.05;
        n.force = sphere_moment / (p.rolling_friction * sphere_radius);
    }
    agglo::vec3 rolling_torque(const agglo::particle_state<true>& st, double dt) {
        agglo::contact_kinematics k;
        k.spin_i = st.angular_velocities()[0];
        k.radius_i = sphere_radius;
        return law.evaluate(k, p, n, h, dt).torque_i;
    }
};
capped_run capped_resistance(double spin_rate, double dt, double tau, int steps) {
    one_sphere sphere;
    agglo::particle_state<true>& state = sphere.state;
    const double spring = sphere_moment / 1e-3;
    agglo::leapfrog integrator(dt);
    agglo::dissipative_contact_terms terms;
    double angle = 0.0, drive = 0.0, sum = 0.0;
    int counted = 0;
    capped_run out;
    for (int s = 0; s < steps; ++s) {
        terms.reset(1);
        integrator.step(state, [&](agglo::particle_state<true>& st) {
            const agglo::vec3 rolling = sphere.rolling_torque(st, dt);
            drive = -spring * (angle - spin_rate * integrator.time());
            st.torques()[0] = agglo::vec3(0, 0, drive) + rolling;
            terms.mark(0);
            terms.rolling_torque[0] = rolling;
            agglo::cap_rolling_torque_at_chatter_mean(st, tau, terms);
        });
        angle += dt * state.angular_velocities()[0].z();
        if (s >= steps / 2) {
            sum += drive;
            ++counted;
            out.reversed = out.reversed || state.angular_velocities()[0].z() < 0.0;
        }
    }
    out.resistance = sum / counted;
    return out;
}

}  // namespace

TEST_CASE("capped at its chatter mean, the rolling torque of a fast run is the slow run's, without chatter",
          "[rolling]") {
    const double dt = 2.74e-8;  // the paper's step
    const double speed_up = 50.0;
    for (const double share : {0.05, 0.25, 0.5}) {
        const double slow_spin = share * sphere_moment * dt / sphere_inertia;
        const double slow = mean_resistance(slow_spin, dt, 200000);
        // 50 times the spin, three times the step, and the chatter mean of the paper's step scaled by 50.
        const capped_run fast = capped_resistance(speed_up * slow_spin, 3.0 * dt, speed_up * dt, 20000);
        INFO("I w / (dt M) = " << share << ": slow, chattering " << slow / sphere_moment << " M; fast, capped "
                               << fast.resistance / sphere_moment << " M");
        // Capped, the torque is smooth, I w / tau exactly at a steady spin: 1 % covers the spring's small lag.
        CHECK(fast.resistance == Approx(share * sphere_moment).epsilon(1e-2));
        // And it equals the chattering slow run's mean within that one's quantisation (0.07 M, above).
        CHECK(std::abs(fast.resistance - slow) < 0.07 * sphere_moment);
        CHECK_FALSE(fast.reversed);
    }
    // Past the cap the law's own torque, the continuum value M, acts unchanged. Nothing damps the spring's
    // oscillation about the spin then, so the mean is taken over many of its periods (about 440 steps each).
    const capped_run spinning =
        capped_resistance(3.0 * sphere_moment * speed_up * dt / sphere_inertia, 3.0 * dt, speed_up * dt, 400000);
    CHECK(spinning.resistance == Approx(sphere_moment).epsilon(1e-3));
}

// Why compression_params refuses a cap below the step: the capped torque I w / tau turns a spin by w dt / tau in one
// step, so with tau = dt / 3 it reverses the spin it holds and chatters as the law it replaces does; at tau = dt it
// stops it at most.
TEST_CASE("capped at a time below the step, the rolling torque reverses the spin, at the step it does not",
          "[rolling]") {
    const double dt = 3.0 * 2.74e-8;  // --fast's step
    const double spin = 0.25 * sphere_moment * dt / sphere_inertia;
    CHECK(capped_resistance(spin, dt, dt / 3.0, 20000).reversed);
    CHECK_FALSE(capped_resistance(spin, dt, dt, 20000).reversed);
}

TEST_CASE("the default rolling law, capped at the step, stops a free spin exactly, uncapped it chatters", "[rolling]") {
    // A sphere spun to w0 about z, held by one contact (F = 10 N, mu_r = 0.05), no other torque. By hand: each step
    // takes a = M dt / I off the spin while |w| >= a; the capped law (tau = dt) then takes exactly the rest, I |w| / dt,
    // so the spin is 0 after ceil(w0 / a) steps and stays 0 (no spin, no torque). Uncapped, the last step overshoots
    // to w - a < 0 and the spin then flips between that and w every step: the chatter.
    const double dt = 2.74e-8;  // the paper's step for this sphere
    const double a = sphere_moment * dt / sphere_inertia;
    const double w0 = 7.3 * a;
    const auto run = [&](bool capped, int steps, std::vector<double>& spins) {
        one_sphere sphere;
        agglo::particle_state<true>& state = sphere.state;
        state.angular_velocities()[0] = agglo::vec3(0, 0, w0);
        agglo::leapfrog integrator(dt);
        integrator.restore(0.0, 1);  // w0 is already the half-step spin: full kicks from the first step
        agglo::dissipative_contact_terms terms;
        for (int s = 0; s < steps; ++s) {
            terms.reset(1);
            integrator.step(state, [&](agglo::particle_state<true>& st) {
                const agglo::vec3 rolling = sphere.rolling_torque(st, dt);
                st.torques()[0] = rolling;
                terms.mark(0);
                terms.rolling_torque[0] = rolling;
                if (capped) agglo::cap_rolling_torque_at_chatter_mean(st, dt, terms);
            });
            spins.push_back(state.angular_velocities()[0].z());
        }
    };
    std::vector<double> capped, uncapped;
    run(true, 12, capped);
    run(false, 12, uncapped);
    // The first 7 steps are the same in both: the full torque, spin w0 - k a (rounding of 7 subtractions).
    for (int k = 1; k <= 7; ++k) {
        CHECK(capped[k - 1] == Approx(w0 - k * a).epsilon(1e-12));
        CHECK(uncapped[k - 1] == capped[k - 1]);
    }
    // Step 8: 0.3 a was left. The cap takes exactly that; the uncapped law overshoots to -0.7 a.
    for (int k = 8; k <= 12; ++k) CHECK(std::abs(capped[k - 1]) < 1e-9 * a);
    CHECK(uncapped[7] == Approx(-0.7 * a).epsilon(1e-9));
    CHECK(uncapped[8] == Approx(0.3 * a).epsilon(1e-9));
    CHECK(uncapped[9] == Approx(-0.7 * a).epsilon(1e-9));
}

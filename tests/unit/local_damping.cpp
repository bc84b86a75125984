// Cundall's local damping (forces/local_damping.hpp) on a sphere held by a linear spring, against the analytic
// motion: the force is (1 + alpha) k x while the sphere moves away from the rest point and (1 - alpha) k x while it
// returns, so each excursion's amplitude is sqrt((1 - alpha) / (1 + alpha)) times the one before, whatever the
// stiffness, and the energy the damping booked (mid-step work) is what the oscillator lost.
#include <catch2/catch.hpp>

#include <agglo/core/particles.hpp>
#include <agglo/forces/local_damping.hpp>
#include <agglo/forces/midpoint_work.hpp>
#include <agglo/integrate/leapfrog.hpp>

#include <cmath>
#include <numbers>
#include <vector>

namespace {

struct oscillation {
    std::vector<double> amplitudes;       // |x| at successive turning points, m
    std::vector<double> spin_amplitudes;  // |theta| at successive turning points, rad
    double energy_start = 0.0, energy_end = 0.0, damping_loss = 0.0;  // J
};

// A sphere of 1 mm radius on a spring of stiffness k (N/m) along x, started 1 mm from its rest point, and on a
// torsional spring about z with the same period, started 0.01 rad from rest; steps_per_period steps per period.
oscillation oscillate(double alpha, double k, double steps_per_period, int periods) {
    agglo::sphere_packing one;
    one.push_back(agglo::vec3(1e-3, 0, 0), 1e-3);
    agglo::particle_state<true> state(one, 2500.0);
    const double mass = 1.0 / state.inverse_masses()[0];
    const double kappa = k / (mass * state.inverse_inertias()[0]);
    const double period = 2.0 * std::numbers::pi * std::sqrt(mass / k);
    const double dt = period / steps_per_period;
    agglo::leapfrog integrator(dt);
    agglo::dissipative_contact_terms terms;
    double theta = 0.01;
    oscillation out;
    const auto energy = [&] {
        const double x = state.positions()[0].x(), v = state.velocities()[0].x(), w = state.angular_velocities()[0].z();
        return 0.5 * k * x * x + 0.5 * mass * v * v + 0.5 * kappa * theta * theta +
               0.5 * w * w / state.inverse_inertias()[0];
    };
    out.energy_start = energy();
    double previous_speed = 0.0, previous_spin = 0.0;
    const int steps = static_cast<int>(periods * steps_per_period);
    for (int n = 0; n < steps; ++n) {
        terms.reset(1);
        const double kick = integrator.kick();
        integrator.step(state, [&](agglo::particle_state<true>& s) {
            s.forces()[0] = agglo::vec3(-k * s.positions()[0].x(), 0, 0);
            s.torques()[0] = agglo::vec3(0, 0, -kappa * theta);
            agglo::apply_local_damping(s, alpha, kick, terms);
        });
        theta += dt * state.angular_velocities()[0].z();
        out.damping_loss += agglo::contact_losses_midpoint(state, terms, dt, kick).damping;
        const double speed = state.velocities()[0].x(), spin = state.angular_velocities()[0].z();
        if (n > 0 && speed * previous_speed < 0.0) out.amplitudes.push_back(std::abs(state.positions()[0].x()));
        if (n > 0 && spin * previous_spin < 0.0) out.spin_amplitudes.push_back(std::abs(theta));
        previous_speed = speed;
        previous_spin = spin;
    }
    out.energy_end = energy();
    return out;
}

}  // namespace

TEST_CASE("local damping shrinks each excursion by sqrt((1 - alpha) / (1 + alpha))", "[local_damping]") {
    for (const double alpha : {0.05, 0.2, 0.7}) {
        for (const double k : {1e3, 1e6}) {
            const oscillation o = oscillate(alpha, k, 400.0, 3);
            REQUIRE(o.amplitudes.size() >= 4);
            REQUIRE(o.spin_amplitudes.size() == o.amplitudes.size());
            const double expected = std::sqrt((1.0 - alpha) / (1.0 + alpha));
            for (std::size_t n = 1; n < o.amplitudes.size(); ++n) {
                // Turning points are sampled once per step: the amplitude is off by up to (2 pi / 400)^2 / 2 = 1.2e-4
                // of itself, and the sign switch of the damping lands within one step of the true turn (another
                // O(1 / 400)); 1e-2 holds both with room, and is 10 times below the smallest change tested (alpha
                // 0.05: 0.951 per excursion).
                INFO("alpha " << alpha << ", k " << k << ", excursion " << n);
                CHECK(o.amplitudes[n] / o.amplitudes[n - 1] == Approx(expected).epsilon(1e-2));
                CHECK(o.spin_amplitudes[n] / o.spin_amplitudes[n - 1] == Approx(expected).epsilon(1e-2));
            }
        }
    }
}

TEST_CASE("local damping books the energy it removes", "[local_damping]") {
    for (const double alpha : {0.1, 0.5}) {
        const oscillation coarse = oscillate(alpha, 1e4, 50.0, 4);
        const oscillation fine = oscillate(alpha, 1e4, 200.0, 4);
        const auto residual = [](const oscillation& o) {
            return std::abs(o.energy_end + o.damping_loss - o.energy_start) / o.energy_start;
        };
        INFO("alpha " << alpha << ": residual " << residual(coarse) << " at 50 steps per period, " << residual(fine)
                      << " at 200");
        CHECK(coarse.damping_loss > 0.5 * coarse.energy_start);
        // The balance is leapfrog's: its energy error is O(dt^2) on a smooth force and O(dt) at the kinks where the
        // damping switches sign (four per period). Measured 1.4e-3 (alpha 0.1) and 2.0e-3 (0.5) at 50 steps per
        // period; 5e-3 bounds them, and four times finer steps must at least halve the residual (they cut it by 2.6
        // and 16 times).
        CHECK(residual(coarse) < 5e-3);
        CHECK(residual(fine) < 0.5 * residual(coarse));
    }
}

TEST_CASE("local damping of zero changes nothing, and an alpha below 0 or from 1 on is refused", "[local_damping]") {
    const oscillation free = oscillate(0.0, 1e4, 100.0, 2);
    for (std::size_t n = 1; n < free.amplitudes.size(); ++n) {
        CHECK(free.amplitudes[n] / free.amplitudes[n - 1] == Approx(1.0).epsilon(1e-3));
        CHECK(free.spin_amplitudes[n] / free.spin_amplitudes[n - 1] == Approx(1.0).epsilon(1e-3));
    }
    CHECK(free.damping_loss == 0.0);
    CHECK_THROWS_AS(agglo::validate_local_damping(1.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::validate_local_damping(-0.1), agglo::invalid_parameter);
    CHECK_NOTHROW(agglo::validate_local_damping(0.0));
}

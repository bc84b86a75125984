#include <catch2/catch.hpp>

#include <agglo/experiments/uniaxial_compression.hpp>
#include <agglo/fragments/breakage_measures.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>

#include "small_agglomerate.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace {

using agglo_test::fast_params;
using agglo_test::small_agglomerate;

template <class Law>
agglo::uniaxial_compression<Law> compressed(const agglo::compression_params& c = fast_params()) {
    agglo::uniaxial_compression<Law> run(small_agglomerate().spheres, small_agglomerate().bonds, c);
    run.run();
    return run;
}

struct pair_bond {
    std::size_t i, j;
};

}  // namespace

TEST_CASE("compression: the energy balance closes for every contact law") {
    // What the walls put in must reappear as kinetic, elastic (contacts, bonds), dissipated and released energy.
    // Contact losses are the work of the dissipative forces at mid-step velocities (forces/midpoint_work.hpp), so
    // what remains is leapfrog's O(dt^2) error and the bond that acts on the step it breaks: measured 2.8e-4 to
    // 4.1e-4 of the work here. Hence 2e-3, which still fails when any one term is left out: the smallest, damping,
    // is above 1e-2 of the work in this scene (checked).
    const auto params = fast_params();
    const auto mindlin = compressed<agglo::hertz_mindlin>(params);
    const auto musen = compressed<agglo::musen_hertz_mindlin>(params);
    const auto rolling_c = compressed<agglo::hertz_mindlin_rolling_c>(params);
    CHECK(mindlin.contact_energy().damping > 1e-2 * mindlin.wall_work());
    CHECK(mindlin.energy_balance_error() < 2e-3);
    CHECK(musen.energy_balance_error() < 2e-3);
    CHECK(rolling_c.energy_balance_error() < 2e-3);
    CHECK(musen.contact_energy().rolling > 0.0);
    CHECK(musen.contact_activation_energy() == 0.0);
}

TEST_CASE("compression: local damping is booked as damping loss, and the balance still closes") {
    // Cundall's damping takes its share through the same mid-step work as the dashpots (forces/local_damping.hpp):
    // with alpha = 0.3 the damping loss must grow by more than the tolerance below, and the residual stay at
    // leapfrog's level (the 2e-3 of the undamped runs above).
    auto params = fast_params();
    const auto undamped = compressed<agglo::musen_hertz_mindlin>(params);
    params.local_damping = 0.3;
    const auto damped = compressed<agglo::musen_hertz_mindlin>(params);
    INFO("damping loss / wall work: " << undamped.contact_energy().damping / undamped.wall_work() << " undamped, "
                                      << damped.contact_energy().damping / damped.wall_work() << " with alpha 0.3");
    CHECK(damped.contact_energy().damping / damped.wall_work() >
          undamped.contact_energy().damping / undamped.wall_work() + 1e-2);
    CHECK(damped.energy_balance_error() < 2e-3);
    params.local_damping = 1.0;
    CHECK_THROWS_AS(agglo::uniaxial_compression<agglo::musen_hertz_mindlin>(small_agglomerate().spheres,
                                                                             small_agglomerate().bonds, params),
                    agglo::invalid_parameter);
}

TEST_CASE("compression: the rolling torque capped at the step by default, or at a longer time, closes the balance") {
    // The cap takes torque off the rolling sums the midpoint losses are taken from (forces/rolling_chatter_mean.hpp),
    // so the booked rolling loss stays the work the torque did: the balance closes as in the undamped runs (2e-3),
    // for the default (tau = the step), the chattering law and a cap for the paper's step at a 50 times faster wall,
    // which lowers the rolling loss.
    auto params = fast_params();
    const auto by_default = compressed<agglo::musen_hertz_mindlin>(params);
    params.rolling_chatter_step = params.dt_fraction;
    const auto at_step = compressed<agglo::musen_hertz_mindlin>(params);
    params.rolling_chatter_step = 50.0 * params.dt_fraction;
    const auto longer = compressed<agglo::musen_hertz_mindlin>(params);
    params.rolling_chatter_step = 0.0;
    params.rolling_chatter = true;
    const auto chattering = compressed<agglo::musen_hertz_mindlin>(params);
    // The default is the cap at the run's own step, bit for bit.
    REQUIRE(by_default.samples().size() == at_step.samples().size());
    bool identical = true;
    for (std::size_t k = 0; k < by_default.samples().size(); ++k)
        identical = identical && by_default.samples()[k].force == at_step.samples()[k].force;
    CHECK(identical);
    bool differs = by_default.samples().size() != chattering.samples().size();
    for (std::size_t k = 0; !differs && k < by_default.samples().size(); ++k)
        differs = by_default.samples()[k].force != chattering.samples()[k].force;
    CHECK(differs);
    INFO("rolling loss / wall work: " << chattering.contact_energy().rolling / chattering.wall_work()
                                      << " chattering, " << by_default.contact_energy().rolling / by_default.wall_work()
                                      << " capped at the step, " << longer.contact_energy().rolling / longer.wall_work()
                                      << " capped at 50 steps");
    CHECK(longer.contact_energy().rolling < by_default.contact_energy().rolling);
    for (const auto* run : {&by_default, &longer, &chattering}) CHECK(run->energy_balance_error() < 2e-3);
}

TEST_CASE("compression: the cap and the chatter belong to the constant rolling torque, they exclude each other") {
    auto params = fast_params();
    const auto& agg = small_agglomerate();
    params.rolling_chatter_step = 50.0 * params.dt_fraction;
    CHECK_THROWS_AS(agglo::uniaxial_compression<agglo::hertz_mindlin>(agg.spheres, agg.bonds, params),
                    agglo::invalid_parameter);
    params.rolling_chatter = true;  // and a cap: contradictory
    CHECK_THROWS_AS(agglo::uniaxial_compression<agglo::musen_hertz_mindlin>(agg.spheres, agg.bonds, params),
                    agglo::invalid_parameter);
    params.rolling_chatter_step = 0.0;
    CHECK_NOTHROW(agglo::uniaxial_compression<agglo::musen_hertz_mindlin>(agg.spheres, agg.bonds, params));
    CHECK_THROWS_AS(agglo::uniaxial_compression<agglo::hertz_mindlin>(agg.spheres, agg.bonds, params),
                    agglo::invalid_parameter);
    params.rolling_chatter = false;  // the default: no cap to refuse for a law without the constant torque
    CHECK_NOTHROW(agglo::uniaxial_compression<agglo::hertz_mindlin>(agg.spheres, agg.bonds, params));
}

TEST_CASE("compression: with contacts excluded across bonds, the energy of contacts switched on by breaks is booked") {
    // The design notes' model: bonded spheres pass into each other, and a bond breaking there starts a Hertz contact
    // at that overlap. The run books that energy; with it the balance closes as above (measured 2.6e-4 at 0.1 m/s).
    auto params = fast_params();
    params.wall_speed = 0.1;
    params.bonded_contacts = agglo::bonded_contact_model::excluded;
    const auto run = compressed<agglo::musen_hertz_mindlin>(params);
    CHECK(run.contact_activation_energy() > 0.0);
    CHECK(run.energy_balance_error() < 2e-3);
}

TEST_CASE("compression: wall work equals the integral of the recorded force over the displacement") {
    // Samples every 1e-6 s (about 37 steps): the trapezoid rule's error on this curve is below 1e-3 of the work.
    const auto run = compressed<agglo::musen_hertz_mindlin>();
    std::vector<double> x, f;
    for (const auto& s : run.samples()) {
        x.push_back(s.displacement);
        f.push_back(s.force);
    }
    CHECK(agglo::integrate_work(x, f) == Approx(run.wall_work()).epsilon(1e-3));
}

TEST_CASE("compression: the primary breakage is the first moment the criterion holds") {
    const auto run = compressed<agglo::musen_hertz_mindlin>();
    const auto& b = run.breakage();
    REQUIRE(b.detected);
    CHECK(b.fragments.broken);
    CHECK(b.fragments.n_fragments >= 2);
    CHECK(b.fragments.largest_fragment_volume_fraction < 0.9);
    // Rebuild the fragments from the initial bonds and the break log, independently of the run's own state.
    const auto& agg = small_agglomerate();
    auto state_at = [&](bool include_break_time) {
        std::vector<char> gone(agg.bonds.size(), 0);
        for (const auto& br : run.breaks())
            if (br.time < b.time || (include_break_time && br.time == b.time)) gone[br.bond] = 1;
        std::vector<pair_bond> intact;
        for (std::size_t k = 0; k < agg.bonds.size(); ++k)
            if (!gone[k]) intact.push_back({agg.bonds[k].i, agg.bonds[k].j});
        return agglo::evaluate_breakage(agglo::find_fragments(agg.spheres, intact), agg.spheres.total_volume());
    };
    CHECK(state_at(true).broken);
    CHECK_FALSE(state_at(false).broken);
    CHECK(state_at(true).largest_fragment_volume_fraction == Approx(b.fragments.largest_fragment_volume_fraction));
    // The maximum force is tracked every step, so it is at least every sampled force up to the breakage.
    double sampled_max = 0.0;
    for (const auto& s : run.samples())
        if (s.time <= b.time) sampled_max = std::max(sampled_max, s.force);
    CHECK(b.max_force_before >= sampled_max);
    CHECK(b.max_force_before < 1.2 * sampled_max);
    CHECK(run.breakage_energy_per_mass() == Approx(b.wall_work / run.mass()));
    CHECK(run.deformation_at_break() == Approx(b.displacement / run.initial_height()));
    const auto broken_by_then = std::count_if(run.breaks().begin(), run.breaks().end(),
                                              [&](const auto& br) { return br.time <= b.time; });
    CHECK(b.damage.damage_ratio ==
          Approx(static_cast<double>(broken_by_then) / static_cast<double>(agg.bonds.size())));
}

TEST_CASE("compression: stop after the breakage plus the margin, and the same seed gives the same curve") {
    const auto a = compressed<agglo::musen_hertz_mindlin>();
    const auto b = compressed<agglo::musen_hertz_mindlin>();
    const double margin = fast_params().stop_margin * a.initial_height();
    CHECK(a.displacement() >= a.breakage().displacement + margin);
    CHECK(a.displacement() < a.breakage().displacement + margin + 2 * a.params().wall_speed * a.dt());
    REQUIRE(a.samples().size() == b.samples().size());
    for (std::size_t k = 0; k < a.samples().size(); ++k) {
        REQUIRE(a.samples()[k].force == b.samples()[k].force);
        REQUIRE(a.samples()[k].broken_bonds == b.samples()[k].broken_bonds);
    }
    CHECK(a.breakage().time == b.breakage().time);
}

TEST_CASE("compression: the walls start touching the agglomerate, and bad parameters are named") {
    const auto& agg = small_agglomerate();
    agglo::uniaxial_compression<> run(agg.spheres, agg.bonds, fast_params());
    double lo = 1e9, hi = -1e9;
    for (std::size_t i = 0; i < agg.spheres.size(); ++i) {
        lo = std::min(lo, agg.spheres.centres[i].z() - agg.spheres.radii[i]);
        hi = std::max(hi, agg.spheres.centres[i].z() + agg.spheres.radii[i]);
    }
    CHECK(run.walls()[0].point().z() == lo);
    CHECK(run.walls()[1].point().z() == hi);
    CHECK(run.initial_height() == Approx(hi - lo));
    auto bad = [&](auto mutate) {
        agglo::compression_params c = fast_params();
        mutate(c);
        return agglo::uniaxial_compression<>(agg.spheres, agg.bonds, c);
    };
    CHECK_THROWS_AS(bad([](auto& c) { c.wall_speed = -1; }), agglo::invalid_parameter);
    CHECK_THROWS_AS(bad([](auto& c) { c.max_deformation = 1.5; }), agglo::invalid_parameter);
    CHECK_THROWS_AS(bad([](auto& c) { c.dt_fraction = 0; }), agglo::invalid_parameter);
    CHECK_THROWS_AS(bad([](auto& c) { c.particle_particle.restitution = 0; }), agglo::invalid_parameter);
    CHECK_THROWS_AS(bad([](auto& c) { c.binder.poisson_ratio = 0.7; }), agglo::invalid_parameter);
    CHECK_THROWS_AS(bad([](auto& c) { c.rolling_chatter_step = 0.5 * c.dt_fraction; }), agglo::invalid_parameter);
    CHECK_NOTHROW(bad([](auto& c) { c.rolling_chatter_step = c.dt_fraction; }));
    // A step so short that the run could never end is refused at once, with the step count it would need.
    CHECK_THROWS_WITH(bad([](auto& c) { c.dt_fraction = 1e-300; }),
                      Catch::Contains("dt_fraction: 1e-300 gives a step of") && Catch::Contains("steps to max_deformation"));
    CHECK_NOTHROW(bad([](auto& c) { c.dt_fraction = 1e-4; }));
    // Under the stiffness rule the step is held within the cap's time instead.
    const auto held = bad([](auto& c) {
        c.time_step = agglo::time_step_rule::stiffness;
        c.dt_fraction = 0.8;
        c.rolling_chatter_step = 0.05;
    });
    CHECK(held.dt() <= 0.05 * held.rayleigh_time() * (1.0 + 1e-12));
}

TEST_CASE("compression: a run resumed from a checkpoint continues exactly as the uninterrupted one") {
    const auto& agg = small_agglomerate();
    auto params = fast_params();
    params.time_step = GENERATE(agglo::time_step_rule::rayleigh, agglo::time_step_rule::stiffness);
    if (params.time_step == agglo::time_step_rule::stiffness) params.dt_fraction = 0.5;
    const auto whole = compressed<agglo::musen_hertz_mindlin>(params);
    REQUIRE(whole.breakage().detected);

    agglo::uniaxial_compression<> first(agg.spheres, agg.bonds, params);
    while (first.steps() < whole.breakage().step / 2) first.step();
    const std::string saved = first.checkpoint();
    agglo::uniaxial_compression<> resumed(agg.spheres, agg.bonds, params);
    resumed.restore(saved);
    resumed.run();

    REQUIRE(resumed.samples().size() == whole.samples().size());
    for (std::size_t k = 0; k < whole.samples().size(); ++k) {
        REQUIRE(resumed.samples()[k].force == whole.samples()[k].force);
        REQUIRE(resumed.samples()[k].kinetic_energy == whole.samples()[k].kinetic_energy);
    }
    REQUIRE(resumed.breaks().size() == whole.breaks().size());
    CHECK(resumed.breakage().time == whole.breakage().time);
    CHECK(resumed.breakage().max_force_before == whole.breakage().max_force_before);
    CHECK(resumed.energy_balance_error() == whole.energy_balance_error());

    // A checkpoint of another agglomerate, or a damaged one, is refused with a message.
    agglo::agglomerate_params other;
    other.agglomerate_radius = 1.2e-3;
    const auto small = agglo::generate_agglomerate(other, 9);
    agglo::uniaxial_compression<> stranger(small.spheres, small.bonds, params);
    CHECK_THROWS_AS(stranger.restore(saved), agglo::error);
    agglo::uniaxial_compression<> truncated(agg.spheres, agg.bonds, params);
    CHECK_THROWS_AS(truncated.restore(std::string_view(saved).substr(0, saved.size() / 2)), agglo::error);
}

TEST_CASE("compression: a time step past the stability limit stops the run with the cause and a smaller step") {
    // A binder 1000 times stiffer than the paper's puts the bonds' critical step near a third of the Rayleigh time
    // (2 sqrt(m / k), k = E_b A / L); dt = T_R then lets the bond modes grow geometrically. The guard must stop the
    // run before anything non-finite reaches the outputs, and say so.
    auto params = fast_params();
    params.binder.youngs_modulus *= 1000.0;
    params.dt_fraction = 1.0;
    agglo::uniaxial_compression<agglo::musen_hertz_mindlin> run(small_agglomerate().spheres, small_agglomerate().bonds,
                                                                 params);
    CHECK_THROWS_AS(run.run(), agglo::numerical_instability);
    try {
        agglo::uniaxial_compression<agglo::musen_hertz_mindlin> again(small_agglomerate().spheres,
                                                                       small_agglomerate().bonds, params);
        again.run();
    } catch (const agglo::numerical_instability& e) {
        CHECK_THAT(e.what(), Catch::Contains("numerical instability") && Catch::Contains("try 0.25"));
    }
    for (const auto& s : run.samples()) {
        CHECK(std::isfinite(s.force));
        CHECK(std::isfinite(s.kinetic_energy));
    }
}

TEST_CASE("compression: the stiffness-based step follows the load, and holds where the Rayleigh step blew up") {
    // With the binder 1000 times stiffer the Rayleigh rule at dt = T_R blows up (the test above); the stiffness rule
    // at 0.8 of its step takes the bonds into account and runs to its end, at a step below the Rayleigh time.
    auto params = fast_params();
    params.binder.youngs_modulus *= 1000.0;
    params.dt_fraction = 0.8;
    params.time_step = agglo::time_step_rule::stiffness;
    const auto stiff = compressed<agglo::musen_hertz_mindlin>(params);
    INFO("stiff binder: last step " << stiff.dt() << " s, Rayleigh time " << stiff.rayleigh_time() << " s");
    CHECK(stiff.finished());
    CHECK(stiff.dt() < 0.8 * stiff.rayleigh_time());
    for (const auto& sample : stiff.samples()) REQUIRE(std::isfinite(sample.force));

    // The paper's binder: soft bonds, and a step that starts from them alone and shrinks as the wall loads the
    // contacts and sets particles moving (the cap for contacts about to form). The energy balance closes to the
    // leapfrog error of the larger steps: measured 2.7e-3 at a mean step of 0.65 T_R, 6.5 times the fixed-step test's
    // at the top (2e-3 there, O(dt^2) would allow 40 times more); 5e-3 still fails without the damping term (above
    // 1e-2 of the work).
    // With the rolling torque capped at the kick (the default) this run breaks past the shared 30 %: run it to 45 %.
    auto soft_params = fast_params();
    soft_params.time_step = agglo::time_step_rule::stiffness;
    soft_params.dt_fraction = 0.8;
    soft_params.max_deformation = 0.45;
    agglo::uniaxial_compression<agglo::musen_hertz_mindlin> soft(small_agglomerate().spheres,
                                                                  small_agglomerate().bonds, soft_params);
    const double first = soft.dt();
    double smallest = first;
    while (!soft.finished()) {
        soft.step();
        smallest = std::min(smallest, soft.dt());
    }
    const double mean = soft.time() / static_cast<double>(soft.steps());
    INFO("paper binder: first step " << first << " s, smallest " << smallest << " s, mean " << mean
                                     << " s, Rayleigh time " << soft.rayleigh_time() << " s, energy balance "
                                     << soft.energy_balance_error());
    CHECK(soft.breakage().detected);
    CHECK(smallest < 0.9 * first);
    CHECK(mean > 0.1 * soft.rayleigh_time());
    CHECK(soft.energy_balance_error() < 5e-3);
}

TEST_CASE("compression: a run on 2 or 3 threads gives the bits of the run on one, breaks included") {
    // The default agglomerate (1246 spheres, 16 chunks of bonds) with its radii grown by 15 %, so that neighbours
    // (at least 0.16 of the smaller radius apart as packed) overlap and over a thousand pairs touch from the first
    // step (the contact pass's blocks hold 64), under a fast wall with weak bonds, so that bonds break within the
    // 3000 steps and the threaded chunks hold both intact and breaking bonds.
    agglo::stochastic_agglomerate agg = agglo::generate_agglomerate(agglo::agglomerate_params{}, 1);
    for (auto& r : agg.spheres.radii) r *= 1.15;
    REQUIRE(agg.bonds.size() > 8 * agglo::bond_chunk_size);
    auto params = fast_params();
    params.wall_speed = 2.0;
    params.binder.tensile_strength = params.binder.shear_strength = 2e5;
    const auto run_on = [&](unsigned threads) {
        params.threads = threads;
        agglo::uniaxial_compression<> run(agg.spheres, agg.bonds, params);
        for (int k = 0; k < 3000; ++k) run.step();
        return run;
    };
    std::size_t touching = 0;
    for (std::size_t i = 0; i < agg.spheres.size(); ++i)
        for (std::size_t j = i + 1; j < agg.spheres.size(); ++j)
            touching += (agg.spheres.centres[i] - agg.spheres.centres[j]).norm() <
                        agg.spheres.radii[i] + agg.spheres.radii[j];
    REQUIRE(touching > 10 * 64);
    const auto one = run_on(1);
    REQUIRE(one.broken_bonds() > 0);
    for (const unsigned threads : {2u, 3u}) {
        INFO(threads << " threads");
        const auto many = run_on(threads);
        // Stepped as slabs, split again as the debris of the broken bonds flew apart.
        REQUIRE(many.scene().split_into_slabs());
        CHECK(many.scene().splits() > 1);
        REQUIRE(many.broken_bonds() == one.broken_bonds());
        REQUIRE(std::equal(many.breaks().begin(), many.breaks().end(), one.breaks().begin(),
                           [](const agglo::bond_break& a, const agglo::bond_break& b) {
                               return a.bond == b.bond && a.i == b.i && a.j == b.j && a.time == b.time &&
                                      a.released_energy == b.released_energy;
                           }));
        for (std::size_t i = 0; i < one.state().size(); ++i) {
            REQUIRE(many.state().positions()[i] == one.state().positions()[i]);
            REQUIRE(many.state().angular_velocities()[i] == one.state().angular_velocities()[i]);
        }
        REQUIRE(many.upper_force() == one.upper_force());
        REQUIRE(many.energy_balance_residual() == one.energy_balance_residual());
    }
    params.threads = 0;
    CHECK_THROWS_AS(agglo::uniaxial_compression<>(agg.spheres, agg.bonds, params), agglo::invalid_parameter);
}

TEST_CASE("compression: on slabs, the stiffness step, local damping and a checkpoint taken to another count keep the "
          "bits of one thread") {
    // The default agglomerate under the stiffness rule (the step from the slabs' springs, every 10 steps) with
    // local damping, broken from step 1 on: a checkpoint written on 2 threads at step 1500 and read on 1 and on 3
    // continues as the run on one thread did without a stop.
    agglo::stochastic_agglomerate agg = agglo::generate_agglomerate(agglo::agglomerate_params{}, 1);
    for (auto& r : agg.spheres.radii) r *= 1.15;
    auto params = fast_params();
    params.wall_speed = 2.0;
    params.binder.tensile_strength = params.binder.shear_strength = 2e5;
    params.time_step = agglo::time_step_rule::stiffness;
    params.dt_fraction = 0.5;
    params.local_damping = 0.1;
    params.threads = 1;
    agglo::uniaxial_compression<> whole(agg.spheres, agg.bonds, params);
    for (int k = 0; k < 3000; ++k) whole.step();
    REQUIRE(whole.broken_bonds() > 0);
    params.threads = 2;
    agglo::uniaxial_compression<> first(agg.spheres, agg.bonds, params);
    REQUIRE(first.scene().split_into_slabs());
    for (int k = 0; k < 1500; ++k) first.step();
    const std::string saved = first.checkpoint();
    for (const unsigned threads : {1u, 3u}) {
        INFO("resumed on " << threads);
        params.threads = threads;
        agglo::uniaxial_compression<> resumed(agg.spheres, agg.bonds, params);
        resumed.restore(saved);
        while (resumed.steps() < whole.steps()) resumed.step();
        REQUIRE(resumed.dt() == whole.dt());
        REQUIRE(resumed.broken_bonds() == whole.broken_bonds());
        for (std::size_t i = 0; i < whole.state().size(); ++i) {
            REQUIRE(resumed.state().positions()[i] == whole.state().positions()[i]);
            REQUIRE(resumed.state().velocities()[i] == whole.state().velocities()[i]);
        }
        REQUIRE(resumed.upper_force() == whole.upper_force());
        REQUIRE(resumed.wall_work() == whole.wall_work());
        REQUIRE(resumed.energy_balance_residual() == whole.energy_balance_residual());
        REQUIRE(resumed.contact_energy().friction == whole.contact_energy().friction);
    }
}

TEST_CASE("compression: what the slabs do not cover runs on the thread pool, with the same bits") {
    // Contacts excluded across intact bonds switch on as the bonds break, a whole-scene bookkeeping: such a run on
    // 2 threads takes the pool, and so does a scene of fewer than 16 particles a thread.
    auto params = fast_params();
    params.bonded_contacts = agglo::bonded_contact_model::excluded;
    params.threads = 1;
    agglo::uniaxial_compression<> one(small_agglomerate().spheres, small_agglomerate().bonds, params);
    params.threads = 2;
    agglo::uniaxial_compression<> two(small_agglomerate().spheres, small_agglomerate().bonds, params);
    CHECK_FALSE(two.scene().split_into_slabs());
    for (int k = 0; k < 2000; ++k) {
        one.step();
        two.step();
    }
    for (std::size_t i = 0; i < one.state().size(); ++i)
        REQUIRE(two.state().positions()[i] == one.state().positions()[i]);
    REQUIRE(two.energy_balance_residual() == one.energy_balance_residual());
}

namespace {

// A user's bond law: the solid bond at twice the binder's strengths, counting the chunks it evaluates.
struct twice_as_strong_bond {
    agglo::solid_bond inner;
    std::size_t* chunks;
    static agglo::solid_bond_parameters doubled(agglo::solid_bond_parameters p) {
        p.tensile_strength *= 2.0;
        p.shear_strength *= 2.0;
        return p;
    }
    twice_as_strong_bond(const agglo::solid_bond_parameters& p, std::size_t* counter)
        : inner(doubled(p)), chunks(counter) {}
    double evaluate(const agglo::bond_chunk_state& s, std::size_t m, agglo::bond_chunk& c, double spin_dt, double dt,
                    bool& any_break) const {
        ++*chunks;
        return inner.evaluate(s, m, c, spin_dt, dt, any_break);
    }
    [[nodiscard]] double elastic_energy(double radius, double length, double stretch, double shear_sq, double bend_sq,
                                        double twist) const {
        return inner.elastic_energy(radius, length, stretch, shear_sq, bend_sq, twist);
    }
    [[nodiscard]] agglo::bond_stiffness stiffness(double radius, double length) const {
        return inner.stiffness(radius, length);
    }
};

}  // namespace

TEST_CASE("compression: a user's bond law runs the experiment, and it is the law that decides") {
    auto params = fast_params();
    params.stop_after_break = false;
    params.max_deformation = 0.2;
    std::size_t chunks = 0;
    agglo::uniaxial_compression<agglo::musen_hertz_mindlin, twice_as_strong_bond> user(
        small_agglomerate().spheres, small_agglomerate().bonds, params, {}, twice_as_strong_bond(params.binder, &chunks));
    user.run();
    CHECK(chunks >= user.steps());  // one chunk (fewer than 256 bonds) per step at least
    // The same law written as the solid bond at twice the strengths: the same run, bit for bit.
    auto stronger = params;
    stronger.binder = twice_as_strong_bond::doubled(params.binder);
    agglo::uniaxial_compression<agglo::musen_hertz_mindlin> reference(small_agglomerate().spheres,
                                                                      small_agglomerate().bonds, stronger);
    reference.run();
    REQUIRE(user.samples().size() == reference.samples().size());
    for (std::size_t k = 0; k < user.samples().size(); ++k) CHECK(user.samples()[k].force == reference.samples()[k].force);
    CHECK(user.broken_bonds() == reference.broken_bonds());
    CHECK(user.energy_balance_error() == reference.energy_balance_error());
    // And the strengths matter here: at the binder's own strengths more bonds break by 20 %.
    const auto weaker = compressed<agglo::musen_hertz_mindlin>(params);
    CHECK(weaker.broken_bonds() > user.broken_bonds());
}

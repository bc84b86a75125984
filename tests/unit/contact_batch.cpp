// The contact law across SIMD lanes (forces/detail/contact_batch.hpp) against the scalar law it stands in for,
// contact_law::evaluate, which stays the reference: the same bits for every field the drivers read, on random
// contacts of every slot combination the batch has, in every instruction set's copy the processor runs; and whole
// runs of the driver with the batch, on one thread and on several, against the scalar path.
#include <catch2/catch.hpp>

#include <agglo/contact/presets.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/random.hpp>
#include <agglo/core/thread_pool.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/forces/detail/contact_batch.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/spatial/pair_list.hpp>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <optional>
#include <vector>

// A build that may contract products and sums into FMA (-march=native on a processor with FMA) rounds the scalar
// law as it pleases, and the batch cannot follow it bit for bit there; the suite's builds target generic x86-64.
#if defined(__FMA__)
TEST_CASE("the batch law is compared with the scalar law only in builds without FMA contraction") {
    WARN("this build may contract into FMA: the batch law's bits are not compared with the scalar law's");
}
#else
namespace {
using batch = agglo::detail::contact_batch;
using agglo::vec3;

const agglo::material glass{6e10, 0.21, 2500.0};

// One random pair in contact, with the branches of the scalar sub-laws all taken now and then: springs that stick
// and slide, that turned far since the last step, that are empty; spins at rest and too small for one division.
struct random_pair {
    vec3 separation, velocity_i, velocity_j, spin_i, spin_j, spring;
    double radius_i, radius_j, inverse_mass_i, inverse_mass_j, spring_energy;
};

random_pair draw(agglo::rng& g) {
    random_pair c;
    c.radius_i = g.uniform(0.1e-3, 0.5e-3);
    c.radius_j = g.uniform(0.1e-3, 0.5e-3);
    const vec3 n = g.in_unit_ball().normalized();
    c.separation = (c.radius_i + c.radius_j) * (1.0 - g.uniform(0.0, 0.02)) * n;
    c.velocity_i = 0.1 * g.in_unit_ball();
    c.velocity_j = 0.1 * g.in_unit_ball();
    c.spin_i = 300.0 * g.in_unit_ball();
    c.spin_j = 300.0 * g.in_unit_ball();
    const double spin_case = g.uniform();
    if (spin_case < 0.1) c.spin_i.setZero();
    if (spin_case > 0.9) c.spin_j.setZero();
    if (spin_case > 0.45 && spin_case < 0.5) c.spin_j = 1e-170 * vec3(1.0, 0.0, 0.0);
    c.inverse_mass_i = 1.0 / (2500.0 * 4.19 * std::pow(c.radius_i, 3));
    c.inverse_mass_j = g.uniform() < 0.1 ? 0.0 : 1.0 / (2500.0 * 4.19 * std::pow(c.radius_j, 3));
    // A spring in the previous contact plane, turned by up to 3 degrees, of up to about twice the stick limit.
    const vec3 tangent = n.cross(g.in_unit_ball()).normalized();
    const double spring_case = g.uniform();
    c.spring = spring_case < 0.1 ? vec3(vec3::Zero())
                                 : vec3(g.uniform(0.0, 3e-6) * (tangent + g.uniform(-0.05, 0.05) * n));
    c.spring_energy = g.uniform(0.0, 1e-9);
    return c;
}

struct evaluation {
    vec3 force, torque_i, torque_j, rolling_i, rolling_j, tangential, damping_force, normal, spring;
    double lever_i, lever_j, normal_energy, spring_energy, damping_loss, friction_loss, rolling_loss, change;
    bool sliding;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const vec3& a, const vec3& b) {
    return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

template <class Law>
evaluation scalar(const Law& law, const agglo::pair_properties& p, const random_pair& c, double dt) {
    const double distance = std::sqrt(c.separation.squaredNorm());
    const agglo::contact_kinematics k =
        agglo::pair_kinematics(c.separation, distance, c.radius_i, c.radius_j, c.velocity_i, c.velocity_j, c.spin_i,
                               c.spin_j, c.inverse_mass_i, c.inverse_mass_j, 1.0, 1.0);
    agglo::history_of<Law> h{};
    if constexpr (!agglo::is_none_v<typename Law::tangential_type>) {
        h.tangential.displacement = c.spring;
        h.tangential.energy = c.spring_energy;
    }
    const agglo::contact_result r = law.template evaluate<true>(k, p, h, dt);
    evaluation e{r.force, r.torque_i, r.torque_j, r.rolling_torque_i, r.rolling_torque_j, r.tangential_force,
                 r.normal_damping_force, k.normal, vec3::Zero(), k.lever_i, k.lever_j, r.normal_energy,
                 r.tangential_energy, r.damping_loss, r.friction_loss, r.rolling_loss, r.tangential_energy_change,
                 r.sliding};
    if constexpr (!agglo::is_none_v<typename Law::tangential_type>) e.spring = h.tangential.displacement;
    return e;
}

template <class Law>
std::vector<evaluation> batched(const Law& law, const agglo::pair_properties& p, const std::vector<random_pair>& pairs,
                                double dt) {
    std::vector<evaluation> out;
    batch b;
    const auto column = [&](int first, std::size_t l) {
        return vec3(b.v[first][l], b.v[first + 1][l], b.v[first + 2][l]);
    };
    for (std::size_t begin = 0; begin < pairs.size(); begin += agglo::detail::contact_batch_size) {
        b.size = std::min(agglo::detail::contact_batch_size, pairs.size() - begin);
        for (std::size_t l = 0; l < b.size; ++l) {
            const random_pair& c = pairs[begin + l];
            const vec3 velocity = c.velocity_i - c.velocity_j;
            for (int d = 0; d < 3; ++d) {
                b.v[batch::separation_x + d][l] = c.separation[d];
                b.v[batch::velocity_x + d][l] = velocity[d];
                b.v[batch::spin_i_x + d][l] = c.spin_i[d];
                b.v[batch::spin_j_x + d][l] = c.spin_j[d];
                b.v[batch::spring_x + d][l] = c.spring[d];
            }
            b.v[batch::radius_i][l] = c.radius_i;
            b.v[batch::radius_j][l] = c.radius_j;
            b.v[batch::inverse_mass_sum][l] = c.inverse_mass_i + c.inverse_mass_j;
            b.v[batch::spring_energy_before][l] = c.spring_energy;
        }
        agglo::detail::contact_batch_kernel(law, p, dt, b);
        const bool spring = !agglo::is_none_v<typename Law::tangential_type>;
        for (std::size_t l = 0; l < b.size; ++l)
            out.push_back({column(batch::force_x, l), column(batch::torque_i_x, l), column(batch::torque_j_x, l),
                           column(batch::rolling_i_x, l), column(batch::rolling_j_x, l),
                           column(batch::tangential_x, l), column(batch::damping_force_x, l),
                           column(batch::normal_x, l), spring ? column(batch::spring_x, l) : vec3::Zero(),
                           b.v[batch::lever_i][l], b.v[batch::lever_j][l], b.v[batch::normal_energy][l],
                           b.v[batch::spring_energy][l], b.v[batch::damping_loss][l], b.v[batch::friction_loss][l],
                           b.v[batch::rolling_loss][l],
                           spring ? b.v[batch::spring_energy][l] - b.v[batch::spring_energy_before][l] : 0.0,
                           b.v[batch::sliding][l] != 0.0});
    }
    return out;
}

// Every field of every pair, bit for bit; and the branches the pairs took, so that each is known to be exercised.
template <class Law>
void check_law(const Law& law, const agglo::interaction& contact) {
    const agglo::pair_properties p = agglo::make_pair_properties(glass, glass, contact);
    const double dt = 2.7e-8;
    agglo::rng g(11);
    std::vector<random_pair> pairs;
    for (int k = 0; k < 2000 + 5; ++k) pairs.push_back(draw(g));  // a partial batch at the end
    std::vector<std::optional<agglo::detail::simd_isa>> copies{std::nullopt};
#if AGGLO_DETAIL_SIMD_DISPATCH
    copies = {agglo::detail::simd_isa::build, agglo::detail::simd_isa::avx2, agglo::detail::simd_isa::avx512};
#endif
    std::size_t sliding = 0;
    for (const auto& copy : copies) {
#if AGGLO_DETAIL_SIMD_DISPATCH
        if (copy && static_cast<int>(*copy) > static_cast<int>(agglo::detail::processor_simd_isa())) {
            WARN("this processor lacks instruction set " << static_cast<int>(*copy) << ": its copy is not tested");
            continue;
        }
        agglo::detail::pinned_simd_isa() = copy;
#endif
        const std::vector<evaluation> lanes = batched(law, p, pairs, dt);
#if AGGLO_DETAIL_SIMD_DISPATCH
        agglo::detail::pinned_simd_isa().reset();
#endif
        REQUIRE(lanes.size() == pairs.size());
        std::size_t differing = 0;
        sliding = 0;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            const evaluation s = scalar(law, p, pairs[k], dt);
            const evaluation& b = lanes[k];
            const bool same = same_bits(s.force, b.force) && same_bits(s.torque_i, b.torque_i) &&
                              same_bits(s.torque_j, b.torque_j) && same_bits(s.rolling_i, b.rolling_i) &&
                              same_bits(s.rolling_j, b.rolling_j) && same_bits(s.tangential, b.tangential) &&
                              same_bits(s.damping_force, b.damping_force) && same_bits(s.normal, b.normal) &&
                              same_bits(s.spring, b.spring) && same_bits(s.lever_i, b.lever_i) &&
                              same_bits(s.lever_j, b.lever_j) && same_bits(s.normal_energy, b.normal_energy) &&
                              same_bits(s.spring_energy, b.spring_energy) &&
                              same_bits(s.damping_loss, b.damping_loss) &&
                              same_bits(s.friction_loss, b.friction_loss) &&
                              same_bits(s.rolling_loss, b.rolling_loss) && same_bits(s.change, b.change) &&
                              s.sliding == b.sliding;
            if (!same) {
                if (differing == 0)
                    UNSCOPED_INFO("first difference at pair " << k << ": force " << s.force.transpose() << " against "
                                                              << b.force.transpose());
                ++differing;
            }
            sliding += s.sliding ? 1 : 0;
        }
        INFO("copy " << (copy ? static_cast<int>(*copy) : -1));
        CHECK(differing == 0);
    }
    if constexpr (!agglo::is_none_v<typename Law::tangential_type>) {
        if (contact.friction > 0.0) {
            CHECK(sliding > pairs.size() / 5);
            CHECK(sliding < pairs.size() * 4 / 5);
        }
    }
}
}  // namespace

TEST_CASE("the batch law gives the scalar law's bits for every slot combination it has") {
    const agglo::interaction contact{0.3, 0.05, 0.5};
    using H = agglo::hertz_normal;
    using D = agglo::restitution_damping;
    using M = agglo::mindlin_tangential;
    using A = agglo::constant_torque_rolling;
    using N = agglo::none;
    check_law(agglo::contact_law<H>(), contact);
    check_law(agglo::contact_law<H, D>(), contact);
    check_law(agglo::contact_law<H, N, M>(), contact);
    check_law(agglo::contact_law<H, N, N, A>(), contact);
    check_law(agglo::contact_law<H, D, M>(), contact);
    check_law(agglo::contact_law<H, D, N, A>(), contact);
    check_law(agglo::contact_law<H, N, M, A>(), contact);
    check_law(agglo::musen_hertz_mindlin(), contact);

    agglo::musen_hertz_mindlin clamped_total;
    clamped_total.damping.prevent_attraction = true;
    clamped_total.tangential.limit = agglo::coulomb_limit::total;
    check_law(clamped_total, contact);
    check_law(agglo::musen_hertz_mindlin(), agglo::interaction{0.0, 0.0, 1.0});
    STATIC_REQUIRE(!agglo::detail::has_contact_batch<agglo::hertz_mindlin_rolling_c>);
}

TEST_CASE("a run through the batch law equals the scalar path bit for bit, on one thread and on three") {
    // A jittered grid of spheres of mixed sizes, overlapping their neighbours by up to a few per cent, moving and
    // spinning at random: contacts that touch, slide, roll and separate over 300 steps. The scalar path is the one
    // the driver takes with per-particle material ids (all 0 here).
    agglo::rng g(5);
    agglo::sphere_packing spheres;
    for (int z = 0; z < 6; ++z)
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x)
                spheres.push_back(0.55e-3 * vec3(x, y, z) + 0.01e-3 * g.in_unit_ball(), g.uniform(0.27e-3, 0.29e-3));
    agglo::particle_state<true> start(spheres, glass.density);
    for (auto& v : start.velocities()) v = 0.2 * g.in_unit_ball();
    for (auto& w : start.angular_velocities()) w = 300.0 * g.in_unit_ball();
    start.inverse_masses()[7] = 0.0;  // a fixed particle among the moving ones
    start.inverse_inertias()[7] = 0.0;
    const agglo::material_table table(glass, {0.3, 0.05, 0.5});
    const agglo::musen_hertz_mindlin law;
    const std::vector<agglo::material_id> zeros(spheres.size(), 0);

    struct outcome {
        std::vector<vec3> positions, spins;
        std::vector<double> energies;  // each step's six terms: a sum over many steps would absorb an ulp
        std::vector<double> dissipative;  // every 10th step's dissipative sums, per particle, and their energies
        agglo::contact_energy energy;
        std::size_t contacts = 0;
    };
    const auto run = [&](bool scalar_path, unsigned threads) {
        agglo::particle_state<true> state = start;
        agglo::pair_list<agglo::history_of<agglo::musen_hertz_mindlin>> pairs(0.05e-3);
        agglo::leapfrog integrator(2e-8);
        agglo::thread_pool pool(threads);
        agglo::contact_thread_workspace workspace;
        agglo::dissipative_contact_terms dissipative;
        outcome out;
        for (int step = 0; step < 300; ++step) {
            dissipative.reset(state.size());
            integrator.step(state, [&](agglo::particle_state<true>& s) {
                agglo::contact_options options{integrator.dt()};
                if (scalar_path) options.material_ids = zeros;
                options.dissipative = &dissipative;
                options.pool = &pool;
                options.workspace = &workspace;
                const auto r = agglo::accumulate_contact_forces(s, law, pairs, table, options);
                out.energy += r.energy;
                for (const double term : {r.energy.normal_elastic, r.energy.tangential_elastic,
                                          r.energy.rolling_elastic, r.energy.damping_loss, r.energy.friction_loss,
                                          r.energy.rolling_loss})
                    out.energies.push_back(term);
                out.contacts += r.contacts;
            });
            if (step % 10 == 0) {
                for (const auto* field : {&dissipative.damping_force, &dissipative.damping_torque,
                                          &dissipative.slip_force, &dissipative.slip_torque,
                                          &dissipative.rolling_torque})
                    for (const vec3& value : *field) out.dissipative.insert(out.dissipative.end(), value.begin(), value.end());
                for (const agglo::contact_energy_terms& e : dissipative.energy)
                    for (const double term : {e.damping_spring_change, e.slip_spring_change, e.damping_wall_power,
                                              e.slip_wall_power, e.normal_elastic, e.tangential_elastic,
                                              e.rolling_elastic})
                        out.dissipative.push_back(term);
            }
        }
        out.positions.assign(state.positions().begin(), state.positions().end());
        out.spins.assign(state.angular_velocities().begin(), state.angular_velocities().end());
        return out;
    };
    const outcome reference = run(true, 1);
    REQUIRE(reference.contacts > 300 * 100);
    REQUIRE(reference.energy.friction_loss > 0.0);
    REQUIRE(reference.energy.rolling_loss > 0.0);
    for (const unsigned threads : {1u, 3u}) {
        INFO(threads << " threads");
        const outcome batched_run = run(false, threads);
        CHECK(batched_run.contacts == reference.contacts);
        CHECK(batched_run.positions == reference.positions);
        CHECK(batched_run.spins == reference.spins);
        CHECK(batched_run.energies == reference.energies);
        // Bytes, so that a -0 where the scalar sums hold +0 shows.
        REQUIRE(batched_run.dissipative.size() == reference.dissipative.size());
        CHECK(std::memcmp(batched_run.dissipative.data(), reference.dissipative.data(),
                          reference.dissipative.size() * sizeof(double)) == 0);
    }
}
#endif

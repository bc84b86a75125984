// A DEM scene of bonded spheres and plane walls, and its step: the loop of experiments/uniaxial_compression.hpp on
// its own, so that a scene of the user's (an agglomerate thrown at a wall, a cluster sheared between plates) steps
// the same physics. One step() is one leapfrog step (integrate/leapfrog.hpp) of
//   - the contact law between particles and with the walls (forces/contact_forces.hpp; beside intact bonds or not,
//     bonds/bonded_contact_model.hpp),
//   - for MUSEN's constant rolling torque, the cap at I |w| / tau that keeps it from reversing spins
//     (forces/rolling_chatter_mean.hpp; tau the step's kick unless given),
//   - the bond law (forces/bond_forces.hpp), whose broken bonds it reports,
//   - optional local damping (forces/local_damping.hpp),
// then moves the walls by their velocities and books the step in the energy account (forces/energy_account.hpp),
// the contact losses with the mid-step velocities (forces/midpoint_work.hpp). The scene holds nothing of any one
// experiment: walls move as their velocities say, which the caller may change between steps, and no breakage is
// judged (fragments/breakage_monitor.hpp does that from the bonds and state it exposes).
//
// Energy: wall work + the initial kinetic energy + the opening balance + activated contacts = kinetic + stored +
// dissipated + released (energy_balance_residual(), zero to the scheme's error).
//
// Threads (options.threads > 1): the scene is split into slabs of equal particle counts along its longest axis,
// one per thread, each stepped by a scene of its own (this class, on one thread) that holds the slab's particles
// and their ghosts (the other slabs' particles bonded to them or within their ghost allowances), numbered in the global
// order, the bonds with an owned end and its own pair and wall lists. After its step each thread writes the
// particles others hold as ghosts to a buffer of its own (positions, velocities, spins) and, past one barrier,
// reads its ghosts from their owners' buffers: no thread touches another's arrays, so each keeps its particles on
// its core (docs/benchmarks.md, "A spatial decomposition"). Every owned particle's loads arrive in the serial
// drivers' orders (pairs, walls, bonds, each restricted to its own), the walls' forces are sums in fixed point and
// the energy account is kept per particle, so a run equals the one-thread run bit for bit for any count. Each
// particle has a ghost allowance, as a pair list's particles have a displacement allowance: a particle is a ghost
// of every slab with a particle nearer than their two allowances, and the split is made again, from the whole
// scene, before the first step at which some particle is further than its allowance from where it was at the
// split; so every particle that can touch an owned one is among the ghosts. The allowance is two skins (more while
// splits come quickly, ghost_allowance_skins), and for the few particles that moved furthest since the last split
// (debris) half the gap to their ninth nearest particle when that is more, so that a lone fast particle does not
// split the scene every few steps. The scene's whole views
// (state(), bonds(), pairs(), account()) are brought up to date from the slabs when asked. Scenes this does not
// cover (contacts excluded across bonds, a bond law that dissipates, fewer than 16 particles per thread) run the
// laws' loops on a thread pool instead, also with the one-thread bits (core/thread_pool.hpp).
//
// Cost per step: O(N) integration, O(contacts) and O(bonds) forces; O(N + bonds) in a step where bonds break. On
// threads: that divided between them, plus the ghosts' copies and two barriers; O(N + bonds + contacts) per split
// and per call of a whole view after a step.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/bonded_contact_model.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/detail/displacement_scan.hpp"
#include "agglo/core/detail/spin_barrier.hpp"
#include "agglo/core/fixed_point_sum.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/experiments/dem_checkpoint.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/forces/energy_account.hpp"
#include "agglo/forces/local_damping.hpp"
#include "agglo/forces/midpoint_work.hpp"
#include "agglo/forces/rolling_chatter_mean.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/stability_guard.hpp"
#include "agglo/integrate/stiffness_timestep.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

struct bonded_dem_options {
    double dt = 0.0;    // s, > 0: the first step (set_dt changes it)
    double skin = 0.0;  // m, > 0: the Verlet skin of the pair lists (the results do not depend on it)
    bonded_contact_model bonded_contacts = bonded_contact_model::parallel;
    double local_damping = 0.0;  // alpha of Cundall's local damping, [0, 1); 0: none
    // Constant-torque rolling only: the cap's tau, s (0: the step's kick), unless rolling_chatter asks for no cap.
    double rolling_cap_time = 0.0;
    bool rolling_chatter = false;
    unsigned threads = 1;  // [1, 1024]: the same bits for any count (see the header)
};

// Law: the contact law (contact/contact_law.hpp); BondLaw: the bond law (forces/bond_forces.hpp, chunked_bond_law).
template <class Law = musen_hertz_mindlin, class BondLaw = solid_bond>
class bonded_dem {
    static constexpr bool constant_rolling = std::is_same_v<typename Law::rolling_type, constant_torque_rolling>;

public:
    using history = history_of<Law>;

    // Particles at their initial positions and velocities (taken as velocities at t = 0), all of material 0 of
    // `materials`, the walls (each names its material there) and the bonds between the particles.
    bonded_dem(particle_state<true> particles, material_table materials, std::vector<plane_wall> walls,
               bond_state bonds, const bonded_dem_options& options, Law law = Law(), BondLaw bond_law = BondLaw())
        : options_(options),
          law_(std::move(law)),
          bond_law_(std::move(bond_law)),
          materials_(std::move(materials)),
          state_(std::move(particles)),
          walls_(std::move(walls)),
          pairs_(checked_skin(options.skin)),
          wall_contacts_(options.skin),
          bonds_(std::move(bonds)),
          integrator_(options.dt) {
        validate_local_damping(options_.local_damping);
        require_closed("threads", options_.threads, 1.0, 1024.0);
        require_non_negative("rolling_cap_time", options_.rolling_cap_time);
        if (!constant_rolling && options_.rolling_cap_time != 0.0)
            throw invalid_parameter("rolling_cap_time", options_.rolling_cap_time,
                                    "0 (the cap belongs to the constant rolling torque, not to this law)");
        if (!constant_rolling && options_.rolling_chatter)
            throw invalid_parameter("rolling_chatter", "the chatter is the constant rolling torque's, not this law's");
        if (options_.rolling_chatter && options_.rolling_cap_time != 0.0)
            throw invalid_parameter("rolling_cap_time", options_.rolling_cap_time,
                                    "0 with rolling_chatter (the chattering law has no cap)");
        for (std::size_t k = 0; k < bonds_.size(); ++k)
            if (bonds_.first(k) >= state_.size() || bonds_.second(k) >= state_.size())
                throw invalid_parameter("bonds", static_cast<double>(std::max(bonds_.first(k), bonds_.second(k))),
                                        "particle indices below the particle count");
        if (excluded())
            for (std::size_t k = 0; k < bonds_.size(); ++k)
                pairs_.exclude(static_cast<std::uint32_t>(bonds_.first(k)),
                               static_cast<std::uint32_t>(bonds_.second(k)));
        account_.set_initial_kinetic(kinetic_energy());
        // Built now, as a slab's are, so that what reads the lists before the first step (the stiffness step)
        // sees the contacts the particles start in.
        pairs_.rebuild(state_.positions(), state_.radii());
        wall_contacts_.rebuild(state_.positions(), state_.radii(), std::span<const plane_wall>(walls_));
        if (options_.threads > 1) {
            if (decomposable()) {
                slabs_ = std::make_unique<decomposition>(options_.threads);
                split({}, {});
                slabs_->start();
            } else {
                pool_ = std::make_unique<thread_pool>(options_.threads);
            }
        }
    }

    // One step; the bonds that broke in it (valid until the next step).
    std::span<const bond_break> step() {
        if (slabs_) return step_on_slabs();
        const double kick = integrator_.kick();
        std::span<const bond_break> broken;
        dissipative_.reset(state_.size());
        integrator_.step(state_, [&](particle_state<true>& s) {
            contact_options options{dt()};
            options.dissipative = &dissipative_;
            options.pool = pool_.get();
            options.workspace = &contact_workspace_;
            options.wall_force_from = wall_force_from_;
            accumulate_contact_forces(s, law_, pairs_, materials_, options);
            accumulate_wall_forces(s, law_, std::span<plane_wall>(walls_), wall_contacts_, materials_, options);
            if constexpr (constant_rolling)
                if (!options_.rolling_chatter)
                    // At the step itself the cap is the kick, which the spin is advanced by: under a changing step
                    // it differs from the step, and a cap at the step would then reverse spins.
                    cap_rolling_torque_at_chatter_mean(
                        s, options_.rolling_cap_time > 0.0 ? options_.rolling_cap_time : kick, dissipative_);
            broken = accumulate_bond_forces(s, bonds_, bond_law_, integrator_.time(), dt(), pool_.get(),
                                            &bond_workspace_)
                         .broken;
            if (excluded())
                for (const bond_break& b : broken)
                    pairs_.include(static_cast<std::uint32_t>(b.i), static_cast<std::uint32_t>(b.j));
            if (options_.local_damping > 0.0) apply_local_damping(s, options_.local_damping, kick, dissipative_);
        });
        account_.book_step(state_, dissipative_, dt(), kick, integrator_.steps());
        for (plane_wall& w : walls_) w.advance(dt());
        if (!broken.empty() && excluded()) book_contact_activation();
        return broken;
    }

    // Throws numerical_instability when the state is non-finite or holds more kinetic energy than ten times all
    // that entered (integrate/stability_guard.hpp): a blow-up stopped with its cause, never NaN in the outputs.
    // On threads each slab first checks its own particles on its own thread, their kinetic energy summed slab by
    // slab; only a state that fails there, or comes within a relative 1e-9 of the bound, is checked again as a
    // whole, so the decision and its message are the one-thread run's.
    void check_stability() const {
        const double available = std::max(0.0, account_.entered(wall_work()));
        const stability_guard_params limits{};
        if (slabs_) {
            slabs_->wait_idle();
            slabs_->check_slabs();
            bool finite = true;
            double kinetic = 0.0;
            for (const slab& s : slabs_->slabs) {
                finite = finite && s.finite;
                kinetic += s.kinetic;
            }
            if (finite && kinetic <= (1.0 - 1e-9) * (limits.energy_growth_limit * available + limits.energy_floor))
                return;
        }
        stability_guard(limits).check(const_cast<particle_state<true>&>(state()), integrator_.steps(), dt(),
                                      available);
    }

    [[nodiscard]] double wall_work() const noexcept {
        double work = 0.0;
        for (const plane_wall& w : walls_) work += w.work();
        return work;
    }
    // Of the stored velocities (integrate/stability_guard.hpp, which only reads them); fixed particles carry none.
    [[nodiscard]] double kinetic_energy() const {
        return agglo::kinetic_energy(const_cast<particle_state<true>&>(state()));
    }
    // Energy now (kinetic, stored, dissipated, released) less what entered (J).
    [[nodiscard]] double energy_balance_residual() const {
        return account().residual(kinetic_energy(), state().positions(), bonds(), bond_law_, wall_work());
    }
    // The largest particle speed, m/s.
    [[nodiscard]] double fastest_speed() const {
        double fastest = 0.0;
        if (slabs_) {
            slabs_->wait_idle();
            for (const slab& s : slabs_->slabs) fastest = std::max(fastest, s.scene->fastest_speed());
            return fastest;
        }
        for (const vec3& v : state_.velocities()) fastest = std::max(fastest, v.squaredNorm());
        return std::sqrt(fastest);
    }
    // The stiffness-based step of the bonds and contacts acting now (integrate/stiffness_timestep.hpp), s; `k` its
    // workspace. On threads the smallest of the slabs': a ghost's stiffness there lacks what only its owner sees,
    // which can only lengthen its own step, and every owned particle's is the one-thread sum.
    [[nodiscard]] double stiffness_step(global_stiffness& k) const {
        if (slabs_) {
            slabs_->wait_idle();
            double step = std::numeric_limits<double>::infinity();
            for (const slab& s : slabs_->slabs) step = std::min(step, s.scene->stiffness_step(k));
            return step;
        }
        return stiffness_time_step(state_, law_, bonds_, bond_law_, pairs_, std::span<const plane_wall>(walls_),
                                   wall_contacts_, materials_, k);
    }

    // The step the next step() takes, s (the integrator's: the one place it is held).
    [[nodiscard]] double dt() const noexcept { return integrator_.dt(); }
    void set_dt(double dt) {
        integrator_.set_dt(dt);
        if (slabs_) {
            slabs_->wait_idle();
            for (slab& s : slabs_->slabs) s.scene->set_dt(dt);
        }
    }
    [[nodiscard]] double kick() const noexcept { return integrator_.kick(); }
    [[nodiscard]] double time() const noexcept { return integrator_.time(); }
    [[nodiscard]] std::uint64_t steps() const noexcept { return integrator_.steps(); }
    // Whether the scene steps on threads as slabs (see the header), or on one thread or a pool; how many times it
    // was split, the first included.
    [[nodiscard]] bool split_into_slabs() const noexcept { return slabs_ != nullptr; }
    [[nodiscard]] std::uint64_t splits() const noexcept { return slabs_ ? slabs_->splits : 0; }

    [[nodiscard]] const particle_state<true>& state() const {
        self().gather_particles();
        return state_;
    }
    // The walls, whose velocities the caller may set between steps.
    [[nodiscard]] std::span<plane_wall> walls() noexcept { return walls_; }
    [[nodiscard]] std::span<const plane_wall> walls() const noexcept { return walls_; }
    [[nodiscard]] const bond_state& bonds() const {
        self().gather_bonds();
        return bonds_;
    }
    // The bonds as they stand after every step, without bringing their loads up to date on threads: which are
    // intact, their ends, radii and lengths, and the break log. The loads (shear_force() and so on) are those of
    // bonds()'s last call.
    [[nodiscard]] const bond_state& bond_network() const noexcept { return bonds_; }
    [[nodiscard]] const pair_list<history>& pairs() const {
        self().gather_contacts();
        return pairs_;
    }
    [[nodiscard]] const wall_contact_list<history>& wall_contacts() const {
        self().gather_contacts();
        return wall_contacts_;
    }
    [[nodiscard]] const material_table& materials() const noexcept { return materials_; }
    [[nodiscard]] const Law& law() const noexcept { return law_; }
    [[nodiscard]] const BondLaw& bond_law() const noexcept { return bond_law_; }
    [[nodiscard]] const energy_account& account() const {
        self().gather_ledger();
        return account_;
    }
    [[nodiscard]] const bonded_dem_options& options() const noexcept { return options_; }

    // The scene's whole state through a binary archive (io/binary_archive.hpp), both ways: read into a scene built
    // from the same particles, materials, walls, bonds and options (any thread count), it continues bit for bit.
    template <class Archive>
    void archive(Archive& a) {
        constexpr bool reading = std::is_same_v<Archive, io::binary_reader>;
        if (slabs_ && !reading) {
            gather_particles();
            gather_bonds();
            gather_ledger();
            gather_contacts();
        }
        if (slabs_) slabs_->wait_idle();
        archive_dem_state(a, state_, integrator_, walls_, bonds_, pairs_, wall_contacts_, excluded());
        a(account_, breaks_booked_);
        if (slabs_ && reading) split(touching_pairs(), wall_histories());
    }

    // A particle's ghost allowance, in skins of the pair lists (see the header), and how many of those that moved
    // furthest since the last split get half the gap to their ghost_neighbours-th nearest particle instead when
    // that is more. Two skins make the split rarer than a pair list's rebuild (half a skin) at the cost of a
    // thicker layer of ghosts; when splits come within quick_split steps of each other (the particles a breakage
    // throws), the allowance doubles at each, up to widest_ghost_allowance_skins, and halves back after
    // slow_split steps without one.
    static constexpr double ghost_allowance_skins = 2.0, widest_ghost_allowance_skins = 8.0;
    static constexpr std::uint64_t quick_split = 500, slow_split = 20000;
    static constexpr std::size_t max_widened_ghosts = 64, ghost_neighbours = 9;

private:
    static double checked_skin(double skin) {
        require_positive("skin", skin);
        return skin;
    }
    [[nodiscard]] bool excluded() const noexcept {
        return options_.bonded_contacts == bonded_contact_model::excluded;
    }
    // What the slabs cover: the contact terms and wall forces are booked per particle; the exclusions of bonded
    // pairs, the energy of contacts they switch on and the bond law's dissipation are sums over the whole scene.
    [[nodiscard]] bool decomposable() const {
        if (excluded() || state_.size() < 16 * static_cast<std::size_t>(options_.threads)) return false;
        if constexpr (requires { bond_law_.damping_time(); })
            return bond_law_.damping_time() == 0.0;
        else
            return false;
    }
    bonded_dem& self() const noexcept { return const_cast<bonded_dem&>(*this); }

    // A pair whose bond broke in this step is evaluated as a contact from the next step on, at the positions the
    // integrator has just produced: the elastic energy the law's normal force stores there (Hertz: 8/15 E* sqrt(R*)
    // delta^(5/2)) is what appears.
    void book_contact_activation() {
        const auto x = state_.positions();
        const auto r = state_.radii();
        for (const bond_break& b : bonds_.breaks().subspan(breaks_booked_)) {
            contact_kinematics k;
            k.overlap = r[b.i] + r[b.j] - (x[b.i] - x[b.j]).norm();
            if (k.overlap > 0.0) {
                k.effective_radius = r[b.i] * r[b.j] / (r[b.i] + r[b.j]);
                account_.add_activation(law_.normal_energy(k, materials_(0, 0)));
            }
        }
        breaks_booked_ = bonds_.breaks().size();
    }

    // ---- The slabs (options_.threads > 1 and decomposable()) ----

    struct keyed_history {
        std::uint32_t i, j;  // the pair's particles, or the wall and the particle
        history h;
    };
    struct ghost_source {
        std::uint32_t local;   // in the slab's scene
        std::uint32_t owner;   // the slab that owns it
        std::uint32_t offset;  // where its doubles start in the owner's buffer
    };
    static constexpr std::size_t exported_doubles = 9;  // position, velocity, spin
    struct slab {
        std::unique_ptr<bonded_dem> scene;  // its particles, owned and ghosts, in the global order
        std::vector<std::uint32_t> global;  // a particle of the scene -> the whole scene's index
        std::vector<std::uint32_t> exported;  // owned particles other slabs hold as ghosts
        std::vector<ghost_source> ghosts;     // by owner and offset, so each owner's buffer is read forwards
        // Read by the others after the mid-step barrier and written again only after the next step's start, which
        // waits for every thread to have finished reading.
        detail::line_buffer exports;
        // Per particle of its scene: where it was at the split, and its ghost allowance squared (m^2; infinite for
        // the ghosts, whose owners check them): one pass over contiguous arrays.
        std::vector<vec3> anchors;
        std::vector<double> allowance2;
        double least_allowance2 = 0.0;  // m^2, of allowance2
        std::size_t breaks_seen = 0;
        std::exception_ptr failure;
        bool split_due = false;  // one of its particles ended the step beyond its ghost allowance
        // Of check_slabs(): its owned particles' kinetic energy (J), and whether all its particles' state is finite.
        double kinetic = 0.0;
        bool finite = true;
    };
    class decomposition {
    public:
        explicit decomposition(unsigned threads) : barrier_(threads) {}
        decomposition(const decomposition&) = delete;
        decomposition& operator=(const decomposition&) = delete;
        ~decomposition() {
            if (workers_.empty()) return;
            wait_idle();
            stopping_.store(true, std::memory_order_relaxed);
            barrier_.arrive_and_wait();
            for (std::thread& w : workers_) w.join();
        }
        void start() {
            for (std::size_t t = 1; t < slabs.size(); ++t)
                workers_.emplace_back([this, t] {
                    for (;;) {
                        barrier_.arrive_and_wait();
                        if (stopping_.load(std::memory_order_relaxed)) return;
                        if (next_ == task::step)
                            run(t);
                        else if (next_ == task::check)
                            check(t);
                        else
                            do_job(t);
                    }
                });
        }
        // Returns once every worker has finished its last step (and waits for the next).
        void wait_idle() const {
            if (!workers_.empty()) barrier_.wait_for_others();
        }
        // One step of every slab; the caller's thread takes slab 0. Call after wait_idle().
        void step() {
            barrier_.arrive_and_wait();
            run(0);
        }
        // f(t) for every slab t, each on its own thread (all on this one before start()); the first exception, in slab
        // order, rethrown once all are done. Call after wait_idle().
        template <class F>
        void for_each_slab(F&& f) {
            for (slab& s : slabs) s.failure = nullptr;
            if (workers_.empty()) {
                for (std::size_t t = 0; t < slabs.size(); ++t) f(t);
                return;
            }
            job_ = [&f](std::size_t t) { f(t); };
            next_ = task::job;
            barrier_.arrive_and_wait();
            do_job(0);
            next_ = task::step;
            job_ = nullptr;
            for (const slab& s : slabs)
                if (s.failure) std::rethrow_exception(s.failure);
        }
        // Each slab's kinetic energy and finiteness, each on its own thread. Call after wait_idle().
        void check_slabs() {
            next_ = task::check;
            barrier_.arrive_and_wait();
            check(0);
            next_ = task::step;
        }

        std::vector<slab> slabs;
        std::vector<std::uint32_t> owner;  // per particle of the whole scene
        std::uint64_t splits = 0;
        // Whether the whole scene's views lag the slabs.
        bool particles_stale = false, bonds_stale = false, ledger_stale = false, contacts_stale = false;

    private:
        void run(std::size_t t) {
            slab& s = slabs[t];
            // The buffer's lines were last read by other cores: asked for in time for writing, they arrive while
            // the step runs instead of one by one as the copy below stores to them.
            detail::prefetch_for_writing(s.exports.data(), exported_doubles * s.exported.size());
            s.failure = nullptr;
            try {
                (void)s.scene->step();
            } catch (...) {
                s.failure = std::current_exception();
            }
            const auto x = s.scene->state_.positions();
            const auto v = s.scene->state_.velocities();
            const auto w = s.scene->state_.angular_velocities();
            s.split_due = !s.anchors.empty() &&
                          detail::any_moved_beyond(x.data()->data(), s.anchors.data()->data(), s.anchors.size(),
                                                   s.least_allowance2, [&](std::size_t k) {
                                                       return (x[k] - s.anchors[k]).squaredNorm() > s.allowance2[k];
                                                   });
            // The buffers keep a line to spare after their doubles, which the AVX2 copies' last access touches.
#if AGGLO_DETAIL_AVX2_VEC3
            if (detail::avx2_runs()) {
                detail::pack_vec3_triples(x.data()->data(), v.data()->data(), w.data()->data(), x.size(),
                                          s.exported.data(), s.exported.size(), s.exports.data());
            } else
#endif
            {
                double* out = s.exports.data();
                for (const std::uint32_t k : s.exported) {
                    for (int d = 0; d < 3; ++d) out[d] = x[k][d];
                    for (int d = 0; d < 3; ++d) out[3 + d] = v[k][d];
                    for (int d = 0; d < 3; ++d) out[6 + d] = w[k][d];
                    out += exported_doubles;
                }
            }
            barrier_.arrive_and_wait();
            // All the owners' lines asked for at once, so that they cross between the cores side by side.
            for (const ghost_source& g : s.ghosts) {
                const double* in = slabs[g.owner].exports.data() + g.offset;
                __builtin_prefetch(in);
                __builtin_prefetch(in + exported_doubles - 1);
            }
#if AGGLO_DETAIL_AVX2_VEC3
            if (detail::avx2_runs()) {
                import_ghosts_avx2(s, x.data()->data(), v.data()->data(), w.data()->data());
                return;
            }
#endif
            for (const ghost_source& g : s.ghosts) {
                const double* in = slabs[g.owner].exports.data() + g.offset;
                for (int d = 0; d < 3; ++d) x[g.local][d] = in[d];
                for (int d = 0; d < 3; ++d) v[g.local][d] = in[3 + d];
                for (int d = 0; d < 3; ++d) w[g.local][d] = in[6 + d];
            }
        }
#if AGGLO_DETAIL_AVX2_VEC3
        [[gnu::target("avx2")]] void import_ghosts_avx2(const slab& s, double* x, double* v, double* w) const {
            for (const ghost_source& g : s.ghosts)
                detail::unpack_vec3_triple(slabs[g.owner].exports.data() + g.offset, x, v, w, g.local);
        }
#endif
        void do_job(std::size_t t) {
            try {
                job_(t);
            } catch (...) {
                slabs[t].failure = std::current_exception();
            }
            barrier_.arrive_and_wait();
        }
        void check(std::size_t t) {
            slab& s = slabs[t];
            const particle_state<true>& p = s.scene->state_;
            const std::vector<std::uint8_t>& owned = s.scene->wall_force_from_;
            // x * 0 is 0 for every finite x and NaN otherwise: one sum answers for all components.
            double poison = 0.0, kinetic = 0.0;
            for (std::size_t k = 0; k < p.size(); ++k) {
                for (const vec3* field : {&p.positions()[k], &p.velocities()[k], &p.forces()[k],
                                          &p.angular_velocities()[k], &p.torques()[k]})
                    poison += field->sum() * 0.0;
                if (owned[k] == 0) continue;
                const double im = p.inverse_masses()[k], ii = p.inverse_inertias()[k];
                if (im > 0.0) kinetic += 0.5 * p.velocities()[k].squaredNorm() / im;
                if (ii > 0.0) kinetic += 0.5 * p.angular_velocities()[k].squaredNorm() / ii;
            }
            s.kinetic = kinetic;
            s.finite = poison == 0.0;
            barrier_.arrive_and_wait();
        }

        enum class task : std::uint8_t { step, check, job };
        task next_ = task::step;  // what the workers do past the next start
        std::function<void(std::size_t)> job_;
        mutable detail::spin_barrier barrier_;
        std::vector<std::thread> workers_;
        std::atomic<bool> stopping_{false};
    };

    std::span<const bond_break> step_on_slabs() {
        decomposition& d = *slabs_;
        d.wait_idle();
        bool split_due = false;
        for (const slab& s : d.slabs) split_due = split_due || s.split_due;
        if (split_due) {
            gather_particles();
            gather_bonds();
            gather_ledger();
            split(slab_touching_pairs(), slab_wall_histories());
        }
        for (slab& s : d.slabs)
            for (std::size_t w = 0; w < walls_.size(); ++w) s.scene->walls_[w].set_velocity(walls_[w].velocity());
        const std::size_t logged = bonds_.breaks().size();
        d.step();
        for (const slab& s : d.slabs)
            if (s.failure) std::rethrow_exception(s.failure);
        for (std::size_t w = 0; w < walls_.size(); ++w) {
            std::array<fixed_point_sum, 3> sums{};
            for (const slab& s : d.slabs)
                for (int c = 0; c < 3; ++c) sums[c].add(s.scene->walls_[w].force_sums()[c]);
            walls_[w].record_step(sums, dt());
            walls_[w].advance(dt());
        }
        merge_breaks();
        const leapfrog& clock = d.slabs.front().scene->integrator_;
        integrator_.restore(clock.time(), clock.steps(), clock.previous_dt());
        d.particles_stale = d.bonds_stale = d.ledger_stale = d.contacts_stale = true;
        if (integrator_.steps() == 1) {
            gather_ledger();
            account_.open();
        }
        return bonds_.breaks().subspan(logged);
    }

    // Each slab's breaks of bonds whose first particle it owns, in bond order, logged in the whole scene's bonds.
    void merge_breaks() {
        using access = detail::bond_state_access;
        decomposition& d = *slabs_;
        merged_.clear();
        for (std::size_t t = 0; t < d.slabs.size(); ++t) {
            slab& s = d.slabs[t];
            const std::span<const bond_break> log = access::log(s.scene->bonds_);
            for (const bond_break& b : log.subspan(s.breaks_seen)) {
                const std::uint32_t i = s.global[b.i], j = s.global[b.j];
                if (d.owner[i] != t) continue;
                bond_break whole = b;
                whole.i = i;
                whole.j = j;
                merged_.push_back(whole);
            }
            s.breaks_seen = log.size();
        }
        if (merged_.empty()) return;
        std::sort(merged_.begin(), merged_.end(), [](const bond_break& a, const bond_break& b) { return a.bond < b.bond; });
        merged_at_.clear();
        std::size_t k = 0;
        for (const bond_break& b : merged_) {
            while (bonds_.original_index(k) != b.bond) ++k;
            merged_at_.push_back(k);
        }
        access::apply_breaks_from(bonds_, merged_at_, merged_);
    }

    void gather_particles() {
        if (!slabs_ || !slabs_->particles_stale) return;
        slabs_->wait_idle();
        auto x = state_.positions();
        auto v = state_.velocities();
        auto f = state_.forces();
        auto w = state_.angular_velocities();
        auto t = state_.torques();
        for (std::size_t n = 0; n < slabs_->slabs.size(); ++n) {
            const slab& s = slabs_->slabs[n];
            const particle_state<true>& p = s.scene->state_;
            for (std::size_t k = 0; k < s.global.size(); ++k) {
                const std::uint32_t g = s.global[k];
                if (slabs_->owner[g] != n) continue;
                x[g] = p.positions()[k];
                v[g] = p.velocities()[k];
                f[g] = p.forces()[k];
                w[g] = p.angular_velocities()[k];
                t[g] = p.torques()[k];
            }
        }
        slabs_->particles_stale = false;
    }
    // The loads of every intact bond from the slab that owns its first particle.
    void gather_bonds() {
        if (!slabs_ || !slabs_->bonds_stale) return;
        slabs_->wait_idle();
        using access = detail::bond_state_access;
        for (std::size_t n = 0; n < slabs_->slabs.size(); ++n) {
            const slab& s = slabs_->slabs[n];
            const bond_state& local = s.scene->bonds_;
            std::size_t k = 0;
            for (std::size_t b = 0; b < local.size(); ++b) {
                if (slabs_->owner[s.global[local.first(b)]] != n) continue;
                while (bonds_.original_index(k) != local.original_index(b)) ++k;
                access::copy_evolving(local, b, bonds_, k);
            }
        }
        slabs_->bonds_stale = false;
    }
    void gather_ledger() {
        if (!slabs_ || !slabs_->ledger_stale) return;
        slabs_->wait_idle();
        contact_energy_ledger& whole = account_.ledger();
        whole.particles.resize(state_.size());
        whole.storing.resize(state_.size(), 1);
        for (std::size_t n = 0; n < slabs_->slabs.size(); ++n) {
            const slab& s = slabs_->slabs[n];
            const contact_energy_ledger& part = s.scene->account_.ledger();
            for (std::size_t k = 0; k < part.particles.size(); ++k) {
                const std::uint32_t g = s.global[k];
                if (slabs_->owner[g] != n) continue;
                whole.particles[g] = part.particles[k];
                whole.storing[g] = part.storing[k];
            }
        }
        slabs_->ledger_stale = false;
    }
    // The whole scene's pair and wall lists, built at its positions, with the histories of the slabs' contacts.
    void gather_contacts() {
        if (!slabs_ || !slabs_->contacts_stale) return;
        gather_particles();
        pairs_.rebuild(state_.positions(), state_.radii());
        wall_contacts_.rebuild(state_.positions(), state_.radii(), std::span<const plane_wall>(walls_));
        set_histories(slab_touching_pairs(), slab_wall_histories());
        slabs_->contacts_stale = false;
    }
    // Into lists built at the present positions.
    void set_histories(const std::vector<keyed_history>& touching, const std::vector<keyed_history>& on_walls) {
        for (const keyed_history& e : touching) {
            const std::size_t k = pairs_.find(e.i, e.j);
            if (k >= pairs_.size()) throw error("bonded_dem: a contact is missing from the pair list");
            if constexpr (pair_list<history>::stores_history) pairs_.history(k) = e.h;
            pairs_.set_in_contact(k, true);
        }
        if constexpr (pair_list<history>::stores_history)
            for (const keyed_history& e : on_walls) {
                const auto particles = wall_contacts_.particles(e.i);
                const auto it = std::lower_bound(particles.begin(), particles.end(), e.j);
                if (it != particles.end() && *it == e.j)
                    wall_contacts_.history(e.i, static_cast<std::size_t>(it - particles.begin())) = e.h;
            }
    }
    // The touching pairs of the slabs whose first particle each owns, and their wall contacts, by whole-scene index.
    std::vector<keyed_history> slab_touching_pairs() {
        slabs_->wait_idle();
        std::vector<keyed_history> out;
        for (std::size_t n = 0; n < slabs_->slabs.size(); ++n) {
            slab& s = slabs_->slabs[n];
            auto& list = s.scene->pairs_;
            for (std::size_t k = 0; k < list.size(); ++k) {
                const std::uint32_t i = s.global[list[k].i];
                if (!list.in_contact(k) || slabs_->owner[i] != n) continue;
                keyed_history e{i, s.global[list[k].j], history{}};
                if constexpr (pair_list<history>::stores_history) e.h = list.history(k);
                out.push_back(e);
            }
        }
        return out;
    }
    std::vector<keyed_history> slab_wall_histories() {
        std::vector<keyed_history> out;
        if constexpr (pair_list<history>::stores_history) {
            slabs_->wait_idle();
            for (std::size_t n = 0; n < slabs_->slabs.size(); ++n) {
                slab& s = slabs_->slabs[n];
                auto& list = s.scene->wall_contacts_;
                for (std::size_t w = 0; w < list.wall_count(); ++w) {
                    const auto particles = list.particles(w);
                    for (std::size_t k = 0; k < particles.size(); ++k) {
                        const std::uint32_t i = s.global[particles[k]];
                        if (slabs_->owner[i] == n)
                            out.push_back({static_cast<std::uint32_t>(w), i, list.history(w, k)});
                    }
                }
            }
        }
        return out;
    }
    // The same from the whole scene's lists (after reading a checkpoint into them).
    std::vector<keyed_history> touching_pairs() const {
        std::vector<keyed_history> out;
        for (std::size_t k = 0; k < pairs_.size(); ++k) {
            if (!pairs_.in_contact(k)) continue;
            keyed_history e{pairs_[k].i, pairs_[k].j, history{}};
            if constexpr (pair_list<history>::stores_history) e.h = pairs_.history(k);
            out.push_back(e);
        }
        return out;
    }
    std::vector<keyed_history> wall_histories() {
        std::vector<keyed_history> out;
        if constexpr (pair_list<history>::stores_history)
            for (std::size_t w = 0; w < wall_contacts_.wall_count(); ++w) {
                const auto particles = wall_contacts_.particles(w);
                for (std::size_t k = 0; k < particles.size(); ++k)
                    out.push_back({static_cast<std::uint32_t>(w), particles[k], wall_contacts_.history(w, k)});
            }
        return out;
    }

    // Every particle's ghost allowance for a new split (ghost_allowance2_), from the positions at the last one; the
    // particles it widens (see ghost_allowance_skins). A widened particle's gap to its ghost_neighbours-th nearest
    // (a pass over all particles: a few dozen passes per split at most) is shortened by a relative 1e-9, so that the
    // bound holds in floating point.
    std::vector<std::uint32_t> choose_ghost_allowances(std::span<const index_pair> near) {
        const std::size_t n = state_.size();
        const auto x = state_.positions();
        const auto r = state_.radii();
        const double common = ghost_skins_ * options_.skin;
        std::vector<std::pair<double, std::uint32_t>> moved;
        if (split_positions_.size() == n)
            for (std::size_t i = 0; i < n; ++i) {
                const double d2 = (x[i] - split_positions_[i]).squaredNorm();
                if (d2 > options_.skin * options_.skin) moved.emplace_back(d2, static_cast<std::uint32_t>(i));
            }
        // One with ghost_neighbours others within the common allowance's reach is not widened: its gap to the
        // farthest of them is below twice the common allowance.
        std::vector<std::uint32_t> neighbours(n, 0);
        for (const index_pair& p : near) {
            ++neighbours[p.i];
            ++neighbours[p.j];
        }
        std::erase_if(moved, [&](const auto& m) { return neighbours[m.second] >= ghost_neighbours; });
        const std::size_t kept = std::min(max_widened_ghosts, moved.size());
        std::partial_sort(moved.begin(), moved.begin() + static_cast<std::ptrdiff_t>(kept), moved.end(),
                          [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
        ghost_allowance2_.assign(n, common * common);
        std::vector<std::uint32_t> widened;
        std::vector<double> gaps;
        for (std::size_t k = 0; k < kept; ++k) {
            const std::uint32_t a = moved[k].second;
            gaps.clear();
            for (std::size_t b = 0; b < n; ++b)
                if (b != a) gaps.push_back((x[a] - x[b]).norm() - r[a] - r[b]);
            if (gaps.size() < ghost_neighbours) continue;
            const auto nth = gaps.begin() + static_cast<std::ptrdiff_t>(ghost_neighbours - 1);
            std::nth_element(gaps.begin(), nth, gaps.end());
            const double own = 0.5 * *nth * (1.0 - 1e-9);
            if (!(own > common)) continue;
            ghost_allowance2_[a] = own * own;
            widened.push_back(a);
        }
        split_positions_.assign(x.begin(), x.end());
        return widened;
    }

    // Splits the whole scene (its views up to date) into slabs of equal counts along its longest axis, with their
    // ghosts, bonds, lists (holding `touching` and `on_walls`' histories), clocks and energy ledgers.
    void split(const std::vector<keyed_history>& touching, const std::vector<keyed_history>& on_walls) {
        decomposition& d = *slabs_;
        d.wait_idle();
        ++d.splits;
        const std::size_t n = state_.size(), count = options_.threads;
        const auto x = state_.positions();
        const auto r = state_.radii();
        vec3 lo = x[0], hi = x[0];
        for (const vec3& p : x) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        int axis = 0;
        (hi - lo).maxCoeff(&axis);
        std::vector<std::uint32_t> order(n);
        std::iota(order.begin(), order.end(), 0U);
        std::stable_sort(order.begin(), order.end(),
                         [&](std::uint32_t a, std::uint32_t b) { return x[a][axis] < x[b][axis]; });
        d.owner.resize(n);
        for (std::size_t rank = 0; rank < n; ++rank) d.owner[order[rank]] = static_cast<std::uint32_t>(rank * count / n);
        const std::uint64_t since = steps() - last_split_;
        if (d.splits > 1 && since < quick_split) ghost_skins_ = std::min(2.0 * ghost_skins_, widest_ghost_allowance_skins);
        if (since > slow_split) ghost_skins_ = std::max(0.5 * ghost_skins_, ghost_allowance_skins);
        last_split_ = steps();
        pair_list<> reach(2.0 * ghost_skins_ * options_.skin);
        reach.rebuild(x, r);
        const std::vector<std::uint32_t> widened = choose_ghost_allowances(reach.pairs());

        std::vector<std::vector<std::uint8_t>> needed(count, std::vector<std::uint8_t>(n, 0));
        for (std::size_t p = 0; p < n; ++p) needed[d.owner[p]][p] = 1;
        const auto link = [&](std::size_t i, std::size_t j) {
            needed[d.owner[i]][j] = 1;
            needed[d.owner[j]][i] = 1;
        };
        for (std::size_t k = 0; k < bonds_.size(); ++k) link(bonds_.first(k), bonds_.second(k));
        for (const index_pair& p : reach.pairs()) link(p.i, p.j);
        for (const std::uint32_t a : widened)
            for (std::size_t b = 0; b < n; ++b) {
                const double reach_ab = r[a] + r[b] + std::sqrt(ghost_allowance2_[a]) + std::sqrt(ghost_allowance2_[b]);
                if (b != a && (x[a] - x[b]).squaredNorm() < reach_ab * reach_ab) link(a, b);
            }

        d.slabs.clear();
        d.slabs.resize(count);
        for (std::size_t t = 0; t < count; ++t)
            for (std::size_t p = 0; p < n; ++p)
                if (needed[t][p] != 0) d.slabs[t].global.push_back(static_cast<std::uint32_t>(p));
        // A particle is exported once, whichever slabs hold it as a ghost; its owner's buffer lists it in order.
        std::vector<std::uint32_t> export_offset(n, std::numeric_limits<std::uint32_t>::max());
        for (std::size_t t = 0; t < count; ++t)
            for (const std::uint32_t g : d.slabs[t].global)
                if (d.owner[g] != t && export_offset[g] == std::numeric_limits<std::uint32_t>::max()) {
                    slab& o = d.slabs[d.owner[g]];
                    export_offset[g] = static_cast<std::uint32_t>(exported_doubles * o.exported.size());
                    o.exported.push_back(g);
                }
        for (std::size_t t = 0; t < count; ++t) {
            slab& s = d.slabs[t];
            // The owner's exports by whole-scene index, turned into its own scene's indices.
            for (std::uint32_t& g : s.exported)
                g = static_cast<std::uint32_t>(std::lower_bound(s.global.begin(), s.global.end(), g) - s.global.begin());
            for (std::size_t k = 0; k < s.global.size(); ++k) {
                const std::uint32_t g = s.global[k];
                if (d.owner[g] != t) s.ghosts.push_back({static_cast<std::uint32_t>(k), d.owner[g], export_offset[g]});
            }
            std::sort(s.ghosts.begin(), s.ghosts.end(), [](const ghost_source& a, const ghost_source& b) {
                return a.owner != b.owner ? a.owner < b.owner : a.offset < b.offset;
            });
        }
        // Each slab's scene built on the thread that steps it, so that its arrays start in that core's cache.
        d.for_each_slab([&](std::size_t t) { build_slab(t, needed[t], touching, on_walls); });
        d.particles_stale = d.bonds_stale = d.ledger_stale = false;
        d.contacts_stale = true;
    }

    // Slab t's scene from the whole scene's views: `needed` flags its particles (its global list already made).
    void build_slab(std::size_t t, const std::vector<std::uint8_t>& needed, const std::vector<keyed_history>& touching,
                    const std::vector<keyed_history>& on_walls) {
        decomposition& d = *slabs_;
        slab& s = d.slabs[t];
        const std::size_t n = state_.size(), m = s.global.size();
        const auto x = state_.positions();
        std::vector<std::uint32_t> local_of(n);
        for (std::size_t k = 0; k < m; ++k) local_of[s.global[k]] = static_cast<std::uint32_t>(k);
        particle_state<true> part;
        part.resize(m);
        for (std::size_t k = 0; k < m; ++k) {
            const std::uint32_t g = s.global[k];
            part.positions()[k] = x[g];
            part.velocities()[k] = state_.velocities()[g];
            part.forces()[k] = state_.forces()[g];
            part.inverse_masses()[k] = state_.inverse_masses()[g];
            part.radii()[k] = state_.radii()[g];
            part.angular_velocities()[k] = state_.angular_velocities()[g];
            part.torques()[k] = state_.torques()[g];
            part.inverse_inertias()[k] = state_.inverse_inertias()[g];
        }
        std::vector<std::size_t> kept;
        for (std::size_t k = 0; k < bonds_.size(); ++k)
            if (d.owner[bonds_.first(k)] == t || d.owner[bonds_.second(k)] == t) kept.push_back(k);
        bonded_dem_options one_thread = options_;
        one_thread.threads = 1;
        s.scene = std::make_unique<bonded_dem>(std::move(part), materials_, walls_,
                                               detail::bond_state_access::subset(bonds_, kept, local_of), one_thread,
                                               law_, bond_law_);
        bonded_dem& scene = *s.scene;
        scene.integrator_.set_dt(dt());
        scene.integrator_.restore(time(), steps(), integrator_.previous_dt());
        scene.wall_force_from_.assign(m, 0);
        s.anchors.resize(m);
        s.allowance2.resize(m);
        for (std::size_t k = 0; k < m; ++k) {
            const std::uint32_t g = s.global[k];
            const bool owned = d.owner[g] == t;
            scene.wall_force_from_[k] = owned ? 1 : 0;
            s.anchors[k] = x[g];
            s.allowance2[k] = owned ? ghost_allowance2_[g] : std::numeric_limits<double>::infinity();
        }
        // A contact of two ghosts would only move ghosts, which the import overwrites: listed, their pairs were a
        // fifth of a slab's candidates before the breakage (13 to 24 % at four splits of the main job).
        scene.pairs_.list_only_pairs_of(scene.wall_force_from_);
        scene.pairs_.rebuild(scene.state_.positions(), scene.state_.radii());
        s.least_allowance2 = m > 0 ? *std::min_element(s.allowance2.begin(), s.allowance2.end()) : 0.0;
        std::vector<keyed_history> mine, mine_on_walls;
        for (const keyed_history& e : touching)
            if (needed[e.i] != 0 && needed[e.j] != 0 && (d.owner[e.i] == t || d.owner[e.j] == t))
                mine.push_back({local_of[e.i], local_of[e.j], e.h});
        for (const keyed_history& e : on_walls)
            if (needed[e.j] != 0) mine_on_walls.push_back({e.i, local_of[e.j], e.h});
        scene.set_histories(mine, mine_on_walls);
        const contact_energy_ledger& whole = account_.ledger();
        if (!whole.particles.empty()) {
            contact_energy_ledger& part_ledger = scene.account_.ledger();
            part_ledger.particles.assign(m, {});
            part_ledger.storing.assign(m, 0);
            for (std::size_t k = 0; k < m; ++k) {
                if (d.owner[s.global[k]] != t) continue;
                part_ledger.particles[k] = whole.particles[s.global[k]];
                part_ledger.storing[k] = whole.storing[s.global[k]];
            }
        }
        s.exports.resize(exported_doubles * s.exported.size());
    }

    bonded_dem_options options_;
    Law law_;
    BondLaw bond_law_;
    material_table materials_;
    particle_state<true> state_;
    std::vector<plane_wall> walls_;
    pair_list<history> pairs_;
    wall_contact_list<history> wall_contacts_;
    bond_state bonds_;
    leapfrog integrator_;
    energy_account account_;
    dissipative_contact_terms dissipative_;  // this step's dissipative contact forces, per particle
    std::unique_ptr<thread_pool> pool_;      // options_.threads > 1, not decomposable() only
    bond_thread_workspace bond_workspace_;
    contact_thread_workspace contact_workspace_;
    std::size_t breaks_booked_ = 0;
    std::vector<std::uint8_t> wall_force_from_;  // a slab's scene: its owned particles
    std::unique_ptr<decomposition> slabs_;       // options_.threads > 1 and decomposable() only
    std::vector<vec3> split_positions_;          // at the last split, m
    double ghost_skins_ = ghost_allowance_skins;  // the common ghost allowance now, in skins
    std::uint64_t last_split_ = 0;                // the step of the last split
    std::vector<double> ghost_allowance2_;       // of the last split, m^2
    std::vector<bond_break> merged_;             // merge_breaks()'s workspace
    std::vector<std::size_t> merged_at_;
};

}  // namespace agglo

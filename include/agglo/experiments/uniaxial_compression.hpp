// Uniaxial compression of one bonded agglomerate between two plane walls (paper section 2.2) with detection of its
// primary breakage from the microstructure (section 2.3) and the measures of section 3.
//
// The scene: particles of one material (glass) joined by solid bonds (bonded-particle model, binder material), a
// fixed lower wall touching the lowest particle and an upper wall touching the highest one, moving down at constant
// speed; the contact law (a compile-time parameter, MUSEN's Hertz-Mindlin with constant rolling torque by default)
// acts between particles (beside an intact bond too, by default: bonded_contact_model) and with the walls. Leapfrog
// integration with dt = dt_fraction x the smallest Rayleigh time, or (time_step_rule::stiffness) dt_fraction x the
// stiffness-based step of the bonds and contacts acting now (integrate/stiffness_timestep.hpp), recomputed every
// stiffness_interval steps as the load stiffens the contacts. The run stops at max_deformation of the initial
// height, or, when asked, a margin after the primary breakage; a run that blows up is stopped with the cause
// (integrate/stability_guard.hpp, every 10 steps).
//
// Breakage (fragments/breakage_monitor.hpp): after every step in which bonds broke, the fragments over the intact
// bonds are found by union-find and the paper's criterion is evaluated (fragments/breakage_criterion.hpp). The first
// time it holds is the primary breakage, dated like the break log by the positions the bonds broke on (the start of
// the step); the maximum wall force up to it is tracked every step (not only at output times), and the breakage
// energy is the wall work up to that moment.
//
// The constant rolling torque is capped at I |w| / tau for each particle (forces/rolling_chatter_mean.hpp), tau the
// step by default: the torque may stop a spin within one step but never reverse it. Integrated without the cap, a
// slowly turning particle's spin flips sign every step (the chatter, docs/accuracy.md); MUSEN 1.74.2, run on the
// same agglomerates at the paper's step, follows the capped law to 1 % and not the chattering one
// (docs/design.md, "Rolling"), so the cap is the default and the chattering law an option (rolling_chatter).
// agglo-study --fast caps at the paper's step scaled with its faster wall, so that each particle feels the rolling
// resistance it felt at the paper's settings.
//
// Options beyond the paper's model, off by default: Cundall's local damping (forces/local_damping.hpp).
//
// Energy (forces/energy_account.hpp): wall work (+ the energy of contacts switched on at an overlap, see
// bonded_contact_model) = kinetic + elastic (contacts and bonds) + dissipated (contact and local damping, friction,
// rolling, bond damping) + the elastic energy released by broken bonds; energy_balance_error() is the relative
// residual. The contact losses are the work the dissipative forces did with the mid-step velocities
// (forces/midpoint_work.hpp), what the scheme really removed.
//
// Cost per step: O(N) integration and list checks, O(contacts) and O(bonds) forces; O(N + bonds) per step with breaks.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/thread_pool.hpp"
#include "agglo/experiments/compression_params.hpp"
#include "agglo/experiments/dem_checkpoint.hpp"
#include "agglo/forces/bond_forces.hpp"
#include "agglo/forces/contact_forces.hpp"
#include "agglo/forces/energy_account.hpp"
#include "agglo/forces/local_damping.hpp"
#include "agglo/forces/rolling_chatter_mean.hpp"
#include "agglo/fragments/breakage_monitor.hpp"
#include "agglo/fragments/fragments.hpp"
#include "agglo/integrate/leapfrog.hpp"
#include "agglo/integrate/stability_guard.hpp"
#include "agglo/integrate/stiffness_timestep.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/io/binary_archive.hpp"
#include "agglo/io/checksum.hpp"
#include "agglo/spatial/pair_list.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

// Law: the contact law; BondLaw: the bond law (forces/bond_forces.hpp, chunked_bond_law), the solid bond unless a
// user's is given.
template <class Law = musen_hertz_mindlin, class BondLaw = solid_bond>
class uniaxial_compression {
public:
    using history = history_of<Law>;
    // The most steps a run may need: 18000 times the paper's settings (5.5e6 steps to 35 % for the default
    // agglomerate), five months on one core for its 1246 particles at the 1.08e7 particle-steps/s of
    // docs/design.md. A step count beyond it is a mistaken option, not a run anyone waits for.
    static constexpr double max_steps = 1e11;

    // The bond law from params.binder.
    uniaxial_compression(const sphere_packing& spheres, const bond_set& bonds, const compression_params& params,
                         Law law = {})
        requires std::constructible_from<BondLaw, const solid_bond_parameters&>
        : uniaxial_compression(spheres, bonds, params, law, BondLaw(params.binder)) {}

    // A bond law of the user's own; params.binder is still checked, and its strengths name the scene's binder.
    uniaxial_compression(const sphere_packing& spheres, const bond_set& bonds, const compression_params& params, Law law,
                         BondLaw bond_law)
        : params_(params), law_(law), bond_law_(bond_law), pairs_(1.0), wall_contacts_(1.0) {
        params_.validate();
        if (params_.threads > 1) pool_ = std::make_unique<thread_pool>(params_.threads);
        if (!std::is_same_v<typename Law::rolling_type, constant_torque_rolling> && params_.rolling_chatter_step != 0.0)
            throw invalid_parameter("rolling_chatter_step", params_.rolling_chatter_step,
                                    "0 (the cap belongs to the constant rolling torque, not to this law)");
        if (!std::is_same_v<typename Law::rolling_type, constant_torque_rolling> && params_.rolling_chatter)
            throw invalid_parameter("rolling_chatter", "the chatter is the constant rolling torque's, not this law's");
        if (spheres.size() < 2) throw invalid_parameter("particles", static_cast<double>(spheres.size()), "[2, inf)");
        state_ = particle_state<true>(spheres, params_.particle.density);
        materials_ = material_table(params_.particle, params_.particle_particle);
        const material_id wall_material = materials_.add(params_.wall, params_.particle_wall);
        materials_.set_interaction(0, wall_material, params_.particle_wall);

        double r_min = std::numeric_limits<double>::infinity(), z_lo = r_min, z_hi = -r_min;
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            r_min = std::min(r_min, spheres.radii[i]);
            z_lo = std::min(z_lo, spheres.centres[i].z() - spheres.radii[i]);
            z_hi = std::max(z_hi, spheres.centres[i].z() + spheres.radii[i]);
            particle_volume_ += sphere_volume(spheres.radii[i]);
        }
        initial_height_ = z_hi - z_lo;
        mass_ = params_.particle.density * particle_volume_;
        walls_.emplace_back(vec3(0, 0, z_lo), vec3::UnitZ(), wall_material);
        walls_.emplace_back(vec3(0, 0, z_hi), -vec3::UnitZ(), wall_material, vec3(0, 0, -params_.wall_speed));

        r_min_ = r_min;
        const double skin = params_.skin_fraction * r_min;
        pairs_ = pair_list<history>(skin);
        wall_contacts_ = wall_contact_list<history>(skin);
        bonds_ = bond_state(spheres, bonds);
        if (params_.bonded_contacts == bonded_contact_model::excluded)
            for (const bond& b : bonds) pairs_.exclude(b.i, b.j);
        monitor_ = breakage_monitor(bonds, particle_volume_, params_.criterion, params_.thick_bond_radius);
        rayleigh_time_ = agglo::rayleigh_time(params_.particle, r_min);
        integrator_ = leapfrog(params_.dt_fraction * rayleigh_time_);
        if (params_.time_step == time_step_rule::stiffness) update_time_step();
        // Refused at once rather than run for ever: the steps to max_deformation at the first step's length.
        const double steps_needed = params_.max_deformation * initial_height_ / (wall_speed() * dt());
        if (!(steps_needed <= max_steps)) {
            const auto two_digits = [](double v) {
                char buffer[32];
                return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 2).ptr);
            };
            throw invalid_parameter("dt_fraction", detail::format_number(params_.dt_fraction) + " gives a step of " +
                                                       two_digits(dt()) + " s, which needs about " +
                                                       two_digits(steps_needed) + " steps to max_deformation, more " +
                                                       "than the " + two_digits(max_steps) + " a run may take");
        }
        samples_.push_back(compression_sample{});
        next_output_ = params_.output_interval;
    }

    // One DEM step, with breakage detection and recording.
    void step() {
        bool any_break = false;
        // Bonds break on the positions at the start of the step: that moment is the breakage, as in the break log.
        const double time_before = integrator_.time(), work_before = wall_work();
        if (params_.time_step == time_step_rule::stiffness && integrator_.steps() % stiffness_interval == 0 &&
            integrator_.steps() > 0)
            update_time_step();
        const double kick = integrator_.kick();
        agglo::contact_energy step_energy;
        dissipative_.reset(state_.size());
        integrator_.step(state_, [&](particle_state<true>& s) {
            contact_options options{dt()};
            options.dissipative = &dissipative_;
            options.pool = pool_.get();
            options.workspace = &contact_workspace_;
            const auto between = accumulate_contact_forces(s, law_, pairs_, materials_, options);
            const auto on_walls =
                accumulate_wall_forces(s, law_, std::span<plane_wall>(walls_), wall_contacts_, materials_, options);
            step_energy = between.energy + on_walls.energy;
            if constexpr (std::is_same_v<typename Law::rolling_type, constant_torque_rolling>)
                if (!params_.rolling_chatter)
                    // At the step itself the cap is the kick, which the spin is advanced by: under the stiffness
                    // rule it differs from the step after a change, and a cap at the step would then reverse spins.
                    cap_rolling_torque_at_chatter_mean(
                        s, params_.rolling_chatter_step > 0.0 ? params_.rolling_chatter_step * rayleigh_time_ : kick,
                        dissipative_);
            const auto bonded =
                accumulate_bond_forces(s, bonds_, bond_law_, integrator_.time(), dt(), pool_.get(), &bond_workspace_);
            if (params_.bonded_contacts == bonded_contact_model::excluded)
                for (const bond_break& b : bonded.broken)
                    pairs_.include(static_cast<std::uint32_t>(b.i), static_cast<std::uint32_t>(b.j));
            any_break = !bonded.broken.empty();
            if (params_.local_damping > 0.0) apply_local_damping(s, params_.local_damping, kick, dissipative_);
        });
        // The losses the dissipative forces really caused in this step (forces/midpoint_work.hpp).
        const midpoint_losses losses =
            contact_losses_midpoint(state_, dissipative_, dt(), kick,
                                    step_energy.rolling_elastic - account_.contacts().rolling_elastic);
        step_energy.damping_loss = losses.damping;
        step_energy.friction_loss = losses.slip;
        step_energy.rolling_loss = losses.rolling;
        account_.add_step(step_energy, integrator_.steps());
        for (plane_wall& w : walls_) w.advance(dt());
        if (any_break && params_.bonded_contacts == bonded_contact_model::excluded) book_contact_activation();

        monitor_.after_step(state_, bonds_, upper_force(), {time_before, wall_speed() * time_before, work_before},
                            integrator_.steps());
        if (integrator_.steps() % guard_interval == 0) check_stability();
        if (integrator_.time() + 0.5 * dt() >= next_output_) {
            record_sample();
            next_output_ += params_.output_interval;
        }
    }

    [[nodiscard]] bool finished() const noexcept {
        const double d = displacement();
        if (d >= params_.max_deformation * initial_height_) return true;
        const primary_breakage& b = monitor_.breakage();
        return params_.stop_after_break && b.detected && d >= b.displacement + params_.stop_margin * initial_height_;
    }

    // Runs to the end; `progress(*this)` is called after every recorded sample.
    template <class Progress>
    void run(Progress&& progress) {
        std::size_t seen = samples_.size();
        while (!finished()) {
            step();
            if (samples_.size() != seen) {
                seen = samples_.size();
                progress(*this);
            }
        }
        if (samples_.back().time < integrator_.time()) record_sample();
    }
    void run() {
        run([](const uniaxial_compression&) {});
    }

    // Fraction of the planned displacement done, [0, 1].
    [[nodiscard]] double progress_fraction() const noexcept {
        const primary_breakage& b = monitor_.breakage();
        const double target = params_.stop_after_break && b.detected
                                  ? std::min(params_.max_deformation,
                                             b.displacement / initial_height_ + params_.stop_margin)
                                  : params_.max_deformation;
        return std::min(1.0, displacement() / (target * initial_height_));
    }

    [[nodiscard]] double displacement() const noexcept { return wall_speed() * integrator_.time(); }
    // The upper wall's speed, m/s, read from the wall itself (the one place it is held once the run is built).
    [[nodiscard]] double wall_speed() const noexcept { return -walls_[1].velocity().z(); }
    [[nodiscard]] double upper_force() const noexcept { return -walls_[1].force().dot(walls_[1].normal()); }
    [[nodiscard]] double lower_force() const noexcept { return -walls_[0].force().dot(walls_[0].normal()); }
    [[nodiscard]] double wall_work() const noexcept { return walls_[0].work() + walls_[1].work(); }
    [[nodiscard]] double kinetic_energy() const {
        double e = 0.0;
        const auto v = state_.velocities();
        const auto w = state_.angular_velocities();
        const auto im = state_.inverse_masses();
        const auto ii = state_.inverse_inertias();
        for (std::size_t i = 0; i < state_.size(); ++i)
            e += 0.5 * (v[i].squaredNorm() / im[i] + w[i].squaredNorm() / ii[i]);
        return e;
    }
    // Energy now (kinetic, stored, dissipated, released) minus what was there at the start and what the walls put in;
    // energy_balance_error() divides it by the wall work.
    [[nodiscard]] double energy_balance_residual() const {
        return account_.residual(kinetic_energy(), state_.positions(), bonds_, bond_law_, wall_work());
    }
    // Elastic energy of contacts switched on by bond breaks at an existing overlap (bonded_contact_model::excluded).
    [[nodiscard]] double contact_activation_energy() const noexcept { return account_.activation(); }
    [[nodiscard]] double energy_balance_error() const {
        const double w = wall_work();
        return w > 0.0 ? std::abs(energy_balance_residual()) / w : 0.0;
    }

    [[nodiscard]] const std::vector<compression_sample>& samples() const noexcept { return samples_; }
    [[nodiscard]] std::span<const bond_break> breaks() const noexcept { return bonds_.breaks(); }
    [[nodiscard]] const primary_breakage& breakage() const noexcept { return monitor_.breakage(); }
    [[nodiscard]] double breakage_energy_per_mass() const noexcept { return breakage().wall_work / mass_; }
    [[nodiscard]] double deformation_at_break() const noexcept { return breakage().displacement / initial_height_; }
    [[nodiscard]] const particle_state<true>& state() const noexcept { return state_; }
    [[nodiscard]] const bond_state& bonds() const noexcept { return bonds_; }
    [[nodiscard]] std::span<const plane_wall> walls() const noexcept { return walls_; }
    // The step the next step() takes, s: the integrator's, the one place it is held (under
    // time_step_rule::stiffness it changes during the run).
    [[nodiscard]] double dt() const noexcept { return integrator_.dt(); }
    // The smallest Rayleigh time of the particles, s: what time_step_rule::rayleigh takes dt_fraction of.
    [[nodiscard]] double rayleigh_time() const noexcept { return rayleigh_time_; }
    [[nodiscard]] double time() const noexcept { return integrator_.time(); }
    [[nodiscard]] std::uint64_t steps() const noexcept { return integrator_.steps(); }
    [[nodiscard]] double initial_height() const noexcept { return initial_height_; }
    [[nodiscard]] double mass() const noexcept { return mass_; }
    [[nodiscard]] double particle_volume() const noexcept { return particle_volume_; }
    [[nodiscard]] std::size_t initial_bonds() const noexcept { return monitor_.initial_bonds(); }
    [[nodiscard]] std::size_t broken_bonds() const noexcept { return monitor_.broken_bonds(); }
    [[nodiscard]] const compression_params& params() const noexcept { return params_; }
    [[nodiscard]] const contact_energy_totals& contact_energy() const noexcept { return account_.contacts(); }

    // The whole state of the run as bytes (io/binary_archive.hpp), sealed by a checksum (io/checksum.hpp).
    // restore() on a run built from the same spheres, bonds and parameters continues exactly where this one was: the
    // same samples, breaks and breakage, bit for bit. Damaged bytes are an error before any value is used.
    [[nodiscard]] std::string checkpoint() const {
        io::binary_writer a;
        a(checkpoint_magic, static_cast<std::uint64_t>(state_.size()), static_cast<std::uint64_t>(initial_bonds()));
        archive_state(a, *const_cast<uniaxial_compression*>(this));
        return io::seal(a.bytes());
    }
    void restore(std::string_view sealed) {
        io::binary_reader a(io::unseal(sealed, "checkpoint"));
        std::uint64_t magic = 0, particles = 0, bonds = 0;
        a(magic, particles, bonds);
        if (magic != checkpoint_magic || particles != state_.size() || bonds != initial_bonds())
            throw error("checkpoint does not belong to this agglomerate and contact law");
        archive_state(a, *this);
        if (!a.at_end()) throw error("checkpoint has trailing data: written by another version");
    }

    // Fragments over the bonds intact now.
    [[nodiscard]] fragment_set current_fragments() const {
        return breakage_monitor::current_fragments(state_, bonds_);
    }

private:
    // "aglocpr6": the version changes with the default law or the layout, so that a checkpoint is never continued
    // under another law or read with another layout (docs/design.md, "Runs that are interrupted").
    static constexpr std::uint64_t checkpoint_magic = 0x61676c6f63707236ULL ^ sizeof(history);

    // The scene (experiments/dem_checkpoint.hpp), then the breakage monitor, the energy account and the record.
    template <class Archive>
    static void archive_state(Archive& a, uniaxial_compression& run) {
        archive_dem_state(a, run.state_, run.integrator_, run.walls_, run.bonds_, run.pairs_, run.wall_contacts_,
                          run.params_.bonded_contacts == bonded_contact_model::excluded);
        a(run.monitor_, run.account_, run.next_output_, run.breaks_booked_, run.samples_);
    }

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

    void record_sample() {
        samples_.push_back({integrator_.time(), displacement(), upper_force(), lower_force(), wall_work(),
                            kinetic_energy(), broken_bonds()});
    }

    // A blow-up stops the run with the cause, never NaN in the outputs: every guard_interval steps the guard
    // (integrate/stability_guard.hpp) checks for non-finite values and kinetic energy above ten times all the energy
    // that entered. Cost: one pass over the particles per guard_interval steps, below 1 % of
    // a step's force work; every 100 steps was too rare: past the limit a stiff binder's modes overflowed first.
    static constexpr std::uint64_t guard_interval = 10;

    // Under time_step_rule::stiffness: the step from the springs acting now, every stiffness_interval steps. Often
    // enough that the wall can only deepen the loaded contacts a little in between (at 1 m/s and 1e-7 s steps, 1 um,
    // against overlaps of micrometres under load), rarely enough to cost a few per cent of the force evaluations.
    // Contacts that form in between have no stiffness yet, so the step is also kept below the critical step of an
    // impact at the fastest closing speed there is (the wall's plus twice the fastest particle's; impact_time_step
    // of the law at the smallest sphere): without it the first steps, taken from the soft bonds alone, let
    // the arriving wall sink into the top sphere. Nor does it exceed the rolling cap's time (rolling_chatter_step).
    static constexpr std::uint64_t stiffness_interval = 10;
    void update_time_step() {
        const double springs = stiffness_time_step(state_, law_, bonds_, bond_law_, pairs_,
                                                   std::span<const plane_wall>(walls_), wall_contacts_, materials_,
                                                   stiffness_);
        double fastest = 0.0;
        for (const auto& v : state_.velocities()) fastest = std::max(fastest, v.squaredNorm());
        const double closing = wall_speed() + 2.0 * std::sqrt(fastest);
        const double m_min = params_.particle.density * sphere_volume(r_min_);
        const double impacts =
            std::min(impact_time_step(law_, materials_(0, 0), 0.5 * r_min_, 0.5 * m_min, closing),
                     impact_time_step(law_, materials_(0, walls_[0].material()), r_min_, m_min, closing));
        double step = params_.dt_fraction * std::min(springs, impacts);
        if (params_.rolling_chatter_step > 0.0) step = std::min(step, params_.rolling_chatter_step * rayleigh_time_);
        integrator_.set_dt(step);
    }
    // No escape radius: a bond that breaks can throw a small particle off at tens of m/s (its elastic energy,
    // sigma_c^2 A L0 / (2 E_b), is about 1e-6 J, on 1e-9 kg), and the paper's default run at the paper's settings
    // carried one past 100 initial heights before its breakage. Such a particle's energy entered through the walls,
    // so the energy bound holds for it; an unstable mode breaks that bound long before it throws anything far.
    void check_stability() const {
        const stability_guard_params p;
        const double available = std::max(0.0, account_.entered(wall_work()));
        try {
            stability_guard(p).check(const_cast<particle_state<true>&>(state_), integrator_.steps(), dt(), available);
        } catch (const numerical_instability& e) {
            throw numerical_instability(std::string("uniaxial compression: ") + e.what() + "; dt_fraction is " +
                                        detail::format_number(params_.dt_fraction) + ": try " +
                                        detail::format_number(0.25 * params_.dt_fraction));
        }
    }

    compression_params params_;
    Law law_;
    BondLaw bond_law_;
    material_table materials_;
    particle_state<true> state_;
    std::vector<plane_wall> walls_;
    pair_list<history> pairs_;
    wall_contact_list<history> wall_contacts_;
    bond_state bonds_;
    breakage_monitor monitor_;
    dissipative_contact_terms dissipative_;  // this step's dissipative contact forces, per particle
    global_stiffness stiffness_;             // workspace of time_step_rule::stiffness
    std::unique_ptr<thread_pool> pool_;      // params_.threads > 1 only
    bond_thread_workspace bond_workspace_;
    contact_thread_workspace contact_workspace_;
    leapfrog integrator_{1.0};
    double rayleigh_time_ = 0.0, r_min_ = 0.0;
    energy_account account_;
    double particle_volume_ = 0.0, mass_ = 0.0, initial_height_ = 0.0;
    double next_output_ = 0.0;
    std::size_t breaks_booked_ = 0;
    std::vector<compression_sample> samples_;
};

}  // namespace agglo

// Uniaxial compression of one bonded agglomerate between two plane walls (paper section 2.2) with detection of its
// primary breakage from the microstructure (section 2.3) and the measures of section 3.
//
// The scene (a bonded_dem, experiments/bonded_dem.hpp, which steps it): particles of one material (glass) joined by
// solid bonds (bonded-particle model, binder material), a fixed lower wall touching the lowest particle and an upper
// wall touching the highest one, moving down at constant speed (or, when asked, at a second speed once the force
// has collapsed: compression_params::collapse_wall_speed); the contact law (a compile-time parameter, MUSEN's
// Hertz-Mindlin with constant rolling torque by default) acts between particles (beside an intact bond too, by
// default: bonded_contact_model) and with the walls. Leapfrog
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
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/bonds/bond_state.hpp"
#include "agglo/bonds/solid_bond.hpp"
#include "agglo/contact/presets.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/experiments/bonded_dem.hpp"
#include "agglo/experiments/compression_params.hpp"
#include "agglo/fragments/breakage_monitor.hpp"
#include "agglo/fragments/fragments.hpp"
#include "agglo/integrate/stiffness_timestep.hpp"
#include "agglo/integrate/timestep.hpp"
#include "agglo/io/binary_archive.hpp"
#include "agglo/io/checksum.hpp"
#include "agglo/walls/plane_wall.hpp"

namespace agglo {

// Law: the contact law; BondLaw: the bond law (forces/bond_forces.hpp, chunked_bond_law), the solid bond unless a
// user's is given.
template <class Law = musen_hertz_mindlin, class BondLaw = solid_bond>
class uniaxial_compression {
public:
    using history = history_of<Law>;
    using scene_type = bonded_dem<Law, BondLaw>;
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
        : params_(checked(params, spheres)),
          extent_(spheres),
          rayleigh_time_(agglo::rayleigh_time(params_.particle, extent_.r_min)),
          scene_(make_scene(spheres, bonds, params_, extent_, rayleigh_time_, law, bond_law)),
          monitor_(bonds, extent_.volume, params_.criterion, params_.thick_bond_radius),
          spheres_(spheres) {
        initial_height_ = extent_.z_hi - extent_.z_lo;
        mass_ = params_.particle.density * extent_.volume;
        if (params_.time_step == time_step_rule::stiffness) update_time_step();
        // Refused at once rather than run for ever: the steps to max_deformation at the first step's length and the
        // slower of the wall's speeds; the slower speed is named if the step alone would do.
        const bool slow_after_collapse =
            params_.collapse_wall_speed > 0.0 && params_.collapse_wall_speed < params_.wall_speed;
        const double slowest = slow_after_collapse ? params_.collapse_wall_speed : params_.wall_speed;
        const double steps_needed = params_.max_deformation * initial_height_ / (slowest * dt());
        if (!(steps_needed <= max_steps)) {
            const auto two_digits = [](double v) {
                char buffer[32];
                return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 2).ptr);
            };
            const std::string too_many = ", which needs about " + two_digits(steps_needed) +
                                         " steps to max_deformation, more than the " + two_digits(max_steps) +
                                         " a run may take";
            if (slow_after_collapse && params_.max_deformation * initial_height_ / (params_.wall_speed * dt()) <= max_steps)
                throw invalid_parameter("collapse_wall_speed", detail::format_number(params_.collapse_wall_speed) +
                                                               " m/s at a step of " + two_digits(dt()) + " s" + too_many);
            throw invalid_parameter("dt_fraction", detail::format_number(params_.dt_fraction) + " gives a step of " +
                                                       two_digits(dt()) + " s" + too_many);
        }
        samples_.push_back(compression_sample{});
        next_output_ = output_interval();
    }

    // One DEM step (bonded_dem::step), with breakage detection and recording.
    void step() {
        // Bonds break on the positions at the start of the step: that moment is the breakage, as in the break log.
        const double time_before = scene_.time(), work_before = wall_work();
        if (params_.time_step == time_step_rule::stiffness && scene_.steps() % stiffness_interval == 0 &&
            scene_.steps() > 0)
            update_time_step();
        (void)scene_.step();
        monitor_.after_step(spheres_, scene_.bond_network(), upper_force(),
                            {time_before, displacement_at(time_before), work_before}, scene_.steps());
        if (scene_.steps() % guard_interval == 0) check_stability();
        if (scene_.time() + 0.5 * dt() >= next_output_) {
            record_sample();
            if (params_.collapse_wall_speed > 0.0 && !collapse_.seen) watch_for_collapse();
            next_output_ += output_interval();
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
        if (samples_.back().time < scene_.time()) record_sample();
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

    [[nodiscard]] double displacement() const noexcept { return displacement_at(scene_.time()); }
    // The upper wall's speed now, m/s, read from the wall itself (the one place it is held once the run is built).
    [[nodiscard]] double wall_speed() const noexcept { return -scene_.walls()[1].velocity().z(); }
    // Whether the wall has slowed to collapse_wall_speed, and at which displacement (m).
    [[nodiscard]] bool collapse_seen() const noexcept { return collapse_.seen; }
    [[nodiscard]] double collapse_displacement() const noexcept { return params_.wall_speed * collapse_.time; }
    [[nodiscard]] double upper_force() const noexcept {
        return -scene_.walls()[1].force().dot(scene_.walls()[1].normal());
    }
    [[nodiscard]] double lower_force() const noexcept {
        return -scene_.walls()[0].force().dot(scene_.walls()[0].normal());
    }
    [[nodiscard]] double wall_work() const noexcept { return scene_.wall_work(); }
    [[nodiscard]] double kinetic_energy() const { return scene_.kinetic_energy(); }
    // Energy now (kinetic, stored, dissipated, released) minus what was there at the start and what the walls put in;
    // energy_balance_error() divides it by the wall work.
    [[nodiscard]] double energy_balance_residual() const { return scene_.energy_balance_residual(); }
    // Elastic energy of contacts switched on by bond breaks at an existing overlap (bonded_contact_model::excluded).
    [[nodiscard]] double contact_activation_energy() const noexcept { return scene_.account().activation(); }
    [[nodiscard]] double energy_balance_error() const {
        const double w = wall_work();
        return w > 0.0 ? std::abs(energy_balance_residual()) / w : 0.0;
    }

    [[nodiscard]] const std::vector<compression_sample>& samples() const noexcept { return samples_; }
    [[nodiscard]] std::span<const bond_break> breaks() const noexcept { return scene_.bond_network().breaks(); }
    [[nodiscard]] const primary_breakage& breakage() const noexcept { return monitor_.breakage(); }
    [[nodiscard]] double breakage_energy_per_mass() const noexcept { return breakage().wall_work / mass_; }
    [[nodiscard]] double deformation_at_break() const noexcept { return breakage().displacement / initial_height_; }
    [[nodiscard]] const particle_state<true>& state() const { return scene_.state(); }
    [[nodiscard]] const bond_state& bonds() const { return scene_.bonds(); }
    [[nodiscard]] std::span<const plane_wall> walls() const noexcept { return scene_.walls(); }
    // The scene the run steps: its pair lists, materials, laws and energy account.
    [[nodiscard]] const scene_type& scene() const noexcept { return scene_; }
    // The step the next step() takes, s: the integrator's, the one place it is held (under
    // time_step_rule::stiffness it changes during the run).
    [[nodiscard]] double dt() const noexcept { return scene_.dt(); }
    // The smallest Rayleigh time of the particles, s: what time_step_rule::rayleigh takes dt_fraction of.
    [[nodiscard]] double rayleigh_time() const noexcept { return rayleigh_time_; }
    [[nodiscard]] double time() const noexcept { return scene_.time(); }
    [[nodiscard]] std::uint64_t steps() const noexcept { return scene_.steps(); }
    [[nodiscard]] double initial_height() const noexcept { return initial_height_; }
    [[nodiscard]] double mass() const noexcept { return mass_; }
    [[nodiscard]] double particle_volume() const noexcept { return extent_.volume; }
    [[nodiscard]] std::size_t initial_bonds() const noexcept { return monitor_.initial_bonds(); }
    [[nodiscard]] std::size_t broken_bonds() const noexcept { return monitor_.broken_bonds(); }
    [[nodiscard]] const compression_params& params() const noexcept { return params_; }
    // O(N): summed over the particles when asked.
    [[nodiscard]] contact_energy_totals contact_energy() const noexcept { return scene_.account().contacts(); }

    // The whole state of the run as bytes (io/binary_archive.hpp), sealed by a checksum (io/checksum.hpp).
    // restore() on a run built from the same spheres, bonds and parameters continues exactly where this one was: the
    // same samples, breaks and breakage, bit for bit. Damaged bytes are an error before any value is used.
    [[nodiscard]] std::string checkpoint() const {
        io::binary_writer a;
        a(checkpoint_magic, static_cast<std::uint64_t>(scene_.state().size()),
          static_cast<std::uint64_t>(initial_bonds()));
        archive_state(a, *const_cast<uniaxial_compression*>(this));
        return io::seal(a.bytes());
    }
    void restore(std::string_view sealed) {
        io::binary_reader a(io::unseal(sealed, "checkpoint"));
        std::uint64_t magic = 0, particles = 0, bonds = 0;
        a(magic, particles, bonds);
        if (magic != checkpoint_magic || particles != scene_.state().size() || bonds != initial_bonds())
            throw error("checkpoint does not belong to this agglomerate and contact law");
        archive_state(a, *this);
        if (!a.at_end()) throw error("checkpoint has trailing data: written by another version");
    }

    // Fragments over the bonds intact now.
    [[nodiscard]] fragment_set current_fragments() const {
        return breakage_monitor::current_fragments(scene_.state(), scene_.bonds());
    }

private:
    // "aglocpra": the version changes with the default law or the layout, so that a checkpoint is never continued
    // under another law or read with another layout (docs/design.md, "Runs that are interrupted").
    static constexpr std::uint64_t checkpoint_magic = 0x61676c6f63707261ULL ^ sizeof(history);

    // The scene (its state and energy account, bonded_dem::archive), then the breakage monitor and the record.
    template <class Archive>
    static void archive_state(Archive& a, uniaxial_compression& run) {
        run.scene_.archive(a);
        a(run.monitor_, run.next_output_, run.samples_, run.collapse_.seen, run.collapse_.largest_force,
          run.collapse_.time);
    }

    // The upper wall's displacement at time t (s) of this run, m: the speed times the time, and after the collapse
    // the displacement there plus the new speed times the time since; before it the same bits as before.
    [[nodiscard]] double displacement_at(double t) const noexcept {
        return collapse_.seen ? collapse_displacement() + wall_speed() * (t - collapse_.time) : wall_speed() * t;
    }
    // Between recorded samples, s: after the collapse scaled with the speed, so that the samples keep their spacing
    // in displacement.
    [[nodiscard]] double output_interval() const noexcept {
        return collapse_.seen ? params_.output_interval * (params_.wall_speed / params_.collapse_wall_speed)
                              : params_.output_interval;
    }

    // After each recorded sample, until the collapse: the upper wall slows (or speeds up) to collapse_wall_speed
    // once the force falls below collapse_force_fraction of the largest sample before, once a bond has broken.
    void watch_for_collapse() {
        const double force = samples_.back().force;
        if (broken_bonds() > 0 && force < params_.collapse_force_fraction * collapse_.largest_force) {
            collapse_.time = scene_.time();
            collapse_.seen = true;
            scene_.walls()[1].set_velocity(vec3(0, 0, -params_.collapse_wall_speed));
        }
        collapse_.largest_force = std::max(collapse_.largest_force, force);
    }

    void record_sample() {
        samples_.push_back({scene_.time(), displacement(), upper_force(), lower_force(), wall_work(),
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
        const scene_type& s = scene_;
        const double springs = s.stiffness_step(stiffness_);
        const double closing = wall_speed() + 2.0 * s.fastest_speed();
        const double r_min = extent_.r_min;
        const double m_min = params_.particle.density * sphere_volume(r_min);
        const double impacts =
            std::min(impact_time_step(s.law(), s.materials()(0, 0), 0.5 * r_min, 0.5 * m_min, closing),
                     impact_time_step(s.law(), s.materials()(0, s.walls()[0].material()), r_min, m_min, closing));
        double step = params_.dt_fraction * std::min(springs, impacts);
        if (params_.rolling_chatter_step > 0.0) step = std::min(step, params_.rolling_chatter_step * rayleigh_time_);
        scene_.set_dt(step);
    }
    // No escape radius: a bond that breaks can throw a small particle off at tens of m/s (its elastic energy,
    // sigma_c^2 A L0 / (2 E_b), is about 1e-6 J, on 1e-9 kg), and the paper's default run at the paper's settings
    // carried one past 100 initial heights before its breakage. Such a particle's energy entered through the walls,
    // so the energy bound holds for it; an unstable mode breaks that bound long before it throws anything far.
    void check_stability() const {
        try {
            scene_.check_stability();
        } catch (const numerical_instability& e) {
            throw numerical_instability(std::string("uniaxial compression: ") + e.what() + "; dt_fraction is " +
                                        detail::format_number(params_.dt_fraction) + ": try " +
                                        detail::format_number(0.25 * params_.dt_fraction));
        }
    }

    // What the run needs of the spheres besides the scene: the smallest radius, the height and the volume.
    struct sphere_extent {
        double r_min = std::numeric_limits<double>::infinity();
        double z_lo = std::numeric_limits<double>::infinity(), z_hi = -std::numeric_limits<double>::infinity();
        double volume = 0.0;  // m^3, of the particles
        explicit sphere_extent(const sphere_packing& spheres) {
            for (std::size_t i = 0; i < spheres.size(); ++i) {
                r_min = std::min(r_min, spheres.radii[i]);
                z_lo = std::min(z_lo, spheres.centres[i].z() - spheres.radii[i]);
                z_hi = std::max(z_hi, spheres.centres[i].z() + spheres.radii[i]);
                volume += sphere_volume(spheres.radii[i]);
            }
        }
    };

    static compression_params checked(const compression_params& params, const sphere_packing& spheres) {
        params.validate();
        constexpr bool constant_rolling = std::is_same_v<typename Law::rolling_type, constant_torque_rolling>;
        if (!constant_rolling && params.rolling_chatter_step != 0.0)
            throw invalid_parameter("rolling_chatter_step", params.rolling_chatter_step,
                                    "0 (the cap belongs to the constant rolling torque, not to this law)");
        if (!constant_rolling && params.rolling_chatter)
            throw invalid_parameter("rolling_chatter", "the chatter is the constant rolling torque's, not this law's");
        if (spheres.size() < 2) throw invalid_parameter("particles", static_cast<double>(spheres.size()), "[2, inf)");
        return params;
    }
    // Glass spheres between two steel walls: the lower fixed at the lowest point of the spheres, the upper at their
    // highest, moving down at the wall speed.
    static scene_type make_scene(const sphere_packing& spheres, const bond_set& bonds, const compression_params& p,
                                 const sphere_extent& e, double rayleigh, const Law& law, const BondLaw& bond_law) {
        material_table materials(p.particle, p.particle_particle);
        const material_id wall_material = materials.add(p.wall, p.particle_wall);
        materials.set_interaction(0, wall_material, p.particle_wall);
        std::vector<plane_wall> walls;
        walls.emplace_back(vec3(0, 0, e.z_lo), vec3::UnitZ(), wall_material);
        walls.emplace_back(vec3(0, 0, e.z_hi), -vec3::UnitZ(), wall_material, vec3(0, 0, -p.wall_speed));
        bonded_dem_options o;
        o.dt = p.dt_fraction * rayleigh;
        o.skin = p.skin_fraction * e.r_min;
        o.bonded_contacts = p.bonded_contacts;
        o.local_damping = p.local_damping;
        o.rolling_cap_time = p.rolling_chatter_step > 0.0 ? p.rolling_chatter_step * rayleigh : 0.0;
        o.rolling_chatter = p.rolling_chatter;
        o.threads = p.threads;
        return scene_type(particle_state<true>(spheres, p.particle.density), std::move(materials), std::move(walls),
                          bond_state(spheres, bonds), o, law, bond_law);
    }

    compression_params params_;
    sphere_extent extent_;
    double rayleigh_time_;
    scene_type scene_;
    breakage_monitor monitor_;
    sphere_packing spheres_;      // as given: the fragments' volumes need only the radii, which never change
    global_stiffness stiffness_;  // workspace of time_step_rule::stiffness
    double mass_ = 0.0, initial_height_ = 0.0;
    double next_output_ = 0.0;  // s
    std::vector<compression_sample> samples_;
    struct collapse_watch {
        bool seen = false;
        double largest_force = 0.0;  // N, of the samples before
        double time = 0.0;           // s, when the wall changed its speed
    } collapse_;
};

}  // namespace agglo

// Infinite plane walls with prescribed translation, and the skin list of particles near each wall.
//
// plane_wall: a point on the plane and the unit normal pointing into the particle side; the signed distance of a
// centre x is s = (x - point) . n and the overlap of a sphere of radius r is r - s. A wall moves with a prescribed
// constant velocity (advance(dt) after each step) and has its own material. It records, each step, the total force
// on the wall (minus the sum of the forces of its contacts on the particles) and accumulates the work done by the
// wall on the particles, W = sum over steps of F_wall_on_particles . v_wall dt (the paper's breakage energy is this
// work up to the breakage time). The contact law treats the wall as a sphere of infinite radius and mass:
// R* = r_p, m* = m_p (physics.md section 3).
//
// wall_contact_list: per wall, the particles with s < r + skin, rebuilt only when some particle has moved more than
// skin/2 or some wall more than skin/2 along its normal since the last build (so contact needs more than the skin of
// combined approach and none is missed). Per-contact history is kept per (wall, particle) and survives rebuilds by
// a sorted merge. Cost: update() O(N) per step; rebuild O(N x walls).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <span>
#include <type_traits>
#include <vector>

#include "agglo/core/fixed_point_sum.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/materials.hpp"
#include "agglo/core/no_history.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/spatial/pair_list.hpp"

namespace agglo {

class plane_wall {
public:
    // point (m) on the plane, normal (any length > 0; normalised) pointing into the particle side, velocity (m/s).
    plane_wall(const vec3& point, const vec3& normal, material_id material = 0,
               const vec3& velocity = vec3::Zero())
        : point_(point), material_(material) {
        if (!point.allFinite()) throw invalid_parameter("wall point", "must be finite");
        const double length = normal.norm();
        if (!(length > 0.0) || !std::isfinite(length))
            throw invalid_parameter("wall normal length", length, "(0, inf)");
        normal_ = normal / length;
        set_velocity(velocity);
    }

    [[nodiscard]] const vec3& point() const noexcept { return point_; }
    [[nodiscard]] const vec3& normal() const noexcept { return normal_; }
    [[nodiscard]] const vec3& velocity() const noexcept { return velocity_; }
    [[nodiscard]] material_id material() const noexcept { return material_; }
    void set_velocity(const vec3& velocity) {
        if (!velocity.allFinite()) throw invalid_parameter("wall velocity", "must be finite");
        velocity_ = velocity;
    }

    [[nodiscard]] double signed_distance(const vec3& x) const noexcept { return (x - point_).dot(normal_); }

    // Moves the wall by velocity * dt (call once per step, after the forces of that step).
    void advance(double dt) noexcept { point_ += dt * velocity_; }

    // Total force on the wall from its contacts at the last evaluation, N.
    [[nodiscard]] const vec3& force() const noexcept { return force_; }
    // Work done by the wall on the particles since construction (or reset_work()), J.
    [[nodiscard]] double work() const noexcept { return work_; }
    void reset_work() noexcept { work_ = 0.0; }

    // Records one step: `force_on_particles` is the sum of the wall's contact forces on the particles.
    void record_step(const vec3& force_on_particles, double dt) noexcept {
        force_ = -force_on_particles;
        work_ += force_on_particles.dot(velocity_) * dt;
    }
    // The same from the sum's components in fixed point (core/fixed_point_sum.hpp), which the wall keeps until the
    // next step: a scene stepped on threads, each with its own copy of the wall, adds its copies' sums.
    void record_step(const std::array<fixed_point_sum, 3>& force_on_particles, double dt) noexcept {
        force_sums_ = force_on_particles;
        record_step(vec3(force_on_particles[0].value(), force_on_particles[1].value(), force_on_particles[2].value()),
                    dt);
    }
    [[nodiscard]] const std::array<fixed_point_sum, 3>& force_sums() const noexcept { return force_sums_; }

    // The moving part of the state, for checkpoints (io/binary_archive.hpp).
    template <class Archive>
    void serialize(Archive& a) {
        a(point_, velocity_, force_, work_);
    }

private:
    vec3 point_;
    vec3 normal_;
    vec3 velocity_ = vec3::Zero();
    material_id material_;
    vec3 force_ = vec3::Zero();
    std::array<fixed_point_sum, 3> force_sums_{};
    double work_ = 0.0;
};

template <class History = no_history>
class wall_contact_list {
public:
    using history_type = History;
    static constexpr bool stores_history = !std::is_empty_v<History>;

    // skin: extra reach beyond touching, m, > 0.
    explicit wall_contact_list(double skin) : skin_(skin) { require_positive("skin", skin); }

    // Rebuilds when needed (first call, changed particle or wall count, a wall's normal changed, some particle or
    // wall displaced by more than skin/2). Returns true when it rebuilt.
    template <class Positions, class Radii>
    bool update(const Positions& positions, const Radii& radii, std::span<const plane_wall> walls) {
        if (built_ && std::ranges::size(positions) == reference_.size() && walls.size() == wall_points_.size() &&
            !walls_moved(walls) && !detail::moved_more_than(positions, reference_, 0.5 * skin_))
            return false;
        rebuild(positions, radii, walls);
        return true;
    }

    template <class Positions, class Radii>
    void rebuild(const Positions& positions, const Radii& radii, std::span<const plane_wall> walls) {
        const std::size_t n = std::ranges::size(positions);
        if (std::ranges::size(radii) != n)
            throw invalid_parameter("radii", static_cast<double>(std::ranges::size(radii)),
                                    "one radius per position (" + detail::format_number(static_cast<double>(n)) + ")");
        if (n > std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("particle count", static_cast<double>(n), "[0, 2^32)");
        reference_.resize(n);
        for (std::size_t i = 0; i < n; ++i) reference_[i] = positions[i];
        fresh_particles_.clear();
        fresh_start_.assign(1, 0);
        for (const plane_wall& wall : walls) {
            for (std::size_t i = 0; i < n; ++i)
                if (wall.signed_distance(reference_[i]) < static_cast<double>(radii[i]) + skin_)
                    fresh_particles_.push_back(static_cast<std::uint32_t>(i));
            fresh_start_.push_back(fresh_particles_.size());
        }
        if constexpr (stores_history) carry_over_history(walls.size());
        particles_.swap(fresh_particles_);
        start_.swap(fresh_start_);
        wall_points_.resize(walls.size());
        wall_normals_.resize(walls.size());
        for (std::size_t w = 0; w < walls.size(); ++w) {
            wall_points_[w] = walls[w].point();
            wall_normals_[w] = walls[w].normal();
        }
        built_ = true;
        ++rebuilds_;
    }

    [[nodiscard]] std::size_t wall_count() const noexcept { return start_.size() - 1; }
    // Candidate particles of wall w, ascending.
    [[nodiscard]] std::span<const std::uint32_t> particles(std::size_t w) const noexcept {
        return std::span<const std::uint32_t>(particles_).subspan(start_[w], start_[w + 1] - start_[w]);
    }
    // History of the k-th candidate of wall w.
    [[nodiscard]] History& history(std::size_t w, std::size_t k) noexcept
        requires stores_history
    {
        return history_.values[start_[w] + k];
    }
    [[nodiscard]] double skin() const noexcept { return skin_; }
    [[nodiscard]] std::uint64_t rebuilds() const noexcept { return rebuilds_; }

private:
    [[nodiscard]] bool walls_moved(std::span<const plane_wall> walls) const noexcept {
        for (std::size_t w = 0; w < walls.size(); ++w) {
            if (walls[w].normal() != wall_normals_[w]) return true;
            if (std::abs((walls[w].point() - wall_points_[w]).dot(wall_normals_[w])) > 0.5 * skin_) return true;
        }
        return false;
    }

    void carry_over_history(std::size_t walls) {
        fresh_history_.assign(fresh_particles_.size(), History{});
        const std::size_t old_walls = start_.size() - 1;
        for (std::size_t w = 0; w < walls && w < old_walls; ++w) {
            std::size_t old = start_[w];
            for (std::size_t k = fresh_start_[w]; k < fresh_start_[w + 1] && old < start_[w + 1]; ++k) {
                while (old < start_[w + 1] && particles_[old] < fresh_particles_[k]) ++old;
                if (old < start_[w + 1] && particles_[old] == fresh_particles_[k])
                    fresh_history_[k] = history_.values[old];
            }
        }
        history_.values.swap(fresh_history_);
    }

    double skin_;
    bool built_ = false;
    std::uint64_t rebuilds_ = 0;
    std::vector<vec3> reference_, wall_points_, wall_normals_;
    std::vector<std::uint32_t> particles_, fresh_particles_;
    std::vector<std::size_t> start_{0}, fresh_start_;
    [[no_unique_address]] detail::history_storage<History> history_;
    std::vector<History> fresh_history_;
};

}  // namespace agglo

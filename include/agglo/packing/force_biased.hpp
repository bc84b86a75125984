// Force-biased rearrangement of overlapping spheres into a packing without (significant) overlap, step 4 of the
// random packing in paper section 2.1.2, after Moscinski & Bargiel (1989) and Bezrukov, Bargiel & Stoyan (2002),
// "Statistical analysis of simulated random packings of spheres", Part. Part. Syst. Charact. 19.
//
// What is implemented. Every overlapping pair (i, j) repels with a "force" proportional to its overlap
// delta_ij = r_i + r_j - d_ij along the line of centres; each iteration moves all spheres at once (Jacobi, as in the
// original algorithm) by
//     dx_i = omega * sum_j delta_ij * v_j / (v_i + v_j) * (x_i - x_j) / d_ij,
// i.e. the force divided by a mass proportional to the sphere volume v = 4/3 pi r^3 and normalised so that with
// omega = 1 a lone pair would just touch (a large sphere moves 1/9 of an overlap with a sphere of half its radius,
// the small one 8/9). Then every centre that left the sampling domain W is projected back onto it
// (Domain::project), which shapes the packing like W (paper step 4). The iteration stops as soon as no pair
// overlaps by more than overlap_tolerance * min(r_i, r_j).
//
// Why this deviates from the original. The original gives each sphere an outer diameter, starts it large and shrinks
// it over the iterations until it meets the true (inner) diameter, which drives the density up to the jamming limit.
// The paper fixes the radii and eta beforehand, so no diameter may change: the spheres keep their true radii and
// only the overlap is removed, which at eta = 0.56 (centres in W, see domain.hpp) is far from jamming. Aiming past
// contact (an outer diameter slightly above the true one) was tried and saved almost nothing once omega is tuned,
// while it makes dense packings infeasible, so the spheres aim at contact.
//
// Step factor. The overlaps form a sparse, nearly linear system, and over-relaxed Jacobi steps (omega near 2) remove
// them several times faster than omega = 1: on the paper's packings (eta = 0.56, N = 286 ... 2293) tolerance 1e-3 is
// reached in a median of 21-45 iterations with omega = 1.8 against 100-230 with omega = 1; omega = 1.8 is still the
// fastest at eta = 0.64 (60 iterations against 545).
//
// Cost: O(N) per iteration, with the cell list (spatial/cell_list.hpp): the first iterations, while spheres still
// jump by more than the skin, sweep the cell candidates afresh; then a Verlet list (pairs within contact + skin) is
// reused until some centre has moved more than skin / 2 since it was built, so no overlapping pair is ever missed.
// Spheres are re-sorted into cell order at every binning, for memory locality, and the result is written back in
// the input order. No allocation per iteration once the buffers have grown. Deterministic: the pair order is that
// of the cell sweep, which depends on the positions only; no hashing, no threads.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particle_traits.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/geometry/domain.hpp"
#include "agglo/spatial/cell_list.hpp"

namespace agglo {

struct force_biased_params {
    // Convergence: no pair overlaps by more than this fraction of the smaller radius of the pair, in (0, 1).
    double overlap_tolerance = 1e-3;
    // Upper bound on the number of displacement steps; 0 only measures the overlaps of the input (projected into W).
    std::size_t max_iterations = 10000;
    // omega, the step factor, in (0, 2): 1 resolves an isolated overlap in one step; the default over-relaxes
    // (tuned on the paper's packings, see above).
    double relaxation = 1.8;
    // Verlet skin as a fraction of the largest radius, in (0, 2]: larger means fewer rebuilds but more pairs.
    double skin = 0.3;
};

struct force_biased_result {
    sphere_packing packing;          // the input spheres, same order and radii, at their new centres (m)
    std::size_t iterations = 0;      // displacement steps done
    bool converged = false;          // the last sweep found no pair overlapping by more than the tolerance
    double max_overlap_rel = 0.0;    // max over all pairs of overlap / min(r_i, r_j); 0 when none overlaps
    double mean_overlap_rel = 0.0;   // mean of overlap / min(r_i, r_j) over the overlapping pairs only; 0 if none
    std::size_t overlapping_pairs = 0;  // pairs with positive overlap
    double packing_density = 0.0;    // total particle volume / vol W
    std::size_t pair_list_builds = 0;   // Verlet list builds (the first iterations bin afresh instead)
};

namespace detail::force_biased {

// Centre and radius side by side: one 32-byte load per sphere in the pair sweep.
struct alignas(32) sphere4 {
    double x, y, z, r;
};
struct alignas(32) shift4 {
    double x = 0.0, y = 0.0, z = 0.0, unused = 0.0;
};

struct pair_entry {
    std::uint32_t i, j;
    double contact;    // r_i + r_j (m)
    double limit;      // r_i + r_j - tol * min(r_i, r_j): closer than this violates the tolerance (m)
    double weight_i;   // v_j / (v_i + v_j): the share of the push taken by i; j takes 1 - weight_i
};

// Two ways to find the overlapping pairs. While spheres still move far in one step (the first iterations, when the
// initial overlaps are large), any Verlet list would go stale at once, so each iteration bins the spheres afresh in
// cells of edge 2 r_max and sweeps the candidate pairs directly. Once a step moves no sphere more than a quarter of
// the skin, a Verlet list of the pairs within contact + skin is built and reused until some sphere has moved more
// than skin / 2 since, which guarantees that no overlapping pair is missing from it.
// Every binning also re-sorts the spheres into cell order, so that the pair sweeps read them almost contiguously;
// input_index() remembers where each came from.
class solver {
public:
    solver(std::vector<sphere4> spheres, const force_biased_params& p)
        : s_(std::move(spheres)), sorted_(s_.size()), shift_(s_.size()), reference_(s_.size()),
          input_index_(s_.size()), sorted_index_(s_.size()), p_(p) {
        for (std::size_t k = 0; k < s_.size(); ++k) input_index_[k] = static_cast<std::uint32_t>(k);
        double r_max = 0.0;
        for (const sphere4& q : s_) r_max = std::max(r_max, q.r);
        contact_cell_ = 2.0 * r_max;
        skin_ = p.skin * r_max;
        half_skin_sq_ = 0.25 * skin_ * skin_;
        settled_step_sq_ = 0.0625 * skin_ * skin_;
    }

    std::span<const sphere4> spheres() const noexcept { return s_; }
    std::span<const std::uint32_t> input_index() const noexcept { return input_index_; }
    std::size_t builds() const noexcept { return builds_; }

    // Accumulates the pushes of the current configuration; returns whether some pair violates the tolerance.
    bool sweep() {
        if (!verlet_) bin(contact_cell_);
        bool violated = false;
        const double omega = p_.relaxation;
        for_each_close_pair([&](std::uint32_t i, std::uint32_t j, double dx, double dy, double dz, double d_sq,
                                double contact, double limit, double weight_i) {
            violated |= d_sq < limit * limit;
            if (d_sq == 0.0) {
                // Coincident centres have no line of centres: separate them along x, the same way every time.
                apply(i, j, weight_i, omega * contact, 0.0, 0.0);
                return;
            }
            const double d = std::sqrt(d_sq);
            const double push = omega * (contact - d) / d;
            apply(i, j, weight_i, push * dx, push * dy, push * dz);
        });
        return violated;
    }

    // Moves every sphere by its accumulated push, projects it into W, and decides how the next sweep finds pairs.
    template <class D>
    void move(const D& domain) {
        bool stale = false;
        double largest_step_sq = 0.0;
        for (std::size_t k = 0; k < s_.size(); ++k) {
            sphere4& q = s_[k];
            shift4& m = shift_[k];
            vec3 x(q.x + m.x, q.y + m.y, q.z + m.z);
            m = shift4{};
            if (!domain.contains(x)) x = domain.project(x);
            largest_step_sq = std::max(largest_step_sq, (x - vec3(q.x, q.y, q.z)).squaredNorm());
            q.x = x[0];
            q.y = x[1];
            q.z = x[2];
            stale = stale || (x - reference_[k]).squaredNorm() > half_skin_sq_;
        }
        if (verlet_ && !stale) return;
        verlet_ = largest_step_sq <= settled_step_sq_;
        if (verlet_) build_verlet_list();
    }

    // Overlap statistics of the current configuration; the sweep that found no violation has set up the pairs.
    void measure(force_biased_result& out) {
        if (!verlet_) bin(contact_cell_);
        double max_rel = 0.0, sum_rel = 0.0;
        std::size_t count = 0;
        for_each_close_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double d_sq,
                                double contact, double, double) {
            const double overlap = contact - std::sqrt(d_sq);
            if (!(overlap > 0.0)) return;
            const double rel = overlap / std::min(s_[i].r, s_[j].r);
            max_rel = std::max(max_rel, rel);
            sum_rel += rel;
            ++count;
        });
        out.max_overlap_rel = max_rel;
        out.mean_overlap_rel = count > 0 ? sum_rel / static_cast<double>(count) : 0.0;
        out.overlapping_pairs = count;
    }

private:
    // Bins the spheres and re-sorts them into cell order (the pushes are all zero between iterations).
    void bin(double cell_size) {
        for (std::size_t k = 0; k < s_.size(); ++k) reference_[k] = vec3(s_[k].x, s_[k].y, s_[k].z);
        cells_.build(reference_, cell_size);
        const std::span<const std::uint32_t> order = cells_.cell_order();
        for (std::size_t k = 0; k < s_.size(); ++k) {
            sorted_[k] = s_[order[k]];
            sorted_index_[k] = input_index_[order[k]];
            reference_[k] = vec3(sorted_[k].x, sorted_[k].y, sorted_[k].z);
        }
        s_.swap(sorted_);
        input_index_.swap(sorted_index_);
    }

    void build_verlet_list() {
        bin(contact_cell_ + skin_);
        pairs_.clear();
        const double tol = p_.overlap_tolerance;
        cells_.for_each_candidate_slot_pair([&](std::uint32_t a, std::uint32_t b) {
            const sphere4& u = s_[a];
            const sphere4& w = s_[b];
            const double dx = u.x - w.x, dy = u.y - w.y, dz = u.z - w.z;
            const double contact = u.r + w.r, reach = contact + skin_;
            if (dx * dx + dy * dy + dz * dz >= reach * reach) return;
            pairs_.push_back({a, b, contact, contact - tol * std::min(u.r, w.r), weight(u.r, w.r)});
        });
        ++builds_;
    }

    // v_j / (v_i + v_j): the share of a push that sphere i takes.
    static double weight(double r_i, double r_j) noexcept {
        const double vi = r_i * r_i * r_i, vj = r_j * r_j * r_j;
        return vj / (vi + vj);
    }

    // visit(i, j, dx, dy, dz, d_sq, contact, limit, weight_i) for every pair closer than contact, x_i - x_j = d.
    template <class Visit>
    void for_each_close_pair(Visit&& visit) const {
        if (verlet_) {
            for (const pair_entry& e : pairs_) {
                const sphere4& u = s_[e.i];
                const sphere4& w = s_[e.j];
                const double dx = u.x - w.x, dy = u.y - w.y, dz = u.z - w.z;
                const double d_sq = dx * dx + dy * dy + dz * dz;
                if (d_sq < e.contact * e.contact) visit(e.i, e.j, dx, dy, dz, d_sq, e.contact, e.limit, e.weight_i);
            }
            return;
        }
        const double tol = p_.overlap_tolerance;
        cells_.for_each_candidate_slot_pair([&](std::uint32_t a, std::uint32_t b) {
            const sphere4& u = s_[a];
            const sphere4& w = s_[b];
            const double dx = u.x - w.x, dy = u.y - w.y, dz = u.z - w.z;
            const double d_sq = dx * dx + dy * dy + dz * dz, contact = u.r + w.r;
            if (d_sq < contact * contact)
                visit(a, b, dx, dy, dz, d_sq, contact, contact - tol * std::min(u.r, w.r), weight(u.r, w.r));
        });
    }

    void apply(std::uint32_t i, std::uint32_t j, double weight_i, double fx, double fy, double fz) noexcept {
        const double wj = 1.0 - weight_i;
        shift4& a = shift_[i];
        shift4& b = shift_[j];
        a.x += weight_i * fx;
        a.y += weight_i * fy;
        a.z += weight_i * fz;
        b.x -= wj * fx;
        b.y -= wj * fy;
        b.z -= wj * fz;
    }

    std::vector<sphere4> s_, sorted_;
    std::vector<shift4> shift_;
    std::vector<vec3> reference_;  // centres at the last binning
    std::vector<std::uint32_t> input_index_, sorted_index_;
    std::vector<pair_entry> pairs_;
    cell_list cells_;
    force_biased_params p_;
    double contact_cell_ = 1.0, skin_ = 0.0, half_skin_sq_ = 0.0, settled_step_sq_ = 0.0;
    bool verlet_ = false;
    std::size_t builds_ = 0;
};

inline void validate(const force_biased_params& p) {
    require_open("overlap_tolerance", p.overlap_tolerance, 0.0, 1.0);
    require_open("relaxation", p.relaxation, 0.0, 2.0);
    require_left_open("skin", p.skin, 0.0, 2.0);
}

}  // namespace detail::force_biased

// Rearranges `spheres` (any SphereSet: centres and radii in m) inside `domain` until no pair overlaps by more than
// params.overlap_tolerance times its smaller radius, or params.max_iterations steps have been done. Radii must be
// positive and finite, centres finite; centres outside the domain are projected into it first.
template <SphereSet S, Domain D>
[[nodiscard]] force_biased_result force_biased(const S& spheres, const D& domain,
                                               const force_biased_params& params = {}) {
    detail::force_biased::validate(params);
    const std::size_t n = sphere_count(spheres);
    if (n >= std::size_t{UINT32_MAX})
        throw invalid_parameter("sphere count", static_cast<double>(n), "[0, 2^32 - 1)");
    const double domain_volume = domain.volume();
    require_positive("domain volume", domain_volume);

    std::vector<detail::force_biased::sphere4> spheres4(n);
    std::vector<double> radii(n);
    double particle_volume = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        vec3 centre = sphere_position(spheres, i);
        radii[i] = sphere_radius(spheres, i);
        require_positive("radius", radii[i]);
        if (!centre.allFinite()) throw invalid_parameter("centre", "every sphere centre must be finite");
        if (!domain.contains(centre)) centre = domain.project(centre);
        spheres4[i] = {centre[0], centre[1], centre[2], radii[i]};
        particle_volume += sphere_volume(radii[i]);
    }

    force_biased_result result;
    result.packing_density = particle_volume / domain_volume;
    if (n == 0) {
        result.converged = true;
        return result;
    }

    detail::force_biased::solver solver(std::move(spheres4), params);
    for (;;) {
        if (!solver.sweep()) {
            result.converged = true;
            break;
        }
        if (result.iterations == params.max_iterations) break;
        ++result.iterations;
        solver.move(domain);
    }
    solver.measure(result);
    result.pair_list_builds = solver.builds();

    result.packing.centres.resize(n);
    result.packing.radii = std::move(radii);
    const std::span<const detail::force_biased::sphere4> out = solver.spheres();
    const std::span<const std::uint32_t> input_index = solver.input_index();
    for (std::size_t k = 0; k < n; ++k) result.packing.centres[input_index[k]] = vec3(out[k].x, out[k].y, out[k].z);
    return result;
}

}  // namespace agglo

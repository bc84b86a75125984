// Bond generation with the paper's binder volume calibration (section 2.1.3):
//     l* = argmin over l >= 0 of | sum over bonds of G(l) of vol B(e) - b_abs |,   b_abs = b * total particle volume,
// solved exactly, not by bisection. G(l) = MST(g) union {pairs with g <= l} (graph/bond_network.hpp), so the total
// bond volume V(l) is a non-decreasing step function of l that jumps only at the gaps of the non-MST candidates.
// Sorting those by gap (equal gaps enter together) and sweeping the prefix sums visits every distinct G(l); the
// prefix closest to b_abs is the optimum, and the sweep stops at the first prefix at or above b_abs since later
// ones are only farther. V(0) is the MST plus every pair with g <= 0; if it already exceeds b_abs the target is
// unreachable and l* = 0 is reported with the ratio achieved.
//
// Candidates are the pairs with g <= g_c (cell list). g_c starts at half the mean radius and doubles until the
// candidate graph is connected (it then contains the whole MST) and its full prefix reaches b_abs (so the optimum
// lies within it), or until g_c exceeds the bounding-box diagonal (every pair is a candidate).
// Bond radius r_b = k_b min(r_i, r_j); bond volume: the cylinder part outside both spheres (geometry/bond_volume.hpp).
//
// Cost: O(N + E log E) per g_c tried, E the candidate count (about 5 per sphere at the first g_c in a packing of
// volume fraction 0.56, where one try usually suffices). A few isolated far-off spheres make g_c, and E, large.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <ranges>
#include <span>
#include <vector>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/geometry/bond_volume.hpp"
#include "agglo/graph/bond_network.hpp"
#include "agglo/graph/minimum_spanning_tree.hpp"

namespace agglo {

struct bond_calibration_params {
    double binder_ratio = 0.1;   // b (-): target bond volume over total particle volume, > 0 (paper: 0.1)
    double radius_factor = 0.4;  // k_b (-): bond radius over the smaller particle's radius, in (0, 1] (paper: 0.4)
};

struct bond_calibration_report {
    std::size_t n_bonds = 0;
    std::size_t n_spanning_tree_bonds = 0;  // bonds of the MST (particles - 1 when connected)
    std::size_t n_connectivity_bonds = 0;   // MST bonds with gap > threshold_l: there only for connectivity
    bool connected = false;                 // every particle reaches every other one over bonds
    double threshold_l = 0.0;               // l*, m: the smallest l giving the chosen G(l)
    double bond_volume = 0.0;               // total bond volume of G(l*), m^3
    double target_volume = 0.0;             // b_abs, m^3
    double particle_volume = 0.0;           // total particle volume, m^3
    double binder_ratio = 0.0;              // bond_volume / particle_volume, achieved (-)
    // False when V(0) > b_abs (even l = 0 has too much binder) or when even all pairs together have too little.
    bool target_reached = false;
    double candidate_gap = 0.0;             // g_c of the last candidate search, m
    std::size_t n_candidates = 0;           // pairs with g <= g_c
};

struct bond_calibration {
    bond_set bonds;  // sorted by (i, j), i < j
    bond_calibration_report report;
};

namespace detail {

struct calibration_spheres {
    std::vector<vec3> centres;
    std::vector<double> radii;
    double r_max = 0.0;
    double diagonal = 0.0;  // of the centres' bounding box: no gap exceeds it
    double particle_volume = 0.0;
    double mean_radius = 0.0;
};

template <SphereSet Spheres>
calibration_spheres copy_spheres(const Spheres& spheres) {
    calibration_spheres s;
    s.r_max = check_spheres(spheres);
    const std::size_t n = sphere_count(spheres);
    s.centres.resize(n);
    s.radii.resize(n);
    vec3 lo = vec3::Zero(), hi = vec3::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        s.centres[i] = sphere_position(spheres, i);
        s.radii[i] = sphere_radius(spheres, i);
        lo = i == 0 ? s.centres[i] : lo.cwiseMin(s.centres[i]);
        hi = i == 0 ? s.centres[i] : hi.cwiseMax(s.centres[i]);
        s.particle_volume += sphere_volume(s.radii[i]);
        s.mean_radius += s.radii[i];
    }
    if (n > 0) s.mean_radius /= static_cast<double>(n);
    s.diagonal = (hi - lo).norm();
    return s;
}

}  // namespace detail

// Generates the bonds of the sphere set `spheres` (paper section 2.1.3) with total volume closest to
// binder_ratio * total particle volume. Throws invalid_parameter for b <= 0 (or not finite), k_b outside (0, 1],
// or a sphere with a non-positive or non-finite radius or a non-finite centre. Deterministic.
template <SphereSet Spheres>
[[nodiscard]] bond_calibration calibrate_bonds(const Spheres& spheres, const bond_calibration_params& params = {}) {
    require_positive("binder_ratio", params.binder_ratio);
    require_left_open("radius_factor", params.radius_factor, 0.0, 1.0);
    const detail::calibration_spheres s = detail::copy_spheres(spheres);
    const std::size_t n = s.radii.size();

    bond_calibration out;
    bond_calibration_report& report = out.report;
    report.particle_volume = s.particle_volume;
    report.target_volume = params.binder_ratio * s.particle_volume;
    if (n <= 1) {
        report.connected = true;
        report.target_reached = n == 0;
        return out;
    }
    const double target = report.target_volume;

    const auto make_bond = [&](const weighted_edge& e) {
        const double ri = s.radii[e.i], rj = s.radii[e.j];
        const double rb = params.radius_factor * std::min(ri, rj);
        const double D = (s.centres[e.i] - s.centres[e.j]).norm();
        return bond{e.i, e.j, rb, e.weight, detail::bond_volume_unchecked(D, ri, rj, rb)};
    };

    double max_gap = 0.5 * s.mean_radius;
    std::vector<weighted_edge> candidates;
    std::vector<char> in_tree;
    std::vector<bond>& bonds = out.bonds.bonds;
    for (;; max_gap *= 2.0) {
        const bool every_pair = max_gap >= s.diagonal;
        detail::pairs_within_gap(s.centres, s.radii, s.r_max, max_gap, candidates);
        // The pairs are unique with i < j, so (gap, i, j) is Kruskal's order and also the sweep's.
        std::sort(candidates.begin(), candidates.end(), [](const weighted_edge& a, const weighted_edge& b) {
            return a.weight != b.weight ? a.weight < b.weight : a.i != b.i ? a.i < b.i : a.j < b.j;
        });
        const spanning_forest forest =
            detail::kruskal_in_order(n, candidates, std::views::iota(std::size_t{0}, candidates.size()));
        if (!forest.connected() && !every_pair) continue;

        // Bonds in sweep order: the tree first, then the other candidates by gap, all with g <= 0 (part of G(0))
        // and then one group of equal gaps at a time; the chosen G(l) is a prefix of this list.
        in_tree.assign(candidates.size(), 0);
        bonds.clear();
        bonds.reserve(candidates.size());
        double volume = 0.0;
        for (std::size_t k : forest.edges) {
            in_tree[k] = 1;
            bonds.push_back(make_bond(candidates[k]));
            volume += bonds.back().volume;
        }
        std::size_t next = 0;
        const auto add_group = [&](double up_to_gap) {
            for (; next < candidates.size() && candidates[next].weight <= up_to_gap; ++next) {
                if (in_tree[next]) continue;
                bonds.push_back(make_bond(candidates[next]));
                volume += bonds.back().volume;
            }
        };
        add_group(0.0);
        double best_l = 0.0, best_volume = volume;
        std::size_t best_count = bonds.size();
        report.target_reached = volume <= target;
        while (volume < target && next < candidates.size()) {
            const double l = candidates[next].weight;
            add_group(l);
            if (std::abs(volume - target) < std::abs(best_volume - target)) {
                best_l = l;
                best_volume = volume;
                best_count = bonds.size();
            }
        }
        const bool crossed = volume >= target;
        if (!crossed && !every_pair) continue;
        if (!crossed) report.target_reached = false;

        bonds.resize(best_count);
        std::sort(bonds.begin(), bonds.end(),
                  [](const bond& a, const bond& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
        for (std::size_t k : forest.edges)
            if (candidates[k].weight > best_l) ++report.n_connectivity_bonds;
        report.n_bonds = bonds.size();
        report.n_spanning_tree_bonds = forest.edges.size();
        report.connected = forest.connected();
        report.threshold_l = best_l;
        report.bond_volume = out.bonds.total_volume();
        report.binder_ratio = report.bond_volume / s.particle_volume;
        report.candidate_gap = max_gap;
        report.n_candidates = candidates.size();
        return out;
    }
}

}  // namespace agglo

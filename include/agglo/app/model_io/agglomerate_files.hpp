// The agglomerate file formats shared by agglo-generate, agglo-compress and other tools:
//   particles.csv   x, y, z, radius                              (m)
//   bonds.csv       i, j, radius, gap, centre_distance, volume   (0-based particle indices; m, m, m, m^3)
//                   gap is the surface gap along the centre line, |x_i - x_j| - r_i - r_j (negative: overlap);
//                   centre_distance is |x_i - x_j|, what MUSEN and most bonded-particle codes call a bond's length
//   agglomerate.vtk ParaView polydata of particles (radius, size class) and bonds (radius, volume)
// Readers accept any tool's files with these columns in any order (bonds.csv needs only i, j and radius, so files
// written before the gap column was named, with `length` for it, read as before), and refuse what no agglomerate
// can be: overlapping or coincident particles, bonds listed twice, bonds across gaps no calibration makes. Every
// error names the file and line.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/geometry/bond_volume.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/io/vtk.hpp"
#include "agglo/spatial/cell_list.hpp"

namespace agglo::io {

inline void save_particles_csv(const std::filesystem::path& path, const sphere_packing& spheres) {
    csv_writer w({"x", "y", "z", "radius"});
    for (std::size_t i = 0; i < spheres.size(); ++i)
        w.row(spheres.centres[i].x(), spheres.centres[i].y(), spheres.centres[i].z(), spheres.radii[i]);
    w.save(path);
}

// Calls visit(i, j, distance) for every pair of spheres whose surfaces overlap (distance < r_i + r_j), i < j.
// Cost: O(N) for packings of similar radii (cells of the largest diameter).
template <class Visit>
void for_each_overlapping_pair(const sphere_packing& spheres, Visit&& visit) {
    if (spheres.size() < 2) return;
    cell_list cells;
    cells.build(spheres.centres, 2.0 * *std::max_element(spheres.radii.begin(), spheres.radii.end()));
    cells.for_each_candidate_pair([&](std::uint32_t a, std::uint32_t b) {
        const std::uint32_t i = std::min(a, b), j = std::max(a, b);
        const double distance = (spheres.centres[i] - spheres.centres[j]).norm();
        if (distance < spheres.radii[i] + spheres.radii[j]) visit(i, j, distance);
    });
}

struct overlap_summary {
    double max_overlap_rel = 0.0;   // max over pairs of overlap / min(r_i, r_j); 0 when none overlaps
    double mean_overlap_rel = 0.0;  // over the overlapping pairs only
    std::size_t overlapping_pairs = 0;
};

// The overlaps of a packing, measured as the force-biased algorithm reports them (packing/force_biased.hpp).
[[nodiscard]] inline overlap_summary measure_overlaps(const sphere_packing& spheres) {
    overlap_summary s;
    for_each_overlapping_pair(spheres, [&](std::uint32_t i, std::uint32_t j, double distance) {
        const double rel = (spheres.radii[i] + spheres.radii[j] - distance) / std::min(spheres.radii[i], spheres.radii[j]);
        s.max_overlap_rel = std::max(s.max_overlap_rel, rel);
        s.mean_overlap_rel += rel;
        ++s.overlapping_pairs;
    });
    if (s.overlapping_pairs > 0) s.mean_overlap_rel /= static_cast<double>(s.overlapping_pairs);
    return s;
}

// The largest overlap / smaller radius a particles.csv may hold. The model's packings stop at 1e-3 (the force-biased
// default tolerance), and DEM codes keep the overlaps of a settled packing below about 1e-2. At 5 % the Hertz
// contact of two of the paper's small glass spheres (r2 = 0.25 mm) pushes with about 20 N, some 13 times the
// tensile force that breaks one of its bonds: more is not a packing at rest but a mistake (units, a repeated row),
// and the compression would blow the agglomerate apart before the walls touch it.
inline constexpr double max_file_overlap_rel = 0.05;

// Reads the particles of a particles.csv held in `text`; `source` names it in errors (file:line).
[[nodiscard]] inline sphere_packing parse_particles_csv(std::string_view text, const std::string& source) {
    const csv_table t = csv_table::parse(text, source);
    const auto x = t.column("x"), y = t.column("y"), z = t.column("z"), r = t.column("radius");
    sphere_packing spheres;
    spheres.reserve(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i) {
        if (!(r[i] > 0.0) || !std::isfinite(r[i])) throw error(t.where(i) + ": radius must be positive and finite");
        const vec3 c(x[i], y[i], z[i]);
        if (!c.allFinite()) throw error(t.where(i) + ": non-finite position");
        spheres.push_back(c, r[i]);
    }
    if (spheres.size() == 0) throw error(source + ": no particles");
    // Thrown at the first pair beyond the limit, so that a file of particles all at one point is refused at once.
    for_each_overlapping_pair(spheres, [&](std::uint32_t i, std::uint32_t j, double distance) {
        const double smaller = std::min(spheres.radii[i], spheres.radii[j]);
        const double rel = (spheres.radii[i] + spheres.radii[j] - distance) / smaller;
        if (distance == 0.0)
            throw error(fmt::format("{} and {}: particles {} and {} are at the same point", t.where(i), t.where(j), i, j));
        if (rel > max_file_overlap_rel)
            throw error(fmt::format("{} and {}: particles {} and {} overlap by {:.3g} m, {:.3g} of the smaller radius "
                                    "(at most {:g} is a packing)",
                                    t.where(i), t.where(j), i, j, rel * smaller, rel, max_file_overlap_rel));
    });
    return spheres;
}

[[nodiscard]] inline sphere_packing load_particles_csv(const std::filesystem::path& path) {
    return parse_particles_csv(read_file(path), path.string());
}

inline void save_bonds_csv(const std::filesystem::path& path, const sphere_packing& spheres, const bond_set& bonds) {
    csv_writer w({"i", "j", "radius", "gap", "centre_distance", "volume"});
    for (const bond& b : bonds)
        w.row(b.i, b.j, b.radius, b.gap, (spheres.centres[b.i] - spheres.centres[b.j]).norm(), b.volume);
    w.save(path);
}

// The longest surface gap a bond in a file may span: five times the larger radius of its pair. The calibration bonds
// the spanning tree and the pairs within l*, and l* grows with the binder ratio b. The longest bonds agglo-generate
// makes (a from 0 to 1, a few seeds) span 0.83 of the larger radius at the paper's b = 0.1, 1.46 at b = 0.3, 2.65
// with binder filling the whole pore space of the paper's packing density 0.56 (b = 0.78), and 4.64 with binder
// filling the pores at density 0.3 (b = 2.31, a = 0.75), where more binder than pore space is no agglomerate. Five
// radii hold two particles of the larger size side by side between the surfaces: such particles are not
// neighbours, and the bond is a misread file (indices, units), like the 8 mm bond in an agglomerate of 0.5 mm spheres.
inline constexpr double max_file_bond_gap_per_radius = 5.0;

// Reads the bonds for `spheres` of a bonds.csv held in `text` (columns i, j, radius); `source` names it in errors.
// Gap and volume are recomputed from the positions, so they always agree with the geometry whatever tool wrote the
// file.
[[nodiscard]] inline bond_set parse_bonds_csv(std::string_view text, const std::string& source,
                                              const sphere_packing& spheres) {
    const csv_table t = csv_table::parse(text, source);
    const auto i = t.column("i"), j = t.column("j"), radius = t.column("radius");
    bond_set bonds;
    bonds.reserve(t.rows());
    const auto n = static_cast<double>(spheres.size());
    std::unordered_map<std::uint64_t, std::size_t> row_of;  // (i, j) -> the row that listed it
    for (std::size_t k = 0; k < t.rows(); ++k) {
        const std::string where = t.where(k);
        for (const auto& [name, index] : {std::pair{"i", i[k]}, std::pair{"j", j[k]}}) {
            if (index != std::floor(index))
                throw error(fmt::format("{}: column '{}': particle index {} is not an integer", where, name, index));
            if (!(index >= 0 && index < n))
                throw error(fmt::format("{}: column '{}': particle index {} out of range [0, {})", where, name, index,
                                        spheres.size()));
        }
        if (i[k] == j[k]) throw error(where + ": a bond needs two different particles");
        bond b;
        b.i = static_cast<std::uint32_t>(std::min(i[k], j[k]));
        b.j = static_cast<std::uint32_t>(std::max(i[k], j[k]));
        const auto [first, inserted] = row_of.emplace((std::uint64_t{b.i} << 32) | b.j, k);
        if (!inserted)
            throw error(fmt::format("{}: bond {}-{} is listed twice (first at {})", where, b.i, b.j,
                                    t.where(first->second)));
        b.radius = radius[k];
        if (!(b.radius > 0.0) || b.radius > std::min(spheres.radii[b.i], spheres.radii[b.j]))
            throw error(where + ": bond radius must be in (0, smaller particle radius]");
        const double distance = (spheres.centres[b.i] - spheres.centres[b.j]).norm();
        b.gap = surface_gap(spheres.centres[b.i], spheres.radii[b.i], spheres.centres[b.j], spheres.radii[b.j]);
        const double larger = std::max(spheres.radii[b.i], spheres.radii[b.j]);
        if (b.gap > max_file_bond_gap_per_radius * larger)
            throw error(fmt::format("{}: bond {}-{} spans a surface gap of {:.3g} m, more than {:g} times the larger "
                                    "radius {:.3g} m (no calibration bonds so far: wrong indices or units?)",
                                    where, b.i, b.j, b.gap, max_file_bond_gap_per_radius, larger));
        b.volume = bond_volume(distance, spheres.radii[b.i], spheres.radii[b.j], b.radius);
        bonds.push_back(b);
    }
    return bonds;
}

[[nodiscard]] inline bond_set load_bonds_csv(const std::filesystem::path& path, const sphere_packing& spheres) {
    return parse_bonds_csv(read_file(path), path.string(), spheres);
}

inline void save_agglomerate_vtk(const std::filesystem::path& path, const sphere_packing& spheres,
                                 const bond_set& bonds) {
    vtk_polydata poly(spheres.centres);
    poly.add_point_data("radius", spheres.radii);
    std::vector<double> bond_radius, bond_vol;
    for (const bond& b : bonds) {
        poly.add_line(b.i, b.j);
        bond_radius.push_back(b.radius);
        bond_vol.push_back(b.volume);
    }
    poly.add_line_data("bond_radius", std::move(bond_radius));
    poly.add_line_data("bond_volume", std::move(bond_vol));
    poly.save(path, "agglo agglomerate");
}

}  // namespace agglo::io

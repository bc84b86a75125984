// The agglomerate file formats shared by agglo-generate, agglo-compress and other tools:
//   particles.csv   x, y, z, radius                       (m)
//   bonds.csv       i, j, radius, length, volume          (0-based particle indices; m, m, m^3)
//                   length is the surface gap along the centre line, |x_i - x_j| - r_i - r_j (negative: overlap)
//   agglomerate.vtk ParaView polydata of particles (radius, size class) and bonds (radius, volume)
// Readers accept any tool's files with these columns in any order, and check indices and values.
#pragma once

#include <cmath>
#include <filesystem>

#include "agglo/bonds/bond_set.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/particles.hpp"
#include "agglo/geometry/bond_volume.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/io/vtk.hpp"

namespace agglo::io {

inline void save_particles_csv(const std::filesystem::path& path, const sphere_packing& spheres) {
    csv_writer w({"x", "y", "z", "radius"});
    for (std::size_t i = 0; i < spheres.size(); ++i)
        w.row(spheres.centres[i].x(), spheres.centres[i].y(), spheres.centres[i].z(), spheres.radii[i]);
    w.save(path);
}

[[nodiscard]] inline sphere_packing load_particles_csv(const std::filesystem::path& path) {
    const csv_table t = csv_table::load(path);
    const auto x = t.column("x"), y = t.column("y"), z = t.column("z"), r = t.column("radius");
    sphere_packing spheres;
    spheres.reserve(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i) {
        if (!(r[i] > 0.0) || !std::isfinite(r[i]))
            throw error(path.string() + ": row " + std::to_string(i + 1) + ": radius must be positive and finite");
        const vec3 c(x[i], y[i], z[i]);
        if (!c.allFinite()) throw error(path.string() + ": row " + std::to_string(i + 1) + ": non-finite position");
        spheres.push_back(c, r[i]);
    }
    if (spheres.size() == 0) throw error(path.string() + ": no particles");
    return spheres;
}

inline void save_bonds_csv(const std::filesystem::path& path, const bond_set& bonds) {
    csv_writer w({"i", "j", "radius", "length", "volume"});
    for (const bond& b : bonds) w.row(b.i, b.j, b.radius, b.gap, b.volume);
    w.save(path);
}

// Reads bonds for `spheres` (columns i, j, radius). Length and volume are recomputed from the positions, so they
// always agree with the geometry whatever tool wrote the file.
[[nodiscard]] inline bond_set load_bonds_csv(const std::filesystem::path& path, const sphere_packing& spheres) {
    const csv_table t = csv_table::load(path);
    const auto i = t.column("i"), j = t.column("j"), radius = t.column("radius");
    bond_set bonds;
    bonds.reserve(t.rows());
    const auto n = static_cast<double>(spheres.size());
    for (std::size_t k = 0; k < t.rows(); ++k) {
        const std::string where = path.string() + ": row " + std::to_string(k + 1);
        if (!(i[k] >= 0 && i[k] < n && j[k] >= 0 && j[k] < n) || i[k] != std::floor(i[k]) || j[k] != std::floor(j[k]))
            throw error(where + ": particle index out of range [0, " + std::to_string(spheres.size()) + ")");
        if (i[k] == j[k]) throw error(where + ": a bond needs two different particles");
        bond b;
        b.i = static_cast<std::uint32_t>(std::min(i[k], j[k]));
        b.j = static_cast<std::uint32_t>(std::max(i[k], j[k]));
        b.radius = radius[k];
        if (!(b.radius > 0.0) || b.radius > std::min(spheres.radii[b.i], spheres.radii[b.j]))
            throw error(where + ": bond radius must be in (0, smaller particle radius]");
        const double distance = (spheres.centres[b.i] - spheres.centres[b.j]).norm();
        b.gap = surface_gap(spheres.centres[b.i], spheres.radii[b.i], spheres.centres[b.j], spheres.radii[b.j]);
        b.volume = bond_volume(distance, spheres.radii[b.i], spheres.radii[b.j], b.radius);
        bonds.push_back(b);
    }
    return bonds;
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

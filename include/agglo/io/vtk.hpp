// ParaView-readable output: legacy VTK polydata (particles as vertices carrying their radius and other point data,
// bonds as lines carrying cell data) and the ".vtk.series" JSON index with which ParaView opens a time series of
// snapshots as one dataset. In ParaView: apply a Glyph filter (sphere, scale by "radius", factor 2) to see spheres.
// Cost: linear in particles plus bonds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/io/atomic_file.hpp"

namespace agglo::io {

class vtk_polydata {
public:
    explicit vtk_polydata(std::vector<vec3> points) : points_(std::move(points)) {}

    void add_line(std::size_t a, std::size_t b) { lines_.emplace_back(a, b); }
    void add_point_data(std::string name, std::vector<double> values) {
        if (values.size() != points_.size()) throw error("vtk point data '" + name + "' has the wrong length");
        point_data_.emplace_back(std::move(name), std::move(values));
    }
    void add_line_data(std::string name, std::vector<double> values) {
        if (values.size() != lines_.size()) throw error("vtk line data '" + name + "' has the wrong length");
        line_data_.emplace_back(std::move(name), std::move(values));
    }

    [[nodiscard]] std::string str(std::string_view title = "agglo") const {
        std::string s = fmt::format("# vtk DataFile Version 3.0\n{}\nASCII\nDATASET POLYDATA\nPOINTS {} double\n", title,
                                    points_.size());
        for (const vec3& p : points_) s += fmt::format("{:.9g} {:.9g} {:.9g}\n", p.x(), p.y(), p.z());
        const std::size_t n = points_.size(), m = lines_.size();
        s += fmt::format("VERTICES {} {}\n", n, 2 * n);
        for (std::size_t i = 0; i < n; ++i) s += fmt::format("1 {}\n", i);
        if (m > 0) {
            s += fmt::format("LINES {} {}\n", m, 3 * m);
            for (const auto& [a, b] : lines_) s += fmt::format("2 {} {}\n", a, b);
        }
        // Cell data covers vertices first, then lines: vertices get 0 in line fields and lines get 0 in a
        // "is_bond" marker so both can be filtered.
        s += fmt::format("CELL_DATA {}\nSCALARS is_bond int 1\nLOOKUP_TABLE default\n", n + m);
        for (std::size_t i = 0; i < n; ++i) s += "0\n";
        for (std::size_t k = 0; k < m; ++k) s += "1\n";
        for (const auto& [name, values] : line_data_) {
            s += fmt::format("SCALARS {} double 1\nLOOKUP_TABLE default\n", name);
            for (std::size_t i = 0; i < n; ++i) s += "0\n";
            for (double v : values) s += fmt::format("{:.9g}\n", v);
        }
        if (!point_data_.empty()) {
            s += fmt::format("POINT_DATA {}\n", n);
            for (const auto& [name, values] : point_data_) {
                s += fmt::format("SCALARS {} double 1\nLOOKUP_TABLE default\n", name);
                for (double v : values) s += fmt::format("{:.9g}\n", v);
            }
        }
        return s;
    }

    void save(const std::filesystem::path& path, std::string_view title = "agglo") const {
        write_file_atomically(path, str(title));
    }

private:
    std::vector<vec3> points_;
    std::vector<std::pair<std::size_t, std::size_t>> lines_;
    std::vector<std::pair<std::string, std::vector<double>>> point_data_, line_data_;
};

// The ParaView file-series index: {"file-series-version": "1.0", "files": [{"name": ..., "time": ...}, ...]}.
inline void save_vtk_series(const std::filesystem::path& path,
                            const std::vector<std::pair<std::string, double>>& files_and_times) {
    std::string s = "{\n  \"file-series-version\": \"1.0\",\n  \"files\": [\n";
    for (std::size_t k = 0; k < files_and_times.size(); ++k)
        s += fmt::format("    {{\"name\": \"{}\", \"time\": {:.17g}}}{}\n", files_and_times[k].first,
                         files_and_times[k].second, k + 1 < files_and_times.size() ? "," : "");
    write_file_atomically(path, s + "  ]\n}\n");
}

}  // namespace agglo::io

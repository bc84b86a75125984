// What a study leaves in its output folder once its records are collected (study_merge.hpp): results.csv (one row
// per agglomerate, by index), the paper's figures as PNG (study_figures.hpp) and report.md (study_report.hpp).
// Cost: O(count) plus the figures' rendering.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agglo/io/atomic_file.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/app/study/study_figures.hpp"
#include "agglo/app/study/study_merge.hpp"
#include "agglo/app/study/study_record.hpp"
#include "agglo/app/study/study_report.hpp"

namespace agglo::study {

// Writes results.csv, the figures and report.md into out; returns the file names.
inline std::vector<std::string> write_study_outputs(const collected_study& study, const std::filesystem::path& out,
                                                    const std::vector<std::string>& notes = {}) {
    std::filesystem::create_directories(out);
    const std::string csv = results_csv(study.records);
    io::write_file_atomically(out / "results.csv", csv);
    const io::csv_table table = io::csv_table::parse(csv, (out / "results.csv").string());

    std::map<std::uint64_t, std::filesystem::path> folder_of;
    for (std::size_t k = 0; k < study.records.size(); ++k) folder_of[study.records[k].index] = study.folders[k];
    const curve_source curves = [&](std::uint64_t index, double mixing_ratio) -> std::optional<study_curve> {
        const auto it = folder_of.find(index);
        if (it == folder_of.end()) return std::nullopt;
        return load_curve_if_any(it->second, index, mixing_ratio);
    };
    std::vector<std::string> files = {"results.csv"};
    for (const std::string& f : write_figures(table, curves, out)) files.push_back(f);

    report_context ctx;
    ctx.planned = study.count;
    ctx.missing = study.missing;
    ctx.notes = notes;
    for (const study_record& r : study.records)
        if (r.failed()) ctx.failures.emplace_back(r.index, r.error);
    io::write_file_atomically(out / "report.md", study_report(table, ctx));
    files.push_back("report.md");
    return files;
}

}  // namespace agglo::study

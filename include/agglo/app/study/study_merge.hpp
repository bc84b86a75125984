// Joins the output folders of a study's shards (or the one folder of an unsharded run): checks that they hold the
// same study (equal manifests, study.json), collects every finished record, sorted by agglomerate index, and writes
// them as results.csv, one row per agglomerate. A record found in two folders must agree in everything but the wall
// times. Cost: O(count) file reads.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/io/atomic_file.hpp"
#include "agglo/io/csv.hpp"
#include "agglo/io/json.hpp"
#include "agglo/app/study/study_record.hpp"
#include "agglo/app/study/study_settings.hpp"

namespace agglo::study {

struct collected_study {
    std::string manifest;                        // study.json, the same in every folder
    std::uint64_t count = 0;                     // agglomerates the study plans
    std::vector<study_record> records;           // finished ones, ascending index
    std::vector<std::filesystem::path> folders;  // where each record lies (its curve is beside it)
    std::vector<std::uint64_t> missing;          // planned indices with no record
};

[[nodiscard]] inline std::uint64_t manifest_count(const std::string& manifest, const std::string& source) {
    const auto fields = io::parse_flat_json(manifest, source);
    const auto it = fields.find("count");
    const std::string* text = it == fields.end() ? nullptr : std::get_if<std::string>(&it->second);
    std::uint64_t count = 0;
    if (text == nullptr || std::from_chars(text->data(), text->data() + text->size(), count).ec != std::errc())
        throw error(source + ": no 'count' (not an agglo-study folder?)");
    return count;
}

[[nodiscard]] inline collected_study collect_study(std::span<const std::filesystem::path> folders) {
    if (folders.empty()) throw error("agglo-study: nothing to merge (no folders given)");
    collected_study out;
    std::map<std::uint64_t, std::pair<study_record, std::filesystem::path>> found;
    for (const auto& folder : folders) {
        const auto manifest_path = folder / "study.json";
        if (!std::filesystem::exists(manifest_path))
            throw error(manifest_path.string() + " does not exist: not an agglo-study output folder");
        const std::string manifest = io::read_file(manifest_path);
        if (out.manifest.empty()) {
            out.manifest = manifest;
            out.count = manifest_count(manifest, manifest_path.string());
        } else if (manifest != out.manifest) {
            throw study_mismatch(fmt::format("{} and {} hold different studies (their study.json differ)",
                                             (folders[0] / "study.json").string(), manifest_path.string()));
        }
        const auto dir = folder / "agglomerates";
        if (!std::filesystem::exists(dir)) continue;
        for (const auto& entry : std::filesystem::directory_iterator(dir)) {
            const std::string name = entry.path().filename().string();
            if (!name.starts_with("agglomerate_") || entry.path().extension() != ".json") continue;
            study_record r = parse_record(io::read_file(entry.path()), entry.path().string());
            if (r.index >= out.count)
                throw study_mismatch(fmt::format("{}: index {} is beyond the study's {} agglomerates",
                                                 entry.path().string(), r.index, out.count));
            const auto [it, inserted] = found.try_emplace(r.index, r, folder);
            if (inserted) continue;
            const study_record& first = it->second.first;
            bool same = first.seed == r.seed && first.mixing_ratio == r.mixing_ratio && first.error == r.error;
            for (std::size_t k = 0; k < r.values.size(); ++k) {
                const double x = first.values[k], y = r.values[k];
                if (!is_timing_column(record_columns()[k]) && !(x == y || (std::isnan(x) && std::isnan(y)))) same = false;
            }
            if (!same)
                throw study_mismatch(fmt::format("agglomerate {} differs between {} and {}", r.index,
                                                 it->second.second.string(), folder.string()));
        }
    }
    for (std::uint64_t i = 0; i < out.count; ++i) {
        const auto it = found.find(i);
        if (it == found.end()) {
            out.missing.push_back(i);
            continue;
        }
        out.records.push_back(std::move(it->second.first));
        out.folders.push_back(std::move(it->second.second));
    }
    return out;
}

// results.csv: index, seed, mixing_ratio, failed, then record_columns(); non-finite values as "nan".
[[nodiscard]] inline std::string results_csv(std::span<const study_record> records) {
    std::vector<std::string> columns = {"index", "seed", "mixing_ratio", "failed"};
    columns.insert(columns.end(), record_columns().begin(), record_columns().end());
    std::string text = fmt::format("{}\n", fmt::join(columns, ","));
    for (const study_record& r : records) {
        text += fmt::format("{},{},{:.17g},{}", r.index, r.seed, r.mixing_ratio, r.failed() ? 1 : 0);
        for (const double v : r.values) text += std::isfinite(v) ? fmt::format(",{:.17g}", v) : std::string(",nan");
        text += '\n';
    }
    return text;
}

}  // namespace agglo::study

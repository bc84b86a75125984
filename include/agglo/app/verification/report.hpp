// Serialisation of verification results: check records as a JSON array (one object per check and compared quantity,
// the format of agglo-verify's verification.json) and data tables as CSV. Doubles are written with 17 significant
// digits (exact round trip); non-finite values become null in JSON and "nan" in CSV. Cost: linear in the output.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "agglo/io/json.hpp"
#include "agglo/app/verification/record.hpp"

namespace agglo::verification {

[[nodiscard]] inline io::json_object to_json(const check_record& r) {
    io::json_object inputs;
    for (const auto& [name, value] : r.inputs) inputs.add(name, value);
    io::json_object o;
    o.add("name", r.name)
        .add("inputs", inputs)
        .add("expected", r.expected)
        .add("source", r.source)
        .add("measured", r.measured)
        .add("rel_error", r.rel_error)
        .add("tolerance", r.tolerance)
        .add("tolerance_reason", r.tolerance_reason)
        .add("comparison", to_string(r.kind))
        .add("pass", r.pass);
    return o;
}

// A JSON array of the records, one object each.
[[nodiscard]] inline std::string records_json(const std::vector<check_record>& records) {
    std::string s = "[\n";
    for (std::size_t k = 0; k < records.size(); ++k) {
        std::string object = to_json(records[k]).str(1);
        s += "  " + object + (k + 1 < records.size() ? ",\n" : "\n");
    }
    return s + "]\n";
}

[[nodiscard]] inline std::string table_csv(const data_table& t) {
    std::string s;
    for (std::size_t k = 0; k < t.columns.size(); ++k) s += (k ? "," : "") + t.columns[k];
    s += '\n';
    for (const auto& row : t.rows) {
        // Appended piece by piece: "," + a temporary string inserts at its front, where GCC 12 warns (-Wrestrict).
        for (std::size_t k = 0; k < row.size(); ++k) {
            if (k) s += ',';
            s += std::isfinite(row[k]) ? fmt::format("{:.17g}", row[k]) : std::string("nan");
        }
        s += '\n';
    }
    return s;
}

}  // namespace agglo::verification

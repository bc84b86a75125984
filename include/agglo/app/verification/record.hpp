// The result of one verification comparison, shared by the unit tests and agglo-verify: what was compared (name,
// inputs), against what (expected value and the reference it was computed from), what came out (measured), how far
// apart they are (rel_error) and how far they may be (tolerance, with the reason for that tolerance).
//
// Three kinds of comparison:
//   relative   rel_error = |measured - expected| / scale (scale = |expected| unless given), pass iff <= tolerance
//   at_most    a bound: rel_error = max(0, measured - expected) / scale, pass iff <= tolerance
//   at_least   a bound: rel_error = max(0, expected - measured) / scale, pass iff <= tolerance
// A non-finite measured value never passes. Cost: O(1) per record.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace agglo::verification {

enum class comparison { relative, at_most, at_least };

[[nodiscard]] inline const char* to_string(comparison c) noexcept {
    switch (c) {
        case comparison::at_most:
            return "at_most";
        case comparison::at_least:
            return "at_least";
        default:
            return "relative";
    }
}

// Named inputs, SI units (the unit belongs in the name: "radius_m", "speed_m_per_s").
using check_inputs = std::vector<std::pair<std::string, double>>;

struct check_record {
    std::string name;  // group.case.quantity, e.g. "chung_ooi_1.glass.peak_force"
    check_inputs inputs;
    double expected = 0.0;  // computed from its formula in the code
    std::string source;     // the reference and formula behind `expected`
    double measured = 0.0;
    double rel_error = 0.0;
    double tolerance = 0.0;
    std::string tolerance_reason;  // why the tolerance is what it is
    comparison kind = comparison::relative;
    bool pass = false;
};

struct check_spec {
    std::string name;
    check_inputs inputs;
    double expected = 0.0;
    std::string source;
    double tolerance = 0.0;
    std::string tolerance_reason;
    comparison kind = comparison::relative;
    double scale = 0.0;  // > 0: divide errors by this instead of |expected|
};

[[nodiscard]] inline check_record evaluate(check_spec spec, double measured) {
    check_record r;
    r.name = std::move(spec.name);
    r.inputs = std::move(spec.inputs);
    r.expected = spec.expected;
    r.source = std::move(spec.source);
    r.measured = measured;
    r.tolerance = spec.tolerance;
    r.tolerance_reason = std::move(spec.tolerance_reason);
    r.kind = spec.kind;
    const double scale = spec.scale > 0.0 ? spec.scale : std::abs(spec.expected);
    double difference = 0.0;
    switch (spec.kind) {
        case comparison::relative:
            difference = std::abs(measured - spec.expected);
            break;
        case comparison::at_most:
            difference = std::max(0.0, measured - spec.expected);
            break;
        case comparison::at_least:
            difference = std::max(0.0, spec.expected - measured);
            break;
    }
    if (!std::isfinite(measured)) difference = std::numeric_limits<double>::infinity();
    r.rel_error = scale > 0.0 ? difference / scale : difference;
    r.pass = std::isfinite(measured) && r.rel_error <= spec.tolerance;
    return r;
}

// A table of numbers a check produced besides its records (curves for plots and CSV files).
struct data_table {
    std::string name;  // file stem, e.g. "chung_ooi_4"
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;

    void add_row(std::vector<double> row) { rows.push_back(std::move(row)); }
    [[nodiscard]] std::vector<double> column(const std::string& c) const {
        std::vector<double> out;
        for (std::size_t k = 0; k < columns.size(); ++k)
            if (columns[k] == c) {
                out.reserve(rows.size());
                for (const auto& row : rows) out.push_back(k < row.size() ? row[k] : std::nan(""));
            }
        return out;
    }
};

// What a group of checks returns.
struct check_report {
    std::vector<check_record> records;
    std::vector<data_table> tables;

    void add(check_record r) { records.push_back(std::move(r)); }
    void append(check_report other) {
        for (auto& r : other.records) records.push_back(std::move(r));
        for (auto& t : other.tables) tables.push_back(std::move(t));
    }
    [[nodiscard]] bool all_pass() const noexcept {
        return std::all_of(records.begin(), records.end(), [](const check_record& r) { return r.pass; });
    }
    [[nodiscard]] std::size_t failures() const noexcept {
        return static_cast<std::size_t>(
            std::count_if(records.begin(), records.end(), [](const check_record& r) { return !r.pass; }));
    }
};

}  // namespace agglo::verification

// Errors: every exception agglo throws derives from agglo::error. Bad parameters throw agglo::invalid_parameter,
// whose message names the parameter, the value it got and the valid range, so that a command-line program can print
// it as one line and exit non-zero.
#pragma once

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

namespace agglo {

class error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class invalid_parameter : public error {
public:
    invalid_parameter(std::string_view name, double value, std::string_view valid_range)
        : error(compose(name, value, valid_range)), name_(name) {}
    invalid_parameter(std::string_view name, std::string_view message) : error(std::string(name) + ": " + std::string(message)), name_(name) {}

    [[nodiscard]] const std::string& parameter() const noexcept { return name_; }

private:
    static std::string compose(std::string_view name, double value, std::string_view valid_range);
    std::string name_;
};

// A run that became unphysical (non-finite state, runaway energy) and was stopped.
class numerical_instability : public error {
public:
    using error::error;
};

namespace detail {
// Shortest text that reads back as the same double.
inline std::string format_number(double v) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
}
}  // namespace detail

inline std::string invalid_parameter::compose(std::string_view name, double value, std::string_view valid_range) {
    return std::string(name) + " = " + detail::format_number(value) + " is invalid; valid range: " +
           std::string(valid_range);
}

// Interval checks: NaN is never in range. Brackets name the closed ends, parentheses the open ones.
inline void require_closed(std::string_view name, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi))
        throw invalid_parameter(name, value, "[" + detail::format_number(lo) + ", " + detail::format_number(hi) + "]");
}
inline void require_open(std::string_view name, double value, double lo, double hi) {
    if (!(value > lo && value < hi))
        throw invalid_parameter(name, value, "(" + detail::format_number(lo) + ", " + detail::format_number(hi) + ")");
}
inline void require_left_open(std::string_view name, double value, double lo, double hi) {
    if (!(value > lo && value <= hi))
        throw invalid_parameter(name, value, "(" + detail::format_number(lo) + ", " + detail::format_number(hi) + "]");
}
inline void require_right_open(std::string_view name, double value, double lo, double hi) {
    if (!(value >= lo && value < hi))
        throw invalid_parameter(name, value, "[" + detail::format_number(lo) + ", " + detail::format_number(hi) + ")");
}
inline void require_positive(std::string_view name, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) throw invalid_parameter(name, value, "(0, inf)");
}
inline void require_non_negative(std::string_view name, double value) {
    if (!(value >= 0.0) || !std::isfinite(value)) throw invalid_parameter(name, value, "[0, inf)");
}

}  // namespace agglo

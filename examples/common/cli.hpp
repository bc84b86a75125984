// A small command-line parser shared by the example programs: --name VALUE options bound to variables, flags,
// --help, and clear one-line errors for unknown flags, missing values and values that are not numbers.
#pragma once

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <agglo/core/error.hpp>

namespace agglo::cli {

class usage_error : public agglo::error {
public:
    using agglo::error::error;
};

// The flag a user types for each parameter name that agglo::invalid_parameter reports, for one group of parameters
// (a name such as youngs_modulus means a different flag in each material).
using flag_names = std::vector<std::pair<std::string_view, std::string_view>>;

// Runs `check`; an invalid_parameter it throws is thrown again with every parameter name in its message (the one
// it is about, and any its range refers to) replaced by the flag, so that errors name what the user typed. The
// library has no flags and keeps its names; the programs translate where they bind the options.
template <class Check>
decltype(auto) with_flag_names(const flag_names& names, Check&& check) {
    try {
        return check();
    } catch (const invalid_parameter& e) {
        const std::string_view what = e.what();
        std::string text;
        bool renamed = false;
        const auto is_word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
        for (std::size_t k = 0; k < what.size();) {
            std::size_t end = k;
            while (end < what.size() && is_word(what[end])) ++end;
            if (end == k) {
                text += what[k++];
                continue;
            }
            const std::string_view word = what.substr(k, end - k);
            const auto it = std::find_if(names.begin(), names.end(), [&](const auto& n) { return n.first == word; });
            renamed = renamed || it != names.end();
            text += it != names.end() ? it->second : word;
            k = end;
        }
        if (!renamed) throw;
        throw usage_error(text);
    }
}

class parser {
public:
    parser(std::string program, std::string description)
        : program_(std::move(program)), description_(std::move(description)) {}

    void option(std::string name, std::string metavar, std::string help, double* target) {
        add(std::move(name), std::move(metavar), std::move(help), fmt::format("{:g}", *target),
            [target, this](std::string_view n, std::string_view v) { *target = to_double(n, v); },
            [target] { return fmt::format("{}", *target); });
    }
    void option(std::string name, std::string metavar, std::string help, std::uint64_t* target) {
        add(std::move(name), std::move(metavar), std::move(help), fmt::format("{}", *target),
            [target, this](std::string_view n, std::string_view v) { *target = to_uint(n, v); },
            [target] { return fmt::format("{}", *target); });
    }
    void option(std::string name, std::string metavar, std::string help, int* target) {
        add(std::move(name), std::move(metavar), std::move(help), fmt::format("{}", *target),
            [target, this](std::string_view n, std::string_view v) { *target = static_cast<int>(to_uint(n, v)); },
            [target] { return fmt::format("{}", *target); });
    }
    void option(std::string name, std::string metavar, std::string help, std::string* target) {
        add(std::move(name), std::move(metavar), std::move(help), *target,
            [target](std::string_view, std::string_view v) { *target = std::string(v); }, [target] { return *target; });
    }
    void option(std::string name, std::string metavar, std::string help, std::filesystem::path* target) {
        add(std::move(name), std::move(metavar), std::move(help), target->string(),
            [target](std::string_view, std::string_view v) { *target = std::filesystem::path(v); },
            [target] { return target->lexically_normal().string(); });
    }
    // A choice among named values: the names on the command line, the value itself in the target, so that nothing
    // is converted in a second pass. `values` pairs each name with its value.
    template <class Value>
    void choice(std::string name, std::vector<std::pair<std::string, Value>> values, std::string help, Value* target) {
        std::vector<std::string> names;
        for (const auto& entry : values) names.push_back(entry.first);
        const auto name_of_value = [values](const Value& v) {
            for (const auto& [text, value] : values)
                if (value == v) return text;
            return std::string("?");
        };
        add(std::move(name), fmt::format("{}", fmt::join(names, "|")), std::move(help), name_of_value(*target),
            [target, values, names](std::string_view n, std::string_view v) {
                for (const auto& [text, value] : values)
                    if (text == v) {
                        *target = value;
                        return;
                    }
                throw usage_error(fmt::format("{}: '{}' is not one of {}", n, v, fmt::join(names, ", ")));
            },
            [target, name_of_value] { return name_of_value(*target); });
    }
    // The choice among `values`, each named by name_of(value) as the library names it in its files.
    template <class Value>
    void choice(std::string name, std::initializer_list<Value> values, std::string help, Value* target) {
        std::vector<std::pair<std::string, Value>> named;
        for (const Value v : values) named.emplace_back(name_of(v), v);
        choice(std::move(name), std::move(named), std::move(help), target);
    }
    void flag(std::string name, std::string help, bool* target) {
        options_.push_back({std::move(name), "", std::move(help), "", {},
                            [target] { return std::string(*target ? "true" : "false"); }, target});
    }

    // Returns false when --help was given (the help has been printed); throws usage_error on bad input.
    [[nodiscard]] bool parse(int argc, char** argv) {
        for (int k = 1; k < argc; ++k) {
            std::string_view arg = argv[k];
            if (arg == "--help" || arg == "-h") {
                print_help();
                return false;
            }
            std::string_view value;
            bool has_inline_value = false;
            if (const auto eq = arg.find('='); arg.starts_with("--") && eq != std::string_view::npos) {
                value = arg.substr(eq + 1);
                arg = arg.substr(0, eq);
                has_inline_value = true;
            }
            const spec* s = find(arg);
            if (s == nullptr)
                throw usage_error(fmt::format("unknown option '{}' (see {} --help)", arg, program_));
            given_.push_back(s->name);
            if (s->flag_target != nullptr) {
                if (has_inline_value) throw usage_error(fmt::format("{} takes no value", arg));
                *s->flag_target = true;
                continue;
            }
            if (!has_inline_value) {
                if (k + 1 >= argc) throw usage_error(fmt::format("{} needs a value ({})", arg, s->metavar));
                value = argv[++k];
            }
            s->set(arg, value);
        }
        return true;
    }

    // Whether the command line named this option (in either form, --name VALUE or --name=VALUE), so that a preset
    // can leave it as given.
    [[nodiscard]] bool given(std::string_view name) const {
        return std::find(given_.begin(), given_.end(), name) != given_.end();
    }

    // Refuses the options among `names` that the command line named: they do not apply to the input it chose, and
    // ignoring them would run something else than the user asked for.
    void refuse_given(std::initializer_list<std::string_view> names, std::string_view why) const {
        for (const std::string_view name : names)
            if (given(name)) throw usage_error(fmt::format("{} does not apply {}", name, why));
    }

    // Every option's value as parsed, one "--name value" line each, in the order of the help, but for `excluded`: the
    // same text for the same run however its command line was spelled (--name=V or --name V, 0.20 or 0.2, any
    // order, a default given or left out), so that a resume compares values, not what was typed.
    [[nodiscard]] std::string parsed_values(std::initializer_list<std::string_view> excluded) const {
        std::string text;
        for (const auto& s : options_)
            if (std::find(excluded.begin(), excluded.end(), s.name) == excluded.end())
                text += s.name + " " + s.value() + "\n";
        return text;
    }

    void print_help() const {
        std::string text = fmt::format("usage: {} [options]\n\n{}\n\noptions:\n", program_, description_);
        for (const auto& s : options_) {
            const std::string left = s.metavar.empty() ? s.name : s.name + " " + s.metavar;
            text += fmt::format("  {:<34} {}", left, s.help);
            if (!s.default_text.empty()) text += fmt::format(" (default: {})", s.default_text);
            text += '\n';
        }
        text += fmt::format("  {:<34} {}\n", "--help", "print this help and exit");
        std::fputs(text.c_str(), stdout);
    }

private:
    struct spec {
        std::string name, metavar, help, default_text;
        std::function<void(std::string_view, std::string_view)> set;
        std::function<std::string()> value;  // the current value, exact (shortest text that reads back the same)
        bool* flag_target = nullptr;
    };
    void add(std::string name, std::string metavar, std::string help, std::string default_text,
             std::function<void(std::string_view, std::string_view)> set, std::function<std::string()> value) {
        options_.push_back({std::move(name), std::move(metavar), std::move(help), std::move(default_text),
                            std::move(set), std::move(value), nullptr});
    }
    [[nodiscard]] const spec* find(std::string_view name) const {
        for (const auto& s : options_)
            if (s.name == name) return &s;
        return nullptr;
    }
    double to_double(std::string_view name, std::string_view v) const {
        double x = 0.0;
        const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
        if (ec != std::errc() || ptr != v.data() + v.size() || v.empty())
            throw usage_error(fmt::format("{}: '{}' is not a number", name, v));
        return x;
    }
    std::uint64_t to_uint(std::string_view name, std::string_view v) const {
        std::uint64_t x = 0;
        const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
        if (ec != std::errc() || ptr != v.data() + v.size() || v.empty())
            throw usage_error(fmt::format("{}: '{}' is not a non-negative integer", name, v));
        return x;
    }

    std::string program_, description_;
    std::vector<spec> options_;
    std::vector<std::string> given_;
};

}  // namespace agglo::cli

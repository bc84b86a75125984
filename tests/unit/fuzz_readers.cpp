// Fuzz tests of every reader of the files agglo writes and reads back: particles.csv, bonds.csv, the flat JSON of
// study records and manifests, and the checkpoints of a compression and of a study's agglomerate. Each starts from a
// valid file and damages it as disks, editors and interrupted copies do (truncation, byte flips, huge numbers, NaN,
// wrong column counts, repeated or lost lines). Every damaged input must give either a result that passes the
// reader's own promises or an agglo::error; any other exception fails here, a crash or a memory error fails the
// program (and the sanitiser build, .ci/run), a hang fails ctest's timeout. The seed is fixed and the counts bounded
// (about a second in all); AGGLO_FUZZ_ITERATIONS raises them for a longer campaign (docs/checked-inputs.md).
#include <catch2/catch.hpp>

#include <agglo/experiments/uniaxial_compression.hpp>
#include <agglo/io/checksum.hpp>
#include <agglo/io/json.hpp>
#include <agglo/app/model_io/agglomerate_files.hpp>
#include <agglo/app/study/study_agglomerate.hpp>
#include <agglo/app/study/study_merge.hpp>
#include <agglo/app/study/study_runner.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include <unistd.h>

#include "small_agglomerate.hpp"

namespace fs = std::filesystem;

namespace {

std::size_t iterations(std::size_t ci_count) {
    const char* campaign = std::getenv("AGGLO_FUZZ_ITERATIONS");
    return campaign != nullptr ? static_cast<std::size_t>(std::strtoull(campaign, nullptr, 10)) : ci_count;
}

// Text a number field may become: the extremes of a double, beyond them, not a number, and not numbers at all.
constexpr std::array<std::string_view, 16> hostile_numbers{
    "1e308", "-1e308", "1e400", "-1e400", "nan", "-nan", "inf", "-inf", "4.9e-324", "0", "-0",
    "18446744073709551616", "9007199254740993", "1e", "0x10", ""};

std::size_t position_in(std::mt19937_64& rng, std::size_t size) {
    return std::uniform_int_distribution<std::size_t>(0, size)(rng);
}

// One to three damages of `text`, each a kind that real files suffer.
std::string damage(std::string text, std::mt19937_64& rng) {
    const int count = std::uniform_int_distribution<int>(1, 3)(rng);
    for (int d = 0; d < count; ++d) {
        const std::size_t at = position_in(rng, text.size());
        switch (std::uniform_int_distribution<int>(0, 7)(rng)) {
            case 0:  // truncated, as by an interrupted copy
                text.resize(at);
                break;
            case 1:  // a byte flipped to any value, NUL included
                if (!text.empty())
                    text[std::min(at, text.size() - 1)] =
                        static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
                break;
            case 2: {  // the field around `at` replaced by a hostile number
                std::size_t begin = at, end = at;
                while (begin > 0 && text[begin - 1] != ',' && text[begin - 1] != '\n' && text[begin - 1] != ' ') --begin;
                while (end < text.size() && text[end] != ',' && text[end] != '\n') ++end;
                const auto pick = std::uniform_int_distribution<std::size_t>(0, hostile_numbers.size() - 1)(rng);
                text.replace(begin, end - begin, hostile_numbers[pick]);
                break;
            }
            case 3:  // a separator lost or added: a wrong column count, a key without its value
                if (const auto comma = text.find(',', at); comma != std::string::npos) text.erase(comma, 1);
                else text.insert(at, ",");
                break;
            case 4: {  // a line repeated
                const std::size_t begin = text.rfind('\n', at == 0 ? 0 : at - 1);
                const std::size_t start = begin == std::string::npos ? 0 : begin + 1;
                const std::size_t end = text.find('\n', start);
                if (end != std::string::npos) text.insert(start, text.substr(start, end - start + 1));
                break;
            }
            case 5: {  // a stretch lost
                const std::size_t length = std::uniform_int_distribution<std::size_t>(1, 64)(rng);
                text.erase(at, length);
                break;
            }
            case 6: {  // bytes of another format pasted in
                static constexpr std::array<std::string_view, 6> junk{"\r\n", "\"", "{", "]", "\\", "#"};
                text.insert(at, junk[std::uniform_int_distribution<std::size_t>(0, junk.size() - 1)(rng)]);
                break;
            }
            default:  // an empty or whitespace-only file
                if (std::uniform_int_distribution<int>(0, 9)(rng) == 0) text = std::string(at % 3, '\n');
                break;
        }
    }
    return text;
}

// Runs `read` on `count` damaged copies of `valid`; `check` receives each result that was read.
template <class Read, class Check>
void fuzz(const std::string& valid, std::size_t count, std::uint64_t seed, Read&& read, Check&& check) {
    std::mt19937_64 rng(seed);
    std::size_t refused = 0, read_back = 0;
    for (std::size_t k = 0; k < count; ++k) {
        const std::string input = damage(valid, rng);
        try {
            check(read(input), input);
            ++read_back;
        } catch (const agglo::error&) {
            ++refused;
        } catch (const std::exception& e) {
            FAIL("input " << k << " of seed " << seed << ": " << typeid(e).name() << ": " << e.what());
        }
    }
    // Both outcomes occur, or the damage would not be exercising the reader past its first check.
    CHECK(refused > 0);
    CHECK(read_back > 0);
    CHECK(refused + read_back == count);
}

std::string read_back(const fs::path& path) { return agglo::io::read_file(path); }

const fs::path& scratch() {
    static const struct root {
        fs::path path = fs::temp_directory_path() / ("agglo_test_fuzz_" + std::to_string(::getpid()));
        root() { fs::create_directories(path); }
        ~root() {
            std::error_code ignored;
            fs::remove_all(path, ignored);
        }
    } r;
    return r.path;
}

}  // namespace

TEST_CASE("fuzzed particles.csv: a packing of positive finite radii without overlap beyond the limit, or an error") {
    const auto& agg = agglo_test::small_agglomerate();
    agglo::io::save_particles_csv(scratch() / "particles.csv", agg.spheres);
    const std::string valid = read_back(scratch() / "particles.csv");
    fuzz(valid, iterations(5000), 1,
         [](const std::string& text) { return agglo::io::parse_particles_csv(text, "particles.csv"); },
         [](const agglo::sphere_packing& spheres, const std::string&) {
             REQUIRE(spheres.size() > 0);
             for (std::size_t i = 0; i < spheres.size(); ++i) {
                 REQUIRE(spheres.radii[i] > 0.0);
                 REQUIRE(std::isfinite(spheres.radii[i]));
                 REQUIRE(spheres.centres[i].allFinite());
             }
             REQUIRE(agglo::io::measure_overlaps(spheres).max_overlap_rel <= agglo::io::max_file_overlap_rel);
         });
}

TEST_CASE("fuzzed bonds.csv: distinct in-range bonds no thicker than their particles, or an error") {
    const auto& agg = agglo_test::small_agglomerate();
    agglo::io::save_bonds_csv(scratch() / "bonds.csv", agg.spheres, agg.bonds);
    const std::string valid = read_back(scratch() / "bonds.csv");
    const auto& spheres = agg.spheres;
    fuzz(valid, iterations(5000), 2,
         [&](const std::string& text) { return agglo::io::parse_bonds_csv(text, "bonds.csv", spheres); },
         [&](const agglo::bond_set& bonds, const std::string&) {
             std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
             for (const agglo::bond& b : bonds) {
                 REQUIRE(b.i < b.j);
                 REQUIRE(b.j < spheres.size());
                 REQUIRE(seen.emplace(b.i, b.j).second);
                 REQUIRE(b.radius > 0.0);
                 REQUIRE(b.radius <= std::min(spheres.radii[b.i], spheres.radii[b.j]));
                 REQUIRE(std::isfinite(b.volume));
             }
         });
}

TEST_CASE("fuzzed study records: every column read back, or an error naming the file") {
    agglo::study::study_record r;
    r.index = 17;
    r.seed = 12345678901234567890ULL;
    r.mixing_ratio = 0.37;
    for (std::size_t k = 0; k < r.values.size(); ++k) r.values[k] = 1.0 / static_cast<double>(k + 3);
    r.values[1] = std::nan("");
    const std::string valid = agglo::study::record_json(r);
    std::size_t named = 0, refused = 0;
    fuzz(valid, iterations(5000), 3,
         [&](const std::string& text) {
             try {
                 return agglo::study::parse_record(text, "agglomerate_000017.json");
             } catch (const agglo::error& e) {
                 ++refused;
                 if (std::string_view(e.what()).starts_with("agglomerate_000017.json")) ++named;
                 throw;
             }
         },
         [&](const agglo::study::study_record& read, const std::string&) {
             REQUIRE(read.values.size() == r.values.size());
             REQUIRE(read.index <= (std::uint64_t{1} << 53));
         });
    CHECK(named == refused);
}

TEST_CASE("fuzzed study manifests: this study's, another study's, or damaged, never another exception") {
    agglo::study::study_settings settings;
    settings.count = 300;
    const std::string valid = agglo::study::settings_manifest(settings);
    const fs::path folder = scratch() / "manifest";
    fs::create_directories(folder);
    fuzz(valid, iterations(2000), 4,
         [&](const std::string& text) {
             agglo::io::write_file_atomically(folder / "study.json", text);
             agglo::study::claim_folder(folder, settings);
             return agglo::study::manifest_count(agglo::io::read_file(folder / "study.json"), "study.json");
         },
         [&](std::uint64_t count, const std::string&) { REQUIRE(count == settings.count); });
}

TEST_CASE("fuzzed flat JSON: values of the four kinds, or an error naming the source") {
    agglo::io::json_object j;
    j.add("a", 1.5).add("b", true).add("c", "text \"quoted\"").add("d", std::vector<double>{1, 2}).add("e", std::nan(""));
    const std::string valid = j.str();
    fuzz(valid, iterations(5000), 5, [](const std::string& text) { return agglo::io::parse_flat_json(text, "x.json"); },
         [](const auto& fields, const std::string&) { REQUIRE(fields.size() <= 5); });
}

TEST_CASE("fuzzed compression checkpoints: any damage is refused before a value is used") {
    const auto& agg = agglo_test::small_agglomerate();
    const agglo::compression_params params = agglo_test::fast_params();
    agglo::uniaxial_compression<> run(agg.spheres, agg.bonds, params);
    for (int k = 0; k < 2000; ++k) run.step();
    const std::string valid = run.checkpoint();
    agglo::uniaxial_compression<> target(agg.spheres, agg.bonds, params);
    target.restore(valid);
    CHECK(target.steps() == run.steps());
    std::size_t accepted_unchanged = 0;
    std::mt19937_64 rng(6);
    for (std::size_t k = 0; k < iterations(1000); ++k) {
        std::string input = damage(valid, rng);
        // Damage the binary body as well as its few text-like bytes.
        if (!input.empty()) input[position_in(rng, input.size() - 1)] ^= static_cast<char>(1 + k % 255);
        try {
            target.restore(input);
            REQUIRE(input == valid);
            ++accepted_unchanged;
        } catch (const agglo::error& e) {
            REQUIRE_THAT(e.what(), Catch::Contains("checkpoint"));
        }
    }
    CHECK(accepted_unchanged == 0);
    // Restored from the intact bytes after all the refusals, the run goes on as the original does.
    target.restore(valid);
    for (int k = 0; k < 200; ++k) {
        run.step();
        target.step();
    }
    CHECK(target.state().positions()[0] == run.state().positions()[0]);
}

TEST_CASE("fuzzed study checkpoints: a damaged one is refused as unreadable, so the agglomerate starts afresh") {
    agglo::study::study_settings s;
    s.count = 1;
    s.microstructure.agglomerate_radius = 1.5e-3;
    s.compression.wall_speed = 0.5;
    s.compression.stop_after_break = true;
    s.compression.dt_fraction = 0.3;
    const auto sample = agglo::study::plan_sample(s.master_seed, 0);
    std::string valid;
    agglo::study::agglomerate_hooks hooks;
    hooks.checkpoint_interval_s = 0.0;
    hooks.checkpoint = [&](const std::string& bytes) { valid = bytes; };
    hooks.stop_requested = [] { return true; };
    REQUIRE_FALSE(agglo::study::study_agglomerate(sample, s, hooks).has_value());
    REQUIRE_FALSE(valid.empty());
    std::mt19937_64 rng(7);
    for (std::size_t k = 0; k < iterations(20); ++k) {
        std::string input = damage(valid, rng);
        if (input == valid) continue;
        hooks.resume_from = input;
        REQUIRE_THROWS_AS(agglo::study::study_agglomerate(sample, s, hooks), agglo::study::study_mismatch);
    }
}

#include <catch2/catch.hpp>

#include <agglo/app/study/study_outputs.hpp>
#include <agglo/app/study/study_plan.hpp>
#include <agglo/app/study/study_runner.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace agglo::study;

namespace {

// Six tiny agglomerates (r = 1.5 mm, 15 to 120 particles) with bonds ten times weaker than the paper's, a wall 25
// times faster and a coarse time step, stopped after the breakage: the whole study runs in about a second.
study_settings tiny_settings() {
    study_settings s;
    s.count = 6;
    s.master_seed = 42;
    s.microstructure.agglomerate_radius = 1.5e-3;
    s.compression.wall_speed = 0.5;
    s.compression.binder.tensile_strength = s.compression.binder.shear_strength = 5e6;
    s.compression.stop_after_break = true;
    s.compression.max_deformation = 0.3;
    s.compression.dt_fraction = 0.3;
    s.compression.output_interval = 1e-5;
    return s;
}

// Every folder of this program lies under one temporary root, removed when the program ends.
const fs::path& test_root() {
    static const struct root {
        fs::path path = fs::temp_directory_path() / ("agglo_test_study_" + std::to_string(::getpid()));
        ~root() {
            std::error_code ignored;
            fs::remove_all(path, ignored);
        }
    } r;
    return r.path;
}

fs::path fresh_folder(const std::string& name) {
    const fs::path p = test_root() / name;
    fs::remove_all(p);
    return p;
}

collected_study run_into(const fs::path& out, const study_settings& s, unsigned workers, std::uint64_t shard = 0,
                         std::uint64_t shards = 1, const std::vector<std::uint64_t>& only = {}) {
    run_options o;
    o.out = out;
    o.workers = workers;
    o.shard = shard;
    o.shards = shards;
    o.only = only;
    const run_summary summary = run_study(s, o);
    REQUIRE_FALSE(summary.interrupted);
    const fs::path folders[] = {out};
    return collect_study(folders);
}

// One uninterrupted run with one worker: the reference every other way of running must reproduce.
const collected_study& reference() {
    static const collected_study study = run_into(fresh_folder("reference"), tiny_settings(), 1);
    return study;
}

// Equal in everything but the wall times, bit for bit (NaN where both have no value), and equal curve files.
void require_same_results(const collected_study& a, const collected_study& b) {
    REQUIRE(a.manifest == b.manifest);
    REQUIRE(a.records.size() == b.records.size());
    for (std::size_t r = 0; r < a.records.size(); ++r) {
        const study_record &x = a.records[r], &y = b.records[r];
        REQUIRE(x.index == y.index);
        REQUIRE(x.seed == y.seed);
        REQUIRE(x.mixing_ratio == y.mixing_ratio);
        REQUIRE(x.error == y.error);
        for (std::size_t k = 0; k < x.values.size(); ++k) {
            if (is_timing_column(record_columns()[k])) continue;
            INFO("agglomerate " << x.index << ", column " << record_columns()[k]);
            REQUIRE((x.values[k] == y.values[k] || (std::isnan(x.values[k]) && std::isnan(y.values[k]))));
        }
        REQUIRE(agglo::io::read_file(agglomerate_path(a.folders[r], x.index, "curve.csv")) ==
                agglo::io::read_file(agglomerate_path(b.folders[r], y.index, "curve.csv")));
    }
}

}  // namespace

TEST_CASE("study: the progress counts every busy worker as running, also as one of them finishes") {
    // The progress is reported when a worker finishes an agglomerate; while two or more are left unfinished, both
    // workers have one (the queue is not empty, or both hold one), so every report must say 2.
    run_options o;
    o.out = fresh_folder("progress");
    o.workers = 2;
    o.progress_interval_s = 1e-3;
    std::vector<study_progress> reports;
    o.on_progress = [&](const study_progress& p) { reports.push_back(p); };
    (void)run_study(tiny_settings(), o);
    std::size_t deciding = 0;
    for (const auto& p : reports) {
        REQUIRE(p.running <= 2);
        if (p.finished >= 1 && p.finished + 2 <= p.shard_total) {
            ++deciding;
            INFO("finished " << p.finished << " of " << p.shard_total);
            CHECK(p.running == 2);
        }
    }
    CHECK(deciding >= 1);
}

TEST_CASE("study: each agglomerate's seed and mixing ratio depend on the master seed and its index alone") {
    std::set<std::uint64_t> seeds;
    double sum = 0.0;
    constexpr int n = 4000;
    for (std::uint64_t i = 0; i < n; ++i) {
        const study_sample s = plan_sample(7, i);
        CHECK(s.index == i);
        CHECK(s.seed == agglo::derive_seed(7, i));
        REQUIRE(s.mixing_ratio >= 0.0);
        REQUIRE(s.mixing_ratio < 1.0);
        const study_sample again = plan_sample(7, i);
        REQUIRE(again.seed == s.seed);
        REQUIRE(again.mixing_ratio == s.mixing_ratio);
        seeds.insert(s.seed);
        sum += s.mixing_ratio;
    }
    CHECK(seeds.size() == n);
    // a ~ U(0, 1): the mean of 4000 has SD 1 / sqrt(12 * 4000) = 0.0046; 0.02 is over 4 SD.
    CHECK(sum / n == Approx(0.5).margin(0.02));
    CHECK(plan_sample(8, 3).seed != plan_sample(7, 3).seed);
    CHECK(plan_sample(8, 3).mixing_ratio != plan_sample(7, 3).mixing_ratio);
}

TEST_CASE("study: shards deal the indices round robin, every index to exactly one shard") {
    std::vector<int> seen(23, 0);
    for (std::uint64_t k = 0; k < 4; ++k) {
        const auto part = shard_indices(23, k, 4);
        for (std::size_t j = 0; j < part.size(); ++j) {
            CHECK(part[j] == k + 4 * j);
            ++seen[part[j]];
        }
    }
    for (const int s : seen) CHECK(s == 1);
    CHECK(shard_indices(3, 0, 1) == std::vector<std::uint64_t>{0, 1, 2});
    CHECK_THROWS_AS(shard_indices(10, 4, 4), agglo::invalid_parameter);
    CHECK_THROWS_AS(shard_indices(10, 0, 0), agglo::invalid_parameter);
}

TEST_CASE("study: an index list keeps its indices once each, in order, and refuses what is not one") {
    using list = std::vector<std::uint64_t>;
    CHECK(parse_index_list("3", 300) == list{3});
    CHECK(parse_index_list("12,3-5,4,299", 300) == list{3, 4, 5, 12, 299});
    CHECK(parse_index_list("7-7", 10) == list{7});
    for (const char* bad : {"", ",", "1,", "a", "1-", "-3", "5-2", "3.5", "1 2", "300", "0-300", "99999999999999999999"}) {
        INFO("\"" << bad << "\"");
        CHECK_THROWS_WITH(parse_index_list(bad, 300), Catch::StartsWith("indices: \""));
    }
    CHECK_THROWS_WITH(parse_index_list("300", 300), Catch::Contains("not in [0, 300)"));
    CHECK(selected_indices(10, 1, 2, {}) == list{1, 3, 5, 7, 9});
    CHECK(selected_indices(10, 1, 2, {2, 3, 4, 5}) == list{3, 5});
    CHECK(selected_indices(10, 0, 1, {2, 9}) == list{2, 9});
}

TEST_CASE("study: a record survives its file exactly, 64-bit seed and missing values included") {
    study_record r;
    r.index = 12;
    r.seed = std::numeric_limits<std::uint64_t>::max();
    r.mixing_ratio = 0.1 + 1e-17;
    r.error = "a \"quoted\" reason";
    for (std::size_t k = 0; k < r.values.size(); ++k) r.values[k] = k % 3 == 0 ? std::nan("") : std::sqrt(static_cast<double>(k) + 0.5);
    const study_record back = parse_record(record_json(r), "test");
    CHECK(back.index == r.index);
    CHECK(back.seed == r.seed);
    CHECK(back.mixing_ratio == r.mixing_ratio);
    CHECK(back.error == r.error);
    for (std::size_t k = 0; k < r.values.size(); ++k) {
        if (k % 3 == 0) CHECK(std::isnan(back.values[k]));
        else CHECK(back.values[k] == r.values[k]);
    }
}

TEST_CASE("study: a truncated record names its file in the parse error") {
    const std::string text = record_json(study_record{});
    CHECK_THROWS_WITH(parse_record(text.substr(0, 50), "DIR/agglomerates/agglomerate_000000.json"),
                      Catch::StartsWith("DIR/agglomerates/agglomerate_000000.json: JSON parse error at offset"));
}

TEST_CASE("study: a corrupt study.json is reported as corrupt, another study's by the settings that differ") {
    const fs::path out = fresh_folder("manifest");
    fs::create_directories(out);
    const study_settings s = tiny_settings();
    const std::string manifest = settings_manifest(s);
    // The message of claim_folder's refusal, and whether it took the folder for another study's.
    const auto refusal = [&](const std::string& text, const study_settings& settings) {
        agglo::io::write_file_atomically(out / "study.json", text);
        try {
            claim_folder(out, settings);
        } catch (const study_mismatch& e) {
            return std::pair{std::string(e.what()), true};
        } catch (const agglo::error& e) {
            return std::pair{std::string(e.what()), false};
        }
        return std::pair{std::string(), false};
    };
    const auto [truncated, truncated_other] = refusal(manifest.substr(0, manifest.size() / 2), s);
    CHECK_FALSE(truncated_other);
    CHECK_THAT(truncated, Catch::StartsWith((out / "study.json").string() + " is corrupt: ") &&
                              Catch::Contains("JSON parse error at offset"));
    std::string without_count = manifest;
    without_count.replace(without_count.find("\"count\""), 7, "\"cuont\"");
    const auto [missing, missing_other] = refusal(without_count, s);
    CHECK_FALSE(missing_other);
    CHECK_THAT(missing, Catch::Contains("is corrupt: it has no 'count'"));
    CHECK_FALSE(refusal("{}", s).second);

    // Equal values spaced otherwise are the same study.
    std::string spaced = manifest;
    for (std::size_t at = spaced.find(": "); at != std::string::npos; at = spaced.find(": ", at + 3)) spaced.insert(at, " ");
    CHECK(refusal(spaced, s).first.empty());

    study_settings other = s;
    other.compression.wall_speed = 0.4;
    const auto [mismatch, is_other] = refusal(manifest, other);
    CHECK(is_other);
    CHECK_THAT(mismatch, Catch::Contains("belongs to a study with other settings (wall_speed_m_per_s 0.5 there, 0.4 here)"));
}

TEST_CASE("study: the results do not depend on the number of worker threads") {
    const collected_study& one = reference();
    REQUIRE(one.records.size() == 6);
    REQUIRE(one.missing.empty());
    std::size_t broken = 0;
    for (const auto& r : one.records) {
        CHECK_FALSE(r.failed());
        CHECK(r.seed == agglo::derive_seed(42, r.index));
        CHECK(r.mixing_ratio == plan_sample(42, r.index).mixing_ratio);
        broken += r["breakage_detected"] == 1.0;
    }
    CHECK(broken >= 2);  // the figures and the report have breakage measures to show
    require_same_results(one, run_into(fresh_folder("three_workers"), tiny_settings(), 3));
}

TEST_CASE("study: shards merged equal one run, and folders of different studies do not merge") {
    std::vector<fs::path> folders;
    for (std::uint64_t k = 0; k < 3; ++k) {
        folders.push_back(fresh_folder("shard_" + std::to_string(k)));
        const collected_study part = run_into(folders.back(), tiny_settings(), 2, k, 3);
        CHECK(part.records.size() == 2);
        CHECK(part.missing.size() == 4);
    }
    const collected_study merged = collect_study(folders);
    CHECK(merged.missing.empty());
    require_same_results(reference(), merged);

    const fs::path out = fresh_folder("merged");
    write_study_outputs(merged, out);
    const agglo::io::csv_table table = agglo::io::csv_table::load(out / "results.csv");
    CHECK(table.rows() == 6);
    CHECK(table.column("index") == std::vector<double>{0, 1, 2, 3, 4, 5});

    // The same shard twice is harmless; another master seed is another study.
    folders.push_back(folders[0]);
    CHECK(collect_study(folders).records.size() == 6);
    study_settings other = tiny_settings();
    other.master_seed = 43;
    other.count = 1;
    folders.push_back(fresh_folder("other_study"));
    run_into(folders.back(), other, 1);
    CHECK_THROWS_AS(collect_study(folders), study_mismatch);
}

TEST_CASE("study: chosen agglomerates come out as the whole study has them, and the rest completes it") {
    const fs::path chosen = fresh_folder("chosen");
    const collected_study part = run_into(chosen, tiny_settings(), 2, 0, 1, {1, 4});
    REQUIRE(part.records.size() == 2);
    CHECK(part.records[0].index == 1);
    CHECK(part.records[1].index == 4);
    CHECK(part.missing == std::vector<std::uint64_t>{0, 2, 3, 5});
    // Of shard 0 of 2 (0, 2, 4) the list {1, 2, 5} keeps 2 alone.
    const fs::path odd = fresh_folder("chosen_of_shard");
    CHECK(run_into(odd, tiny_settings(), 1, 0, 2, {1, 2, 5}).records.size() == 1);
    run_into(chosen, tiny_settings(), 2, 0, 1, {0, 2, 3, 5});
    const fs::path folders[] = {chosen};
    require_same_results(reference(), collect_study(folders));
}

TEST_CASE("study: killed and started again, it loses nothing and recomputes nothing finished") {
    const fs::path out = fresh_folder("interrupted");
    // The stop is polled after every force sample of every compression: the reference's count of them tells
    // where half the work is done.
    double samples = 0.0;
    for (const auto& r : reference().records) samples += r["simulated_time_s"] / tiny_settings().compression.output_interval;
    const int half = static_cast<int>(samples / 2), sixth = static_cast<int>(samples / 6);
    std::atomic<int> polls{0};
    run_options o;
    o.out = out;
    o.workers = 2;
    o.checkpoint_interval_s = 1e9;  // only the stop writes a checkpoint: a kill after it, as after a periodic one
    // Stop after some compressions' samples: a few agglomerates finish, the running ones are cut mid-compression.
    o.stop_requested = [&] { return ++polls > half; };
    const run_summary first = run_study(tiny_settings(), o);
    REQUIRE(first.interrupted);
    REQUIRE(first.computed >= 1);
    std::size_t checkpoints = 0;
    for (const auto& e : fs::directory_iterator(out / "agglomerates")) checkpoints += e.path().extension() == ".checkpoint";
    REQUIRE(checkpoints >= 1);

    // A second interruption, of the resumed compressions this time.
    polls = 0;
    o.stop_requested = [&] { return ++polls > sixth; };
    const run_summary second = run_study(tiny_settings(), o);
    CHECK(second.finished_before == first.computed);
    CHECK(second.resumed >= 1);

    // A kill in the middle of writing a file leaves its temporary, which nothing reads.
    agglo::io::write_file_atomically(out / "agglomerates" / "agglomerate_000005.json.tmp.1", "{ trunc");

    o.stop_requested = {};
    const run_summary last = run_study(tiny_settings(), o);
    CHECK_FALSE(last.interrupted);
    CHECK(last.finished_before == second.finished_before + second.computed);
    CHECK(last.computed == 6 - last.finished_before);
    const fs::path folders[] = {out};
    require_same_results(reference(), collect_study(folders));
    for (const auto& e : fs::directory_iterator(out / "agglomerates")) CHECK(e.path().extension() != ".checkpoint");

    // Started once more, there is nothing left to do.
    const run_summary again = run_study(tiny_settings(), o);
    CHECK(again.computed == 0);
    CHECK(again.finished_before == 6);
}

TEST_CASE("study: a folder holding another study is refused") {
    const fs::path out = fresh_folder("claimed");
    study_settings s = tiny_settings();
    s.count = 1;
    run_into(out, s, 1);
    s.compression.wall_speed = 0.4;
    run_options o;
    o.out = out;
    CHECK_THROWS_AS(run_study(s, o), study_mismatch);
}

TEST_CASE("study: figures and report from a small results file") {
    const fs::path out = fresh_folder("plots");
    // Twelve synthetic agglomerates, one band of Figure 7 left empty, one agglomerate without a breakage.
    std::vector<study_record> records;
    for (std::uint64_t i = 0; i < 12; ++i) {
        study_record r;
        r.index = i;
        r.seed = i + 100;
        r.mixing_ratio = i == 11 ? 0.99 : 0.01 + 0.07 * static_cast<double>(i);
        for (std::size_t k = 0; k < r.values.size(); ++k) r.values[k] = 0.3 + 0.01 * static_cast<double>(k + i);
        r.set("breakage_detected", i != 3).set("max_force_before_break_N", i == 3 ? std::nan("") : 100.0 - 20 * r.mixing_ratio);
        r.set("largest_fragment_volume_fraction", 0.5).set("second_fragment_volume_fraction", 0.3);
        r.set("rest_volume_fraction", 0.2).set("breakage_displacement_m", 1e-4);
        records.push_back(r);
        study_curve c{i, r.mixing_ratio, {0.0, 1e-4, 2e-4}, {0.0, 5.0, 2.0}};
        save_curve(agglomerate_path(out, i, "curve.csv"), c);
    }
    agglo::io::write_file_atomically(out / "results.csv", results_csv(records));
    const agglo::io::csv_table table = agglo::io::csv_table::load(out / "results.csv");
    const curve_source curves = [&](std::uint64_t index, double a) -> std::optional<study_curve> {
        return load_curve(agglomerate_path(out, index, "curve.csv"), index, a);
    };
    for (const std::string& name : write_figures(table, curves, out)) {
        const std::string png = agglo::io::read_file(out / name);
        CHECK(png.size() > 1000);
        CHECK(png.substr(1, 3) == "PNG");
    }
    report_context ctx;
    ctx.planned = 12;
    const std::string md = study_report(table, ctx);
    CHECK(md.find("48 %") != std::string::npos);
    CHECK(md.find("| largest fragment | 50.0 +- 0.0 (n = 12) % | 48 % |") != std::string::npos);
    // max force 100 - 20 a falls with a: the fitted quadratic is lowest at a = 1.
    CHECK(md.find("lowest on [0, 1] at a = 1.00") != std::string::npos);
}

TEST_CASE("study: the --fast preset changes the wall speed, the step, the rolling's chatter, the sampling, the stop") {
    study_settings paper, fast;
    const auto changes = apply_fast(fast);
    CHECK(fast.compression.wall_speed == fast_wall_speed);
    CHECK(fast.compression.dt_fraction == fast_dt_fraction);
    CHECK(fast.rolling == paper.rolling);
    // The paper's step in Rayleigh times, times the wall's speed-up: the chatter mean the paper's runs had.
    CHECK(fast.compression.rolling_chatter_step ==
          Approx(paper.compression.dt_fraction * fast_wall_speed / paper.compression.wall_speed).epsilon(1e-12));
    CHECK(paper_rolling_chatter_step(0.5) == Approx(2.5).epsilon(1e-12));
    // The same force samples per metre of wall travel as the paper's 0.4 ms at 0.02 m/s.
    CHECK(fast.compression.output_interval * fast.compression.wall_speed ==
          Approx(paper.compression.output_interval * paper.compression.wall_speed).epsilon(1e-12));
    CHECK(fast.compression.stop_after_break);
    CHECK(fast.count == paper.count);
    CHECK(fast.microstructure.agglomerate_radius == paper.microstructure.agglomerate_radius);
    CHECK(fast.compression.binder.tensile_strength == paper.compression.binder.tensile_strength);
    CHECK(fast.compression.particle_particle.friction == paper.compression.particle_particle.friction);
    CHECK(fast.compression.local_damping == paper.compression.local_damping);
    // Every change is printed, under the option that makes it.
    REQUIRE(changes.size() == 5);
    CHECK(changes[0].option == "--wall-speed");
    CHECK(changes[1].option == "--rolling-chatter-step");
    CHECK(changes[1].value == "5");
    CHECK(changes[2].option == "--dt-fraction");
    CHECK(settings_manifest(fast) != settings_manifest(paper));  // no resume or merge across the two
}

TEST_CASE("study: the --faithful preset changes the wall speeds, the step, the rolling cap, the sampling, the stop") {
    study_settings paper, faithful;
    faithful.compression.rolling_chatter_step = 3.0;  // a cap the user did not name is set back to the step's
    const auto changes = apply_faithful(faithful);
    CHECK(faithful.compression.wall_speed == faithful_wall_speed);
    CHECK(faithful.compression.wall_speed == Approx(10 * paper.compression.wall_speed).epsilon(1e-12));
    CHECK(faithful.compression.collapse_wall_speed == Approx(2.5 * paper.compression.wall_speed).epsilon(1e-12));
    CHECK(paper.compression.collapse_wall_speed == 0.0);
    CHECK(faithful.compression.stop_margin == faithful_stop_margin);
    CHECK(faithful.compression.dt_fraction == faithful_dt_fraction);
    CHECK(faithful.compression.rolling_chatter_step == 0.0);
    CHECK(faithful.compression.output_interval == Approx(paper_output_interval(faithful_wall_speed)).epsilon(1e-12));
    CHECK(faithful.compression.stop_after_break);
    CHECK(faithful.rolling == paper.rolling);
    CHECK(faithful.count == paper.count);
    CHECK(faithful.compression.binder.tensile_strength == paper.compression.binder.tensile_strength);
    CHECK_NOTHROW(faithful.validate());
    REQUIRE(changes.size() == 7);
    CHECK(changes[0].option == "--wall-speed");
    CHECK(changes[1].option == "--collapse-wall-speed");
    CHECK(changes[2].option == "--dt-fraction");
    CHECK(changes[3].option == "--rolling-chatter-step");
    CHECK(changes[6].option == "--stop-margin");
    CHECK(settings_manifest(faithful) != settings_manifest(paper));
    // The collapse's speed is in the manifest only where it is used, so that earlier studies' manifests still match.
    CHECK(settings_manifest(faithful).find("collapse_wall_speed") != std::string::npos);
    CHECK(settings_manifest(paper).find("collapse_wall_speed") == std::string::npos);

    study_settings named;  // an option the user named stays
    named.compression.dt_fraction = 0.1;
    const auto kept = apply_faithful(named, [](std::string_view option) { return option == "--dt-fraction"; });
    CHECK(named.compression.dt_fraction == 0.1);
    CHECK(kept[2].given);
    CHECK(kept[2].value == "0.3");
}

TEST_CASE("study: a preset leaves the options a user named, and derives the rest from the final wall speed") {
    study_settings slower;
    slower.compression.wall_speed = 0.1;
    slower.compression.output_interval = 1e-3;
    const auto changes = apply_fast(slower, [](std::string_view option) {
        return option == "--wall-speed" || option == "--output-interval";
    });
    CHECK(slower.compression.wall_speed == 0.1);
    CHECK(slower.compression.output_interval == 1e-3);
    CHECK(slower.compression.dt_fraction == fast_dt_fraction);
    CHECK(slower.compression.rolling_chatter_step == Approx(paper_rolling_chatter_step(0.1)).epsilon(1e-12));
    REQUIRE(changes.size() == 5);
    CHECK(changes[0].given);
    CHECK(changes[0].value == "1");  // what --fast would have chosen, for "as given (not the preset's 1)"
    CHECK(changes[1].value == "0.5");
    CHECK_FALSE(changes[2].given);
    CHECK(changes[3].given);

    study_settings sampled;  // the sampling follows a named wall speed when it is not named itself
    sampled.compression.wall_speed = 0.25;
    (void)apply_fast(sampled, [](std::string_view option) { return option == "--wall-speed"; });
    CHECK(sampled.compression.output_interval * 0.25 ==
          Approx(study_settings{}.compression.output_interval * study_settings{}.compression.wall_speed).epsilon(1e-12));

    // Below 0.06 m/s the paper's chatter step scaled with the wall falls under 0.3: the step follows it down.
    study_settings slow;
    slow.compression.wall_speed = 0.05;
    (void)apply_fast(slow, [](std::string_view option) { return option == "--wall-speed"; });
    CHECK(slow.compression.rolling_chatter_step == Approx(0.25).epsilon(1e-12));
    CHECK(slow.compression.dt_fraction == Approx(0.25).epsilon(1e-12));
    CHECK_NOTHROW(slow.validate());
    study_settings named_cap;  // and a cap the user names
    named_cap.compression.rolling_chatter_step = 0.2;
    (void)apply_fast(named_cap, [](std::string_view option) { return option == "--rolling-chatter-step"; });
    CHECK(named_cap.compression.dt_fraction == Approx(0.2).epsilon(1e-12));

    study_settings no_rolling;
    no_rolling.rolling = rolling_model::none;
    const auto none = apply_fast(no_rolling);
    CHECK(no_rolling.compression.rolling_chatter_step == 0.0);
    CHECK(none[1].value == "0");

    study_settings quick;
    quick.count = 3;
    const auto q = apply_quick(quick, [](std::string_view option) { return option == "--count"; });
    CHECK(quick.count == 3);
    CHECK(q[0].given);
    CHECK(quick.compression.wall_speed == quick_wall_speed);
    CHECK(quick.compression.output_interval == Approx(paper_output_interval(quick_wall_speed)).epsilon(1e-12));
}

// The Verlet pair list against brute force on a shaken polydisperse system, after every step: it never misses a
// contact, it rebuilds rarely, history follows its pair over rebuilds, and exclusions persist.
#include <catch2/catch.hpp>

#include <agglo/core/random.hpp>
#include <agglo/core/vec.hpp>
#include <agglo/spatial/pair_list.hpp>

#include <algorithm>
#include <cstdint>
#include <set>
#include <utility>
#include <vector>

namespace {
struct tag_history {
    std::uint64_t key = 0;  // the pair it was written for
    std::uint64_t since = 0;  // step at which this contact began
};

std::uint64_t key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t{i} << 32) | j; }

// n spheres of radii 0.1 to 0.3 mm at random in a 4 mm box, moving at up to 1 m/s in random directions.
struct shaken_system {
    static constexpr double box = 4e-3;  // m
    std::vector<agglo::vec3> x, v;
    std::vector<double> r;
    shaken_system(agglo::rng& g, std::size_t n) : x(n), v(n), r(n) {
        for (std::size_t i = 0; i < n; ++i) {
            x[i] = agglo::vec3(g.uniform(0, box), g.uniform(0, box), g.uniform(0, box));
            r[i] = g.uniform(1e-4, 3e-4);
            v[i] = g.in_unit_ball();
        }
    }
};
}  // namespace

TEST_CASE("pair_list_vs_bruteforce: a shaken system never misses a contact and keeps contact history") {
    agglo::rng g(2024);
    const std::size_t n = 400;
    shaken_system system(g, n);
    const double box = shaken_system::box;
    std::vector<agglo::vec3>& x = system.x;
    std::vector<agglo::vec3>& v = system.v;
    const std::vector<double>& r = system.r;
    const double dt = 2e-6, skin = 5e-5;  // max speed 1 m/s: at most 2e-6 m per step, rebuild every >= 12 steps
    agglo::pair_list<tag_history> pairs(skin);
    std::set<std::pair<std::uint32_t, std::uint32_t>> excluded_pairs;
    std::set<std::uint64_t> touching_before;
    const int steps = 600;
    std::size_t checked_contacts = 0, carried = 0;
    std::uint64_t just_included = 0;  // its history starts afresh
    for (int step = 0; step < steps; ++step) {
        pairs.update(x, r);
        // Brute force: every touching pair.
        std::set<std::uint64_t> touching;
        for (std::uint32_t i = 0; i < n; ++i)
            for (std::uint32_t j = i + 1; j < n; ++j)
                if ((x[i] - x[j]).norm() < r[i] + r[j]) touching.insert(key(i, j));
        std::set<std::uint64_t> listed;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            const auto& p = pairs[k];
            REQUIRE(p.i < p.j);
            if (k > 0) REQUIRE(key(pairs[k - 1].i, pairs[k - 1].j) < key(p.i, p.j));  // sorted, no duplicates
            REQUIRE(pairs.excluded(k) == (excluded_pairs.count({p.i, p.j}) == 1));
            const bool touches = (x[p.i] - x[p.j]).norm() < r[p.i] + r[p.j];
            if (pairs.excluded(k)) {  // the driver skips it: no force, no history
                if (touches) listed.insert(key(p.i, p.j));
                continue;
            }
            if (!touches) {
                pairs.history(k) = {};  // as the driver does for candidates out of contact
                continue;
            }
            listed.insert(key(p.i, p.j));
            auto& h = pairs.history(k);
            if (h.key == 0) {
                // A contact that was already touching in the previous step must have kept its history.
                REQUIRE((touching_before.count(key(p.i, p.j)) == 0 || just_included == key(p.i, p.j)));
                h = {key(p.i, p.j), static_cast<std::uint64_t>(step)};
            } else {
                REQUIRE(h.key == key(p.i, p.j));
                ++carried;
            }
        }
        REQUIRE(listed == touching);
        checked_contacts += touching.size();
        touching_before = touching;
        // Shake: random velocity changes, reflected at the box walls; exclude or re-include a few pairs.
        for (std::size_t i = 0; i < n; ++i) {
            v[i] = 0.7 * v[i] + 0.3 * g.in_unit_ball();
            x[i] += dt * v[i];
            for (int d = 0; d < 3; ++d)
                if (x[i][d] < 0 || x[i][d] > box) v[i][d] = -v[i][d];
        }
        if (step % 50 == 10 && pairs.size() > 0) {
            const auto& p = pairs[g.below(pairs.size())];
            pairs.exclude(p.j, p.i);
            excluded_pairs.insert({p.i, p.j});
        }
        if (step % 120 == 100 && !excluded_pairs.empty()) {
            const auto p = *excluded_pairs.begin();
            pairs.include(p.first, p.second);
            excluded_pairs.erase(excluded_pairs.begin());
            just_included = key(p.first, p.second);
        } else {
            just_included = 0;
        }
    }
    CHECK(checked_contacts > 1000);
    CHECK(carried > 1000);
    INFO("rebuilds: " << pairs.rebuilds());
    CHECK(pairs.rebuilds() > 1);
    CHECK(pairs.rebuilds() < steps / 10);
    CHECK(pairs.exclusion_count() == excluded_pairs.size());
}

TEST_CASE("pair_list: excluded contacts flag every listed excluded pair (brute force on the mask)") {
    // The excluded mask touches every listed excluded pair, and exclusions made before the pair is in the list
    // apply when it enters.
    std::vector<agglo::vec3> x{{0, 0, 0}, {1.5, 0, 0}, {10, 0, 0}};
    std::vector<double> r{1, 1, 1};
    agglo::pair_list<> pairs(0.5);
    pairs.exclude(0, 2);
    pairs.exclude(1, 0);
    pairs.exclude(0, 1);  // duplicates are harmless
    pairs.update(x, r);
    REQUIRE(pairs.size() == 1);
    CHECK(pairs.excluded(0));
    x[2] = agglo::vec3(-1.2, 0, 0);  // moves next to 0: a rebuild brings (0, 2) in, already excluded
    CHECK(pairs.update(x, r));
    REQUIRE(pairs.find(0, 2) != agglo::pair_list<>::npos);
    CHECK(pairs.excluded(pairs.find(2, 0)));
    pairs.include(2, 0);
    CHECK_FALSE(pairs.excluded(pairs.find(0, 2)));
    CHECK(pairs.exclusion_count() == 1);
    CHECK_FALSE(pairs.update(x, r));  // nothing moved: no rebuild
    CHECK_THROWS_AS(agglo::pair_list<>(0.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(pairs.exclude(1, 1), agglo::invalid_parameter);
}

TEST_CASE("pair_list: debris flying into a cluster widens its allowance, rebuilds less and never misses a contact") {
    // A slowly shaken cluster, two spheres that fly at 30 m/s from 5 mm away into it and through it, and two more
    // that fly at each other above it, so that two widened spheres meet. The uniform rule (rebuild when anything
    // moved skin/2) is followed by a shadow reference in the test; the list must miss no contact at any step
    // (brute force) and rebuild at most a quarter as often as that rule.
    agglo::rng g(77);
    const std::size_t cluster = 300, n = cluster + 4;
    std::vector<agglo::vec3> x(n), v(n);
    std::vector<double> r(n);
    for (std::size_t i = 0; i < cluster; ++i) {
        x[i] = agglo::vec3(g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3));
        r[i] = g.uniform(1e-4, 3e-4);
        v[i] = 0.01 * g.in_unit_ball();
    }
    for (std::size_t i = cluster; i < cluster + 2; ++i) {
        x[i] = agglo::vec3(6e-3, (i == cluster ? 1.0 : -1.0) * 8e-4, 1e-4);  // 1.4 mm apart
        v[i] = agglo::vec3(-30.0, 0.0, 0.0);
    }
    for (std::size_t i = cluster + 2; i < n; ++i) {  // meet at x = 0, 2 mm above the cluster, after 2000 steps
        const double side = i == cluster + 2 ? 1.0 : -1.0;
        x[i] = agglo::vec3(side * 6e-3, 0.0, 3e-3);
        v[i] = agglo::vec3(-side * 30.0, 0.0, 0.0);
    }
    for (std::size_t i = cluster; i < n; ++i) r[i] = 1e-4;
    const double dt = 1e-7, skin = 5e-5;  // 3e-6 m per step: the uniform rule rebuilds every 9 steps
    agglo::pair_list<> pairs(skin);
    std::vector<agglo::vec3> shadow_reference;
    std::size_t uniform_rebuilds = 0, checked_debris_contacts = 0, debris_meetings = 0;
    const int steps = 2400;  // through the cluster from x = 1 mm to -1 mm after step 1667
    for (int step = 0; step < steps; ++step) {
        pairs.update(x, r);
        bool uniform_due = shadow_reference.empty();
        for (std::size_t i = 0; i < shadow_reference.size() && !uniform_due; ++i)
            uniform_due = (x[i] - shadow_reference[i]).norm() > 0.5 * skin;
        if (uniform_due) {
            shadow_reference = x;
            ++uniform_rebuilds;
        }
        std::set<std::uint64_t> listed;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            listed.insert(key(pairs[k].i, pairs[k].j));
            // Sorted, and a pair that two widened spheres both add is there once.
            if (k > 0) REQUIRE(key(pairs[k - 1].i, pairs[k - 1].j) < key(pairs[k].i, pairs[k].j));
        }
        for (std::uint32_t i = 0; i < n; ++i)
            for (std::uint32_t j = i + 1; j < n; ++j)
                if ((x[i] - x[j]).norm() < r[i] + r[j]) {
                    REQUIRE(listed.count(key(i, j)) == 1);
                    if (j >= cluster) ++checked_debris_contacts;
                    if (i >= cluster) ++debris_meetings;
                }
        if (step == 100)  // 0.3 mm flown: half the gap to the 9th nearest sphere, millimetres away, not skin/2
            for (std::size_t i = cluster; i < n; ++i) CHECK(pairs.allowance(i) > 10.0 * skin);
        for (std::size_t i = 0; i < n; ++i) x[i] += dt * v[i];
    }
    INFO("rebuilds " << pairs.rebuilds() << ", the uniform rule's " << uniform_rebuilds);
    CHECK(checked_debris_contacts > 50);
    CHECK(debris_meetings > 20);
    CHECK(uniform_rebuilds > 250);
    CHECK(4 * pairs.rebuilds() < uniform_rebuilds);
}

TEST_CASE("pair_list: debris widened build after build keeps every left-out pair as far apart as its skins") {
    // A shaken cluster and eight lone spheres: five flying at it from 6 to 9 mm away at 20 to 40 m/s, one flying
    // away from everything at 30 m/s, and two, A and B, above it on one vertical, flying at each other at 20 m/s
    // each: B starts 3.3 mm from A, beyond A's nine nearest (the cluster's top, 2.7 mm below A), so that A keeps
    // its skin from build to build while B closes in; a skin that lost only A's own displacement, and not the
    // furthest any sphere moved, would pass B's gap after some 38 builds. The list is rebuilt at least every 8
    // steps (1.3 to 2.6 skins/4 of flight: the lone spheres are always widened). After every build, every pair the
    // list left out must be at least as far apart (gap at the build's positions) as both its spheres' skins (twice
    // their allowances), so that the two allowances never add up to more than the gap: the bound that no contact
    // can be missed rests on, checked by brute force over all pairs, whether or not the spheres ever meet.
    agglo::rng g(2027);
    const std::size_t cluster = 200, n = cluster + 8, lone = cluster + 5, a = cluster + 6, b = cluster + 7;
    std::vector<agglo::vec3> x(n), v(n);
    std::vector<double> r(n, 1e-4);
    for (std::size_t i = 0; i < cluster; ++i) {
        x[i] = agglo::vec3(g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3));
        r[i] = g.uniform(1e-4, 3e-4);
        v[i] = 0.01 * g.in_unit_ball();
    }
    for (std::size_t i = cluster; i < lone; ++i) {
        const agglo::vec3 direction = g.in_unit_ball().normalized();
        x[i] = g.uniform(6e-3, 9e-3) * direction;
        v[i] = -g.uniform(20.0, 40.0) * direction;
    }
    x[lone] = agglo::vec3(-7e-3, 0.0, 0.0);
    v[lone] = agglo::vec3(-30.0, 0.0, 0.0);
    x[a] = agglo::vec3(0.0, 0.0, 4.0e-3);
    v[a] = agglo::vec3(0.0, 0.0, 20.0);
    x[b] = agglo::vec3(0.0, 0.0, 7.5e-3);
    v[b] = agglo::vec3(0.0, 0.0, -20.0);
    const double dt = 1e-7, skin = 5e-5;
    agglo::pair_list<> pairs(skin);
    std::size_t builds = 0, lone_checks = 0, left_out_checked = 0;
    for (int step = 0; step < 3000; ++step) {
        bool built = step % 8 == 0;
        if (built)
            pairs.rebuild(x, r);
        else
            built = pairs.update(x, r);
        if (!built) {
            for (std::size_t i = 0; i < n; ++i) x[i] += dt * v[i];
            continue;
        }
        ++builds;
        std::set<std::uint64_t> listed;
        for (std::size_t k = 0; k < pairs.size(); ++k) listed.insert(key(pairs[k].i, pairs[k].j));
        for (std::uint32_t i = 0; i < n; ++i)
            for (std::uint32_t j = i + 1; j < n; ++j) {
                if (listed.count(key(i, j)) == 1) continue;
                const double gap = (x[i] - x[j]).norm() - r[i] - r[j];
                REQUIRE(gap >= 2.0 * std::max(pairs.allowance(i), pairs.allowance(j)));
                ++left_out_checked;
            }
        // Millimetres from the rest: its allowance stays far above skin/2 build after build.
        if (step > 100) {
            CHECK(pairs.allowance(lone) > 10.0 * skin);
            ++lone_checks;
        }
        for (std::size_t i = 0; i < n; ++i) x[i] += dt * v[i];
    }
    INFO("builds " << builds);
    CHECK(builds >= 375);
    CHECK(lone_checks > 350);
    CHECK(left_out_checked > 375 * 20000);
}

TEST_CASE("pair_list: a list of the pairs of flagged particles is the whole list less the pairs of two unflagged") {
    // The shaken system of the first test with ten fast spheres among it (so that allowances are widened), listed
    // twice: whole, and with a fifth of the particles unflagged (a slab's ghosts). Both must rebuild at the same
    // steps with the same allowances, and the flagged list must hold exactly the whole list's pairs that have a
    // flagged particle, build after build.
    agglo::rng g(31);
    const std::size_t n = 400;
    shaken_system system(g, n);
    std::vector<agglo::vec3>& x = system.x;
    const std::vector<double>& r = system.r;
    std::vector<agglo::vec3> v = system.v;
    for (std::size_t i = 0; i < 10; ++i) v[i] *= 20.0;
    std::vector<std::uint8_t> flags(n);
    for (std::size_t i = 0; i < n; ++i) flags[i] = g.uniform() < 0.8 ? 1 : 0;
    const double dt = 2e-6, skin = 5e-5;
    agglo::pair_list<> whole(skin), flagged(skin);
    CHECK_THROWS_AS((flagged.list_only_pairs_of(std::vector<std::uint8_t>(n - 1, 1)), flagged.rebuild(x, r)),
                    agglo::invalid_parameter);
    flagged.list_only_pairs_of(flags);
    std::size_t builds = 0, left_out = 0, kept = 0;
    for (int step = 0; step < 300; ++step) {
        const bool built = whole.update(x, r);
        REQUIRE(flagged.update(x, r) == built);
        if (built) {
            ++builds;
            std::vector<std::uint64_t> expected, listed;
            for (std::size_t k = 0; k < whole.size(); ++k) {
                const agglo::index_pair p = whole[k];
                if (flags[p.i] != 0 || flags[p.j] != 0)
                    expected.push_back(key(p.i, p.j));
                else
                    ++left_out;
            }
            for (std::size_t k = 0; k < flagged.size(); ++k) listed.push_back(key(flagged[k].i, flagged[k].j));
            REQUIRE(listed == expected);
            kept += listed.size();
            for (std::uint32_t i = 0; i < n; ++i) REQUIRE(flagged.allowance(i) == whole.allowance(i));
        }
        for (std::size_t i = 0; i < n; ++i) x[i] += dt * v[i];
    }
    CHECK(builds > 10);
    CHECK(left_out > 100);
    CHECK(kept > 10 * left_out);
}

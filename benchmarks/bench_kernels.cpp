// ns per item of the kernels that bench_contacts (contact laws, per sub-law) and bench_bonds (the bond law) leave
// out, on the paper's default agglomerate (a = 0.5, seed 1, generated here, so no data file is needed), so that a
// regression in any one shows at once:
//   cell_list_build    cell_list::build over the particles, 2 r_max cells            ns per particle
//   pair_list_rebuild  pair_list::rebuild (cell sweep, candidate pairs within skin)    ns per particle
//   pair_list_update   pair_list::update when nothing moved (the per-step check)       ns per particle
//   pair_list_update_aged  the same check with the particles moved down by up to 0.45 skins in proportion to
//                      their height (a slow compression just before a rebuild)          ns per particle
//   pair_list_debris   pair_list::update, rebuilds included, while the 30 outermost particles fly out and back
//                      at 5 to 30 m/s (debris after a breakage) and the rest stay: the list's own rebuild rule
//                      against its per-step cost                                        ns per particle-step
//   pair_list_flung    pair_list::rebuild with a tenth of the particles flung 1 to 60 mm out, each rebuild 55
//                      steps of 5 to 30 m/s from the last (the scene after a breakage)  ns per particle
//   wall_contacts      accumulate_wall_forces of the full law on the particles pressed 0.1 mm into two walls,
//                      list update included                                            ns per wall contact
//   leapfrog_step      one leapfrog step of a rotational state with no forces          ns per particle
//   pool_handoff       thread_pool(2)::for_each_index of two empty items: what each threaded loop of a step pays
//                                                                                      ns per loop
//   line_other_core    a 64-byte line of a 312 KiB buffer (the size of the default agglomerate's bond loads)
//                      written by the pool's worker and then read and rewritten by the caller: what data that
//                      crosses cores every step costs                                  ns per line
//   line_same_core     the same with the caller writing it, for comparison             ns per line
//   arithmetic_1       16 independent multiply-add chains, one step of each, on the caller alone
//   arithmetic_2       the same work on each of the pool's two threads at once: equal to arithmetic_1 when the
//                      two processors are whole cores, twice it when they share one  ns per step of the 16
// The last five need two processors and are left out on one.
// Each is the median of the repeats, with the minimum beside it; DIR/bench_kernels.csv holds the same.
//
// usage: bench_kernels [--smoke] [--out DIR] [--repeats N]
#include <agglo/contact/presets.hpp>
#include <agglo/core/materials.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/thread_pool.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/spatial/cell_list.hpp>
#include <agglo/spatial/pair_list.hpp>
#include <agglo/walls/plane_wall.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <stdexcept>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace {

struct measured {
    std::string kernel;
    double items = 0.0;  // per call
    double min_ns = std::numeric_limits<double>::infinity(), median_ns = 0.0;  // per item
};

// Times `calls` calls of `kernel` per repeat.
measured time_kernel(const std::string& name, double items, int calls, int repeats, const std::function<void()>& kernel) {
    std::vector<double> per_item;
    for (int r = 0; r < repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        for (int c = 0; c < calls; ++c) kernel();
        const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count();
        per_item.push_back(ns / (static_cast<double>(calls) * items));
    }
    std::sort(per_item.begin(), per_item.end());
    return {name, items, per_item.front(), per_item[per_item.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::string out;
    int repeats = 7;
    for (int k = 1; k < argc; ++k) {
        const std::string arg = argv[k];
        if (arg == "--smoke") smoke = true;
        else if (arg == "--out" && k + 1 < argc) out = argv[++k];
        else if (arg == "--repeats" && k + 1 < argc) {
            const std::string value = argv[++k];
            const auto [end, problem] = std::from_chars(value.data(), value.data() + value.size(), repeats);
            if (problem != std::errc() || end != value.data() + value.size() || repeats < 1) {
                fmt::print(stderr, "bench_kernels: --repeats = {} is invalid; valid range: [1, inf)\n", value);
                return 2;
            }
        }
        else if (arg == "--help") {
            fmt::print("usage: bench_kernels [--smoke] [--out DIR] [--repeats N]\n"
                       "ns per item of the cell-list build, pair-list rebuild and update, wall contacts and leapfrog "
                       "step on the default agglomerate, and of the thread pool's hand-off and of data that crosses "
                       "cores\n");
            return 0;
        } else {
            fmt::print(stderr, "bench_kernels: unknown option or missing value '{}'\nusage: bench_kernels [--smoke] "
                       "[--out DIR] [--repeats N]\n", arg);
            return 2;
        }
    }
    const int scale = smoke ? 1 : 100;
    if (smoke) repeats = 1;
    try {
        const agglo::stochastic_agglomerate agg = agglo::generate_agglomerate(agglo::agglomerate_params{}, 1);
        const auto& spheres = agg.spheres;
        const double n = static_cast<double>(spheres.size());
        const double r_max = *std::max_element(spheres.radii.begin(), spheres.radii.end());
        std::vector<measured> results;

        agglo::cell_list cells;
        results.push_back(time_kernel("cell_list_build", n, 10 * scale, repeats,
                                      [&] { cells.build(spheres.centres, 2.0 * r_max); }));

        agglo::particle_state<true> state(spheres, 2500.0);
        using law_type = agglo::musen_hertz_mindlin;
        const double skin = 0.25 * r_max;
        agglo::pair_list<agglo::history_of<law_type>> pairs(skin);
        results.push_back(time_kernel("pair_list_rebuild", n, 10 * scale, repeats,
                                      [&] { pairs.rebuild(state.positions(), state.radii()); }));
        results.push_back(time_kernel("pair_list_update", n, 100 * scale, repeats,
                                      [&] { (void)pairs.update(state.positions(), state.radii()); }));
        {
            // Each particle moved down by up to 0.45 skins in proportion to its height, as under the wall of a slow
            // compression just before the list's rebuild: most groups of four then need their whole squared norms.
            double z_lo = spheres.centres.front().z(), z_hi = z_lo;
            for (const agglo::vec3& c : spheres.centres) z_lo = std::min(z_lo, c.z()), z_hi = std::max(z_hi, c.z());
            std::vector<agglo::vec3> pressed = spheres.centres;
            for (agglo::vec3& c : pressed) c.z() -= 0.45 * skin * (c.z() - z_lo) / (z_hi - z_lo);
            agglo::pair_list<agglo::history_of<law_type>> aged(skin);
            aged.rebuild(state.positions(), state.radii());
            results.push_back(time_kernel("pair_list_update_aged", n, 100 * scale, repeats, [&] {
                if (aged.update(pressed, state.radii())) throw std::logic_error("pair_list_update_aged rebuilt");
            }));
        }

        // The paper's step; each piece of debris turns back after 2000 steps, so the scene repeats itself.
        const double debris_dt = 2.74e-8;
        const std::size_t debris = 30, turn_after = 2000;
        agglo::vec3 centre = agglo::vec3::Zero();
        for (const agglo::vec3& c : spheres.centres) centre += c / n;
        // Outermost first: the first `debris` fly out and back, the first tenth are flung for pair_list_flung.
        const std::size_t scattered = spheres.size() / 10;
        std::vector<std::size_t> outermost(spheres.size());
        for (std::size_t i = 0; i < outermost.size(); ++i) outermost[i] = i;
        std::partial_sort(outermost.begin(), outermost.begin() + static_cast<std::ptrdiff_t>(std::max(debris, scattered)),
                          outermost.end(),
                          [&](std::size_t a, std::size_t b) {
                              return (spheres.centres[a] - centre).squaredNorm() >
                                     (spheres.centres[b] - centre).squaredNorm();
                          });
        std::vector<agglo::vec3> flying = spheres.centres, velocity(debris);
        for (std::size_t k = 0; k < debris; ++k)
            velocity[k] = (5.0 + 25.0 * static_cast<double>(k) / (debris - 1)) *
                          (spheres.centres[outermost[k]] - centre).normalized();
        agglo::pair_list<agglo::history_of<law_type>> debris_pairs(skin);
        std::size_t debris_steps = 0;
        const std::uint64_t rebuilds_before = debris_pairs.rebuilds();
        results.push_back(time_kernel("pair_list_debris", n, 100 * scale, repeats, [&] {
            (void)debris_pairs.update(flying, state.radii());
            const double direction = (debris_steps / turn_after) % 2 == 0 ? 1.0 : -1.0;
            for (std::size_t k = 0; k < debris; ++k) flying[outermost[k]] += (direction * debris_dt) * velocity[k];
            ++debris_steps;
        }));
        const double steps_per_debris_rebuild =
            static_cast<double>(debris_steps) / static_cast<double>(debris_pairs.rebuilds() - rebuilds_before);

        // A tenth of the particles (the outermost) flung 1 to 60 mm out, as the default run leaves them after its
        // breakage (its box then spans 13 by 9 cm), and rebuilt 55 steps of 5 to 30 m/s later and back.
        std::vector<agglo::vec3> flung = spheres.centres;
        for (std::size_t k = 0; k < scattered; ++k) {
            const double fraction = static_cast<double>(k) / static_cast<double>(scattered - 1);
            const agglo::vec3 outward = (spheres.centres[outermost[k]] - centre).normalized();
            flung[outermost[k]] += (1e-3 + 59e-3 * fraction) * outward;
        }
        std::vector<agglo::vec3> flung_later = flung;
        for (std::size_t k = 0; k < scattered; ++k) {
            const double speed = 5.0 + 25.0 * static_cast<double>(k) / static_cast<double>(scattered - 1);
            flung_later[outermost[k]] += (55.0 * debris_dt * speed) * (flung[outermost[k]] - centre).normalized();
        }
        agglo::pair_list<agglo::history_of<law_type>> scattered_pairs(skin);
        bool later = false;
        results.push_back(time_kernel("pair_list_flung", n, 10 * scale, repeats, [&] {
            scattered_pairs.rebuild(later ? flung_later : flung, state.radii());
            later = !later;
        }));

        // Two walls pressed 0.1 mm (0.4 small radii) into the top and the bottom of the agglomerate, so that tens of
        // particles touch each, as under load.
        double top = -1.0, bottom = 1.0;
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            top = std::max(top, spheres.centres[i].z() + spheres.radii[i]);
            bottom = std::min(bottom, spheres.centres[i].z() - spheres.radii[i]);
        }
        std::vector<agglo::plane_wall> walls{
            agglo::plane_wall(agglo::vec3(0, 0, bottom + 1e-4), agglo::vec3::UnitZ()),
            agglo::plane_wall(agglo::vec3(0, 0, top - 1e-4), -agglo::vec3::UnitZ())};
        const agglo::material_table materials(agglo::material{6e10, 0.21, 2500.0}, agglo::interaction{0.2, 0.05, 0.5});
        agglo::wall_contact_list<agglo::history_of<law_type>> wall_contacts(skin);
        wall_contacts.rebuild(state.positions(), state.radii(), std::span<const agglo::plane_wall>(walls));
        const law_type law;
        const agglo::contact_options options{2.7e-8};
        const auto touching = agglo::accumulate_wall_forces(state, law, std::span<agglo::plane_wall>(walls),
                                                            wall_contacts, materials, options);
        (void)touching;
        std::size_t wall_contact_count = 0;
        for (std::size_t w = 0; w < walls.size(); ++w)
            for (const std::uint32_t i : wall_contacts.particles(w))
                if (walls[w].signed_distance(state.positions()[i]) < state.radii()[i]) ++wall_contact_count;
        if (wall_contact_count == 0) throw std::runtime_error("no particle touches the walls");
        results.push_back(time_kernel("wall_contacts", static_cast<double>(wall_contact_count), 1000 * scale, repeats, [&] {
            (void)agglo::accumulate_wall_forces(state, law, std::span<agglo::plane_wall>(walls), wall_contacts,
                                                materials, options);
        }));

        agglo::particle_state<true> free_state(spheres, 2500.0);
        agglo::leapfrog integrator(2.7e-8);
        results.push_back(time_kernel("leapfrog_step", n, 100 * scale, repeats,
                                      [&] { integrator.step(free_state, [](auto&) {}); }));

        if (std::thread::hardware_concurrency() >= 2) {
            agglo::thread_pool pool(2);
            volatile std::size_t sink = 0;
            results.push_back(time_kernel("pool_handoff", 1.0, 1000 * scale, repeats, [&] {
                pool.for_each_index(2, [&](std::size_t k) { sink = sink + k; });
            }));
            constexpr std::size_t lines = 312 * 1024 / 64;
            std::vector<double> buffer(8 * lines, 1.0);
            const auto touch = [&](std::size_t writer) {
                pool.for_each_index(2, [&](std::size_t k) {
                    if (k == writer)
                        for (double& x : buffer) x += 1.0;
                });
                for (double& x : buffer) x *= 0.5;
            };
            results.push_back(time_kernel("line_other_core", static_cast<double>(lines), 10 * scale, repeats,
                                          [&] { touch(1); }));
            results.push_back(time_kernel("line_same_core", static_cast<double>(lines), 10 * scale, repeats,
                                          [&] { touch(0); }));
            constexpr std::size_t chain_steps = 100000;
            double chain_sums[2] = {0.0, 0.0};
            const auto chains = [&](std::size_t thread) {
                double c[16];
                for (int k = 0; k < 16; ++k) c[k] = 1.0 + k + chain_sums[thread];
                for (std::size_t s = 0; s < chain_steps; ++s)
                    for (double& x : c) x = x * 0.999999 + 1e-7;
                for (const double x : c) chain_sums[thread] += x;
            };
            results.push_back(time_kernel("arithmetic_1", static_cast<double>(chain_steps), 10 * scale, repeats,
                                          [&] { chains(0); }));
            results.push_back(time_kernel("arithmetic_2", static_cast<double>(chain_steps), 10 * scale, repeats,
                                          [&] { pool.for_each_index(2, chains); }));
            sink = sink + static_cast<std::size_t>(chain_sums[0] + chain_sums[1] > 0.0);
        }

        fmt::print("bench_kernels: the default agglomerate ({} particles), median of {} repeats (minimum)\n",
                   spheres.size(), repeats);
        fmt::print("pair_list_debris: a rebuild every {:.1f} steps (the uniform rule, skin/2, would need one every "
                   "{:.1f})\n", steps_per_debris_rebuild, 0.5 * skin / (30.0 * debris_dt));
        std::string csv = "kernel,items_per_call,median_ns_per_item,min_ns_per_item\n";
        for (const measured& m : results) {
            fmt::print("{:<18} {:>9.0f} items  {:8.2f} ns per item  ({:8.2f})\n", m.kernel, m.items, m.median_ns,
                       m.min_ns);
            csv += fmt::format("{},{},{:.6g},{:.6g}\n", m.kernel, m.items, m.median_ns, m.min_ns);
        }
        if (!out.empty()) {
            std::filesystem::create_directories(out);
            std::ofstream(std::filesystem::path(out) / "bench_kernels.csv") << csv;
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_kernels: %s\n", e.what());
        return 1;
    }
    return 0;
}

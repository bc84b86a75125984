// The spatial decomposition that issue 16's one-compression-on-all-cores goal needs, measured on the bonds, the
// contact law between particles and the leapfrog before it is built into bonded_dem (experiments/bonded_dem.hpp):
// does a second thread pay on this machine when each thread owns its particles from step to step? The threaded
// drivers of forces/bond_forces.hpp and forces/contact_forces.hpp, whose every step moves the whole state between
// the cores, do not (docs/benchmarks.md, "Threads").
//
// Each of T threads owns the particles of one slab along the scene's longest axis (equal counts) and keeps its own
// particle_state of those and of their ghosts (the other slabs' particles bonded to them and, with --contacts,
// within the pair lists' reach of them), its own bond_state of every bond with an owned end and its own pair list,
// all in the global order. A step is, on every thread at once: the leapfrog step of its state with its contacts and
// bonds (those across a slab border evaluated on both sides), the positions and spins (and velocities, with
// contacts) of its particles that are ghosts elsewhere written to a compact export buffer, a barrier, and the ghosts
// read from their owners' buffers. The buffers alternate from step to step, so that one barrier a step suffices,
// and no thread ever reads another's particle arrays: reading the ghosts straight from them, tried first, made
// every owner's next drift wait for the lines the reader had taken (1.06 times the serial speed instead of 1.9
// without any copy). An owned particle's loads are then added in the global pair and bond orders restricted to its
// own, which are the serial drivers' orders, so every owned particle's position, velocity and spin equals the serial
// run's bit for bit; the program checks that after the timed steps and fails otherwise.
//
// Scenes: the peers' agglomerate425 (2315 spheres, 6471 bonds; bench_bonds's workload, its file or its fallback) or
// with --lattice N a cubic lattice of N^3 spheres bonded to their face neighbours (N = 47: 1.04e5 spheres, for the
// scaling with size). Prints the time per step, ns per bond-step and particle-steps per second of the serial
// drivers (the reference) and of the decomposition at 1 to --threads threads (default: the processors, at most 4;
// --smoke: 3), the ghosts, the border bonds and the speed-up; the minimum over the repeats, also written to
// DIR/bench_decomposition.csv. Cost: O(bonds + contacts + particles) per step, split over the threads.
//
// usage: bench_decomposition [--smoke] [--out DIR] [--data PREFIX] [--lattice N] [--contacts] [--skin M]
//                            [--threads T] [--steps N] [--repeats N]
#include <agglo/bonds/bond_state.hpp>
#include <agglo/bonds/solid_bond.hpp>
#include <agglo/contact/presets.hpp>
#include <agglo/core/materials.hpp>
#include <agglo/core/particles.hpp>
#include <agglo/core/detail/spin_barrier.hpp>
#include <agglo/core/random.hpp>
#include <agglo/core/thread_pool.hpp>
#include <agglo/forces/bond_forces.hpp>
#include <agglo/forces/contact_forces.hpp>
#include <agglo/integrate/leapfrog.hpp>
#include <agglo/integrate/timestep.hpp>
#include <agglo/spatial/pair_list.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace {

struct options {
    bool smoke = false;
    std::string out;
    std::string data = "/work/shared/peers/common/agglomerate425";
    int lattice = 0;
    bool contacts = false;
    double skin = 1.25e-4;  // m, the peers' decks' (with --contacts)
    int threads = 0;  // 0: the hardware's, at most 4
    int steps = 2000;
    int repeats = 5;
};

struct workload {
    agglo::sphere_packing spheres;
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    std::string source;
};

workload cubic_lattice(int side) {
    workload w;
    const double spacing = 0.55e-3;  // m, 0.25 mm spheres 0.05 mm apart: bonded, not touching
    const auto index = [&](int a, int b, int c) { return static_cast<std::size_t>((a * side + b) * side + c); };
    for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
            for (int c = 0; c < side; ++c) {
                w.spheres.push_back(spacing * agglo::vec3(a, b, c), 0.25e-3);
                if (a > 0) w.pairs.emplace_back(index(a - 1, b, c), index(a, b, c));
                if (b > 0) w.pairs.emplace_back(index(a, b - 1, c), index(a, b, c));
                if (c > 0) w.pairs.emplace_back(index(a, b, c - 1), index(a, b, c));
            }
    w.source = fmt::format("cubic lattice of {}^3", side);
    return w;
}

workload load(const options& opt) {
    if (opt.lattice > 0) return cubic_lattice(opt.lattice);
    workload w;
    std::ifstream particles(opt.data + ".txt"), bonds(opt.data + ".bonds.txt");
    if (particles && bonds) {
        double x, y, z, r;
        while (particles >> x >> y >> z >> r) w.spheres.push_back(agglo::vec3(x, y, z), r);
        std::size_t i, j;
        while (bonds >> i >> j) w.pairs.emplace_back(i, j);
        w.source = opt.data;
        return w;
    }
    w = cubic_lattice(13);
    w.source += " (" + opt.data + ".txt/.bonds.txt not readable)";
    return w;
}

constexpr double density = 2500.0;  // kg/m^3
constexpr double bond_radius_factor = 0.4;

// The contact law with --contacts: MUSEN's (the scene's default), glass on glass as in bench_contacts.
using contact_law = agglo::musen_hertz_mindlin;
using contact_history = agglo::history_of<contact_law>;
const agglo::material glass{6e10, 0.21, density};
const agglo::interaction glass_pair{0.2, 0.05, 0.5};

// What every thread's step applies: the bond law, and the contact law between particles when `contacts`.
struct physics {
    agglo::solid_bond bond_law;
    bool contacts;
    agglo::material_table materials;
    contact_law law;
    agglo::contact_options options;
};

template <class State>
void add_forces(State& s, agglo::pair_list<contact_history>& pairs, agglo::bond_state& bonds,
                const agglo::leapfrog& integrator, const physics& ph) {
    if (ph.contacts) agglo::accumulate_contact_forces(s, ph.law, pairs, ph.materials, ph.options);
    agglo::accumulate_bond_forces(s, bonds, ph.bond_law, integrator.time(), integrator.dt());
}

// The initial state: small random velocities and spins, so that every bond is loaded (bench_bonds's).
agglo::particle_state<true> initial_state(const workload& w) {
    agglo::particle_state<true> state(w.spheres, density);
    agglo::rng g(2024);
    for (std::size_t k = 0; k < state.size(); ++k) {
        state.velocities()[k] = 1e-3 * g.in_unit_ball();         // m/s
        state.angular_velocities()[k] = 4.0 * g.in_unit_ball();  // rad/s, ~ v / r
    }
    return state;
}

// Doubles exported per ghost: its position and spin, all the bond law reads, and with contacts its velocity.
constexpr std::size_t stride(bool contacts) { return contacts ? 9 : 6; }

struct ghost {
    std::size_t local;   // its index in this block's state
    std::size_t owner;   // the block that owns it
    std::size_t offset;  // where its doubles start in the owner's export buffer
};

// One thread's share: its owned particles and their ghosts (local indices in increasing global order), the bonds
// with an owned end in the global order, its own integrator, and the two export buffers of its particles that are
// ghosts elsewhere.
struct block {
    explicit block(double skin) : pairs(skin) {}
    std::vector<std::size_t> global;  // local index -> global index
    std::vector<ghost> ghosts;        // sorted by owner and offset: each owner's buffer is read forwards
    std::vector<std::size_t> exported;  // local indices of its particles that are ghosts elsewhere
    agglo::detail::line_buffer exports[2];
    std::size_t border_bonds = 0;  // bonds with one end a ghost: evaluated on both sides
    agglo::particle_state<true> state;
    agglo::bond_state bonds;
    agglo::pair_list<contact_history> pairs;
    agglo::leapfrog integrator{1.0};
};

// Slabs of equal particle counts along the longest axis of the bounding box.
std::vector<std::size_t> slab_owners(const agglo::sphere_packing& spheres, std::size_t blocks) {
    const std::size_t n = spheres.size();
    agglo::vec3 lo = spheres.centres.front(), hi = lo;
    for (const agglo::vec3& c : spheres.centres) {
        lo = lo.cwiseMin(c);
        hi = hi.cwiseMax(c);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return spheres.centres[a][axis] < spheres.centres[b][axis]; });
    std::vector<std::size_t> owner(n);
    for (std::size_t rank = 0; rank < n; ++rank) owner[order[rank]] = rank * blocks / n;
    return owner;
}

// The ghosts are the particles bonded to owned ones and, with contacts, those within the pair lists' reach of
// them (r_i + r_j + skin) at the start: enough while no particle moves by more than half the skin, which main()
// checks, since the ghost sets are not renewed here.
std::vector<block> decompose(const workload& w, const agglo::particle_state<true>& initial, std::size_t count,
                             double dt, const options& opt) {
    const std::size_t n = w.spheres.size();
    const std::vector<std::size_t> owner = slab_owners(w.spheres, count);
    std::vector<std::pair<std::size_t, std::size_t>> reach;
    if (opt.contacts) {
        agglo::pair_list<contact_history> candidates(opt.skin);
        candidates.rebuild(w.spheres.centres, w.spheres.radii);
        for (const agglo::index_pair& c : candidates.pairs()) reach.emplace_back(c.i, c.j);
    }
    std::vector<block> blocks(count, block(opt.skin));
    std::vector<std::vector<std::size_t>> local_of(count, std::vector<std::size_t>(n, n));
    for (std::size_t t = 0; t < count; ++t) {
        std::vector<unsigned char> needed(n, 0);
        for (std::size_t p = 0; p < n; ++p) needed[p] = owner[p] == t ? 1 : 0;
        for (const auto* links : {&w.pairs, static_cast<const decltype(reach)*>(&reach)})
            for (const auto& [i, j] : *links)
                if (owner[i] == t || owner[j] == t) needed[i] = needed[j] = 1;
        block& b = blocks[t];
        agglo::sphere_packing local;
        for (std::size_t p = 0; p < n; ++p)
            if (needed[p] != 0) {
                local_of[t][p] = b.global.size();
                b.global.push_back(p);
                local.push_back(w.spheres.centres[p], w.spheres.radii[p]);
            }
        std::vector<std::pair<std::size_t, std::size_t>> pairs;
        for (const auto& [i, j] : w.pairs)
            if (owner[i] == t || owner[j] == t) {
                pairs.emplace_back(local_of[t][i], local_of[t][j]);
                b.border_bonds += owner[i] != owner[j] ? 1 : 0;
            }
        b.state = agglo::particle_state<true>(local, density);
        for (std::size_t k = 0; k < b.global.size(); ++k) {
            b.state.velocities()[k] = initial.velocities()[b.global[k]];
            b.state.angular_velocities()[k] = initial.angular_velocities()[b.global[k]];
        }
        b.bonds = agglo::bond_state(local, pairs, bond_radius_factor);
        b.integrator = agglo::leapfrog(dt);
    }
    // A particle is exported once, whichever blocks hold it as a ghost.
    std::vector<std::size_t> export_offset(n, n);
    for (std::size_t t = 0; t < count; ++t)
        for (const std::size_t p : blocks[t].global)
            if (owner[p] != t && export_offset[p] == n) {
                block& o = blocks[owner[p]];
                export_offset[p] = stride(opt.contacts) * o.exported.size();
                o.exported.push_back(local_of[owner[p]][p]);
            }
    for (std::size_t t = 0; t < count; ++t) {
        block& b = blocks[t];
        for (std::size_t k = 0; k < b.global.size(); ++k) {
            const std::size_t p = b.global[k];
            if (owner[p] != t) b.ghosts.push_back({k, owner[p], export_offset[p]});
        }
        std::sort(b.ghosts.begin(), b.ghosts.end(), [](const ghost& a, const ghost& c) {
            return std::pair(a.owner, a.offset) < std::pair(c.owner, c.offset);
        });
        for (agglo::detail::line_buffer& e : b.exports) e.resize(stride(opt.contacts) * b.exported.size());
    }
    return blocks;
}

void step_block(std::vector<block>& blocks, std::size_t t, const physics& ph, agglo::detail::spin_barrier& barrier,
                int step) {
    block& b = blocks[t];
    b.integrator.step(b.state,
                      [&](agglo::particle_state<true>& s) { add_forces(s, b.pairs, b.bonds, b.integrator, ph); });
    const auto x = b.state.positions();
    const auto v = b.state.velocities();
    const auto w = b.state.angular_velocities();
    const int parity = step % 2;
    double* out = b.exports[parity].data();
    for (const std::size_t k : b.exported) {
        for (int d = 0; d < 3; ++d) out[d] = x[k][d];
        for (int d = 0; d < 3; ++d) out[3 + d] = w[k][d];
        if (ph.contacts)
            for (int d = 0; d < 3; ++d) out[6 + d] = v[k][d];
        out += stride(ph.contacts);
    }
    barrier.arrive_and_wait();
    for (const ghost& g : b.ghosts) {
        const double* in = blocks[g.owner].exports[parity].data() + g.offset;
        for (int d = 0; d < 3; ++d) x[g.local][d] = in[d];
        for (int d = 0; d < 3; ++d) w[g.local][d] = in[3 + d];
        if (ph.contacts)
            for (int d = 0; d < 3; ++d) v[g.local][d] = in[6 + d];
    }
}

bool same_bits(const agglo::vec3& a, const agglo::vec3& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
}

double skin_option(const std::string& text) {
    double skin = 0.0;
    const auto [end, problem] = std::from_chars(text.data(), text.data() + text.size(), skin);
    if (problem != std::errc() || end != text.data() + text.size() || !(skin > 0.0) || !(skin < 1.0)) {
        fmt::print(stderr, "bench_decomposition: --skin = {} is invalid; valid range: (0, 1) m\n", text);
        std::exit(2);
    }
    return skin;
}

int count_option(const std::string& name, const std::string& text, int lo, int hi) {
    int n = 0;
    const auto [end, problem] = std::from_chars(text.data(), text.data() + text.size(), n);
    if (problem != std::errc() || end != text.data() + text.size() || n < lo || n > hi) {
        fmt::print(stderr, "bench_decomposition: {} = {} is invalid; valid range: [{}, {}]\n", name, text, lo, hi);
        std::exit(2);
    }
    return n;
}

}  // namespace

int main(int argc, char** argv) {
    options opt;
    const char* const usage =
        "usage: bench_decomposition [--smoke] [--out DIR] [--data PREFIX] [--lattice N] [--contacts] [--skin M] "
        "[--threads T] [--steps N] [--repeats N]";
    for (int k = 1; k < argc; ++k) {
        const std::string arg = argv[k];
        const auto value = [&]() -> std::string {
            if (k + 1 >= argc) {
                fmt::print(stderr, "bench_decomposition: {} needs a value\n", arg);
                std::exit(2);
            }
            return argv[++k];
        };
        if (arg == "--smoke") opt.smoke = true;
        else if (arg == "--out") opt.out = value();
        else if (arg == "--data") opt.data = value();
        else if (arg == "--lattice") opt.lattice = count_option(arg, value(), 2, 200);
        else if (arg == "--contacts") opt.contacts = true;
        else if (arg == "--skin") opt.skin = skin_option(value());
        else if (arg == "--threads") opt.threads = count_option(arg, value(), 1, 1024);
        else if (arg == "--steps") opt.steps = count_option(arg, value(), 1, 1000000000);
        else if (arg == "--repeats") opt.repeats = count_option(arg, value(), 1, 1000);
        else if (arg == "--help") {
            fmt::print("{}\n", usage);
            return 0;
        } else {
            fmt::print(stderr, "bench_decomposition: unknown option '{}'\n{}\n", arg, usage);
            return 2;
        }
    }
    // The smoke run checks the bits of a slab between two others too.
    if (opt.smoke) {
        opt.steps = 50;
        opt.repeats = 1;
        if (opt.threads == 0) opt.threads = 3;
    }
    const int max_threads =
        opt.threads > 0 ? opt.threads : std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 4);

    try {
        const workload w = load(opt);
        const agglo::particle_state<true> initial = initial_state(w);
        // 10 % of the Rayleigh time of the smallest sphere, as in the peers' decks.
        const double dt = 0.1 * agglo::rayleigh_time(glass, w.spheres.radii);
        const physics ph{agglo::solid_bond({.youngs_modulus = 4e8, .poisson_ratio = 0.3, .tensile_strength = 5e7,
                                            .shear_strength = 5e7}),
                         opt.contacts, agglo::material_table(glass, glass_pair), contact_law{},
                         agglo::contact_options{dt}};
        const std::size_t n = w.spheres.size();
        fmt::print("bench_decomposition: {} particles, {} bonds from {}{}; dt = {:.4g} s, {} steps x {} repeats\n", n,
                   w.pairs.size(), w.source,
                   opt.contacts ? fmt::format(", with contacts (MUSEN's law, skin {:.3g} m)", opt.skin) : "", dt,
                   opt.steps, opt.repeats);
        using clock = std::chrono::steady_clock;
        const double bond_steps = static_cast<double>(w.pairs.size()) * opt.steps;
        const double particle_steps = static_cast<double>(n) * opt.steps;

        // The reference: the serial drivers and leapfrog on the whole state.
        agglo::particle_state<true> serial = initial;
        double serial_best = 1e300;
        std::size_t broken = 0, contacts = 0;
        {
            agglo::bond_state bonds(w.spheres, w.pairs, bond_radius_factor);
            agglo::pair_list<contact_history> pairs(opt.skin);
            agglo::leapfrog integrator(dt);
            for (int r = 0; r < opt.repeats; ++r) {
                const auto start = clock::now();
                for (int s = 0; s < opt.steps; ++s)
                    integrator.step(serial, [&](agglo::particle_state<true>& st) {
                        add_forces(st, pairs, bonds, integrator, ph);
                    });
                serial_best = std::min(serial_best, std::chrono::duration<double>(clock::now() - start).count());
            }
            broken = bonds.broken();
            for (std::size_t k = 0; k < pairs.size(); ++k) contacts += pairs.in_contact(k) ? 1 : 0;
            double moved = 0.0;
            for (std::size_t k = 0; k < n; ++k)
                moved = std::max(moved, (serial.positions()[k] - initial.positions()[k]).norm());
            if (opt.contacts && !(moved < 0.5 * opt.skin))
                throw agglo::error(fmt::format("a particle moved {:.3g} m, more than half the skin: the ghost sets "
                                               "would have to be renewed; run fewer steps",
                                               moved));
        }
        fmt::print("serial run: {} bonds broke, {} contacts at the end\n", broken, contacts);
        fmt::print("{:<22} {:>8} {:>8} {:>12} {:>12} {:>12} {:>10}\n", "run", "ghosts", "border", "us/step",
                   "ns/bond-step", "p-steps/s", "speed-up");
        fmt::print("{:<22} {:>8} {:>8} {:12.3f} {:12.3f} {:12.4g} {:>10}\n", "serial drivers", 0, 0,
                   1e6 * serial_best / opt.steps, 1e9 * serial_best / bond_steps, particle_steps / serial_best, "1");
        struct row {
            int threads;
            std::size_t ghosts, border;
            double seconds;
        };
        std::vector<row> rows;
        bool all_same = true;
        for (int threads = 1; threads <= max_threads; ++threads) {
            const auto count = static_cast<std::size_t>(threads);
            std::vector<block> blocks = decompose(w, initial, count, dt, opt);
            agglo::detail::spin_barrier barrier(static_cast<unsigned>(threads));
            double best = 1e300;
            for (int r = 0; r < opt.repeats; ++r) {
                const auto start = clock::now();
                {
                    std::vector<std::jthread> workers;
                    for (std::size_t t = 1; t < count; ++t)
                        workers.emplace_back([&, t] {
                            for (int s = 0; s < opt.steps; ++s) step_block(blocks, t, ph, barrier, r * opt.steps + s);
                        });
                    for (int s = 0; s < opt.steps; ++s) step_block(blocks, 0, ph, barrier, r * opt.steps + s);
                }
                best = std::min(best, std::chrono::duration<double>(clock::now() - start).count());
            }
            std::size_t ghosts = 0, border = 0;
            for (const block& b : blocks) {
                ghosts += b.ghosts.size();
                border += b.border_bonds;
                std::vector<unsigned char> is_ghost(b.global.size(), 0);
                for (const ghost& g : b.ghosts) is_ghost[g.local] = 1;
                for (std::size_t k = 0; k < b.global.size(); ++k) {
                    const std::size_t p = b.global[k];
                    if (is_ghost[k] != 0) continue;
                    all_same = all_same && same_bits(b.state.positions()[k], serial.positions()[p]) &&
                               same_bits(b.state.velocities()[k], serial.velocities()[p]) &&
                               same_bits(b.state.angular_velocities()[k], serial.angular_velocities()[p]);
                }
            }
            rows.push_back({threads, ghosts, border / 2, best});
            fmt::print("{:<22} {:>8} {:>8} {:12.3f} {:12.3f} {:12.4g} {:10.3f}\n",
                       fmt::format("decomposed, {} thread{}", threads, threads > 1 ? "s" : ""), ghosts, border / 2,
                       1e6 * best / opt.steps, 1e9 * best / bond_steps, particle_steps / best, serial_best / best);
        }
        fmt::print("owned particles equal to the serial run's, bit for bit: {}\n", all_same ? "yes" : "NO");

        if (!opt.out.empty()) {
            std::filesystem::create_directories(opt.out);
            const std::filesystem::path file = std::filesystem::path(opt.out) / "bench_decomposition.csv";
            const std::filesystem::path part = file.string() + ".part";
            {
                std::ofstream csv(part);
                csv << "run,contacts,threads,particles,bonds,steps,ghosts,border_bonds,s_min,ns_per_bond_step,"
                       "particle_steps_per_s,speed_up\n";
                csv << fmt::format("serial,{},1,{},{},{},0,0,{:.6g},{:.4f},{:.6g},1\n", int(opt.contacts), n,
                                   w.pairs.size(), opt.steps, serial_best, 1e9 * serial_best / bond_steps,
                                   particle_steps / serial_best);
                for (const row& r : rows)
                    csv << fmt::format("decomposed,{},{},{},{},{},{},{},{:.6g},{:.4f},{:.6g},{:.4f}\n",
                                       int(opt.contacts), r.threads, n, w.pairs.size(), opt.steps, r.ghosts, r.border,
                                       r.seconds,
                                       1e9 * r.seconds / bond_steps, particle_steps / r.seconds,
                                       serial_best / r.seconds);
            }
            std::filesystem::rename(part, file);
        }
        return all_same ? 0 : 1;
    } catch (const std::exception& e) {
        fmt::print(stderr, "bench_decomposition: {}\n", e.what());
        return 1;
    }
}

// Verlet pair list with a skin (Verlet 1967; Allen & Tildesley, "Computer simulation of liquids", section 5.3):
// the candidate pairs i < j with |x_i - x_j| < r_i + r_j + skin, found through a uniform cell list and kept until
// some particle has moved more than its allowance since the build. The allowance is skin/2, except for the few
// fastest particles of the last interval (debris flying off a broken agglomerate): such a particle i gets a skin
// of its own, s_i = its gap to its (widened_neighbours + 1)-th nearest particle, the nearer ones join the list,
// and its allowance is s_i/2. Every pair left out of the list then has a gap of at least both particles'
// skins, so the two allowances add up to no more than it: no two particles that were farther apart than
// r_i + r_j + skin can have come into contact, no contact is ever missed, and a lone fast particle (or a small
// bonded piece of debris, whose own bonds leave gaps wider than the skin) no longer forces a rebuild every
// skin / (2 v dt) steps. After the default agglomerate's breakage at the paper's settings, a particle at 29 m/s
// did so every 24 steps (docs/benchmarks.md, "Debris that no longer rebuilds the pair list").
//
// Pairs are stored contiguously in ascending (i, j) order, so the list is deterministic and the per-contact history
// (tangential spring, rolling spring, ...) survives a rebuild by a sorted merge of old and new lists keyed by the
// pair. History is stored only when History is not an empty type.
//
// Exclusions: pairs joined by an intact bond must not also feel a contact force. exclude(i, j) marks a pair (it
// stays in the list, flagged, and its history is cleared); include(i, j) lifts the mark when the bond breaks, with
// effect from the next force evaluation (no rebuild). The set of excluded pairs persists over rebuilds. Both calls
// accept i and j in either order. list_only_pairs_of(flags) leaves out, from the next rebuild on, every pair of two
// unflagged particles.
//
// Cost: update() O(N) per step (the displacement check); a rebuild O(N + P) besides the cell sweep (counting sort by
// i, insertion sort of each short row, linear merges), plus for each of the at most max_widened particles whose
// allowance it widens a search of the cells around it (O(N) at worst, for one far from all others), or O(1) for one
// that keeps its skin from the build before (see widen_allowances);
// exclude/include O(log P) (amortised O(log E) for the set), and O(P) once at the next force evaluation after any
// of them, to list the non-excluded pairs for the force driver.
// Particle indices and radii must stay fixed between builds: call rebuild() after changing either.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "agglo/core/detail/displacement_scan.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/no_history.hpp"
#include "agglo/core/vec.hpp"
#include "agglo/spatial/cell_list.hpp"

namespace agglo {

struct index_pair {
    std::uint32_t i = 0;  // i < j
    std::uint32_t j = 0;
};

namespace detail {
[[nodiscard]] constexpr std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) noexcept {
    return (static_cast<std::uint64_t>(i) << 32) | j;
}
[[nodiscard]] constexpr std::uint64_t ordered_pair_key(std::uint32_t a, std::uint32_t b) noexcept {
    return a < b ? pair_key(a, b) : pair_key(b, a);
}

// Largest squared displacement test: true when some position moved more than `limit` from its reference.
template <class Positions>
[[nodiscard]] bool moved_more_than(const Positions& positions, const std::vector<vec3>& reference, double limit) {
    const double limit2 = limit * limit;
    const std::size_t n = reference.size();
    const auto beyond = [&](std::size_t i) {
        const vec3& p = positions[i];
        return (p - reference[i]).squaredNorm() > limit2;
    };
    if constexpr (contiguous_vec3s<Positions>) {
        return n > 0 &&
               any_moved_beyond(std::ranges::data(positions)->data(), reference.data()->data(), n, limit2, beyond);
    } else {
        for (std::size_t i = 0; i < n; ++i)
            if (beyond(i)) return true;
        return false;
    }
}

template <class History>
struct pair_list_access;

// Empty storage for history types that carry nothing.
template <class History, bool Store = !std::is_empty_v<History>>
struct history_storage {
    std::vector<History> values;
};
template <class History>
struct history_storage<History, false> {};
}  // namespace detail

template <class History = no_history>
class pair_list {
public:
    using history_type = History;
    static constexpr bool stores_history = !std::is_empty_v<History>;
    static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();

    // skin: extra reach beyond touching, m, > 0. Larger skins rebuild less often but hold more candidate pairs.
    explicit pair_list(double skin) : skin_(skin) { require_positive("skin", skin); }

    // The most particles a rebuild widens the allowance of (each costs a search of the cells around it), and how
    // many of its nearest particles each then lists besides those within the skin.
    static constexpr std::size_t max_widened = 64;
    static constexpr std::size_t widened_neighbours = 8;

    // Rebuilds when needed (first call, a changed particle count, or some particle displaced by more than its
    // allowance since the last build). Positions: random-access range of vec3 (m); radii: of double (m).
    // Returns true when it rebuilt.
    template <class Positions, class Radii>
    bool update(const Positions& positions, const Radii& radii) {
        const std::size_t n = std::ranges::size(positions);
        if (built_ && n == reference_.size() && !moved_beyond_allowance(positions)) return false;
        rebuild(positions, radii);
        return true;
    }

    // Unconditional rebuild, keeping the history of every pair that remains a candidate.
    template <class Positions, class Radii>
    void rebuild(const Positions& positions, const Radii& radii) {
        const std::size_t n = std::ranges::size(positions);
        if (std::ranges::size(radii) != n)
            throw invalid_parameter("radii", static_cast<double>(std::ranges::size(radii)),
                                    "one radius per position (" + detail::format_number(static_cast<double>(n)) + ")");
        if (n > std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("particle count", static_cast<double>(n), "[0, 2^32)");
        if (!listed_flags_.empty() && listed_flags_.size() != n)
            throw invalid_parameter("listed particle flags", static_cast<double>(listed_flags_.size()),
                                    "one flag per particle (" + detail::format_number(static_cast<double>(n)) + ")");
        choose_widened(positions, n);
        reference_.resize(n);
        double max_radius = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            reference_[i] = positions[i];
            const double r = radii[i];
            if (!(r > 0.0) || !std::isfinite(r)) throw invalid_parameter("radius", r, "(0, inf)");
            max_radius = std::max(max_radius, r);
        }
        collect_candidates(radii, max_radius);
        widen_allowances(radii);
        sort_candidates(n);
        carry_over_history();
        apply_exclusions();
        active_valid_ = false;
        built_ = true;
        ++rebuilds_;
    }

    // From the next rebuild on, only the pairs with at least one particle whose flag is non-zero are listed (empty,
    // the default: every pair). A slab of a threaded scene (experiments/bonded_dem.hpp) lists no pair of two of
    // its ghosts, whose forces it never uses.
    void list_only_pairs_of(std::vector<std::uint8_t> flags) { listed_flags_ = std::move(flags); }

    [[nodiscard]] std::size_t size() const noexcept { return pairs_.size(); }
    [[nodiscard]] std::span<const index_pair> pairs() const noexcept { return pairs_; }
    [[nodiscard]] const index_pair& operator[](std::size_t k) const noexcept { return pairs_[k]; }
    [[nodiscard]] bool excluded(std::size_t k) const noexcept { return (flags_[k] & excluded_flag) != 0; }
    // Whether the driver evaluated pair k as touching in the last step: only such pairs can hold history that
    // needs a reset when they separate, which spares a history write per idle candidate and step.
    [[nodiscard]] bool in_contact(std::size_t k) const noexcept { return (flags_[k] & contact_flag) != 0; }
    void set_in_contact(std::size_t k, bool touching) noexcept {
        flags_[k] = static_cast<std::uint8_t>(touching ? flags_[k] | contact_flag : flags_[k] & ~contact_flag);
    }
    [[nodiscard]] History& history(std::size_t k) noexcept
        requires stores_history
    {
        return history_.values[k];
    }
    [[nodiscard]] const History& history(std::size_t k) const noexcept
        requires stores_history
    {
        return history_.values[k];
    }
    // Index of pair (a, b) in the current list, or npos.
    [[nodiscard]] std::size_t find(std::uint32_t a, std::uint32_t b) const noexcept {
        const std::uint64_t key = detail::ordered_pair_key(a, b);
        const auto it = std::lower_bound(pairs_.begin(), pairs_.end(), key, [](const index_pair& p, std::uint64_t k) {
            return detail::pair_key(p.i, p.j) < k;
        });
        if (it == pairs_.end() || detail::pair_key(it->i, it->j) != key) return npos;
        return static_cast<std::size_t>(it - pairs_.begin());
    }

    // Pair (a, b) gets no contact force until include(a, b). Its contact history is cleared.
    void exclude(std::uint32_t a, std::uint32_t b) {
        if (a == b) throw invalid_parameter("exclude", "a particle cannot be excluded from itself");
        const std::uint64_t key = detail::ordered_pair_key(a, b);
        if (exclusions_.empty() || key > exclusions_.back()) {
            exclusions_.push_back(key);
        } else if (key != exclusions_.back()) {
            exclusions_.push_back(key);
            exclusions_sorted_ = false;
        }
        const std::size_t k = find(a, b);
        if (k != npos) {
            flags_[k] = excluded_flag;
            if constexpr (stores_history) history_.values[k] = History{};
            active_valid_ = false;
        }
    }
    // Lifts the exclusion of pair (a, b) (a no-op if it was not excluded).
    void include(std::uint32_t a, std::uint32_t b) {
        sort_exclusions();
        const std::uint64_t key = detail::ordered_pair_key(a, b);
        const auto it = std::lower_bound(exclusions_.begin(), exclusions_.end(), key);
        if (it == exclusions_.end() || *it != key) return;
        exclusions_.erase(it);
        const std::size_t k = find(a, b);
        if (k != npos) {
            flags_[k] = 0;
            active_valid_ = false;
        }
    }
    [[nodiscard]] bool is_excluded(std::uint32_t a, std::uint32_t b) {
        sort_exclusions();
        return std::binary_search(exclusions_.begin(), exclusions_.end(), detail::ordered_pair_key(a, b));
    }
    [[nodiscard]] std::size_t exclusion_count() {
        sort_exclusions();
        return exclusions_.size();
    }
    void clear_exclusions() noexcept {
        exclusions_.clear();
        exclusions_sorted_ = true;
        for (auto& f : flags_) f = static_cast<std::uint8_t>(f & ~excluded_flag);
        active_valid_ = false;
    }

    [[nodiscard]] double skin() const noexcept { return skin_; }
    [[nodiscard]] std::uint64_t rebuilds() const noexcept { return rebuilds_; }
    // How far particle i (below the particle count of the last build) may move from where that build saw it before
    // the list must be rebuilt, m.
    [[nodiscard]] double allowance(std::size_t i) const noexcept { return std::sqrt(allowance2_[i]); }

private:
    friend struct detail::pair_list_access<History>;

    // The pairs that are not excluded, with their indices in the list, rebuilt after a change of the list or of
    // the exclusions: the force driver's first pass then streams through them without testing flags.
    void refresh_active() {
        if (active_valid_) return;
        if (pairs_.size() > std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("candidate pairs", static_cast<double>(pairs_.size()), "[0, 2^32)");
        active_pairs_.clear();
        active_index_.clear();
        for (std::size_t k = 0; k < pairs_.size(); ++k) {
            if ((flags_[k] & excluded_flag) != 0) continue;
            active_pairs_.push_back(pairs_[k]);
            active_index_.push_back(static_cast<std::uint32_t>(k));
        }
        active_valid_ = true;
    }

    [[nodiscard]] bool wanted(std::uint32_t a, std::uint32_t b) const noexcept {
        return listed_flags_.empty() || listed_flags_[a] != 0 || listed_flags_[b] != 0;
    }
    template <class Radii>
    void collect_candidates(const Radii& radii, double max_radius) {
        candidates_.clear();
        if (reference_.size() < 2) return;
        cells_.build(reference_, 2.0 * max_radius + skin_);
        // The sweep reads its pairs' positions and reaches in cell order, from one contiguous copy, rather than
        // through the cell order into the particle arrays.
        const std::span<const std::uint32_t> order = cells_.cell_order();
        in_cell_order_.resize(order.size());
        for (std::size_t k = 0; k < order.size(); ++k)
            in_cell_order_[k] = {reference_[order[k]], static_cast<double>(radii[order[k]])};
        cells_.for_each_candidate_slot_pair([&](std::uint32_t sa, std::uint32_t sb) {
            const placed& p = in_cell_order_[sa];
            const placed& q = in_cell_order_[sb];
            const double reach = p.radius + q.radius + skin_;
            if ((p.centre - q.centre).squaredNorm() < reach * reach) {
                const std::uint32_t a = order[sa], b = order[sb];
                if (wanted(a, b)) candidates_.push_back(a < b ? index_pair{a, b} : index_pair{b, a});
            }
        });
    }

    // Only the rare particle past skin/2 reads its own allowance, so the common check stays one comparison.
    template <class Positions>
    [[nodiscard]] bool moved_beyond_allowance(const Positions& positions) const {
        const double half = 0.5 * skin_;
        const double common2 = half * half;
        const std::size_t n = reference_.size();
        const auto beyond = [&](std::size_t i) {
            const vec3& p = positions[i];
            const double moved2 = (p - reference_[i]).squaredNorm();
            return moved2 > common2 && moved2 > allowance2_[i];
        };
        if constexpr (detail::contiguous_vec3s<Positions>) {
            return n > 0 && detail::any_moved_beyond(std::ranges::data(positions)->data(), reference_.data()->data(),
                                                     n, common2, beyond);
        } else {
            for (std::size_t i = 0; i < n; ++i)
                if (beyond(i)) return true;
            return false;
        }
    }

    // The particles whose allowance this build widens: of those that moved more than skin/4 since the last build
    // (at least half the pace of one that used up skin/2) or were widened by it (a build soon after another must
    // not take a lone fast particle's allowance away), the max_widened that moved furthest, ties by index.
    template <class Positions>
    void choose_widened(const Positions& positions, std::size_t n) {
        widened_.clear();
        if (!built_ || n != reference_.size()) return;
        const double quarter = 0.25 * skin_;
        fast_.clear();
        double furthest2 = 0.0;
        std::size_t last = 0;  // into widenings_, by particle
        for (std::size_t i = 0; i < n; ++i) {
            const vec3& p = positions[i];
            const double moved2 = (p - reference_[i]).squaredNorm();
            furthest2 = std::max(furthest2, moved2);
            while (last < widenings_.size() && widenings_[last].first < i) ++last;
            const bool was_widened = last < widenings_.size() && widenings_[last].first == i;
            if (moved2 > quarter * quarter || was_widened) fast_.emplace_back(moved2, static_cast<std::uint32_t>(i));
        }
        furthest_move_ = std::sqrt(furthest2);
        const std::size_t kept = std::min(max_widened, fast_.size());
        std::partial_sort(fast_.begin(), fast_.begin() + static_cast<std::ptrdiff_t>(kept), fast_.end(),
                          [](const auto& a, const auto& b) {
                              return a.first > b.first || (a.first == b.first && a.second < b.second);
                          });
        widened_moves_.clear();
        for (std::size_t k = 0; k < kept; ++k) {
            widened_.push_back(fast_[k].second);
            widened_moves_.push_back(std::sqrt(fast_[k].first));
        }
    }

    // A widened particle's own skin s_i is its gap |x_i - x_j| - r_i - r_j to its (widened_neighbours + 1)-th
    // nearest particle (infinite with fewer others); the nearer ones that the skin left out become candidates (a
    // pair two widened particles both add is listed once, sort_candidates), and a_i = s_i / 2 where s_i exceeds
    // the skin (skin/2 elsewhere). The nearest are kept in a heap of widened_neighbours + 1, offered shell by
    // shell of cells outwards (cell_list::for_each_in_shell) until no particle beyond can be nearer than the
    // heap's farthest, or in a pass over all particles for one so far out that its shells would hold more cells
    // than there are particles; the heap ends with the gaps a pass over all leaves. Once it is full, a particle is
    // taken only if its squared distance is below (s + r_i + r_j)^2 for the heap's largest gap s, so that most
    // cost no square root. Every particle left out has a gap of at least s_i up to the rounding of the squares
    // (a relative 1e-16), and s_i is shortened by a relative 1e-9 for the allowance, so that the bound holds in
    // floating point.
    //
    // A particle widened at the last build too keeps its nearer ones and takes s_i less its own displacement and
    // the furthest any particle moved since as its skin, while that stays above twice the skin and half what its
    // last search found: every particle that was at least s_i away is at least that far now (the triangle
    // inequality). Debris far from the rest then costs no search at each rebuild (after a breakage the searches
    // were half of a rebuild).
    template <class Radii>
    void widen_allowances(const Radii& radii) {
        const std::size_t n = reference_.size();
        const double half = 0.5 * skin_;
        allowance2_.assign(n, half * half);
        fresh_widenings_.clear();
        const auto widen = [&](std::uint32_t a, const widening& w) {
            const double widened = 0.5 * w.skin * (1.0 - 1e-9);
            allowance2_[a] = widened * widened;
            fresh_widenings_.emplace_back(a, w);
        };
        const auto keep_widenings = [&] {
            widenings_.swap(fresh_widenings_);
            std::sort(widenings_.begin(), widenings_.end(),
                      [](const auto& p, const auto& q) { return p.first < q.first; });
        };
        if (n < 2) return keep_widenings();  // nothing to meet, and no cells were built
        // The heap's front is the farthest of the nearest kept.
        const auto nearer = [](const std::pair<double, std::uint32_t>& p, const std::pair<double, std::uint32_t>& q) {
            return p.first < q.first;
        };
        double largest_radius = 0.0;
        if (!widened_.empty())
            for (std::size_t b = 0; b < n; ++b)
                largest_radius = std::max(largest_radius, static_cast<double>(radii[b]));
        for (std::size_t w = 0; w < widened_.size(); ++w) {
            const std::uint32_t a = widened_[w];
            const double ra = radii[a];
            const vec3 xa = reference_[a];
            const auto listed = [&](std::uint32_t b) {
                const double reach = ra + static_cast<double>(radii[b]) + skin_;
                return (xa - reference_[b]).squaredNorm() < reach * reach;
            };
            const auto last = std::lower_bound(widenings_.begin(), widenings_.end(), a,
                                               [](const auto& p, std::uint32_t i) { return p.first < i; });
            if (last != widenings_.end() && last->first == a) {
                widening kept = last->second;
                kept.skin -= widened_moves_[w] + furthest_move_;
                if (kept.skin > 2.0 * skin_ && kept.skin >= 0.5 * kept.searched_skin) {
                    for (std::uint32_t k = 0; k < kept.nearer_count; ++k) {
                        const std::uint32_t b = kept.nearer[k];
                        if (!listed(b) && wanted(a, b))
                            candidates_.push_back(a < b ? index_pair{a, b} : index_pair{b, a});
                    }
                    widen(a, kept);
                    continue;
                }
            }
            // The particles of the 27 cells around it are some of all: if widened_neighbours + 1 of them lie
            // within twice the skin, s_i does too, and widening would not repay its pass (a particle of a moving
            // layer). Counted on squared distances, with no root and no ranking of the gaps.
            std::size_t crowding = 0;
            cells_.for_each_near(xa, [&](std::uint32_t b) {
                const double reach = 2.0 * skin_ + ra + static_cast<double>(radii[b]);
                crowding += b != a && (xa - reference_[b]).squaredNorm() < reach * reach;
            });
            if (crowding > widened_neighbours) continue;
            nearest_.clear();
            const auto offer = [&](std::size_t b) {
                if (b == a) return;
                const double rb = radii[b];
                const double distance2 = (xa - reference_[b]).squaredNorm();
                if (nearest_.size() > widened_neighbours) {
                    const double reach = nearest_.front().first + ra + rb;
                    if (reach < 0.0 || !(distance2 < reach * reach)) return;
                }
                const double gap = std::sqrt(distance2) - ra - rb;
                if (nearest_.size() > widened_neighbours) {
                    if (!(gap < nearest_.front().first)) return;
                    std::pop_heap(nearest_.begin(), nearest_.end(), nearer);
                    nearest_.pop_back();
                }
                nearest_.emplace_back(gap, static_cast<std::uint32_t>(b));
                std::push_heap(nearest_.begin(), nearest_.end(), nearer);
            };
            // Shells of cells outwards, until no particle beyond them can be nearer than the farthest kept: the
            // nearest and their gaps are those of a pass over all particles. A particle so far out that its shells
            // would hold more cells than there are particles takes that pass.
            bool found = false;
            for (std::int64_t shell = 0; (2 * shell + 1) * (2 * shell + 1) * (2 * shell + 1) <= std::int64_t(n);
                 ++shell) {
                if (!cells_.for_each_in_shell(xa, shell, offer)) {
                    found = true;
                    break;
                }
                const double beyond = static_cast<double>(shell) * cells_.cell_size() - ra - largest_radius;
                if (nearest_.size() > widened_neighbours && nearest_.front().first <= beyond) {
                    found = true;
                    break;
                }
            }
            if (!found) {
                nearest_.clear();
                for (std::size_t b = 0; b < n; ++b) offer(b);
            }
            widening fresh;
            fresh.skin = nearest_.size() > widened_neighbours ? nearest_.front().first
                                                              : std::numeric_limits<double>::infinity();
            if (!(fresh.skin > skin_)) continue;
            fresh.searched_skin = fresh.skin;
            for (const auto& [gap, b] : nearest_) {
                if (!(gap < fresh.skin)) continue;
                fresh.nearer[fresh.nearer_count++] = b;
                if (!listed(b) && wanted(a, b)) candidates_.push_back(a < b ? index_pair{a, b} : index_pair{b, a});
            }
            widen(a, fresh);
        }
        keep_widenings();
    }

    // Counting sort by i, then insertion sort of each row by j: O(P) for the short rows of a contact network.
    void sort_candidates(std::size_t n) {
        row_start_.assign(n + 1, 0);
        for (const index_pair& p : candidates_) ++row_start_[p.i + 1];
        for (std::size_t i = 0; i < n; ++i) row_start_[i + 1] += row_start_[i];
        fresh_.resize(candidates_.size());
        row_fill_.assign(row_start_.begin(), row_start_.end() - 1);
        for (const index_pair& p : candidates_) fresh_[row_fill_[p.i]++] = p;
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t b = row_start_[i], e = row_start_[i + 1];
            for (std::size_t a = b + 1; a < e; ++a) {
                const index_pair x = fresh_[a];
                std::size_t c = a;
                while (c > b && fresh_[c - 1].j > x.j) {
                    fresh_[c] = fresh_[c - 1];
                    --c;
                }
                fresh_[c] = x;
            }
        }
        if (widened_.empty()) return;  // only widened particles add pairs that may come twice
        const auto last = std::unique(fresh_.begin(), fresh_.end(), [](const index_pair& p, const index_pair& q) {
            return p.i == q.i && p.j == q.j;
        });
        fresh_.erase(last, fresh_.end());
    }

    // Sorted merge of the previous list into the new one: history follows its pair.
    void carry_over_history() {
        if constexpr (stores_history) fresh_history_.assign(fresh_.size(), History{});
        fresh_flags_.assign(fresh_.size(), 0);
        std::size_t old = 0;
        for (std::size_t k = 0; k < fresh_.size() && old < pairs_.size(); ++k) {
            const std::uint64_t key = detail::pair_key(fresh_[k].i, fresh_[k].j);
            while (old < pairs_.size() && detail::pair_key(pairs_[old].i, pairs_[old].j) < key) ++old;
            if (old < pairs_.size() && detail::pair_key(pairs_[old].i, pairs_[old].j) == key) {
                if constexpr (stores_history) fresh_history_[k] = history_.values[old];
                fresh_flags_[k] = static_cast<std::uint8_t>(flags_[old] & contact_flag);
            }
        }
        if constexpr (stores_history) history_.values.swap(fresh_history_);
        flags_.swap(fresh_flags_);
        pairs_.swap(fresh_);
    }

    void apply_exclusions() {
        sort_exclusions();
        std::size_t e = 0;
        for (std::size_t k = 0; k < pairs_.size() && e < exclusions_.size(); ++k) {
            const std::uint64_t key = detail::pair_key(pairs_[k].i, pairs_[k].j);
            while (e < exclusions_.size() && exclusions_[e] < key) ++e;
            if (e < exclusions_.size() && exclusions_[e] == key) {
                flags_[k] = excluded_flag;
                if constexpr (stores_history) history_.values[k] = History{};
            }
        }
    }

    void sort_exclusions() {
        if (exclusions_sorted_) return;
        std::sort(exclusions_.begin(), exclusions_.end());
        exclusions_.erase(std::unique(exclusions_.begin(), exclusions_.end()), exclusions_.end());
        exclusions_sorted_ = true;
    }

    double skin_;
    std::vector<std::uint8_t> listed_flags_;  // list_only_pairs_of
    bool built_ = false;
    std::uint64_t rebuilds_ = 0;
    std::vector<vec3> reference_;
    std::vector<double> allowance2_;  // squared, m^2, per particle
    std::vector<std::uint32_t> widened_;
    std::vector<double> widened_moves_;  // m, since the last build, of each of widened_
    double furthest_move_ = 0.0;         // m, of any particle since the last build
    // A widened particle's own skin s_i (m), what its last search found (m), and the particles nearer than it,
    // which the list holds.
    struct widening {
        double skin = 0.0, searched_skin = 0.0;
        std::array<std::uint32_t, widened_neighbours> nearer{};
        std::uint32_t nearer_count = 0;
    };
    std::vector<std::pair<std::uint32_t, widening>> widenings_, fresh_widenings_;  // by particle, of the last build
    std::vector<std::pair<double, std::uint32_t>> fast_;  // choose_widened's scratch: (moved^2, particle)
    std::vector<std::pair<double, std::uint32_t>> nearest_;  // widen_allowances' heap: (gap, particle)
    cell_list cells_;
    std::vector<index_pair> candidates_, fresh_, pairs_;
    struct placed {
        vec3 centre;    // m
        double radius;  // m
    };
    std::vector<placed> in_cell_order_;  // collect_candidates' copy of the positions and radii
    std::vector<std::size_t> row_start_, row_fill_;
    static constexpr std::uint8_t excluded_flag = 1, contact_flag = 2;
    std::vector<std::uint8_t> flags_, fresh_flags_;
    [[no_unique_address]] detail::history_storage<History> history_;
    std::vector<History> fresh_history_;
    std::vector<std::uint64_t> exclusions_;
    bool exclusions_sorted_ = true;
    std::vector<index_pair> active_pairs_;
    std::vector<std::uint32_t> active_index_;
    std::vector<std::uint32_t> touching_;  // the driver's scratch: indices of the touching pairs of one call
    bool active_valid_ = false;
};

namespace detail {
// What the contact-force driver needs beyond the public interface (forces/contact_forces.hpp).
template <class History>
struct pair_list_access {
    static std::span<const index_pair> active_pairs(pair_list<History>& p) {
        p.refresh_active();
        return p.active_pairs_;
    }
    static std::span<const std::uint32_t> active_index(const pair_list<History>& p) noexcept {
        return p.active_index_;
    }
    static std::vector<std::uint32_t>& touching(pair_list<History>& p) noexcept { return p.touching_; }
    static std::uint8_t* flags(pair_list<History>& p) noexcept { return p.flags_.data(); }
    static constexpr std::uint8_t contact_flag = pair_list<History>::contact_flag;
};
}  // namespace detail

}  // namespace agglo

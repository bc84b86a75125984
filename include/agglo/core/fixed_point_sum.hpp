// A sum of doubles that does not depend on the order of its terms: each term is cut to a multiple of 2^-79 (of its
// unit: 1.7e-24 N for forces) and added as a 128-bit integer, so any order, and any split of the terms between
// threads whose sums are then added, gives the same bits (the way GPU molecular-dynamics codes such as AMBER's sum
// forces). Terms must be finite and below 2^46 (7.0e13) in magnitude; the sum is read back rounded to the nearest
// double. Why not a double: a thread's share of a sum depends on the thread count, and a double sum on the order.
// Cost: a floor, a subtraction, two conversions and a 128-bit addition per term.
#pragma once

#include <cmath>
#include <cstdint>

namespace agglo {

class fixed_point_sum {
public:
    // The largest magnitude a term may have.
    static constexpr double max_term = 0x1p46;

    // Adds x, |x| < max_term (not checked here: is_addable says so). The magnitude is cut, then the sign applied, so
    // a term's integer is a function of the term alone.
    void add(double x) noexcept {
        const double magnitude = std::abs(x) * 0x1p16;  // exact
        const double whole = std::floor(magnitude);
        // (magnitude - whole) is exact and below 1; times 2^63 it is cut to an integer below 2^63.
        const int128 term = (static_cast<int128>(static_cast<std::int64_t>(whole)) << 63) +
                            static_cast<std::int64_t>((magnitude - whole) * 0x1p63);
        total_ += x < 0.0 ? -term : term;
    }
    void add(const fixed_point_sum& other) noexcept { total_ += other.total_; }
    [[nodiscard]] static bool is_addable(double x) noexcept { return std::abs(x) < max_term; }

    [[nodiscard]] double value() const noexcept { return static_cast<double>(total_) * 0x1p-79; }
    void clear() noexcept { total_ = 0; }

private:
    __extension__ using int128 = __int128;  // GCC's and Clang's; __extension__ tells -Wpedantic it is meant
    int128 total_ = 0;                      // in units of 2^-79
};

}  // namespace agglo

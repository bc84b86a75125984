// Self-contained figures: a grid of plot panels rendered to an RGB image and written as PNG (agglo/io/png.hpp), with
// no plotting program or library at run time, so that studies on bare cluster nodes can draw the paper's figures
// (force-displacement curves as in Figure 7, scatter plots with a fitted quadratic as in Figures 9-11).
//
//   agglo::io::figure fig(2, 2);                       // rows, columns; 640 x 480 px per panel by default
//   auto& p = fig.at(0, 0);                            // row, column
//   p.title("Maximum force").x_label("mixing ratio a").y_label("F_max / N");
//   p.scatter(a, force, "agglomerates");               // std::span<const double> x, y; label; series_style
//   const agglo::io::quadratic_fit q = p.add_quadratic_fit(a, force);   // drawn in red, coefficients returned
//   fig.at(0, 1).line(u, f, "a = 0.02").annotate(u_break, f_break, "primary breakage");
//   fig.save("figure9.png");                           // atomic write; fig.png() gives the bytes, render() the image
//
// panel: title/x_label/y_label(text); x_range/y_range(lo, hi) fix an axis (otherwise automatic); legend(position);
//   line (polyline, broken at non-finite points), scatter (filled markers), error_bars(x, y, half_width),
//   band(x, lo, hi) (shaded at 25 % opacity), annotate(x, y, label) (a ring marker with a label), and
//   add_quadratic_fit(x, y) (least squares, drawn over the data's x extent). Every series takes an optional legend
//   label and a series_style (colour, default the panel's next default_palette entry; line width; marker radius and
//   shape; opacity). Points with a non-finite coordinate are skipped; empty series draw nothing.
// Axes: automatic ranges cover the data (points inside a fixed x range for an automatic y); panels of lines end
//   at the enclosing "nice" ticks (1, 2 or 5 times a power of ten), panels with markers add 5 % of the span on
//   each side so that no marker sits on the frame. Tick labels use fixed notation, or "2.5e-4" style when the
//   largest tick is >= 1e5 or < 1e-3. nice_ticks() and tick_labels() are public for programs that print axes.
// Text uses the 5x7 bitmap font of detail/font5x7.hpp at figure_options::text_scale (2: 10 x 14 px capitals).
// Lines and markers are anti-aliased (coverage from the exact distance to the segment or marker outline) and clipped
// to the plot area; figure::frame() tells where a panel's plot area is and maps data to pixels.
// Cost: O(pixels) per panel plus O(points * line width) for the series; a 2 x 2 figure with 40 000 line segments
// renders in about 60 ms and encodes in about 75 ms (1280 x 960 px to 145 KB).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "agglo/core/error.hpp"
#include "agglo/io/atomic_file.hpp"
#include "agglo/io/detail/font5x7.hpp"
#include "agglo/io/png.hpp"

namespace agglo::io {

// ---------------------------------------------------------------------------------------------------------------
// Axis ticks

struct axis_ticks {
    double lo = 0.0, hi = 1.0;   // the axis range
    double step = 0.2;           // distance between ticks: 1, 2 or 5 times a power of ten
    std::vector<double> values;  // ticks in [lo, hi], ascending, exact zero where a tick is zero
};

namespace detail {

// The 1-2-5 step nearest to raw on a logarithmic scale (thresholds at the geometric means of neighbours).
inline double nice_step(double raw) {
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double fraction = raw / magnitude;
    const double mantissa = fraction < 1.4142135623730951   ? 1.0
                            : fraction < 3.1622776601683795 ? 2.0
                            : fraction < 7.0710678118654755 ? 5.0
                                                            : 10.0;
    return mantissa * magnitude;
}

}  // namespace detail

// Ticks for data in [lo, hi] (either order) with about target_intervals intervals. expand = true widens the range
// to the enclosing ticks; expand = false keeps [lo, hi] and puts the ticks inside. A zero-width range (or one below
// 1e-12 of its magnitude) is widened by 10 % of its value on each side, or to [-1, 1] around zero.
[[nodiscard]] inline axis_ticks nice_ticks(double lo, double hi, int target_intervals = 5, bool expand = true) {
    constexpr double largest = 1e300;  // keeps hi - lo and the tick arithmetic finite
    if (!(std::abs(lo) <= largest)) throw invalid_parameter("lo", lo, "[-1e300, 1e300]");
    if (!(std::abs(hi) <= largest)) throw invalid_parameter("hi", hi, "[-1e300, 1e300]");
    if (target_intervals < 1 || target_intervals > 100)
        throw invalid_parameter("target_intervals", target_intervals, "[1, 100]");
    if (hi < lo) std::swap(lo, hi);
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    if (!(hi - lo > 1e-12 * magnitude) || hi - lo < 1e-280) {
        const double mid = 0.5 * lo + 0.5 * hi;
        const double pad = std::abs(mid) > 1e-270 ? 0.1 * std::abs(mid) : 1.0;
        lo = mid - pad;
        hi = mid + pad;
    }
    axis_ticks t;
    t.step = detail::nice_step((hi - lo) / target_intervals);
    // The 1e-9 slack absorbs rounding in lo / step, so that a bound on a tick is not pushed one step out.
    double first, last;
    if (expand) {
        first = std::floor(lo / t.step + 1e-9);
        last = std::ceil(hi / t.step - 1e-9);
        t.lo = first * t.step;
        t.hi = last * t.step;
    } else {
        // A kept range may hold a single tick at the nearest step; the next smaller 1-2-5 steps (5 -> 2 -> 1) give
        // at least two, since a step of at most 1.42 times the span shrinks below half of it in two refinements.
        t.lo = lo;
        t.hi = hi;
        for (int refinement = 0;; ++refinement) {
            first = std::ceil(lo / t.step - 1e-9);
            last = std::floor(hi / t.step + 1e-9);
            if (last > first || refinement == 2) break;
            const double mantissa = t.step / std::pow(10.0, std::floor(std::log10(t.step) + 1e-9));
            t.step *= mantissa > 3.0 ? 0.4 : 0.5;
        }
    }
    const double count = last - first + 1.0;
    if (!(count >= 0.0 && count <= 1000.0)) throw error("nice_ticks: tick count out of bounds");
    for (double k = first; k <= last; k += 1.0) {
        const double v = k == 0.0 ? 0.0 : std::clamp(k * t.step, t.lo, t.hi);
        t.values.push_back(v);
    }
    return t;
}

// One label per tick, with just enough decimals to tell neighbouring ticks apart ("0.25", "1.5e-4", "3e6").
[[nodiscard]] inline std::vector<std::string> tick_labels(const axis_ticks& t) {
    if (!(t.step > 0.0) || !std::isfinite(t.step)) throw invalid_parameter("step", t.step, "(0, inf)");
    double largest = 0.0;
    for (const double v : t.values) {
        if (!std::isfinite(v)) throw invalid_parameter("values", v, "finite");
        largest = std::max(largest, std::abs(v));
    }
    const int step_exponent = static_cast<int>(std::floor(std::log10(t.step) + 1e-9));
    const bool scientific = largest >= 1e5 || (largest > 0.0 && largest < 1e-3);
    std::vector<std::string> labels;
    labels.reserve(t.values.size());
    for (double v : t.values) {
        if (std::abs(v) < 1e-6 * t.step) v = 0.0;  // no "-0.0" from rounding
        if (!scientific) {
            labels.push_back(fmt::format("{:.{}f}", v, std::max(0, -step_exponent)));
            continue;
        }
        if (v == 0.0) {
            labels.emplace_back("0");
            continue;
        }
        const int exponent = static_cast<int>(std::floor(std::log10(std::abs(v))));
        const std::string raw = fmt::format("{:.{}e}", v, std::max(0, exponent - step_exponent));
        const std::size_t e = raw.find('e');
        std::string mantissa = raw.substr(0, e);
        if (mantissa.find('.') != std::string::npos) {
            while (mantissa.back() == '0') mantissa.pop_back();
            if (mantissa.back() == '.') mantissa.pop_back();
        }
        labels.push_back(mantissa + "e" + std::to_string(std::stoi(raw.substr(e + 1))));
    }
    return labels;
}

// ---------------------------------------------------------------------------------------------------------------
// Least-squares quadratic

struct quadratic_fit {
    double c0 = 0.0, c1 = 0.0, c2 = 0.0;  // y = c0 + c1 x + c2 x^2
    [[nodiscard]] double operator()(double x) const noexcept { return c0 + x * (c1 + x * c2); }
};

// Least squares over the points whose x and y are both finite; needs three distinct x. The normal equations are
// solved in the centred, scaled variable t = (x - mean) / max|x - mean| in [-1, 1], where they are well conditioned,
// and the coefficients transformed back. Cost: O(n log n) (the distinct-x check sorts).
[[nodiscard]] inline quadratic_fit fit_quadratic(std::span<const double> x, std::span<const double> y) {
    if (x.size() != y.size())
        throw invalid_parameter("y", fmt::format("has {} values for {} x values", y.size(), x.size()));
    std::vector<double> xs, ys;
    for (std::size_t k = 0; k < x.size(); ++k) {
        if (std::isfinite(x[k]) && std::isfinite(y[k])) {
            xs.push_back(x[k]);
            ys.push_back(y[k]);
        }
    }
    std::vector<double> distinct = xs;
    std::sort(distinct.begin(), distinct.end());
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    if (distinct.size() < 3)
        throw invalid_parameter("x",
                                fmt::format("has {} distinct finite points; a quadratic fit needs 3", distinct.size()));

    double mean = 0.0;
    for (const double v : xs) mean += v / static_cast<double>(xs.size());
    double scale = 0.0;
    for (const double v : xs) scale = std::max(scale, std::abs(v - mean));

    std::array<std::array<double, 4>, 3> a{};  // augmented normal equations
    for (std::size_t k = 0; k < xs.size(); ++k) {
        const double t = (xs[k] - mean) / scale;
        const std::array<double, 3> p{1.0, t, t * t};
        for (std::size_t r = 0; r < 3; ++r) {
            for (std::size_t c = 0; c < 3; ++c) a[r][c] += p[r] * p[c];
            a[r][3] += p[r] * ys[k];
        }
    }
    for (std::size_t col = 0; col < 3; ++col) {
        std::size_t pivot = col;
        for (std::size_t r = col + 1; r < 3; ++r)
            if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
        std::swap(a[col], a[pivot]);
        for (std::size_t r = col + 1; r < 3; ++r) {
            const double f = a[r][col] / a[col][col];
            for (std::size_t c = col; c < 4; ++c) a[r][c] -= f * a[col][c];
        }
    }
    std::array<double, 3> b{};
    for (std::size_t r = 3; r-- > 0;) {
        double s = a[r][3];
        for (std::size_t c = r + 1; c < 3; ++c) s -= a[r][c] * b[c];
        b[r] = s / a[r][r];
    }
    const double m = mean / scale;
    quadratic_fit fit{b[0] - b[1] * m + b[2] * m * m, (b[1] - 2.0 * b[2] * m) / scale, b[2] / (scale * scale)};
    if (!std::isfinite(fit.c0) || !std::isfinite(fit.c1) || !std::isfinite(fit.c2))
        throw numerical_instability("fit_quadratic: non-finite coefficients (data beyond the double range?)");
    return fit;
}

// ---------------------------------------------------------------------------------------------------------------
// Styles

enum class marker_shape { circle, square, diamond };
enum class legend_position { best, top_right, top_left, bottom_right, bottom_left, hidden };

// Colour-blind-safe categorical colours (after Okabe and Ito), in the order series take them.
inline constexpr std::array<rgb8, 7> default_palette = {
    rgb8{0, 114, 178}, rgb8{213, 94, 0},   rgb8{0, 158, 115}, rgb8{204, 121, 167},
    rgb8{230, 159, 0}, rgb8{86, 180, 233}, rgb8{90, 90, 90},
};
inline constexpr rgb8 fit_red{214, 30, 30};

struct series_style {
    std::optional<rgb8> colour = std::nullopt;  // default: the panel's next default_palette colour
    double line_width = 2.0;                    // px, (0, 20]; error bars use 3/4 of it
    double marker_radius = 3.5;                 // px, (0, 50]; squares and diamonds have the same area
    marker_shape marker = marker_shape::circle;
    double opacity = 1.0;  // (0, 1]; bands multiply it by 0.25
};

struct figure_options {
    int panel_width = 640;   // px, [200, 4096]
    int panel_height = 480;  // px, [150, 4096]
    int text_scale = 2;      // font magnification, [1, 6]: capitals are 5s x 7s px
};

// ---------------------------------------------------------------------------------------------------------------
// Panels

class panel {
public:
    panel& title(std::string text) { return set(title_, std::move(text)); }
    panel& x_label(std::string text) { return set(x_label_, std::move(text)); }
    panel& y_label(std::string text) { return set(y_label_, std::move(text)); }
    panel& x_range(double lo, double hi) { return fix(x_range_, lo, hi, "x_range"); }
    panel& y_range(double lo, double hi) { return fix(y_range_, lo, hi, "y_range"); }
    panel& legend(legend_position where) {
        legend_ = where;
        return *this;
    }

    panel& line(std::span<const double> x, std::span<const double> y, std::string label = {}, series_style style = {}) {
        return add(kind::line, x, y, {}, {}, std::move(label), style);
    }
    panel& scatter(std::span<const double> x, std::span<const double> y, std::string label = {},
                   series_style style = {}) {
        return add(kind::scatter, x, y, {}, {}, std::move(label), style);
    }
    // Markers at (x, y) with vertical bars from y - |half_width| to y + |half_width|.
    panel& error_bars(std::span<const double> x, std::span<const double> y, std::span<const double> half_width,
                      std::string label = {}, series_style style = {}) {
        require_same_size(x, half_width, "half_width");
        std::vector<double> lo(y.size()), hi(y.size());
        for (std::size_t k = 0; k < y.size() && k < half_width.size(); ++k) {
            lo[k] = y[k] - std::abs(half_width[k]);
            hi[k] = y[k] + std::abs(half_width[k]);
        }
        return add(kind::error_bars, x, y, lo, hi, std::move(label), style);
    }
    // The region between lo(x) and hi(x), points taken in the given order of x.
    panel& band(std::span<const double> x, std::span<const double> lo, std::span<const double> hi,
                std::string label = {}, series_style style = {}) {
        return add(kind::band, x, {}, lo, hi, std::move(label), style);
    }
    // A ring marker around (x, y) with a label beside it, e.g. "primary breakage" on a force-displacement curve.
    panel& annotate(double x, double y, std::string label, rgb8 colour = black) {
        notes_.push_back({x, y, std::move(label), colour});
        return *this;
    }
    // fit_quadratic(x, y), drawn as a line over the fitted points' x extent (red unless style says otherwise).
    quadratic_fit add_quadratic_fit(std::span<const double> x, std::span<const double> y,
                                    std::string label = "quadratic fit", series_style style = {}) {
        const quadratic_fit fit = fit_quadratic(x, y);
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (std::size_t k = 0; k < x.size(); ++k) {
            if (std::isfinite(x[k]) && std::isfinite(y[k])) {
                lo = std::min(lo, x[k]);
                hi = std::max(hi, x[k]);
            }
        }
        constexpr int samples = 256;
        std::vector<double> fx(samples), fy(samples);
        for (int k = 0; k < samples; ++k) {
            fx[static_cast<std::size_t>(k)] = lo + (hi - lo) * k / (samples - 1);
            fy[static_cast<std::size_t>(k)] = fit(fx[static_cast<std::size_t>(k)]);
        }
        if (!style.colour) style.colour = fit_red;
        add(kind::line, fx, fy, {}, {}, std::move(label), style);
        return fit;
    }

    [[nodiscard]] bool empty() const noexcept {
        return series_.empty() && notes_.empty() && title_.empty() && x_label_.empty() && y_label_.empty();
    }

private:
    friend class figure;
    enum class kind { line, scatter, error_bars, band };
    struct series {
        kind type;
        std::vector<double> x, y, lo, hi;
        std::string label;
        rgb8 colour;
        series_style style;
    };
    struct note {
        double x, y;
        std::string label;
        rgb8 colour;
    };

    panel& set(std::string& field, std::string text) {
        field = std::move(text);
        return *this;
    }
    panel& fix(std::optional<std::pair<double, double>>& range, double lo, double hi, std::string_view name) {
        if (!(std::abs(lo) <= 1e300) || !(std::abs(hi) <= 1e300) ||
            !(hi - lo > 1e-12 * std::max(std::abs(lo), std::abs(hi))))
            throw invalid_parameter(
                name, fmt::format("[{}, {}] is invalid; need finite lo < hi (|lo|, |hi| <= 1e300)", lo, hi));
        range.emplace(lo, hi);
        return *this;
    }
    static void require_same_size(std::span<const double> x, std::span<const double> other, std::string_view name) {
        if (other.size() != x.size())
            throw invalid_parameter(name, fmt::format("has {} values for {} x values", other.size(), x.size()));
    }
    panel& add(kind type, std::span<const double> x, std::span<const double> y, std::span<const double> lo,
               std::span<const double> hi, std::string label, series_style style) {
        if (type != kind::band) require_same_size(x, y, "y");
        if (type == kind::band) {
            require_same_size(x, lo, "lo");
            require_same_size(x, hi, "hi");
        }
        if (!(style.line_width > 0.0 && style.line_width <= 20.0))
            throw invalid_parameter("line_width", style.line_width, "(0, 20]");
        if (!(style.marker_radius > 0.0 && style.marker_radius <= 50.0))
            throw invalid_parameter("marker_radius", style.marker_radius, "(0, 50]");
        if (!(style.opacity > 0.0 && style.opacity <= 1.0)) throw invalid_parameter("opacity", style.opacity, "(0, 1]");
        const rgb8 colour = style.colour ? *style.colour : default_palette[next_colour_++ % default_palette.size()];
        series_.push_back({type,
                           {x.begin(), x.end()},
                           {y.begin(), y.end()},
                           {lo.begin(), lo.end()},
                           {hi.begin(), hi.end()},
                           std::move(label),
                           colour,
                           style});
        return *this;
    }

    std::string title_, x_label_, y_label_;
    std::optional<std::pair<double, double>> x_range_, y_range_;
    legend_position legend_ = legend_position::best;
    std::vector<series> series_;
    std::vector<note> notes_;
    std::size_t next_colour_ = 0;
};

// Where a panel's plot area lies in the figure's image. Data is drawn in the columns [left, left + width) and rows
// [top, top + height); the frame lines around them (columns left - 1 and left + width, rows top - 1 and
// top + height) are the ends of the axes, x.lo/x.hi and y.hi/y.lo, at their pixel centres.
struct plot_frame {
    int left = 0, top = 0, width = 0, height = 0;
    axis_ticks x, y;
    // Continuous image coordinates: pixel (i, j) covers [i, i + 1) x [j, j + 1).
    [[nodiscard]] double pixel_x(double v) const noexcept {
        return (left - 0.5) + (v - x.lo) / (x.hi - x.lo) * (width + 1);
    }
    [[nodiscard]] double pixel_y(double v) const noexcept {
        return (top + height + 0.5) - (v - y.lo) / (y.hi - y.lo) * (height + 1);
    }
};

// ---------------------------------------------------------------------------------------------------------------
// Rasterising

namespace detail {

struct pixel_rect {
    int x = 0, y = 0, w = 0, h = 0;
    [[nodiscard]] bool contains(int px, int py) const noexcept {
        return px >= x && py >= y && px < x + w && py < y + h;
    }
};

inline constexpr rgb8 text_colour{25, 25, 25};
inline constexpr rgb8 frame_colour{40, 40, 40};
inline constexpr rgb8 grid_colour{226, 226, 226};
inline constexpr rgb8 legend_border{170, 170, 170};

inline void fill(rgb_image& img, pixel_rect r, rgb8 c) {
    for (int j = std::max(r.y, 0); j < std::min(r.y + r.h, img.height()); ++j)
        for (int i = std::max(r.x, 0); i < std::min(r.x + r.w, img.width()); ++i) img.set(i, j, c);
}

// Integer pixel index of a continuous coordinate, saturated to [lo, hi] before the conversion (which would be
// undefined for values beyond int).
inline int pixel_index(double v, int lo, int hi) noexcept {
    if (!(v >= lo)) return lo;
    if (v >= hi) return hi;
    return static_cast<int>(std::floor(v));
}

inline int text_width(std::string_view s, int scale) noexcept {
    return s.empty() ? 0 : (static_cast<int>(s.size()) * glyph_advance - 1) * scale;
}

// The text cut to at most max_width px, ending in "..." where it was cut.
inline std::string fit_text(std::string_view s, int max_width, int scale) {
    if (text_width(s, scale) <= max_width) return std::string(s);
    std::string cut(s);
    while (!cut.empty() && text_width(cut + "...", scale) > max_width) cut.pop_back();
    return cut + "...";
}

// Text with its box's top-left corner at (x, y); the box is text_width wide and glyph_height * scale tall, capitals
// filling its top glyph_cap_height rows. upward = true turns it 90 degrees counter-clockwise (reading bottom to top,
// box glyph_height * scale wide and text_width tall).
inline void draw_text(rgb_image& img, pixel_rect clip, int x, int y, std::string_view s, int scale, rgb8 colour,
                      bool upward = false) {
    const int units = static_cast<int>(s.size()) * glyph_advance - 1;
    for (std::size_t k = 0; k < s.size(); ++k) {
        const glyph_rows& g = glyph(s[k]);
        for (int row = 0; row < glyph_height; ++row) {
            for (int col = 0; col < glyph_width; ++col) {
                if (!((g[static_cast<std::size_t>(row)] >> (glyph_width - 1 - col)) & 1u)) continue;
                const int u = static_cast<int>(k) * glyph_advance + col;
                const int px = upward ? x + row * scale : x + u * scale;
                const int py = upward ? y + (units - 1 - u) * scale : y + row * scale;
                for (int a = 0; a < scale; ++a)
                    for (int b = 0; b < scale; ++b)
                        if (clip.contains(px + a, py + b)) img.set(px + a, py + b, colour);
            }
        }
    }
}

// Text over data: a one-pixel white outline keeps it legible where it crosses a curve.
inline void draw_text_with_halo(rgb_image& img, pixel_rect clip, int x, int y, std::string_view s, int scale,
                                rgb8 colour) {
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
            if (dx || dy) draw_text(img, clip, x + dx, y + dy, s, scale, white);
    draw_text(img, clip, x, y, s, scale, colour);
}

// Per-pixel coverage of one series, accumulated as a maximum and composited once, so that overlapping segments and
// markers of a series do not darken where they meet.
class coverage_mask {
public:
    explicit coverage_mask(pixel_rect area)
        : area_(area),
          cover_(static_cast<std::size_t>(std::max(area.w, 0)) * static_cast<std::size_t>(std::max(area.h, 0)), 0.0f) {}

    [[nodiscard]] const pixel_rect& area() const noexcept { return area_; }

    void add(int x, int y, double c) {
        if (!area_.contains(x, y) || !(c > 0.0)) return;
        float& cell = cover_[static_cast<std::size_t>(y - area_.y) * static_cast<std::size_t>(area_.w) +
                             static_cast<std::size_t>(x - area_.x)];
        cell = std::max(cell, static_cast<float>(std::min(c, 1.0)));
        x0_ = std::min(x0_, x);
        x1_ = std::max(x1_, x);
        y0_ = std::min(y0_, y);
        y1_ = std::max(y1_, y);
    }

    void composite(rgb_image& img, rgb8 colour, double opacity) const {
        for (int y = y0_; y <= y1_; ++y) {
            for (int x = x0_; x <= x1_; ++x) {
                const float c = cover_[static_cast<std::size_t>(y - area_.y) * static_cast<std::size_t>(area_.w) +
                                       static_cast<std::size_t>(x - area_.x)];
                if (c > 0.0f) img.blend(x, y, colour, c * opacity);
            }
        }
    }

private:
    pixel_rect area_;
    std::vector<float> cover_;
    int x0_ = std::numeric_limits<int>::max(), y0_ = std::numeric_limits<int>::max();
    int x1_ = std::numeric_limits<int>::min(), y1_ = std::numeric_limits<int>::min();
};

// A segment of the given width with round ends. It is first clipped (Liang-Barsky) to the mask's area widened by the
// pen, so that far-away endpoints cost nothing; pixels then get coverage from the distance of their centre to the
// segment, walking along the major axis and scanning a short run across it.
inline void stroke(coverage_mask& m, double x0, double y0, double x1, double y1, double width) {
    const double dx = x1 - x0, dy = y1 - y0;
    if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(dx) || !std::isfinite(dy)) return;
    const double hw = 0.5 * width, margin = hw + 2.0;
    const pixel_rect& a = m.area();
    double t0 = 0.0, t1 = 1.0;
    const auto clip = [&](double p, double q) {
        if (p == 0.0) return q >= 0.0;
        const double r = q / p;
        if (p < 0.0) {
            if (r > t1) return false;
            t0 = std::max(t0, r);
        } else {
            if (r < t0) return false;
            t1 = std::min(t1, r);
        }
        return true;
    };
    if (!clip(-dx, x0 - (a.x - margin)) || !clip(dx, (a.x + a.w + margin) - x0) || !clip(-dy, y0 - (a.y - margin)) ||
        !clip(dy, (a.y + a.h + margin) - y0))
        return;
    const double ax = x0 + t0 * dx, ay = y0 + t0 * dy, ux = (t1 - t0) * dx, uy = (t1 - t0) * dy;
    const double length2 = ux * ux + uy * uy;
    const auto cover = [&](int i, int j) {
        const double px = i + 0.5 - ax, py = j + 0.5 - ay;
        const double t = length2 > 0.0 ? std::clamp((px * ux + py * uy) / length2, 0.0, 1.0) : 0.0;
        const double ex = px - t * ux, ey = py - t * uy;
        return std::clamp(hw + 0.5 - std::sqrt(ex * ex + ey * ey), 0.0, 1.0);
    };
    // Across a line of slope at most 1, the pen reaches sqrt(2) (hw + 0.5) pixels from its centre line.
    const int reach = static_cast<int>(std::ceil(1.5 * (hw + 0.5))) + 1;
    const bool along_x = std::abs(ux) >= std::abs(uy);
    const double major0 = along_x ? ax : ay, major_d = along_x ? ux : uy;
    const double minor0 = along_x ? ay : ax, minor_d = along_x ? uy : ux;
    const int major_lo = along_x ? a.x : a.y, major_hi = along_x ? a.x + a.w - 1 : a.y + a.h - 1;
    const int minor_lo = along_x ? a.y : a.x, minor_hi = along_x ? a.y + a.h - 1 : a.x + a.w - 1;
    const int i0 =
        std::max(major_lo, pixel_index(std::min(major0, major0 + major_d), major_lo - reach, major_hi) - reach);
    const int i1 =
        std::min(major_hi, pixel_index(std::max(major0, major0 + major_d), major_lo, major_hi + reach) + reach);
    for (int i = i0; i <= i1; ++i) {
        const double t = major_d != 0.0 ? std::clamp((i + 0.5 - major0) / major_d, 0.0, 1.0) : 0.0;
        const int centre = pixel_index(minor0 + t * minor_d, minor_lo - reach, minor_hi + reach);
        for (int j = std::max(minor_lo, centre - reach); j <= std::min(minor_hi, centre + reach); ++j)
            along_x ? m.add(i, j, cover(i, j)) : m.add(j, i, cover(j, i));
    }
}

inline void stamp_marker(coverage_mask& m, double cx, double cy, double r, marker_shape shape) {
    if (!std::isfinite(cx) || !std::isfinite(cy)) return;
    const pixel_rect& a = m.area();
    const double reach = 1.5 * r + 2.0;
    if (cx < a.x - reach || cx > a.x + a.w + reach || cy < a.y - reach || cy > a.y + a.h + reach) return;
    const double half_side = 0.886226925452758 * r;  // sqrt(pi) / 2: the square of the circle's area
    for (int j = static_cast<int>(std::floor(cy - reach)); j <= static_cast<int>(std::ceil(cy + reach)); ++j) {
        for (int i = static_cast<int>(std::floor(cx - reach)); i <= static_cast<int>(std::ceil(cx + reach)); ++i) {
            const double dx = i + 0.5 - cx, dy = j + 0.5 - cy;
            double outside = 0.0;  // signed distance to the outline, negative inside
            switch (shape) {
                case marker_shape::circle: outside = std::sqrt(dx * dx + dy * dy) - r; break;
                case marker_shape::square: outside = std::max(std::abs(dx), std::abs(dy)) - half_side; break;
                case marker_shape::diamond: outside = (std::abs(dx) + std::abs(dy)) / std::sqrt(2.0) - half_side; break;
            }
            m.add(i, j, std::clamp(0.5 - outside, 0.0, 1.0));
        }
    }
}

inline void stamp_ring(coverage_mask& m, double cx, double cy, double r, double width) {
    if (!std::isfinite(cx) || !std::isfinite(cy)) return;
    const pixel_rect& a = m.area();
    const double reach = r + width + 1.0;
    if (cx < a.x - reach || cx > a.x + a.w + reach || cy < a.y - reach || cy > a.y + a.h + reach) return;
    for (int j = static_cast<int>(std::floor(cy - reach)); j <= static_cast<int>(std::ceil(cy + reach)); ++j) {
        for (int i = static_cast<int>(std::floor(cx - reach)); i <= static_cast<int>(std::ceil(cx + reach)); ++i) {
            const double dx = i + 0.5 - cx, dy = j + 0.5 - cy;
            m.add(i, j, std::clamp(0.5 * width + 0.5 - std::abs(std::sqrt(dx * dx + dy * dy) - r), 0.0, 1.0));
        }
    }
}

// The pixels whose centres lie between the lines (xa, la)-(xb, lb) and (xa, ha)-(xb, hb), columns [xa, xb).
inline void fill_between(coverage_mask& m, double xa, double la, double ha, double xb, double lb, double hb) {
    if (xb < xa) {
        std::swap(xa, xb);
        std::swap(la, lb);
        std::swap(ha, hb);
    }
    if (!(xb > xa) || !std::isfinite(xb - xa) || !std::isfinite(la) || !std::isfinite(ha) || !std::isfinite(lb) ||
        !std::isfinite(hb))
        return;
    const pixel_rect& a = m.area();
    const int i0 = pixel_index(std::ceil(xa - 0.5), a.x, a.x + a.w);
    const int i1 = pixel_index(std::ceil(xb - 0.5), a.x, a.x + a.w);
    for (int i = i0; i < i1; ++i) {
        const double t = (i + 0.5 - xa) / (xb - xa);
        const double y1 = la + t * (lb - la), y2 = ha + t * (hb - ha);
        const int j0 = pixel_index(std::ceil(std::min(y1, y2) - 0.5), a.y, a.y + a.h);
        const int j1 = pixel_index(std::floor(std::max(y1, y2) - 0.5), a.y - 1, a.y + a.h - 1);
        for (int j = j0; j <= j1; ++j) m.add(i, j, 1.0);
    }
}

struct panel_layout {
    plot_frame frame;
    std::vector<std::string> x_labels, y_labels;
};

}  // namespace detail

// ---------------------------------------------------------------------------------------------------------------
// Figures

class figure {
public:
    explicit figure(int rows = 1, int columns = 1, figure_options options = {})
        : rows_(rows), columns_(columns), options_(options) {
        if (rows < 1 || rows > 8) throw invalid_parameter("rows", rows, "[1, 8]");
        if (columns < 1 || columns > 8) throw invalid_parameter("columns", columns, "[1, 8]");
        if (options.panel_width < 200 || options.panel_width > 4096)
            throw invalid_parameter("panel_width", options.panel_width, "[200, 4096]");
        if (options.panel_height < 150 || options.panel_height > 4096)
            throw invalid_parameter("panel_height", options.panel_height, "[150, 4096]");
        if (options.text_scale < 1 || options.text_scale > 6)
            throw invalid_parameter("text_scale", options.text_scale, "[1, 6]");
        panels_.resize(static_cast<std::size_t>(rows * columns));
    }

    // Panels left blank (nothing added, no title or labels) are not drawn, e.g. the fourth cell of Figure 9's grid.
    panel& at(int row, int column) { return panels_[slot(row, column)]; }
    [[nodiscard]] const panel& at(int row, int column) const { return panels_[slot(row, column)]; }

    [[nodiscard]] plot_frame frame(int row, int column) const {
        return layout(at(row, column), column * options_.panel_width, row * options_.panel_height).frame;
    }

    [[nodiscard]] rgb_image render() const {
        rgb_image img(columns_ * options_.panel_width, rows_ * options_.panel_height);
        for (int r = 0; r < rows_; ++r) {
            for (int c = 0; c < columns_; ++c) {
                const panel& p = at(r, c);
                if (p.empty()) continue;
                const int cx = c * options_.panel_width, cy = r * options_.panel_height;
                draw(img, p, layout(p, cx, cy), {cx, cy, options_.panel_width, options_.panel_height});
            }
        }
        return img;
    }

    [[nodiscard]] std::string png(png_compression mode = png_compression::fixed_huffman) const {
        return encode_png(render(), mode);
    }
    void save(const std::filesystem::path& path) const { write_file_atomically(path, png()); }

private:
    using series = panel::series;
    using kind = panel::kind;

    // Spacing in units of the text scale s: at s = 2, capitals are 14 px tall.
    struct metrics {
        int s, cap, full, pad, tick, tick_gap, label_gap;
        explicit metrics(int scale)
            : s(scale), cap(detail::glyph_cap_height * scale), full(detail::glyph_height * scale), pad(4 * scale),
              tick(3 * scale), tick_gap(2 * scale), label_gap(3 * scale) {}
    };

    std::size_t slot(int row, int column) const {
        if (row < 0 || row >= rows_) throw invalid_parameter("row", row, fmt::format("[0, {}]", rows_ - 1));
        if (column < 0 || column >= columns_)
            throw invalid_parameter("column", column, fmt::format("[0, {}]", columns_ - 1));
        return static_cast<std::size_t>(row * columns_ + column);
    }

    struct extent {
        double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
        void add(double v) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        [[nodiscard]] bool valid() const { return lo <= hi; }
    };

    // Calls visit(x, y) for every finite point a series draws (and for band and error-bar ends).
    template <class Visit>
    static void for_each_point(const series& s, Visit&& visit) {
        const auto emit = [&](double x, double y) {
            if (std::isfinite(x) && std::isfinite(y)) visit(x, y);
        };
        for (std::size_t k = 0; k < s.x.size(); ++k) {
            if (!s.y.empty()) emit(s.x[k], s.y[k]);
            if (!s.lo.empty() && (s.y.empty() || std::isfinite(s.y[k]))) {
                emit(s.x[k], s.lo[k]);
                emit(s.x[k], s.hi[k]);
            }
        }
    }

    static bool has_markers(const panel& p) {
        return std::any_of(p.series_.begin(), p.series_.end(),
                           [](const series& s) { return s.type == kind::scatter || s.type == kind::error_bars; });
    }

    static axis_ticks axis(const std::optional<std::pair<double, double>>& fixed, extent data, bool padded,
                           int target) {
        if (fixed) return nice_ticks(fixed->first, fixed->second, target, false);
        if (!data.valid()) return nice_ticks(0.0, 1.0, target, true);
        data.lo = std::max(data.lo, -1e300);
        data.hi = std::min(data.hi, 1e300);
        if (!padded || data.hi == data.lo) return nice_ticks(data.lo, data.hi, target, true);
        const double pad = 0.05 * (data.hi - data.lo);
        return nice_ticks(std::max(data.lo - pad, -1e300), std::min(data.hi + pad, 1e300), target, false);
    }

    detail::panel_layout layout(const panel& p, int cell_x, int cell_y) const {
        const metrics m(options_.text_scale);
        extent xs, ys;
        for (const series& s : p.series_) for_each_point(s, [&](double x, double) { xs.add(x); });
        for (const auto& n : p.notes_)
            if (std::isfinite(n.x) && std::isfinite(n.y)) xs.add(n.x);
        const auto in_x = [&](double x) { return !p.x_range_ || (x >= p.x_range_->first && x <= p.x_range_->second); };
        for (const series& s : p.series_)
            for_each_point(s, [&](double x, double y) {
                if (in_x(x)) ys.add(y);
            });
        for (const auto& n : p.notes_)
            if (std::isfinite(n.x) && std::isfinite(n.y) && in_x(n.x)) ys.add(n.y);
        const bool padded = has_markers(p);

        const int top = m.pad + (p.title_.empty() ? 2 * m.s : m.cap + 6 * m.s) + 1;
        const int bottom = 1 + m.tick + m.tick_gap + m.cap + (p.x_label_.empty() ? 0 : m.label_gap + m.full) + m.pad;
        const int plot_h = options_.panel_height - top - bottom;

        detail::panel_layout out;
        // Ticks at least 5 capitals apart vertically, and x labels two characters apart.
        int target = std::max(1, plot_h / (5 * m.cap));
        for (;; --target) {
            out.frame.y = axis(p.y_range_, ys, padded, target);
            const double spacing = out.frame.y.step / (out.frame.y.hi - out.frame.y.lo) * plot_h;
            if (target == 1 || spacing >= 2.5 * m.cap) break;
        }
        out.y_labels = tick_labels(out.frame.y);
        int y_label_w = 0;
        for (const auto& l : out.y_labels) y_label_w = std::max(y_label_w, detail::text_width(l, m.s));
        const int left = m.pad + (p.y_label_.empty() ? 0 : m.full + m.label_gap) + y_label_w + m.tick_gap + m.tick + 1;

        int right = 0, plot_w = 0;
        target = std::max(1, (options_.panel_width - left) / (7 * m.cap));
        for (;; --target) {
            out.frame.x = axis(p.x_range_, xs, padded, target);
            out.x_labels = tick_labels(out.frame.x);
            int widest = 0;
            for (const auto& l : out.x_labels) widest = std::max(widest, detail::text_width(l, m.s));
            const int last_w = out.x_labels.empty() ? 0 : detail::text_width(out.x_labels.back(), m.s);
            right = 1 + std::max(2 * m.pad, last_w / 2 + m.s);
            plot_w = options_.panel_width - left - right;
            const double spacing = out.frame.x.step / (out.frame.x.hi - out.frame.x.lo) * plot_w;
            if (target == 1 || spacing >= widest + 2 * detail::glyph_advance * m.s) break;
        }
        out.frame.left = cell_x + left;
        out.frame.top = cell_y + top;
        out.frame.width = std::max(1, plot_w);
        out.frame.height = std::max(1, plot_h);
        return out;
    }

    void draw(rgb_image& img, const panel& p, const detail::panel_layout& lay, detail::pixel_rect cell) const {
        using namespace detail;
        const metrics m(options_.text_scale);
        const plot_frame& f = lay.frame;
        const pixel_rect area{f.left, f.top, f.width, f.height};

        for (const double v : f.x.values) {
            const int col = pixel_index(f.pixel_x(v), f.left - 1, f.left + f.width);
            if (col > f.left && col < f.left + f.width - 1) fill(img, {col, f.top, 1, f.height}, grid_colour);
        }
        for (const double v : f.y.values) {
            const int row = pixel_index(f.pixel_y(v), f.top - 1, f.top + f.height);
            if (row > f.top && row < f.top + f.height - 1) fill(img, {f.left, row, f.width, 1}, grid_colour);
        }

        for (const series& s : p.series_)
            if (s.type == kind::band) draw_series(img, f, area, s);
        for (const series& s : p.series_)
            if (s.type != kind::band) draw_series(img, f, area, s);

        const std::vector<placed_note> notes = place_notes(p, f, m);
        for (const placed_note& n : notes) {
            coverage_mask mask(area);
            stamp_ring(mask, n.x, n.y, n.ring, m.s);
            stamp_marker(mask, n.x, n.y, 0.75 * m.s, marker_shape::circle);
            mask.composite(img, n.source->colour, 1.0);
            draw_text_with_halo(img, area, n.text.x, n.text.y, n.source->label, m.s, n.source->colour);
        }

        draw_legend(img, p, f, area, m, notes);

        fill(img, {f.left - 1, f.top - 1, f.width + 2, 1}, frame_colour);
        fill(img, {f.left - 1, f.top + f.height, f.width + 2, 1}, frame_colour);
        fill(img, {f.left - 1, f.top - 1, 1, f.height + 2}, frame_colour);
        fill(img, {f.left + f.width, f.top - 1, 1, f.height + 2}, frame_colour);
        for (std::size_t k = 0; k < f.x.values.size(); ++k) {
            const int col = pixel_index(f.pixel_x(f.x.values[k]), f.left - 1, f.left + f.width);
            fill(img, {col, f.top + f.height + 1, 1, m.tick}, frame_colour);
            const int w = text_width(lay.x_labels[k], m.s);
            draw_text(img, cell, col - w / 2, f.top + f.height + 1 + m.tick + m.tick_gap, lay.x_labels[k], m.s,
                      text_colour);
        }
        for (std::size_t k = 0; k < f.y.values.size(); ++k) {
            const int row = pixel_index(f.pixel_y(f.y.values[k]), f.top - 1, f.top + f.height);
            fill(img, {f.left - 1 - m.tick, row, m.tick, 1}, frame_colour);
            const int w = text_width(lay.y_labels[k], m.s);
            draw_text(img, cell, f.left - 1 - m.tick - m.tick_gap - w, row - m.cap / 2, lay.y_labels[k], m.s,
                      text_colour);
        }

        // Titles and axis labels are centred on the plot area, kept inside the cell, and cut with "..." if longer.
        const auto centred = [&](int w) {
            return std::max(cell.x + m.pad, std::min(f.left + (f.width - w) / 2, cell.x + cell.w - m.pad - w));
        };
        if (!p.title_.empty()) {
            const std::string title = fit_text(p.title_, cell.w - 2 * m.pad - 1, m.s);
            const int x = centred(text_width(title, m.s));
            // Double-struck, one pixel apart, for a bold title.
            draw_text(img, cell, x, cell.y + m.pad, title, m.s, text_colour);
            draw_text(img, cell, x + 1, cell.y + m.pad, title, m.s, text_colour);
        }
        if (!p.x_label_.empty()) {
            const std::string label = fit_text(p.x_label_, cell.w - 2 * m.pad, m.s);
            draw_text(img, cell, centred(text_width(label, m.s)),
                      f.top + f.height + 1 + m.tick + m.tick_gap + m.cap + m.label_gap, label, m.s, text_colour);
        }
        if (!p.y_label_.empty()) {
            const std::string label = fit_text(p.y_label_, cell.h - 2 * m.pad, m.s);
            const int h = text_width(label, m.s);
            const int y = std::max(cell.y + m.pad, std::min(f.top + (f.height - h) / 2, cell.y + cell.h - m.pad - h));
            draw_text(img, cell, cell.x + m.pad, y, label, m.s, text_colour, true);
        }
    }

    // An annotation in pixels: the ring's centre and radius, and the label's box, beside the ring to the upper right,
    // moved to the left or below where it would leave the plot area.
    struct placed_note {
        const panel::note* source;
        double x, y, ring;
        detail::pixel_rect text;
    };

    static std::vector<placed_note> place_notes(const panel& p, const plot_frame& f, const metrics& m) {
        std::vector<placed_note> out;
        for (const auto& n : p.notes_) {
            const double px = f.pixel_x(n.x), py = f.pixel_y(n.y);
            if (!(px >= f.left && px <= f.left + f.width && py >= f.top && py <= f.top + f.height)) continue;
            const double ring = 3.5 * m.s;
            const int w = detail::text_width(n.label, m.s), gap = static_cast<int>(ring) + 2 * m.s;
            int tx = static_cast<int>(px) + gap, ty = static_cast<int>(py) - gap - m.cap / 2;
            if (tx + w > f.left + f.width - m.s) tx = static_cast<int>(px) - gap - w;
            if (ty < f.top + m.s) ty = static_cast<int>(py) + gap - m.cap / 2;
            out.push_back({&n, px, py, ring, {std::max(tx, f.left + m.s), ty, w, m.full}});
        }
        return out;
    }

    static void draw_series(rgb_image& img, const plot_frame& f, detail::pixel_rect area, const series& s) {
        using namespace detail;
        coverage_mask mask(area);
        const auto finite = [](double a, double b) { return std::isfinite(a) && std::isfinite(b); };
        const double r = s.style.marker_radius;
        switch (s.type) {
            case kind::line:
                for (std::size_t k = 0; k + 1 < s.x.size(); ++k) {
                    if (finite(s.x[k], s.y[k]) && finite(s.x[k + 1], s.y[k + 1]))
                        stroke(mask, f.pixel_x(s.x[k]), f.pixel_y(s.y[k]), f.pixel_x(s.x[k + 1]), f.pixel_y(s.y[k + 1]),
                               s.style.line_width);
                }
                // A point with no finite neighbour would vanish; show it as a dot.
                for (std::size_t k = 0; k < s.x.size(); ++k) {
                    const bool prev = k > 0 && finite(s.x[k - 1], s.y[k - 1]);
                    const bool next = k + 1 < s.x.size() && finite(s.x[k + 1], s.y[k + 1]);
                    if (finite(s.x[k], s.y[k]) && !prev && !next)
                        stroke(mask, f.pixel_x(s.x[k]), f.pixel_y(s.y[k]), f.pixel_x(s.x[k]), f.pixel_y(s.y[k]),
                               s.style.line_width);
                }
                break;
            case kind::scatter:
                for (std::size_t k = 0; k < s.x.size(); ++k)
                    if (finite(s.x[k], s.y[k]))
                        stamp_marker(mask, f.pixel_x(s.x[k]), f.pixel_y(s.y[k]), r, s.style.marker);
                break;
            case kind::error_bars:
                for (std::size_t k = 0; k < s.x.size(); ++k) {
                    if (!finite(s.x[k], s.y[k])) continue;
                    const double px = f.pixel_x(s.x[k]);
                    if (finite(s.lo[k], s.hi[k])) {
                        const double w = 0.75 * s.style.line_width, cap = r + 1.0;
                        const double lo = f.pixel_y(s.lo[k]), hi = f.pixel_y(s.hi[k]);
                        stroke(mask, px, lo, px, hi, w);
                        stroke(mask, px - cap, lo, px + cap, lo, w);
                        stroke(mask, px - cap, hi, px + cap, hi, w);
                    }
                    stamp_marker(mask, px, f.pixel_y(s.y[k]), r, s.style.marker);
                }
                break;
            case kind::band:
                for (std::size_t k = 0; k + 1 < s.x.size(); ++k) {
                    if (!finite(s.x[k], s.x[k + 1]) || !finite(s.lo[k], s.hi[k]) || !finite(s.lo[k + 1], s.hi[k + 1]))
                        continue;
                    fill_between(mask, f.pixel_x(s.x[k]), f.pixel_y(s.lo[k]), f.pixel_y(s.hi[k]), f.pixel_x(s.x[k + 1]),
                                 f.pixel_y(s.lo[k + 1]), f.pixel_y(s.hi[k + 1]));
                }
                break;
        }
        mask.composite(img, s.colour, s.type == kind::band ? 0.25 * s.style.opacity : s.style.opacity);
    }

    static void draw_legend(rgb_image& img, const panel& p, const plot_frame& f, detail::pixel_rect area,
                            const metrics& m, const std::vector<placed_note>& notes) {
        using namespace detail;
        const int row_h = m.cap + 4 * m.s, sample_w = 12 * m.s, inner = 3 * m.s;
        std::vector<const series*> entries;
        std::vector<std::string> labels;
        int label_w = 0;
        for (const series& s : p.series_) {
            if (s.label.empty()) continue;
            entries.push_back(&s);
            labels.push_back(fit_text(s.label, f.width - 2 * m.pad - 2 * inner - sample_w - 3 * m.s, m.s));
            label_w = std::max(label_w, text_width(labels.back(), m.s));
        }
        if (entries.empty() || p.legend_ == legend_position::hidden) return;
        const int box_w = inner + sample_w + 3 * m.s + label_w + inner;
        const int box_h = static_cast<int>(entries.size()) * row_h + 2 * m.s;
        const auto place = [&](legend_position where) {
            const bool right = where == legend_position::top_right || where == legend_position::bottom_right;
            const bool top = where == legend_position::top_right || where == legend_position::top_left;
            return pixel_rect{right ? f.left + f.width - m.pad - box_w : f.left + m.pad,
                              top ? f.top + m.pad : f.top + f.height - m.pad - box_h, box_w, box_h};
        };

        legend_position where = p.legend_;
        if (where == legend_position::best) {
            // The corner that hides the fewest drawn points (segments sampled along their length), and never an
            // annotation if a corner avoids them.
            const std::array<legend_position, 4> corners{legend_position::top_right, legend_position::top_left,
                                                         legend_position::bottom_right, legend_position::bottom_left};
            std::array<std::size_t, 4> hidden{};
            for (std::size_t c = 0; c < corners.size(); ++c) {
                const pixel_rect box = place(corners[c]);
                const auto inside = [&](double x, double y) {
                    return x >= box.x && x < box.x + box.w && y >= box.y && y < box.y + box.h;
                };
                for (const series& s : p.series_) {
                    double px = std::numeric_limits<double>::quiet_NaN(), py = px;
                    for_each_point(s, [&](double x, double y) {
                        const double qx = f.pixel_x(x), qy = f.pixel_y(y);
                        const int samples = s.type == kind::line && std::isfinite(px) ? 8 : 1;
                        for (int k = 1; k <= samples; ++k) {
                            const double t = static_cast<double>(k) / samples;
                            if (inside(samples == 1 ? qx : px + t * (qx - px), samples == 1 ? qy : py + t * (qy - py)))
                                ++hidden[c];
                        }
                        px = qx;
                        py = qy;
                    });
                }
                const auto overlaps = [&](pixel_rect r) {
                    return r.x < box.x + box.w && box.x < r.x + r.w && r.y < box.y + box.h && box.y < r.y + r.h;
                };
                for (const placed_note& n : notes) {
                    const int reach = static_cast<int>(n.ring) + m.s;
                    const pixel_rect ring{static_cast<int>(n.x) - reach, static_cast<int>(n.y) - reach, 2 * reach,
                                          2 * reach};
                    if (overlaps(n.text) || overlaps(ring)) hidden[c] += 100000;
                }
            }
            where = corners[static_cast<std::size_t>(std::min_element(hidden.begin(), hidden.end()) - hidden.begin())];
        }

        const pixel_rect box = place(where);
        fill(img, box, white);
        fill(img, {box.x, box.y, box.w, 1}, legend_border);
        fill(img, {box.x, box.y + box.h - 1, box.w, 1}, legend_border);
        fill(img, {box.x, box.y, 1, box.h}, legend_border);
        fill(img, {box.x + box.w - 1, box.y, 1, box.h}, legend_border);
        for (std::size_t k = 0; k < entries.size(); ++k) {
            const series& s = *entries[k];
            const int y0 = box.y + m.s + static_cast<int>(k) * row_h;
            const double cy = y0 + 0.5 * row_h, x0 = box.x + inner, x1 = x0 + sample_w;
            coverage_mask mask({box.x + 1, box.y + 1, box.w - 2, box.h - 2});
            double opacity = s.style.opacity;
            switch (s.type) {
                case kind::line: stroke(mask, x0, cy, x1, cy, s.style.line_width); break;
                case kind::scatter:
                    stamp_marker(mask, 0.5 * (x0 + x1), cy, std::min(s.style.marker_radius, 0.4 * row_h),
                                 s.style.marker);
                    break;
                case kind::error_bars:
                    stroke(mask, 0.5 * (x0 + x1), cy - 0.4 * row_h, 0.5 * (x0 + x1), cy + 0.4 * row_h,
                           0.75 * s.style.line_width);
                    stamp_marker(mask, 0.5 * (x0 + x1), cy, std::min(s.style.marker_radius, 0.4 * row_h),
                                 s.style.marker);
                    break;
                case kind::band:
                    fill_between(mask, x0, cy - 0.3 * row_h, cy + 0.3 * row_h, x1, cy - 0.3 * row_h, cy + 0.3 * row_h);
                    opacity *= 0.25;
                    break;
            }
            mask.composite(img, s.colour, opacity);
            draw_text(img, area, static_cast<int>(x1) + 3 * m.s, static_cast<int>(cy) - m.cap / 2, labels[k], m.s,
                      text_colour);
        }
    }

    int rows_, columns_;
    figure_options options_;
    std::vector<panel> panels_;
};

}  // namespace agglo::io

#include <catch2/catch.hpp>

#include <agglo/core/random.hpp>
#include <agglo/io/atomic_file.hpp>
#include <agglo/io/detail/font5x7.hpp>
#include <agglo/io/plot.hpp>
#include <agglo/io/png.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using agglo::io::rgb8;
using agglo::io::rgb_image;
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();
constexpr double infinity = std::numeric_limits<double>::infinity();

// ----- Independent decoders: written from the specifications, sharing no code with png.hpp -----

// CRC-32 bit by bit (no table), reflected polynomial 0xEDB88320, as in PNG section 5.5.
std::uint32_t crc32_bitwise(std::string_view data) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (const char ch : data) {
        crc ^= static_cast<std::uint8_t>(ch);
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

// Adler-32 with a modulo after every byte (RFC 1950 section 8).
std::uint32_t adler32_naive(std::string_view data) {
    std::uint32_t a = 1, b = 0;
    for (const char ch : data) {
        a = (a + static_cast<std::uint8_t>(ch)) % 65521u;
        b = (b + a) % 65521u;
    }
    return (b << 16) | a;
}

std::uint32_t read_u32_be(std::string_view s, std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<std::uint8_t>(s.at(at + k));
    return v;
}

// RFC 1951 inflate for stored (BTYPE 00) and fixed-Huffman (BTYPE 01) blocks; dynamic blocks are rejected because
// the encoder never writes them.
class inflater {
public:
    explicit inflater(std::string_view in) : in_(in) {}

    std::string run() {
        std::string out;
        bool final_block = false;
        while (!final_block) {
            final_block = bits(1) == 1;
            const std::uint32_t type = bits(2);
            if (type == 0)
                stored(out);
            else if (type == 1)
                fixed(out);
            else
                throw std::runtime_error("inflate: unexpected block type " + std::to_string(type));
        }
        consumed_bytes_ = (bit_ + 7) / 8;
        return out;
    }
    [[nodiscard]] std::size_t consumed_bytes() const { return consumed_bytes_; }

private:
    std::uint32_t bit() {
        if (bit_ / 8 >= in_.size()) throw std::runtime_error("inflate: read past the end");
        const std::uint32_t b = (static_cast<std::uint8_t>(in_[bit_ / 8]) >> (bit_ % 8)) & 1u;
        ++bit_;
        return b;
    }
    std::uint32_t bits(int n) {  // extra bits and header fields: least significant bit first
        std::uint32_t v = 0;
        for (int k = 0; k < n; ++k) v |= bit() << k;
        return v;
    }
    void stored(std::string& out) {
        bit_ = (bit_ + 7) / 8 * 8;
        const std::uint32_t len = bits(16), nlen = bits(16);
        if ((len ^ 0xFFFFu) != nlen) throw std::runtime_error("inflate: LEN/NLEN mismatch");
        for (std::uint32_t k = 0; k < len; ++k) out.push_back(static_cast<char>(bits(8)));
    }
    // Fixed code (section 3.2.6), read one bit at a time, most significant first: 7-bit codes 0..23 are symbols
    // 256..279, 8-bit codes 48..191 literals 0..143 and 192..199 symbols 280..287, 9-bit codes 400..511 literals
    // 144..255.
    std::uint32_t symbol() {
        std::uint32_t code = 0;
        for (int length = 1; length <= 9; ++length) {
            code = (code << 1) | bit();
            if (length == 7 && code <= 23) return 256 + code;
            if (length == 8 && code >= 48 && code <= 191) return code - 48;
            if (length == 8 && code >= 192 && code <= 199) return 280 + (code - 192);
            if (length == 9 && code >= 400) return 144 + (code - 400);
        }
        throw std::runtime_error("inflate: invalid fixed code");
    }
    void fixed(std::string& out) {
        static constexpr std::array<std::uint32_t, 29> length_base{3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                                                   15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                                                   67, 83, 99, 115, 131, 163, 195, 227, 258};
        static constexpr std::array<int, 29> length_extra{0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                                          2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
        static constexpr std::array<std::uint32_t, 30> distance_base{
            1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
            193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
        static constexpr std::array<int, 30> distance_extra{0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                                            6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
        for (;;) {
            const std::uint32_t s = symbol();
            if (s < 256) {
                out.push_back(static_cast<char>(s));
                continue;
            }
            if (s == 256) return;
            if (s > 285) throw std::runtime_error("inflate: invalid length symbol");
            const std::size_t li = s - 257;
            const std::uint32_t length = length_base[li] + bits(length_extra[li]);
            std::uint32_t dcode = 0;
            for (int k = 0; k < 5; ++k) dcode = (dcode << 1) | bit();
            if (dcode > 29) throw std::runtime_error("inflate: invalid distance code");
            const std::uint32_t distance = distance_base[dcode] + bits(distance_extra[dcode]);
            if (distance > out.size() || distance > 32768) throw std::runtime_error("inflate: distance too far back");
            for (std::uint32_t k = 0; k < length; ++k) out.push_back(out[out.size() - distance]);
        }
    }

    std::string_view in_;
    std::size_t bit_ = 0;
    std::size_t consumed_bytes_ = 0;
};

struct decoded_png {
    std::uint32_t width = 0, height = 0;
    std::vector<std::string> chunk_types;
    std::string scanlines;  // inflated IDAT: filter byte + RGB row, per row
};

// Checks the signature, every chunk's CRC, IHDR's fields, the chunk order and the zlib wrapper, and inflates.
decoded_png decode_png(const std::string& png) {
    decoded_png d;
    REQUIRE(png.size() >= 8);
    REQUIRE(png.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    std::string idat;
    std::size_t at = 8;
    while (at < png.size()) {
        REQUIRE(at + 12 <= png.size());
        const std::uint32_t length = read_u32_be(png, at);
        REQUIRE(at + 12 + length <= png.size());
        const std::string type = png.substr(at + 4, 4);
        const std::string data = png.substr(at + 8, length);
        CHECK(read_u32_be(png, at + 8 + length) == crc32_bitwise(type + data));
        d.chunk_types.push_back(type);
        if (type == "IHDR") {
            REQUIRE(length == 13);
            d.width = read_u32_be(data, 0);
            d.height = read_u32_be(data, 4);
            CHECK(static_cast<int>(data[8]) == 8);   // bit depth
            CHECK(static_cast<int>(data[9]) == 2);   // colour type RGB
            CHECK(static_cast<int>(data[10]) == 0);  // compression method deflate
            CHECK(static_cast<int>(data[11]) == 0);  // filter method 0
            CHECK(static_cast<int>(data[12]) == 0);  // no interlace
        }
        if (type == "IDAT") idat += data;
        at += 12 + length;
    }
    REQUIRE(!d.chunk_types.empty());
    CHECK(d.chunk_types.front() == "IHDR");
    CHECK(d.chunk_types.back() == "IEND");
    REQUIRE(idat.size() >= 6);
    const auto cmf = static_cast<std::uint8_t>(idat[0]), flg = static_cast<std::uint8_t>(idat[1]);
    CHECK((cmf & 0x0F) == 8);  // deflate
    CHECK((cmf >> 4) <= 7);    // window at most 32 KiB
    CHECK((flg & 0x20) == 0);  // no preset dictionary
    CHECK((cmf * 256 + flg) % 31 == 0);
    inflater decoder(std::string_view(idat).substr(2));
    d.scanlines = decoder.run();
    REQUIRE(2 + decoder.consumed_bytes() + 4 == idat.size());  // the Adler-32 trailer follows the deflate data exactly
    CHECK(read_u32_be(idat, idat.size() - 4) == adler32_naive(d.scanlines));
    return d;
}

// The decoded scanlines must be exactly filter byte 0 followed by the image's row, for every row.
void check_round_trip(const rgb_image& img, agglo::io::png_compression mode) {
    const decoded_png d = decode_png(agglo::io::encode_png(img, mode));
    REQUIRE(d.width == static_cast<std::uint32_t>(img.width()));
    REQUIRE(d.height == static_cast<std::uint32_t>(img.height()));
    const std::size_t row = 1 + 3 * static_cast<std::size_t>(img.width());
    REQUIRE(d.scanlines.size() == row * static_cast<std::size_t>(img.height()));
    std::string expected;
    for (int y = 0; y < img.height(); ++y) {
        expected.push_back('\0');
        expected.append(reinterpret_cast<const char*>(img.bytes().data()) + static_cast<std::size_t>(y) * (row - 1),
                        row - 1);
    }
    CHECK(d.scanlines == expected);
}

bool is_grey(rgb8 c) {  // text, frame, grid and background are grey; series colours are not
    const int hi = std::max({c.r, c.g, c.b}), lo = std::min({c.r, c.g, c.b});
    return hi - lo <= 8;
}

std::vector<double> range_of(int n, double lo, double step) {
    std::vector<double> v(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) v[static_cast<std::size_t>(k)] = lo + step * k;
    return v;
}

}  // namespace

// ----- Checksums -----

TEST_CASE("crc32 and adler32 match the published check values and chain") {
    CHECK(agglo::io::crc32("123456789") == 0xCBF43926u);
    CHECK(agglo::io::crc32("") == 0u);
    CHECK(agglo::io::adler32("Wikipedia") == 0x11E60398u);
    CHECK(agglo::io::adler32("") == 1u);
    static_assert(agglo::io::crc32("123456789") == 0xCBF43926u);
    CHECK(agglo::io::crc32("6789", agglo::io::crc32("12345")) == 0xCBF43926u);
    CHECK(agglo::io::adler32("pedia", agglo::io::adler32("Wiki")) == 0x11E60398u);

    // Long input of 0xFF bytes: the deferred modulo of adler32 must not overflow (the naive one reduces per byte).
    agglo::rng g(7);
    std::string data(200000, '\xFF');
    for (std::size_t k = 0; k < data.size(); k += 3) data[k] = static_cast<char>(g.below(256));
    CHECK(agglo::io::adler32(data) == adler32_naive(data));
    CHECK(agglo::io::crc32(data) == crc32_bitwise(data));
}

// ----- PNG container and zlib stream -----

TEST_CASE("png bytes decode back to the exact pixels, stored and compressed") {
    using agglo::io::png_compression;
    agglo::rng g(42);

    rgb_image pattern(37, 23);
    for (int y = 0; y < pattern.height(); ++y)
        for (int x = 0; x < pattern.width(); ++x)
            pattern.set(x, y,
                        {static_cast<std::uint8_t>(7 * x), static_cast<std::uint8_t>(11 * y),
                         static_cast<std::uint8_t>((x * y) % 256)});
    rgb_image single(1, 1, {1, 2, 3});
    rgb_image noise(64, 48);
    for (int y = 0; y < noise.height(); ++y)
        for (int x = 0; x < noise.width(); ++x)
            noise.set(x, y,
                      {static_cast<std::uint8_t>(g.below(256)), static_cast<std::uint8_t>(g.below(256)),
                       static_cast<std::uint8_t>(g.below(256))});
    // Random rows repeated three rows later: matches 18003 bytes back exercise the long distance codes.
    rgb_image repeats(2000, 9);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < repeats.width(); ++x) {
            const rgb8 c{static_cast<std::uint8_t>(g.below(256)), static_cast<std::uint8_t>(g.below(256)),
                         static_cast<std::uint8_t>(g.below(256))};
            for (int r = y; r < repeats.height(); r += 3) repeats.set(x, r, c);
        }

    for (const rgb_image* img : {&pattern, &single, &noise, &repeats}) {
        check_round_trip(*img, png_compression::stored);
        check_round_trip(*img, png_compression::fixed_huffman);
    }

    // Property of the compressor, not of validity: two thirds of `repeats` are copies and must come out as matches
    // (random bytes cost at least 8 bits as literals, so without matches the stream would exceed the raw size).
    const auto stored = agglo::io::encode_png(repeats, png_compression::stored).size();
    const auto packed = agglo::io::encode_png(repeats, png_compression::fixed_huffman).size();
    CHECK(packed < stored / 2);
}

TEST_CASE("a rendered figure is a valid png, split over several IDAT chunks when stored") {
    agglo::io::figure fig(1, 1);
    const auto x = range_of(50, 0.0, 0.1);
    std::vector<double> y;
    for (const double v : x) y.push_back(std::sin(v));
    fig.at(0, 0).title("sine").x_label("x").y_label("sin x").line(x, y, "sin");
    const rgb_image img = fig.render();
    check_round_trip(img, agglo::io::png_compression::stored);
    check_round_trip(img, agglo::io::png_compression::fixed_huffman);

    const decoded_png d = decode_png(fig.png(agglo::io::png_compression::stored));
    // 640 x 480 RGB is 900 KiB of scanlines; at 256 KiB per IDAT that is 4 chunks.
    CHECK(std::count(d.chunk_types.begin(), d.chunk_types.end(), "IDAT") == 4);
    // A plot is mostly flat colour: the compressor must gain at least a factor 10 (measured: about 40).
    CHECK(fig.png().size() * 10 < fig.png(agglo::io::png_compression::stored).size());
}

TEST_CASE("rgb_image rejects bad sizes and ignores writes outside") {
    CHECK_THROWS_AS(rgb_image(0, 10), agglo::invalid_parameter);
    CHECK_THROWS_AS(rgb_image(10, 20000), agglo::invalid_parameter);
    rgb_image img(4, 3);
    img.set(-1, 0, agglo::io::black);
    img.set(4, 2, agglo::io::black);
    img.blend(0, 0, agglo::io::black, not_a_number);
    img.blend(1, 0, agglo::io::black, 0.5);
    CHECK(img.at(0, 0) == agglo::io::white);
    CHECK(img.at(1, 0) == rgb8{128, 128, 128});  // 255 * 0.5 = 127.5 rounds up
    CHECK_THROWS_AS(img.at(4, 0), agglo::error);
}

// ----- Font -----

TEST_CASE("font has distinct glyphs with ink for every printable character") {
    using namespace agglo::io::detail;
    std::set<glyph_rows> seen;
    for (char c = first_glyph; c <= last_glyph; ++c) {
        const glyph_rows& g = glyph(c);
        int ink = 0;
        for (const auto row : g) {
            CHECK(row < (1u << glyph_width));
            for (int k = 0; k < glyph_width; ++k) ink += (row >> k) & 1;
        }
        if (c == ' ')
            CHECK(ink == 0);
        else
            CHECK(ink > 0);
        seen.insert(g);
    }
    CHECK(seen.size() == static_cast<std::size_t>(glyph_count));
    CHECK(glyph('\x7f') == glyph('?'));
    CHECK(glyph('\n') == glyph('?'));

    // Each ink cell becomes a scale x scale block.
    rgb_image img(40, 30);
    draw_text(img, {0, 0, 40, 30}, 1, 1, "Hg", 2, agglo::io::black);
    int dark = 0, ink = 0;
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) dark += img.at(x, y) == agglo::io::black;
    for (const char c : std::string("Hg"))
        for (const auto row : glyph(c))
            for (int k = 0; k < glyph_width; ++k) ink += (row >> k) & 1;
    CHECK(dark == 4 * ink);
}

// ----- Ticks -----

TEST_CASE("nice ticks on typical, negative, scientific and degenerate ranges") {
    using agglo::io::nice_ticks;
    using agglo::io::tick_labels;
    // Tick values are integer multiples of the step computed in double: within 1e-12 of the decimal value.
    const auto approx = [](double v) { return Approx(v).margin(1e-12); };

    auto t = nice_ticks(0.0, 1.0);
    CHECK(t.lo == 0.0);
    CHECK(t.hi == approx(1.0));
    CHECK(t.step == approx(0.2));
    REQUIRE(t.values.size() == 6);
    for (std::size_t k = 0; k < 6; ++k) CHECK(t.values[k] == approx(0.2 * static_cast<double>(k)));
    CHECK(tick_labels(t) == std::vector<std::string>{"0.0", "0.2", "0.4", "0.6", "0.8", "1.0"});

    t = nice_ticks(0.013, 0.087);
    CHECK(t.step == approx(0.02));
    CHECK(t.lo == 0.0);
    CHECK(t.hi == approx(0.1));
    CHECK(tick_labels(t) == std::vector<std::string>{"0.00", "0.02", "0.04", "0.06", "0.08", "0.10"});
    t = nice_ticks(0.013, 0.087, 5, false);  // kept range, ticks inside
    CHECK(t.lo == 0.013);
    CHECK(t.hi == 0.087);
    CHECK(tick_labels(t) == std::vector<std::string>{"0.02", "0.04", "0.06", "0.08"});

    t = nice_ticks(-3.7, -0.2);
    CHECK(t.step == approx(0.5));
    CHECK(t.lo == approx(-4.0));
    CHECK(t.hi == approx(0.0));
    const auto labels = tick_labels(t);
    CHECK(labels.front() == "-4.0");
    CHECK(labels.back() == "0.0");  // never "-0.0"
    CHECK(tick_labels(nice_ticks(-250.0, 250.0)) ==
          std::vector<std::string>{"-300", "-200", "-100", "0", "100", "200", "300"});

    CHECK(tick_labels(nice_ticks(-1e-4, 3e-4)) == std::vector<std::string>{"-1e-4", "0", "1e-4", "2e-4", "3e-4"});
    CHECK(tick_labels(nice_ticks(0.0, 2.5e6)) == std::vector<std::string>{"0", "5e5", "1e6", "1.5e6", "2e6", "2.5e6"});
    CHECK(tick_labels(nice_ticks(0.0, 2e-4, 4)) == std::vector<std::string>{"0", "5e-5", "1e-4", "1.5e-4", "2e-4"});

    // Degenerate ranges are widened, never divided by zero.
    for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
             {5.0, 5.0}, {0.0, 0.0}, {-2e-7, -2e-7}, {1.0, 1.0 + 1e-15}, {1e300, 1e300}, {0.0, 1e-300}}) {
        t = nice_ticks(lo, hi);
        CHECK(t.lo < lo);
        CHECK(t.hi > hi);
        CHECK(std::isfinite(t.step));
        CHECK(t.step > 0.0);
        CHECK(t.values.size() >= 2);
        CHECK(t.values.size() <= 12);
        const auto l = tick_labels(t);
        CHECK(std::set<std::string>(l.begin(), l.end()).size() == l.size());
    }
    CHECK(nice_ticks(0.0, 0.0).values == std::vector<double>{-1.0, -0.5, 0.0, 0.5, 1.0});
    CHECK(nice_ticks(1.0, 0.0).values == nice_ticks(0.0, 1.0).values);
    t = nice_ticks(-1e300, 1e300);
    CHECK(std::isfinite(t.lo));
    CHECK(std::isfinite(t.hi));

    CHECK_THROWS_AS(nice_ticks(not_a_number, 1.0), agglo::invalid_parameter);
    CHECK_THROWS_AS(nice_ticks(0.0, infinity), agglo::invalid_parameter);
    CHECK_THROWS_AS(nice_ticks(0.0, 1.0, 0), agglo::invalid_parameter);
}

TEST_CASE("nice ticks on random ranges: 1-2-5 steps, covering, distinct labels") {
    agglo::rng g(2024);
    for (int trial = 0; trial < 2000; ++trial) {
        const double scale = std::pow(10.0, g.uniform(-9.0, 9.0));
        const double a = g.uniform(-1.0, 1.0) * scale, b = a + g.uniform(0.01, 3.0) * scale;
        const int target = 2 + static_cast<int>(g.below(7));
        const bool expand = trial % 2 == 0;
        const auto t = agglo::io::nice_ticks(a, b, target, expand);
        const double mantissa = t.step / std::pow(10.0, std::floor(std::log10(t.step) + 1e-9));
        const bool one_two_five =
            std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9;
        CHECK(one_two_five);
        if (expand) {
            CHECK(t.lo <= a);
            CHECK(t.hi >= b);
        } else {
            CHECK(t.lo == a);
            CHECK(t.hi == b);
        }
        // The step is the 1-2-5 value nearest to span / target on a log scale, so at least span / target / sqrt(5/2):
        // at most 1.58 times as many intervals as asked for, plus one partial interval at each end.
        CHECK(t.values.size() >= 2);
        CHECK(static_cast<double>(t.values.size()) <= 1.6 * target + 3);
        for (std::size_t k = 0; k < t.values.size(); ++k) {
            CHECK(t.values[k] >= t.lo);
            CHECK(t.values[k] <= t.hi);
            const double multiple = t.values[k] / t.step;
            CHECK(std::abs(multiple - std::round(multiple)) < 1e-6);
            if (k) CHECK(t.values[k] > t.values[k - 1]);
        }
        const auto labels = agglo::io::tick_labels(t);
        CHECK(std::set<std::string>(labels.begin(), labels.end()).size() == labels.size());
        for (const auto& l : labels) CHECK(l.size() <= 12);
    }
}

// ----- Quadratic fit -----

TEST_CASE("quadratic fit recovers exact coefficients and satisfies the normal equations") {
    // Exact data: the centred normal equations have condition number ~1e2, so the coefficients come back to a few
    // hundred ulps; 1e-11 leaves room and still fails for any real error.
    std::vector<double> x = range_of(21, -3.0, 0.4), y;
    for (const double v : x) y.push_back(3.0 - 2.0 * v + 0.25 * v * v);
    x.push_back(not_a_number);
    y.push_back(1.0);
    x.push_back(2.0);
    y.push_back(infinity);
    const auto fit = agglo::io::fit_quadratic(x, y);
    CHECK(fit.c0 == Approx(3.0).margin(1e-11));
    CHECK(fit.c1 == Approx(-2.0).margin(1e-11));
    CHECK(fit.c2 == Approx(0.25).margin(1e-11));
    CHECK(fit(2.0) == Approx(3.0 - 4.0 + 1.0).margin(1e-11));

    // Noisy data: residuals are orthogonal to 1, x and x^2 (the definition of least squares). Sums of 300 terms of
    // size ~10 cancel to round-off, ~1e-12; 1e-9 is the bound.
    agglo::rng g(5);
    std::vector<double> a, f;
    for (int k = 0; k < 300; ++k) {
        a.push_back(g.uniform());
        f.push_back(10.0 + 5.0 * (a.back() - 0.5) * (a.back() - 0.5) + g.uniform(-1.0, 1.0));
    }
    const auto q = agglo::io::fit_quadratic(a, f);
    std::array<double, 3> moments{};
    for (std::size_t k = 0; k < a.size(); ++k) {
        const double r = f[k] - q(a[k]);
        moments[0] += r;
        moments[1] += r * a[k];
        moments[2] += r * a[k] * a[k];
    }
    for (const double m : moments) CHECK(std::abs(m) < 1e-9);

    // The panel helper returns the same fit.
    agglo::io::figure fig;
    const auto drawn = fig.at(0, 0).scatter(a, f).add_quadratic_fit(a, f);
    CHECK(drawn.c0 == q.c0);
    CHECK(drawn.c1 == q.c1);
    CHECK(drawn.c2 == q.c2);

    CHECK_THROWS_AS(
        agglo::io::fit_quadratic(std::vector<double>{1, 1, 2, 2, not_a_number}, std::vector<double>{1, 2, 3, 4, 5}),
        agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::io::fit_quadratic(std::vector<double>{1, 2, 3}, std::vector<double>{1, 2}),
                    agglo::invalid_parameter);
    CHECK_THROWS_AS(agglo::io::fit_quadratic(std::vector<double>{}, std::vector<double>{}), agglo::invalid_parameter);
}

// ----- Rendering -----

TEST_CASE("a known line lands on the expected pixels and nothing is drawn outside the plot area") {
    agglo::io::figure fig(1, 1);
    const rgb8 green{0, 170, 0};
    // The line runs far beyond the fixed ranges on both ends: clipping must cut it at the frame.
    fig.at(0, 0).title("y = x").x_label("x").y_label("y").x_range(0, 10).y_range(0, 10).line(
        std::vector<double>{-50.0, 60.0}, std::vector<double>{-50.0, 60.0}, {}, {.colour = green});
    const rgb_image img = fig.render();
    const agglo::io::plot_frame f = fig.frame(0, 0);
    REQUIRE(f.width > 300);
    REQUIRE(f.height > 250);
    CHECK(f.left + f.width < img.width());
    CHECK(f.top + f.height < img.height());

    const auto in_area = [&](int x, int y) {
        return x >= f.left && x < f.left + f.width && y >= f.top && y < f.top + f.height;
    };

    // Along the line, some pixel within one of the exact point is fully covered (a 2 px pen covers every pixel whose
    // centre is within 1 px of the line, and a point's nearest pixel centre is within 0.71 px).
    for (double t = 0.1; t < 9.95; t += 0.1) {
        const int px = static_cast<int>(std::floor(f.pixel_x(t))), py = static_cast<int>(std::floor(f.pixel_y(t)));
        bool solid = false;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) solid = solid || img.at(px + dx, py + dy) == green;
        CHECK(solid);
    }

    // Every coloured pixel is inside the plot area and within the pen's reach (half width + 0.5 px of
    // anti-aliasing = 1.5 px) of the ideal line through the mapped points (0, 0) and (10, 10).
    const double x0 = f.pixel_x(0), y0 = f.pixel_y(0), x1 = f.pixel_x(10), y1 = f.pixel_y(10);
    const double length = std::hypot(x1 - x0, y1 - y0);
    int coloured = 0;
    for (int y = 0; y < img.height(); ++y) {
        for (int x = 0; x < img.width(); ++x) {
            if (is_grey(img.at(x, y))) continue;
            ++coloured;
            CHECK(in_area(x, y));
            const double d = std::abs((x1 - x0) * (y0 - (y + 0.5)) - (x0 - (x + 0.5)) * (y1 - y0)) / length;
            CHECK(d <= 1.5 + 1e-9);
        }
    }
    CHECK(coloured > 2 * static_cast<int>(length));  // the line is there, about 3 px across

    // Frame lines are where plot_frame says, dark; far from the line the plot area is background or grid.
    CHECK(img.at(f.left - 1, f.top + f.height / 2) == rgb8{40, 40, 40});
    CHECK(img.at(f.left + f.width, f.top + f.height / 3) == rgb8{40, 40, 40});
    CHECK(is_grey(img.at(static_cast<int>(f.pixel_x(2)), static_cast<int>(f.pixel_y(8)))));
    CHECK(img.at(static_cast<int>(f.pixel_x(8.1)), static_cast<int>(f.pixel_y(1.9))) == agglo::io::white);
    // Tick labels and axis labels put dark text in the margins.
    int dark_left = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < f.left - 1; ++x) dark_left += img.at(x, y).r < 100;
    CHECK(dark_left > 100);
}

TEST_CASE("legends, markers, bands and annotations stay inside their plot areas") {
    agglo::io::figure fig(2, 2, {.panel_width = 400, .panel_height = 300});
    const auto x = range_of(40, 0.0, 0.025);
    std::vector<double> y, lo, hi, err;
    for (const double v : x) {
        y.push_back(v * v);
        lo.push_back(v * v - 0.1);
        hi.push_back(v * v + 0.1);
        err.push_back(0.05);
    }
    using agglo::io::legend_position;
    fig.at(0, 0).line(x, y, "line").scatter(x, hi, "scatter").legend(legend_position::top_left);
    fig.at(0, 1).band(x, lo, hi, "band").line(x, y, "mean").legend(legend_position::best);
    fig.at(1, 0).error_bars(x, y, err, "bars", {.marker = agglo::io::marker_shape::square});
    fig.at(1, 1)
        .scatter(x, y, "diamonds", {.marker = agglo::io::marker_shape::diamond})
        .annotate(0.5, 0.25, "here", rgb8{200, 0, 0});
    const rgb_image img = fig.render();
    std::vector<agglo::io::plot_frame> frames;
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) frames.push_back(fig.frame(r, c));
    int coloured = 0;
    for (int py = 0; py < img.height(); ++py) {
        for (int px = 0; px < img.width(); ++px) {
            if (is_grey(img.at(px, py))) continue;
            ++coloured;
            bool inside = false;
            for (const auto& f : frames)
                inside = inside || (px >= f.left && px < f.left + f.width && py >= f.top && py < f.top + f.height);
            CHECK(inside);
        }
    }
    CHECK(coloured > 1000);
}

TEST_CASE("empty series, NaN, infinite and huge data render without error") {
    agglo::io::figure fig(2, 2);
    const std::vector<double> empty;
    const std::vector<double> all_nan{not_a_number, not_a_number, not_a_number};
    const std::vector<double> mixed_x{0.0, not_a_number, 1.0, 2.0, infinity, 3.0, -infinity, 4.0};
    const std::vector<double> mixed_y{1.0, 2.0, not_a_number, 3.0, 4.0, 1.0, 2.0, infinity};
    fig.at(0, 0)
        .line(empty, empty, "empty")
        .scatter(empty, empty)
        .band(empty, empty, empty)
        .error_bars(empty, empty, empty);
    fig.at(0, 1).scatter(all_nan, all_nan, "nan").line(mixed_x, mixed_y, "mixed").annotate(not_a_number, 1.0, "lost");
    fig.at(1, 0).title("only a title");
    fig.at(1, 1)
        .line(std::vector<double>{0.0, 1e300, -1e300, 1.0}, std::vector<double>{0.0, 1.0, -1e308, 1e308}, "huge")
        .band(mixed_x, mixed_y, mixed_y)
        .error_bars(mixed_x, mixed_y, std::vector<double>(8, not_a_number))
        .annotate(1e300, 1e300, "far away");
    rgb_image img(1, 1);
    REQUIRE_NOTHROW(img = fig.render());
    CHECK(img.width() == 1280);
    CHECK(img.height() == 960);
    check_round_trip(img, agglo::io::png_compression::fixed_huffman);

    // Fixed ranges far from the data and a point series of one point.
    agglo::io::figure one;
    one.at(0, 0).x_range(100, 200).y_range(-1, 1).line(std::vector<double>{0.5}, std::vector<double>{0.5}, "dot");
    REQUIRE_NOTHROW(one.render());
    agglo::io::figure dot;
    dot.at(0, 0).line(std::vector<double>{0.5}, std::vector<double>{0.5});
    REQUIRE_NOTHROW(dot.render());
}

TEST_CASE("bad plot parameters throw invalid_parameter") {
    using agglo::invalid_parameter;
    CHECK_THROWS_AS(agglo::io::figure(0, 1), invalid_parameter);
    CHECK_THROWS_AS(agglo::io::figure(1, 1, {.panel_width = 50}), invalid_parameter);
    CHECK_THROWS_AS(agglo::io::figure(1, 1, {.text_scale = 0}), invalid_parameter);
    agglo::io::figure fig(1, 2);
    CHECK_THROWS_AS(fig.at(1, 0), invalid_parameter);
    CHECK_THROWS_AS(fig.at(0, 2), invalid_parameter);
    auto& p = fig.at(0, 1);
    const std::vector<double> three{1, 2, 3}, two{1, 2};
    CHECK_THROWS_AS(p.line(three, two), invalid_parameter);
    CHECK_THROWS_AS(p.band(three, three, two), invalid_parameter);
    CHECK_THROWS_AS(p.error_bars(three, three, two), invalid_parameter);
    CHECK_THROWS_AS(p.scatter(three, three, "", {.line_width = 0.0}), invalid_parameter);
    CHECK_THROWS_AS(p.scatter(three, three, "", {.marker_radius = not_a_number}), invalid_parameter);
    CHECK_THROWS_AS(p.scatter(three, three, "", {.opacity = 1.5}), invalid_parameter);
    CHECK_THROWS_AS(p.x_range(1.0, 1.0), invalid_parameter);
    CHECK_THROWS_AS(p.y_range(2.0, 1.0), invalid_parameter);
    CHECK_THROWS_AS(p.y_range(0.0, not_a_number), invalid_parameter);
}

// ----- The demonstration figure, in the layout of the paper's Figures 7 and 9 -----

TEST_CASE("demo figure: force-displacement curves, scatter with fitted quadratic, bands, error bars") {
    agglo::rng g(11);
    agglo::io::figure fig(2, 2);

    // Force-displacement: linear loading with sudden drops where bonds break.
    auto& curves = fig.at(0, 0);
    curves.title("Force-displacement").x_label("displacement / um").y_label("force / mN");
    for (const double a : {0.02, 0.8}) {
        std::vector<double> u, force;
        double f = 0.0, stiffness = 2.0 + 3.0 * a;
        double u_break = 0, f_break = -1;
        for (int k = 0; k <= 300; ++k) {
            const double uk = 0.02 * k;
            f += stiffness * 0.02 * (1.0 + 0.3 * (g.uniform() - 0.5));
            if (uk > 2.0 + 2.0 * a && f_break < 0) {
                u_break = uk;
                f_break = f;
                f *= 0.45;
                stiffness *= 0.5;
            } else if (g.uniform() < 0.02) {
                f *= 0.9;
            }
            u.push_back(uk);
            force.push_back(f);
        }
        curves.line(u, force, fmt::format("a = {:.2f}", a));
        curves.annotate(u_break, f_break, "primary breakage");
    }

    // 300 agglomerates: maximum force against mixing ratio, with the quadratic fit drawn in red.
    std::vector<double> a, fmax;
    for (int k = 0; k < 300; ++k) {
        a.push_back(g.uniform());
        fmax.push_back(12.0 - 14.0 * a.back() + 16.0 * a.back() * a.back() + 3.0 * (g.uniform() - 0.5));
    }
    auto& scatter = fig.at(0, 1);
    scatter.title("Maximum force").x_label("mixing ratio a").y_label("F_max / mN");
    scatter.scatter(a, fmax, "agglomerates", {.marker_radius = 3.0, .opacity = 0.8});
    const auto q = scatter.add_quadratic_fit(a, fmax, "quadratic fit");
    CHECK(q.c2 == Approx(16.0).margin(2.0));  // 300 points of noise +-1.5: the curvature is well determined

    // Mean with a band of one standard deviation.
    auto& band = fig.at(1, 0);
    band.title("Coordination number").x_label("mixing ratio a").y_label("mean coordination");
    std::vector<double> ab = range_of(21, 0.0, 0.05), mean, lo, hi, err;
    for (const double v : ab) {
        mean.push_back(4.0 + 2.0 * std::sin(3.0 * v));
        lo.push_back(mean.back() - 0.5 - v);
        hi.push_back(mean.back() + 0.5 + v);
        err.push_back(0.3);
    }
    band.band(ab, lo, hi, "+- 1 std").line(ab, mean, "mean");

    // Small values in scientific notation, error bars with square markers.
    auto& energy = fig.at(1, 1);
    energy.title("Breakage energy").x_label("mixing ratio a").y_label("E / (J/kg)");
    std::vector<double> e, e_err;
    for (const double v : ab) {
        e.push_back(2e-5 * (1.0 + v) + 2e-6 * (g.uniform() - 0.5));
        e_err.push_back(3e-6);
    }
    energy.error_bars(ab, e, e_err, "mean +- std", {.marker = agglo::io::marker_shape::square});

    const std::filesystem::path path = std::filesystem::temp_directory_path() / "agglo_plot_demo.png";
    fig.save(path);
    const std::string bytes = agglo::io::read_file(path);
    CHECK(bytes == fig.png());
    const decoded_png d = decode_png(bytes);
    CHECK(d.width == 1280);
    CHECK(d.height == 960);
}

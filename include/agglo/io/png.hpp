// PNG encoding of 8-bit RGB images with nothing but the standard library, so that a program can write its figures
// on a cluster node where no plotting tool or image library is installed. Follows the PNG specification (W3C PNG,
// 2nd edition / ISO/IEC 15948): colour type 2 (RGB), bit depth 8, no interlace, filter type 0 on every scanline,
// chunks with CRC-32 (ISO 3309 / ITU-T V.42 polynomial). The image data is one zlib stream (RFC 1950, with its
// Adler-32 trailer) whose deflate data (RFC 1951) is either
//   - png_compression::stored: uncompressed blocks of at most 65535 bytes (trivially decodable), or
//   - png_compression::fixed_huffman (default): one block with the fixed Huffman code over LZ77 matches found by a
//     hash chain in the 32 KiB window, which shrinks plots (large flat areas, repeated rows) by one to two orders
//     of magnitude.
// Public API:
//   rgb8                         one pixel colour
//   rgb_image(w, h, fill)        a w x h canvas, top row first; at(), set(), blend() (set/blend ignore pixels outside)
//   crc32(bytes, crc=0)          CRC-32 as in PNG/zlib/gzip; chainable: crc32(b, crc32(a)) == crc32(a + b)
//   adler32(bytes, adler=1)      Adler-32 as in zlib; chainable likewise
//   encode_png(image, mode)      the PNG file's bytes
//   save_png(path, image, mode)  encode and write atomically (agglo::io::write_file_atomically)
// Cost: O(pixels) for stored; O(pixels * chain depth) at worst for fixed_huffman (chain depth 32; a long match
// ends the search, so flat images cost a few operations per byte).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "agglo/core/error.hpp"
#include "agglo/io/atomic_file.hpp"

namespace agglo::io {

struct rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
    friend constexpr bool operator==(rgb8, rgb8) = default;
};

inline constexpr rgb8 white{255, 255, 255};
inline constexpr rgb8 black{0, 0, 0};

class rgb_image {
public:
    // Each side in [1, 16384] px, which bounds the canvas to 768 MiB.
    rgb_image(int width, int height, rgb8 fill = white) : width_(width), height_(height) {
        if (width < 1 || width > max_side) throw invalid_parameter("width", width, "[1, 16384]");
        if (height < 1 || height > max_side) throw invalid_parameter("height", height, "[1, 16384]");
        bytes_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
        for (std::size_t k = 0; k < bytes_.size(); k += 3) {
            bytes_[k] = fill.r;
            bytes_[k + 1] = fill.g;
            bytes_[k + 2] = fill.b;
        }
    }

    [[nodiscard]] int width() const noexcept { return width_; }
    [[nodiscard]] int height() const noexcept { return height_; }
    [[nodiscard]] bool contains(int x, int y) const noexcept { return x >= 0 && y >= 0 && x < width_ && y < height_; }

    [[nodiscard]] rgb8 at(int x, int y) const {
        if (!contains(x, y)) throw error("rgb_image::at: pixel outside the image");
        const std::size_t k = index(x, y);
        return {bytes_[k], bytes_[k + 1], bytes_[k + 2]};
    }

    void set(int x, int y, rgb8 c) noexcept {
        if (!contains(x, y)) return;
        const std::size_t k = index(x, y);
        bytes_[k] = c.r;
        bytes_[k + 1] = c.g;
        bytes_[k + 2] = c.b;
    }

    // Paints c over the pixel with opacity alpha in [0, 1] (clamped; NaN paints nothing).
    void blend(int x, int y, rgb8 c, double alpha) noexcept {
        if (!contains(x, y) || !(alpha > 0.0)) return;
        alpha = std::min(alpha, 1.0);
        const std::size_t k = index(x, y);
        const auto mix = [alpha](std::uint8_t under, std::uint8_t over) {
            return static_cast<std::uint8_t>(std::lround(under + alpha * (double(over) - double(under))));
        };
        bytes_[k] = mix(bytes_[k], c.r);
        bytes_[k + 1] = mix(bytes_[k + 1], c.g);
        bytes_[k + 2] = mix(bytes_[k + 2], c.b);
    }

    // Row-major R, G, B bytes, top row first: the PNG scanlines without their filter bytes.
    [[nodiscard]] const std::vector<std::uint8_t>& bytes() const noexcept { return bytes_; }

private:
    static constexpr int max_side = 16384;
    [[nodiscard]] std::size_t index(int x, int y) const noexcept {
        return (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)) * 3;
    }
    int width_, height_;
    std::vector<std::uint8_t> bytes_;
};

namespace detail {

inline constexpr std::array<std::uint32_t, 256> crc32_table = [] {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t n = 0; n < 256; ++n) {
        std::uint32_t c = n;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[n] = c;
    }
    return table;
}();

}  // namespace detail

[[nodiscard]] constexpr std::uint32_t crc32(std::string_view data, std::uint32_t crc = 0) noexcept {
    crc = ~crc;
    for (const char ch : data) crc = detail::crc32_table[(crc ^ static_cast<std::uint8_t>(ch)) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

[[nodiscard]] constexpr std::uint32_t adler32(std::string_view data, std::uint32_t adler = 1) noexcept {
    constexpr std::uint32_t modulus = 65521;
    // 5552 is the longest run of 0xFF bytes after which s2 still fits in 32 bits, so the modulo is taken per run.
    constexpr std::size_t run = 5552;
    std::uint32_t s1 = adler & 0xFFFFu, s2 = adler >> 16;
    for (std::size_t begin = 0; begin < data.size(); begin += run) {
        const std::size_t end = std::min(data.size(), begin + run);
        for (std::size_t k = begin; k < end; ++k) {
            s1 += static_cast<std::uint8_t>(data[k]);
            s2 += s1;
        }
        s1 %= modulus;
        s2 %= modulus;
    }
    return (s2 << 16) | s1;
}

enum class png_compression { stored, fixed_huffman };

namespace detail {

// Deflate's bit order: fields are packed from the least significant bit of each byte; Huffman codes are sent most
// significant bit first, hence reversed before packing.
class deflate_bit_writer {
public:
    explicit deflate_bit_writer(std::string& out) : out_(out) {}

    void bits(std::uint32_t value, int count) {
        buffer_ |= static_cast<std::uint64_t>(value) << filled_;
        filled_ += count;
        while (filled_ >= 8) {
            out_.push_back(static_cast<char>(buffer_ & 0xFFu));
            buffer_ >>= 8;
            filled_ -= 8;
        }
    }
    void huffman(std::uint32_t code, int length) {
        std::uint32_t reversed = 0;
        for (int k = 0; k < length; ++k) reversed |= ((code >> k) & 1u) << (length - 1 - k);
        bits(reversed, length);
    }
    void finish() {
        if (filled_ > 0) out_.push_back(static_cast<char>(buffer_ & 0xFFu));
        buffer_ = 0;
        filled_ = 0;
    }

private:
    std::string& out_;
    std::uint64_t buffer_ = 0;
    int filled_ = 0;
};

// RFC 1951 section 3.2.6: the fixed literal/length code.
inline void put_fixed_symbol(deflate_bit_writer& w, std::uint32_t symbol) {
    if (symbol < 144)
        w.huffman(0x30u + symbol, 8);
    else if (symbol < 256)
        w.huffman(0x190u + (symbol - 144), 9);
    else if (symbol < 280)
        w.huffman(symbol - 256, 7);
    else
        w.huffman(0xC0u + (symbol - 280), 8);
}

inline int floor_log2(std::uint32_t v) noexcept {
    int e = 0;
    while (v >>= 1) ++e;
    return e;
}

// Length 3..258 as symbol 257..285 plus extra bits. Lengths 3..10 have symbols of their own; beyond, each power of
// two is split into four symbols whose extra bits give the offset within the quarter; 258 has symbol 285.
inline void put_length(deflate_bit_writer& w, std::uint32_t length) {
    if (length <= 10) return put_fixed_symbol(w, 257 + (length - 3));
    if (length == 258) return put_fixed_symbol(w, 285);
    const std::uint32_t v = length - 3;
    const int e = floor_log2(v);
    const int extra = e - 2;
    const std::uint32_t quarter = (v >> extra) & 3u;
    put_fixed_symbol(w, 257 + 4 * static_cast<std::uint32_t>(e - 1) + quarter);
    w.bits(v - ((4u + quarter) << extra), extra);
}

// Distance 1..32768 as one of 30 five-bit codes plus extra bits, by the same halving scheme.
inline void put_distance(deflate_bit_writer& w, std::uint32_t distance) {
    const std::uint32_t v = distance - 1;
    if (v < 4) return w.huffman(v, 5);
    const int e = floor_log2(v);
    const int extra = e - 1;
    const std::uint32_t half = (v >> extra) & 1u;
    w.huffman(2 * static_cast<std::uint32_t>(e) + half, 5);
    w.bits(v - ((2u + half) << extra), extra);
}

inline void deflate_stored(std::string& out, std::string_view data) {
    constexpr std::size_t max_block = 65535;
    std::size_t pos = 0;
    do {
        const std::size_t len = std::min(max_block, data.size() - pos);
        const bool final_block = pos + len == data.size();
        out.push_back(static_cast<char>(final_block ? 1 : 0));  // BFINAL, BTYPE = 00, then padding to the byte
        const auto n = static_cast<std::uint16_t>(len);
        const auto complement = static_cast<std::uint16_t>(~n);
        out.push_back(static_cast<char>(n & 0xFFu));
        out.push_back(static_cast<char>(n >> 8));
        out.push_back(static_cast<char>(complement & 0xFFu));
        out.push_back(static_cast<char>(complement >> 8));
        out.append(data.substr(pos, len));
        pos += len;
    } while (pos < data.size());
}

inline void deflate_fixed_huffman(std::string& out, std::string_view data) {
    constexpr std::size_t window = 32768, min_match = 3, max_match = 258;
    constexpr int hash_bits = 15, max_chain = 32;
    const std::size_t n = data.size();
    const auto byte = [&](std::size_t k) { return static_cast<std::uint32_t>(static_cast<std::uint8_t>(data[k])); };
    const auto hash = [&](std::size_t k) {
        const std::uint32_t key = (byte(k) << 16) | (byte(k + 1) << 8) | byte(k + 2);
        return (key * 2654435761u) >> (32 - hash_bits);
    };
    std::vector<std::int64_t> head(std::size_t{1} << hash_bits, -1);
    std::vector<std::int64_t> previous(window, -1);  // ring buffer: chain link of position p at p % window
    const auto insert = [&](std::size_t k) {
        if (k + min_match > n) return;
        const std::uint32_t h = hash(k);
        previous[k % window] = head[h];
        head[h] = static_cast<std::int64_t>(k);
    };

    deflate_bit_writer w(out);
    w.bits(1, 1);  // BFINAL
    w.bits(1, 2);  // BTYPE = 01, fixed Huffman codes
    std::size_t pos = 0;
    while (pos < n) {
        std::size_t best_length = 0, best_distance = 0;
        if (pos + min_match <= n) {
            const std::size_t limit = std::min(max_match, n - pos);
            std::int64_t candidate = head[hash(pos)];
            for (int depth = 0; depth < max_chain && candidate >= 0; ++depth) {
                const auto c = static_cast<std::size_t>(candidate);
                if (pos - c > window) break;
                std::size_t length = 0;
                while (length < limit && data[c + length] == data[pos + length]) ++length;
                if (length > best_length) {
                    best_length = length;
                    best_distance = pos - c;
                    if (length == limit) break;
                }
                const std::int64_t next = previous[c % window];
                if (next >= candidate) break;  // the slot was reused by a newer position: the chain ends here
                candidate = next;
            }
        }
        if (best_length >= min_match) {
            put_length(w, static_cast<std::uint32_t>(best_length));
            put_distance(w, static_cast<std::uint32_t>(best_distance));
            for (std::size_t k = 0; k < best_length; ++k) insert(pos + k);
            pos += best_length;
        } else {
            put_fixed_symbol(w, byte(pos));
            insert(pos);
            ++pos;
        }
    }
    put_fixed_symbol(w, 256);
    w.finish();
}

inline void put_u32_be(std::string& out, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xFFu));
}

inline void put_chunk(std::string& out, std::string_view type, std::string_view payload) {
    put_u32_be(out, static_cast<std::uint32_t>(payload.size()));
    const std::size_t typed = out.size();
    out.append(type);
    out.append(payload);
    put_u32_be(out, crc32(std::string_view(out).substr(typed)));
}

}  // namespace detail

[[nodiscard]] inline std::string encode_png(const rgb_image& image,
                                            png_compression mode = png_compression::fixed_huffman) {
    const auto w = static_cast<std::size_t>(image.width()), h = static_cast<std::size_t>(image.height());
    std::string scanlines;
    scanlines.reserve(h * (1 + 3 * w));
    const auto* pixels = reinterpret_cast<const char*>(image.bytes().data());
    for (std::size_t y = 0; y < h; ++y) {
        scanlines.push_back('\0');  // filter type 0 (None)
        scanlines.append(pixels + y * 3 * w, 3 * w);
    }

    std::string zlib;
    zlib.push_back(static_cast<char>(0x78));  // CM = 8 (deflate), CINFO = 7 (32 KiB window)
    zlib.push_back(static_cast<char>(0x01));  // FLEVEL 0, no preset dictionary; 0x7801 is a multiple of 31
    if (mode == png_compression::stored)
        detail::deflate_stored(zlib, scanlines);
    else
        detail::deflate_fixed_huffman(zlib, scanlines);
    detail::put_u32_be(zlib, adler32(scanlines));

    std::string png("\x89PNG\r\n\x1a\n", 8);
    std::string header;
    detail::put_u32_be(header, static_cast<std::uint32_t>(w));
    detail::put_u32_be(header, static_cast<std::uint32_t>(h));
    header += std::string("\x08\x02\x00\x00\x00", 5);  // depth 8, RGB, deflate, adaptive filtering, no interlace
    detail::put_chunk(png, "IHDR", header);
    // Readers stream IDAT chunk by chunk; 256 KiB keeps each one modest.
    constexpr std::size_t idat_size = std::size_t{1} << 18;
    for (std::size_t pos = 0; pos < zlib.size(); pos += idat_size)
        detail::put_chunk(png, "IDAT", std::string_view(zlib).substr(pos, idat_size));
    detail::put_chunk(png, "IEND", {});
    return png;
}

inline void save_png(const std::filesystem::path& path, const rgb_image& image,
                     png_compression mode = png_compression::fixed_huffman) {
    write_file_atomically(path, encode_png(image, mode));
}

}  // namespace agglo::io

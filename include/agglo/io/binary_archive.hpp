// Binary archives for checkpoints: a writer that appends values to a byte string and a reader that takes them back
// in the same order, for values that can be copied as bytes (see bitwise_archivable_v), std::vector and C arrays of them, and types
// with a serialize() member. A type makes itself
// archivable with a member `template <class Archive> void serialize(Archive& a) { a(member, ...); }`, used by both
// directions. The reader checks every length against what is left, so a truncated or foreign file is an error, not
// undefined behaviour. Byte order and layout are the machine's: a checkpoint resumes on the build that wrote it.
// Cost: a copy of each value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "agglo/core/error.hpp"

namespace agglo::io {

// Values copied as bytes: trivially copyable ones, and standard-layout, trivially destructible ones such as Eigen's
// fixed-size vectors, which hold their coefficients in place but declare their own copy constructors.
template <class T>
inline constexpr bool bitwise_archivable_v =
    std::is_trivially_copyable_v<T> || (std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>);

class binary_writer {
public:
    template <class... T>
    void operator()(const T&... values) {
        (put(values), ...);
    }
    [[nodiscard]] const std::string& bytes() const noexcept { return bytes_; }

private:
    template <class T>
    void put(const T& value) {
        if constexpr (requires { const_cast<T&>(value).serialize(*this); }) {
            const_cast<T&>(value).serialize(*this);
        } else if constexpr (std::is_array_v<T>) {
            for (const auto& element : value) put(element);
        } else {
            static_assert(bitwise_archivable_v<T>, "binary_writer: give this type a serialize() member");
            bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
        }
    }
    template <class T>
    void put(const std::vector<T>& values) {
        put(static_cast<std::uint64_t>(values.size()));
        if constexpr (bitwise_archivable_v<T> && !requires(T& t) { t.serialize(std::declval<binary_writer&>()); }) {
            bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
        } else {
            for (const T& v : values) put(v);
        }
    }
    std::string bytes_;
};

class binary_reader {
public:
    explicit binary_reader(std::string_view bytes) : bytes_(bytes) {}

    template <class... T>
    void operator()(T&... values) {
        (get(values), ...);
    }
    [[nodiscard]] bool at_end() const noexcept { return position_ == bytes_.size(); }

private:
    void need(std::size_t n) const {
        if (n > bytes_.size() - position_) throw error("checkpoint is truncated or was written by another version");
    }
    template <class T>
    void get(T& value) {
        if constexpr (requires { value.serialize(*this); }) {
            value.serialize(*this);
        } else if constexpr (std::is_array_v<T>) {
            for (auto& element : value) get(element);
        } else {
            static_assert(bitwise_archivable_v<T>, "binary_reader: give this type a serialize() member");
            need(sizeof(T));
            std::memcpy(static_cast<void*>(&value), bytes_.data() + position_, sizeof(T));
            position_ += sizeof(T);
        }
    }
    template <class T>
    void get(std::vector<T>& values) {
        std::uint64_t n = 0;
        get(n);
        if constexpr (bitwise_archivable_v<T> && !requires(T& t) { t.serialize(std::declval<binary_reader&>()); }) {
            if (n > (bytes_.size() - position_) / sizeof(T)) need(bytes_.size());
            values.resize(static_cast<std::size_t>(n));
            // An empty vector's data() may be null, which memcpy may not be given even for no bytes.
            if (n > 0) std::memcpy(static_cast<void*>(values.data()), bytes_.data() + position_, values.size() * sizeof(T));
            position_ += values.size() * sizeof(T);
        } else {
            if (n > bytes_.size() - position_) need(bytes_.size());
            if constexpr (std::is_default_constructible_v<T>) {
                values.resize(static_cast<std::size_t>(n));
            } else if (values.size() != n) {
                // Objects without a default constructor are read into the ones already there.
                throw error("checkpoint holds " + std::to_string(n) + " objects where " +
                            std::to_string(values.size()) + " exist");
            }
            for (T& v : values) get(v);
        }
    }
    std::string_view bytes_;
    std::size_t position_ = 0;
};

}  // namespace agglo::io

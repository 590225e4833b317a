// SPDX-License-Identifier: MIT
// A byte archive of solver state, for checkpoints: plain values, vectors and Eigen matrices in
// host byte order, each vector preceded by its length. The same `serialize(archive)` member lists
// the fields for writing and reading, so the two cannot drift apart. The checkpoint file around it
// (header, checksum, atomic write) is io's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "core/errors.h"

namespace cratersim::sim {

/// Appends values to a byte buffer.
class StateWriter {
public:
    explicit StateWriter(std::vector<std::byte>& out) : out_(out) {}
    static constexpr bool kReading = false;

    template <class T>
    void value(const T& v)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        bytes(&v, sizeof v);
    }
    template <class T>
    void vector(const std::vector<T>& v)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        value(static_cast<std::uint64_t>(v.size()));
        bytes(v.data(), v.size() * sizeof(T));
    }
    void matrix(const Eigen::Matrix3Xd& m)
    {
        value(static_cast<std::uint64_t>(m.cols()));
        bytes(m.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
    }
    void string(const std::string& s)
    {
        value(static_cast<std::uint64_t>(s.size()));
        bytes(s.data(), s.size());
    }
    /// A marker that the reader checks: catches a field list that differs between versions.
    void tag(std::uint32_t t) { value(t); }

private:
    void bytes(const void* p, std::size_t n)
    {
        const auto* b = static_cast<const std::byte*>(p);
        out_.insert(out_.end(), b, b + n);
    }
    std::vector<std::byte>& out_;
};

/// Reads what StateWriter wrote. Every read is bounds-checked.
/// \throws InputError("<what>: ...") when the data ends early or a tag does not match.
class StateReader {
public:
    StateReader(const std::byte* data, std::size_t size, std::string what)
        : p_(data), end_(data + size), what_(std::move(what))
    {
    }
    static constexpr bool kReading = true;

    template <class T>
    void value(T& v)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        bytes(&v, sizeof v);
    }
    template <class T>
    void vector(std::vector<T>& v)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        const std::size_t n = length(sizeof(T));
        v.resize(n);
        bytes(v.data(), n * sizeof(T));
    }
    void matrix(Eigen::Matrix3Xd& m)
    {
        const std::size_t n = length(3 * sizeof(double));
        m.resize(3, static_cast<Eigen::Index>(n));
        bytes(m.data(), n * 3 * sizeof(double));
    }
    void string(std::string& s)
    {
        const std::size_t n = length(1);
        s.resize(n);
        bytes(s.data(), n);
    }
    void tag(std::uint32_t expected)
    {
        std::uint32_t t = 0;
        value(t);
        if (t != expected)
            throw InputError(what_ +
                             ": state layout does not match this program (section tag): written by another version "
                             "of cratersim, whose state this one cannot read");
    }
    std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

private:
    std::size_t length(std::size_t element_bytes)
    {
        std::uint64_t n = 0;
        value(n);
        if (element_bytes > 0 && n > remaining() / element_bytes) throw InputError(what_ + ": state is truncated");
        return static_cast<std::size_t>(n);
    }
    void bytes(void* out, std::size_t n)
    {
        if (n > remaining()) throw InputError(what_ + ": state is truncated");
        if (n > 0) std::memcpy(out, p_, n);
        p_ += n;
    }
    const std::byte* p_;
    const std::byte* end_;
    std::string what_;
};

}  // namespace cratersim::sim

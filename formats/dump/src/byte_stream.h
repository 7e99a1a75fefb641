// SPDX-License-Identifier: Apache-2.0
// Little-endian encoding helpers for the dump container. Private to kiln_dump.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::formats::detail {

static_assert(std::endian::native == std::endian::little,
              "kiln dumps are little-endian; a big-endian port must byte-swap here");

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::byte>& out) : out_(out) {}

  template <class T>
  void put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    out_.insert(out_.end(), p, p + sizeof(T));
  }
  void putBytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::byte*>(data);
    out_.insert(out_.end(), p, p + size);
  }
  void putString(std::string_view s) {
    put(static_cast<std::uint32_t>(s.size()));
    putBytes(s.data(), s.size());
  }
  std::size_t size() const { return out_.size(); }
  // Overwrites a value written earlier (lengths known only afterwards).
  template <class T>
  void patch(std::size_t offset, T value) {
    std::memcpy(out_.data() + offset, &value, sizeof(T));
  }

 private:
  std::vector<std::byte>& out_;
};

// Bounds-checked reader: every failure names the source and the byte offset.
class ByteReader {
 public:
  ByteReader(const std::byte* data, std::size_t size, std::size_t baseOffset,
             const std::string& source)
      : data_(data), size_(size), base_(baseOffset), source_(source) {}

  template <class T>
  T get(std::string_view what) {
    require(sizeof(T), what);
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  const std::byte* getBytes(std::size_t size, std::string_view what) {
    require(size, what);
    const std::byte* p = data_ + pos_;
    pos_ += size;
    return p;
  }
  std::string getString(std::string_view what, std::uint32_t maxLength = 4096) {
    const auto length = get<std::uint32_t>(what);
    if (length > maxLength) fail(fmt::format("{} has length {}; expected at most {}", what, length, maxLength));
    const std::byte* p = getBytes(length, what);
    return std::string(reinterpret_cast<const char*>(p), length);
  }
  std::span<const std::byte> getSpan(std::size_t size, std::string_view what) { return {getBytes(size, what), size}; }
  std::size_t offset() const { return base_ + pos_; }
  std::size_t remaining() const { return size_ - pos_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError(fmt::format("{}: offset {}: {}", source_, offset(), what));
  }

 private:
  void require(std::size_t n, std::string_view what) const {
    if (n > size_ - pos_)
      fail(fmt::format("{} needs {} bytes but only {} remain (truncated?)", what, n, size_ - pos_));
  }

  const std::byte* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::size_t base_;
  const std::string& source_;
};

}  // namespace kiln::formats::detail

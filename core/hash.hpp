#pragma once
/// \file hash.hpp
/// 64-bit FNV-1a: stable content hashes for cache keys, file names and ids (not for security).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>

#include "core/geometry.hpp"

namespace vgrade {

inline constexpr std::uint64_t kFnv1a64Offset = 14695981039346656037ull;

/// FNV-1a of `n` bytes at `data`, continuing from `h` (chain calls to hash several pieces).
/// Named apart from the string overload: `fnv1a64("text", h)` must not read h bytes.
inline std::uint64_t fnv1a64_bytes(const void* data, std::size_t n,
                                   std::uint64_t h = kFnv1a64Offset) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

inline std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnv1a64Offset) {
  return fnv1a64_bytes(bytes.data(), bytes.size(), h);
}

/// `v` as 16 lower-case hex digits.
inline std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// The seed of a second, independent FNV-1a hash (two together make collisions negligible).
inline constexpr std::uint64_t kFnv1aSecondSeed = 0x9e3779b97f4a7c15ull;

/// Bytes that identify a computation's inputs (a cache key). Each spec type writes its own
/// key next to its definition (`append_key(KeyWriter&, const Spec&)`), so a member added to
/// a spec cannot be forgotten by a key kept elsewhere.
class KeyWriter {
 public:
  void bytes(const void* p, std::size_t n) { key_.append(static_cast<const char*>(p), n); }
  void number(double v) { bytes(&v, sizeof v); }
  void count(std::uint64_t v) { bytes(&v, sizeof v); }
  void flag(bool b) { key_ += b ? '1' : '0'; }
  void tag(char c) { key_ += c; }
  /// Length-prefixed, so ("ab", "c") and ("a", "bc") differ.
  void text(std::string_view s) {
    count(s.size());
    key_ += s;
  }
  void vec(const Vec3& v) {
    number(v.x);
    number(v.y);
    number(v.z);
  }
  const std::string& str() const { return key_; }
  std::string release() { return std::move(key_); }

 private:
  std::string key_;
};

}  // namespace vgrade

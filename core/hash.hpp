#pragma once
/// \file hash.hpp
/// 64-bit FNV-1a: stable content hashes for cache keys, file names and ids (not for security).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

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

}  // namespace vgrade

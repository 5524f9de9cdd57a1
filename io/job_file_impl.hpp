#pragma once
/// \file job_file_impl.hpp
/// Internal to io/job_file*.cpp: typed access to the parsed job JSON with a JSON path (and a
/// line) in every error, and the readers of the job's sections. Includes nlohmann, so only
/// .cpp files include it.

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/gcode_values.hpp"
#include "io/job_file.hpp"
#include "io/json_checks.hpp"
#include "io/settings_reader.hpp"

namespace vgrade::io::job_file_impl {

using namespace json_checks;

// Letters, digits and _, not starting with a digit, at most 64 characters.
bool is_identifier(std::string_view s);

// "line L, column C" of byte `offset` in `text`.
std::string line_column_text(std::string_view text, std::size_t offset);

// ---------------------------------------------------------------------------------------------
// Pre-scan: nesting depth and duplicate keys, before nlohmann builds the document, and where
// each key and array element starts (so later errors can name a line). JSON itself is checked by
// nlohmann afterwards, so this scanner is lenient about everything else.

using PositionMap = std::map<std::string, std::size_t>;  // JSON path → byte offset

// Also throws InputError for nesting deeper than `max_depth`, an object with more than
// `max_object_keys` keys (before nlohmann inserts them one linear search each) and keys repeated
// in an object as written (spelt with escapes, they are caught by parse_json_limited).
PositionMap prescan(std::string_view text, const std::string& source, int max_depth,
                    std::size_t max_object_keys);

// ---------------------------------------------------------------------------------------------
// Typed access with JSON paths in every error.

struct Context {
  std::string source;
  std::filesystem::path folder;
  JobParseOptions options;
  std::string_view text;
  const PositionMap* positions = nullptr;

  /// " (line L, column C)" of `path` or of its nearest ancestor found in the text, or "".
  std::string place(const std::string& path) const;
  /// Throws InputError(source, path, message + place(path)).
  [[noreturn]] void fail(const std::string& path, const std::string& message) const;
};

inline std::string child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}
inline std::string element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

double number_at(const Context& ctx, const Json& j, const std::string& path, Range range);
int integer_at(const Context& ctx, const Json& j, const std::string& path, int lo, int hi);
Vec3 vec3_at(const Context& ctx, const Json& j, const std::string& path, bool nonzero,
             double limit = 1e6);

/// An object whose keys are checked against an allowed list on construction.
class ObjectReader {
 public:
  ObjectReader(const Context& ctx, const Json& j, std::string path,
               std::vector<std::string> allowed, const std::string& what = "an object")
      : ctx_(ctx), j_(j), path_(std::move(path)) {
    if (!j.is_object()) ctx.fail(path_, "expected " + what + ", got " + type_phrase(j));
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
        ctx.fail(child(path_, it.key()), "unknown key" + did_you_mean(it.key(), allowed) +
                                             "; allowed here: " + join(allowed));
    }
  }

  const std::string& path() const { return path_; }
  std::string at(std::string_view key) const { return child(path_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }
  const Json& get(const std::string& key) const { return j_.at(key); }
  const Json& required(const std::string& key) const {
    if (!has(key)) ctx_.fail(at(key), "missing (required)");
    return get(key);
  }

  double number(const std::string& key, double fallback, Range range) const {
    return has(key) ? number_at(ctx_, get(key), at(key), range) : fallback;
  }
  double required_number(const std::string& key, Range range) const {
    return number_at(ctx_, required(key), at(key), range);
  }
  std::optional<double> optional_number(const std::string& key, Range range) const {
    if (!has(key)) return std::nullopt;
    return number_at(ctx_, get(key), at(key), range);
  }
  int integer(const std::string& key, int fallback, int lo, int hi) const {
    return has(key) ? integer_at(ctx_, get(key), at(key), lo, hi) : fallback;
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    const Json& v = get(key);
    if (!v.is_boolean()) ctx_.fail(at(key), "expected true or false, got " + type_phrase(v));
    return v.get<bool>();
  }
  std::string string(const std::string& key, const std::string& fallback,
                     std::size_t max_length = 4096) const {
    if (!has(key)) return fallback;
    const Json& v = get(key);
    if (!v.is_string()) ctx_.fail(at(key), "expected a string, got " + type_phrase(v));
    std::string s = v.get<std::string>();
    if (s.size() > max_length)
      ctx_.fail(at(key), "longer than " + std::to_string(max_length) + " characters");
    return s;
  }
  std::string required_string(const std::string& key, std::size_t max_length = 4096) const {
    required(key);
    std::string s = string(key, "", max_length);
    if (s.empty()) ctx_.fail(at(key), "must not be empty");
    return s;
  }
  Vec3 vec3(const std::string& key, Vec3 fallback, bool nonzero = false) const {
    return has(key) ? vec3_at(ctx_, get(key), at(key), nonzero) : fallback;
  }

  /// One of `names` (index-aligned with `values`).
  template <class E>
  E choice(const std::string& key, E fallback,
           std::initializer_list<std::pair<const char*, E>> table) const {
    if (!has(key)) return fallback;
    const Json& v = get(key);
    std::vector<std::string> names;
    for (const auto& [n, e] : table) names.emplace_back(n);
    if (!v.is_string())
      ctx_.fail(at(key), "expected one of " + join(names, " | ") + ", got " + type_phrase(v));
    const std::string s = v.get<std::string>();
    for (const auto& [n, e] : table)
      if (s == n) return e;
    ctx_.fail(at(key),
              in_quotes(s) + " is not one of " + join(names, " | ") + did_you_mean(s, names));
  }

 private:
  const Context& ctx_;
  const Json& j_;
  std::string path_;
};

// `file` relative to the job's folder; with JobParseOptions::check_files_exist it must exist.
std::filesystem::path resolve_file(const Context& ctx, const std::string& path,
                                   const std::string& file);

// Reports the settings reader's errors through ctx.fail (so they name a line).
SettingFail fail_with_place(const Context& ctx);

struct PartNames {
  std::vector<std::string> names;
  bool contains(const std::string& n) const {
    return std::find(names.begin(), names.end(), n) != names.end();
  }
};

// ---------------------------------------------------------------------------------------------
// Sections (job_file_parts.cpp, job_file_channels.cpp)

PartTransform parse_transform(const Context& ctx, const Json& j, const std::string& path);
// Also checks the parts' references to each other (parent, place.onto), parent cycles and that
// there is exactly one build part.
std::vector<Part> parse_parts(const Context& ctx, const Json& j);
/// A number of the job that is a channel's value as written (its nominal, a region's value, a
/// ramp's ends, an image's black and white values), for the range and number-format checks.
struct ChannelConstant {
  std::size_t channel = 0;  ///< index in Job::channels
  std::string path;         ///< JSON path
  double value = 0.0;
};

// Also fills `ranges` (every channel, declared or default) and `constants`.
std::vector<fields::ChannelSpec> parse_channels(const Context& ctx, const Json& j,
                                                const PartNames& parts, ChannelRanges& ranges,
                                                std::vector<ChannelConstant>& constants);

}  // namespace vgrade::io::job_file_impl

#include "io/job_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "core/error.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::io {

namespace {

using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// Small helpers

std::string format_number(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// The closest candidate within a small edit distance, or "".
std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string n = nearest(word, candidates);
  return n.empty() ? std::string() : " (did you mean " + in_quotes(n) + "?)";
}

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string s;
  for (const std::string& i : items) {
    if (!s.empty()) s += sep;
    s += i;
  }
  return s;
}

std::string type_phrase(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

bool is_identifier(std::string_view s) {
  if (s.empty() || s.size() > 64) return false;
  auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(s[0])) return false;
  return std::all_of(s.begin(), s.end(),
                     [&](char c) { return alpha(c) || (c >= '0' && c <= '9'); });
}

std::pair<std::size_t, std::size_t> line_column(std::string_view text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

std::string line_column_text(std::string_view text, std::size_t offset) {
  const auto [line, column] = line_column(text, offset);
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// ---------------------------------------------------------------------------------------------
// Pre-scan: nesting depth and duplicate keys, before nlohmann builds the document, and where
// each key and array element starts (so later errors can name a line). JSON itself is checked by
// nlohmann afterwards, so this scanner is lenient about everything else.

using PositionMap = std::map<std::string, std::size_t>;  // JSON path → byte offset

PositionMap prescan(std::string_view text, const std::string& source, int max_depth) {
  constexpr std::size_t kMaxPositions = 200000;  // beyond this, errors name no line
  struct Frame {
    bool object = false;
    std::set<std::string> keys;
    std::string key;
    long index = 0;
    bool element_seen = false;  // arrays: the current element's first character was recorded
  };
  PositionMap positions;
  std::vector<Frame> stack;
  auto path_of = [&](std::size_t frames) {
    std::string p;
    for (std::size_t f = 0; f < frames; ++f) {
      if (stack[f].object) {
        if (!p.empty()) p += '.';
        p += stack[f].key;
      } else {
        p += "[" + std::to_string(stack[f].index) + "]";
      }
    }
    return p;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    if (!stack.empty() && !stack.back().object && !stack.back().element_seen && c != ',' &&
        c != ']') {
      stack.back().element_seen = true;
      if (positions.size() < kMaxPositions) positions.emplace(path_of(stack.size()), i);
    }
    if (c == '"') {
      const std::size_t start = i + 1;
      std::size_t j = start;
      while (j < text.size() && text[j] != '"') j += (text[j] == '\\') ? 2 : 1;
      if (j >= text.size()) return positions;  // unterminated: nlohmann reports it
      std::string s(text.substr(start, j - start));
      std::size_t k = j + 1;
      while (k < text.size() &&
             (text[k] == ' ' || text[k] == '\t' || text[k] == '\n' || text[k] == '\r'))
        ++k;
      if (!stack.empty() && stack.back().object && k < text.size() && text[k] == ':') {
        Frame& top = stack.back();
        top.key = s;
        if (!top.keys.insert(s).second)
          throw InputError(
              source, path_of(stack.size()),
              "key appears twice in the same object (" + line_column_text(text, i) + ")");
        if (positions.size() < kMaxPositions) positions.emplace(path_of(stack.size()), i);
      }
      i = j;
    } else if (c == '{' || c == '[') {
      if (static_cast<int>(stack.size()) >= max_depth)
        throw InputError(source, line_column_text(text, i),
                         "nesting deeper than " + std::to_string(max_depth) + " levels");
      Frame f;
      f.object = (c == '{');
      stack.push_back(std::move(f));
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      if (!stack.empty() && !stack.back().object) {
        ++stack.back().index;
        stack.back().element_seen = false;
      }
    }
  }
  return positions;
}

// ---------------------------------------------------------------------------------------------
// Typed access with JSON paths in every error.

struct Context {
  std::string source;
  std::filesystem::path folder;
  JobParseOptions options;
  std::string_view text;
  const PositionMap* positions = nullptr;

  /// Throws InputError(source, path, message + " (line L, column C)"), the place being that of
  /// `path` or of its nearest ancestor found in the text.
  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    std::string where;
    if (positions) {
      std::string p = path;
      while (!p.empty()) {
        if (const auto it = positions->find(p); it != positions->end()) {
          where = " (" + line_column_text(text, it->second) + ")";
          break;
        }
        const std::size_t cut = p.find_last_of(".[");
        p = cut == std::string::npos ? std::string() : p.substr(0, cut);
      }
    }
    throw InputError(source, path, message + where);
  }
};

std::string child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}
std::string element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

/// Numeric range check. Bounds are inclusive unless the *_open flag is set.
struct Range {
  double lo = -1e9;
  double hi = 1e9;
  bool lo_open = false;
  bool hi_open = false;

  static Range positive(double hi = 1e9) { return {0.0, hi, true, false}; }
  static Range non_negative(double hi = 1e9) { return {0.0, hi, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  /// Names the whole interval when it is a natural one ([0, 1], [-360, 360]); for wide
  /// sanity bounds only the side that `v` violates.
  std::string describe(double v) const {
    const std::string low = std::string(lo_open ? "> " : ">= ") + format_number(lo);
    const std::string high = std::string(hi_open ? "< " : "<= ") + format_number(hi);
    if (hi - lo <= 1000)
      return std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
             format_number(hi) + (hi_open ? ")" : "]");
    return "must be " + ((lo_open ? v <= lo : v < lo) ? low : high);
  }
};

double number_at(const Context& ctx, const Json& j, const std::string& path, Range range) {
  if (!j.is_number()) ctx.fail(path, "expected a number, got " + type_phrase(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) ctx.fail(path, "must be a finite number");
  if (!range.contains(v)) ctx.fail(path, range.describe(v) + ", got " + format_number(v));
  return v;
}

int integer_at(const Context& ctx, const Json& j, const std::string& path, int lo, int hi) {
  if (!j.is_number()) ctx.fail(path, "expected an integer, got " + type_phrase(j));
  const double v = j.get<double>();
  if (!std::isfinite(v) || v != std::floor(v))
    ctx.fail(path, "expected an integer, got " + format_number(v));
  if (v < lo || v > hi)
    ctx.fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                       format_number(v));
  return static_cast<int>(v);
}

Vec3 vec3_at(const Context& ctx, const Json& j, const std::string& path, bool nonzero,
             double limit = 1e6) {
  if (!j.is_array() || j.size() != 3)
    ctx.fail(path, "expected an array of 3 numbers [x, y, z], got " +
                       (j.is_array() ? "an array of " + std::to_string(j.size()) : type_phrase(j)));
  Vec3 v;
  v.x = number_at(ctx, j[0], element(path, 0), Range::closed(-limit, limit));
  v.y = number_at(ctx, j[1], element(path, 1), Range::closed(-limit, limit));
  v.z = number_at(ctx, j[2], element(path, 2), Range::closed(-limit, limit));
  if (nonzero && length(v) < 1e-12) ctx.fail(path, "must not be the zero vector");
  return v;
}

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

std::filesystem::path resolve_file(const Context& ctx, const std::string& path,
                                   const std::string& file) {
  std::filesystem::path p(file);
  if (p.is_relative()) p = ctx.folder / p;
  p = p.lexically_normal();
  if (ctx.options.check_files_exist) {
    std::error_code ec;
    if (!std::filesystem::exists(p, ec)) ctx.fail(path, "file not found: " + p.string());
    if (!std::filesystem::is_regular_file(p, ec)) ctx.fail(path, "not a file: " + p.string());
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Sections

PartTransform parse_transform(const Context& ctx, const Json& j, const std::string& path) {
  ObjectReader r(ctx, j, path, {"translate", "rotate", "rotate_deg", "scale"});
  PartTransform t;
  t.translate_mm = r.vec3("translate", {});
  if (r.has("rotate") && r.has("rotate_deg"))
    ctx.fail(r.at("rotate_deg"), "use either rotate or rotate_deg, not both");
  if (r.has("rotate")) {
    const Json& list = r.get("rotate");
    if (!list.is_array())
      ctx.fail(r.at("rotate"), "expected an array of {axis, deg}, got " + type_phrase(list));
    if (list.size() > 64) ctx.fail(r.at("rotate"), "more than 64 rotations");
    for (std::size_t i = 0; i < list.size(); ++i) {
      ObjectReader rr(ctx, list[i], element(r.at("rotate"), i), {"axis", "deg"});
      AxisRotation rot;
      rot.axis = vec3_at(ctx, rr.required("axis"), rr.at("axis"), true);
      rot.deg = rr.required_number("deg", Range::closed(-36000, 36000));
      t.rotations.push_back(rot);
    }
  }
  if (r.has("rotate_deg")) {
    const Vec3 xyz = vec3_at(ctx, r.get("rotate_deg"), r.at("rotate_deg"), false, 36000);
    t.rotations = {{{1, 0, 0}, xyz.x}, {{0, 1, 0}, xyz.y}, {{0, 0, 1}, xyz.z}};
  }
  if (r.has("scale")) {
    const Json& s = r.get("scale");
    const Range range{0.0, 1e6, true, false};
    if (s.is_number()) {
      const double f = number_at(ctx, s, r.at("scale"), range);
      t.scale = {f, f, f};
    } else if (s.is_array()) {
      t.scale = vec3_at(ctx, s, r.at("scale"), false);
      for (int i = 0; i < 3; ++i) number_at(ctx, s[i], element(r.at("scale"), i), range);
    } else {
      ctx.fail(r.at("scale"), "expected a number or [sx, sy, sz], got " + type_phrase(s));
    }
  }
  return t;
}

std::optional<Placement> parse_place(const Context& ctx, const Json& j, const std::string& path) {
  ObjectReader r(ctx, j, path, {"onto", "point", "ray", "embed_depth_mm"});
  Placement p;
  p.onto = r.required_string("onto");
  if (r.has("point") == r.has("ray")) ctx.fail(path, "give exactly one of point or ray");
  if (r.has("point")) p.point = r.vec3("point", {});
  if (r.has("ray")) {
    ObjectReader ray(ctx, r.get("ray"), r.at("ray"), {"origin", "direction"});
    p.ray_origin = vec3_at(ctx, ray.required("origin"), ray.at("origin"), false);
    p.ray_direction =
        normalized(vec3_at(ctx, ray.required("direction"), ray.at("direction"), true));
  }
  p.embed_depth_mm = r.number("embed_depth_mm", 0.0, Range::non_negative(1e4));
  return p;
}

RegionOverrides parse_overrides(const Context& ctx, const Json& j, const std::string& path) {
  ObjectReader r(ctx, j, path, {"infill_density", "infill_angle_deg", "perimeters", "infill"});
  RegionOverrides o;
  o.infill_density = r.optional_number("infill_density", Range::closed(0, 1));
  o.infill_angle_deg = r.optional_number("infill_angle_deg", Range::closed(-360, 360));
  if (r.has("perimeters")) o.perimeters = r.integer("perimeters", 0, 0, 100);
  if (r.has("infill")) o.infill = r.boolean("infill", true);
  return o;
}

std::vector<Part> parse_parts(const Context& ctx, const Json& j) {
  const std::string path = "parts";
  if (!j.is_array()) ctx.fail(path, "expected an array of parts, got " + type_phrase(j));
  if (j.empty()) ctx.fail(path, "needs at least one part (the build part)");
  if (j.size() > 1000) ctx.fail(path, "more than 1000 parts");
  std::vector<Part> parts;
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string p = element(path, i);
    ObjectReader r(ctx, j[i], p,
                   {"name", "role", "mesh", "transform", "parent", "place", "settings",
                    "voxel_mm"});
    Part part;
    part.name = r.required_string("name", 64);
    if (!is_identifier(part.name))
      ctx.fail(r.at("name"), in_quotes(part.name) +
                                 " is not a valid part name (letters, digits and _, not starting "
                                 "with a digit; expressions refer to it as d_<name>)");
    if (auto [it, fresh] = index_of.emplace(part.name, i); !fresh)
      ctx.fail(r.at("name"), in_quotes(part.name) + " is already the name of parts[" +
                                 std::to_string(it->second) + "]");
    r.required("role");
    part.role = r.choice("role", PartRole::Build,
                         {{"build", PartRole::Build},
                          {"settings", PartRole::Settings},
                          {"child", PartRole::Child},
                          {"clipping", PartRole::Clipping}});
    part.mesh = resolve_file(ctx, r.at("mesh"), r.required_string("mesh"));
    if (r.has("transform"))
      part.transform = parse_transform(ctx, r.get("transform"), r.at("transform"));
    part.parent = r.string("parent", "", 64);
    if (r.has("parent") && part.parent.empty()) ctx.fail(r.at("parent"), "must not be empty");
    if (r.has("place")) {
      if (part.role == PartRole::Build)
        ctx.fail(r.at("place"), "the build part cannot be placed onto another part");
      part.place = parse_place(ctx, r.get("place"), r.at("place"));
    }
    if (r.has("voxel_mm")) part.voxel_mm = r.number("voxel_mm", 0.0, Range::closed(0.001, 100));
    if (r.has("settings")) {
      if (part.role != PartRole::Settings)
        ctx.fail(r.at("settings"), "only parts with role \"settings\" take region settings");
      part.settings = parse_overrides(ctx, r.get("settings"), r.at("settings"));
    }
    parts.push_back(std::move(part));
  }

  std::vector<std::string> names;
  for (const Part& part : parts) names.push_back(part.name);
  auto check_reference = [&](const std::string& where, const std::string& name,
                             const std::string& self) {
    if (name == self) ctx.fail(where, "a part cannot refer to itself");
    if (!index_of.count(name))
      ctx.fail(where, "no part is named " + in_quotes(name) + did_you_mean(name, names) +
                          "; parts: " + join(names));
  };
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!parts[i].parent.empty())
      check_reference(element(path, i) + ".parent", parts[i].parent, parts[i].name);
    if (parts[i].place)
      check_reference(element(path, i) + ".place.onto", parts[i].place->onto, parts[i].name);
  }
  // Parent cycles: follow each chain; a chain longer than the part count revisits a part.
  for (std::size_t i = 0; i < parts.size(); ++i) {
    std::vector<std::string> chain{parts[i].name};
    std::size_t k = i;
    while (!parts[k].parent.empty()) {
      k = index_of.at(parts[k].parent);
      chain.push_back(parts[k].name);
      if (k == i) ctx.fail(element(path, i) + ".parent", "parent cycle: " + join(chain, " -> "));
      if (chain.size() > parts.size() + 1) break;  // cycle not through i: reported at its member
    }
  }
  const auto builds = std::count_if(parts.begin(), parts.end(),
                                    [](const Part& p) { return p.role == PartRole::Build; });
  if (builds != 1)
    ctx.fail(path, "exactly one part must have role \"build\", found " + std::to_string(builds) +
                       " (the others are \"settings\", \"child\" or \"clipping\")");
  return parts;
}

ProcessSettings parse_process(const Context& ctx, const Json& j) {
  ObjectReader r(
      ctx, j, "process",
      {"layer_height_mm", "first_layer_height_mm", "bead_width_mm", "perimeters", "infill_density",
       "infill_angle_deg", "infill_pattern", "top_solid_layers", "bottom_solid_layers", "speeds",
       "slicing_direction", "min_segment_mm", "lead_mm", "latency_s", "setpoint_ramp_mm"});
  ProcessSettings p;
  p.layer_height_mm = r.number("layer_height_mm", p.layer_height_mm, Range::positive(100));
  p.first_layer_height_mm = r.optional_number("first_layer_height_mm", Range::positive(100));
  p.bead_width_mm = r.number("bead_width_mm", p.bead_width_mm, Range::positive(100));
  p.perimeters = r.integer("perimeters", p.perimeters, 0, 100);
  p.infill_density = r.number("infill_density", p.infill_density, Range::closed(0, 1));
  p.infill_angle_deg = r.number("infill_angle_deg", p.infill_angle_deg, Range::closed(-360, 360));
  p.infill_pattern = r.choice("infill_pattern", p.infill_pattern,
                              {{"lines", InfillPattern::Lines},
                               {"grid", InfillPattern::Grid},
                               {"concentric", InfillPattern::Concentric}});
  p.top_solid_layers = r.integer("top_solid_layers", p.top_solid_layers, 0, 1000);
  p.bottom_solid_layers = r.integer("bottom_solid_layers", p.bottom_solid_layers, 0, 1000);
  if (r.has("speeds")) {
    ObjectReader s(
        ctx, r.get("speeds"), r.at("speeds"),
        {"outer_perimeter_mm_s", "perimeter_mm_s", "infill_mm_s", "skin_mm_s", "first_layer_mm_s"});
    const Range speed = Range::positive(10000);
    p.speeds.outer_perimeter_mm_s =
        s.number("outer_perimeter_mm_s", p.speeds.outer_perimeter_mm_s, speed);
    p.speeds.perimeter_mm_s = s.number("perimeter_mm_s", p.speeds.perimeter_mm_s, speed);
    p.speeds.infill_mm_s = s.number("infill_mm_s", p.speeds.infill_mm_s, speed);
    p.speeds.skin_mm_s = s.number("skin_mm_s", p.speeds.skin_mm_s, speed);
    p.speeds.first_layer_mm_s = s.number("first_layer_mm_s", 0.0, Range::non_negative(10000));
  }
  p.slicing_direction = normalized(r.vec3("slicing_direction", p.slicing_direction, true));
  p.min_segment_mm = r.number("min_segment_mm", p.min_segment_mm, Range::positive(1000));
  p.lead_mm = r.number("lead_mm", p.lead_mm, Range::non_negative(1000));
  p.latency_s = r.number("latency_s", p.latency_s, Range::non_negative(100));
  p.setpoint_ramp_mm = r.number("setpoint_ramp_mm", p.setpoint_ramp_mm, Range::non_negative(1000));
  return p;
}

std::string code_block(const Context& ctx, const ObjectReader& r, const std::string& key) {
  const Json& v = r.get(key);
  if (v.is_string()) return v.get<std::string>();
  if (!v.is_array())
    ctx.fail(r.at(key), "expected a string or an array of lines, got " + type_phrase(v));
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string())
      ctx.fail(element(r.at(key), i), "expected a string, got " + type_phrase(v[i]));
    if (i) s += '\n';
    s += v[i].get<std::string>();
  }
  return s;
}

OutputSettings parse_output(const Context& ctx, const Json& j, const std::string& job_name) {
  static const std::vector<std::string> common = {
      "dialect",           "gcode_file",    "coordinate_decimals",
      "feed_decimals",     "channel_words", "type_names",
      "travel_speed_mm_s", "z_hop_mm",      "start_code",
      "end_code",          "header"};
  static const std::vector<std::string> directed_energy = {"process_on_code", "process_off_code"};
  static const std::vector<std::string> esp_only = {"esp_decimals"};
  static const std::vector<std::string> power_only = {"power_decimals"};
  static const std::vector<std::string> marlin_only = {
      "filament_diameter_mm",  "relative_extrusion",   "bead_area",
      "extrusion_decimals",    "retract_length_mm",    "retract_speed_mm_s",
      "retract_min_travel_mm", "hotend_temperature_c", "bed_temperature_c"};
  std::vector<std::string> all = common;
  for (const auto* list : {&directed_energy, &esp_only, &power_only, &marlin_only})
    all.insert(all.end(), list->begin(), list->end());
  ObjectReader r(ctx, j, "output", all);

  OutputSettings out;
  GcodeOptions& g = out.gcode;
  g.dialect = r.choice("dialect", GcodeDialect::DedEsp,
                       {{"ded-esp", GcodeDialect::DedEsp},
                        {"laser-power", GcodeDialect::LaserPower},
                        {"marlin", GcodeDialect::Marlin}});
  const std::string dialect_name(to_string(g.dialect));
  auto only_for = [&](const std::vector<std::string>& keys, std::initializer_list<GcodeDialect> ok,
                      const std::string& which) {
    if (std::find(ok.begin(), ok.end(), g.dialect) != ok.end()) return;
    for (const std::string& k : keys)
      if (r.has(k))
        ctx.fail(r.at(k), "only for dialect " + which + " (this job's dialect is " +
                              in_quotes(dialect_name) + ")");
  };
  only_for(directed_energy, {GcodeDialect::DedEsp, GcodeDialect::LaserPower},
           "\"ded-esp\" or \"laser-power\"");
  only_for(esp_only, {GcodeDialect::DedEsp}, "\"ded-esp\"");
  only_for(power_only, {GcodeDialect::LaserPower}, "\"laser-power\"");
  only_for(marlin_only, {GcodeDialect::Marlin}, "\"marlin\"");

  out.gcode_file = r.string("gcode_file", job_name + ".gcode", 255);
  if (out.gcode_file.empty() || out.gcode_file.find('/') != std::string::npos ||
      out.gcode_file.find('\\') != std::string::npos || out.gcode_file == "." ||
      out.gcode_file == "..")
    ctx.fail(r.at("gcode_file"), "must be a plain file name (no folders)");
  g.coordinate_decimals = r.integer("coordinate_decimals", g.coordinate_decimals, 0, 9);
  g.feed_decimals = r.integer("feed_decimals", g.feed_decimals, 0, 6);
  g.esp_decimals = r.integer("esp_decimals", g.esp_decimals, 0, 9);
  g.power_decimals = r.integer("power_decimals", g.power_decimals, 0, 9);
  if (r.has("channel_words")) {
    const Json& list = r.get("channel_words");
    if (!list.is_array())
      ctx.fail(r.at("channel_words"),
               "expected an array of {channel, word, ...}, got " + type_phrase(list));
    for (std::size_t i = 0; i < list.size(); ++i) {
      ObjectReader w(ctx, list[i], element(r.at("channel_words"), i),
                     {"channel", "word", "decimals", "every_move", "required"});
      ChannelWord cw;
      cw.channel = w.required_string("channel", 64);
      cw.word = w.required_string("word", 8);
      if (!std::all_of(cw.word.begin(), cw.word.end(), [](char c) { return c >= 'A' && c <= 'Z'; }))
        ctx.fail(w.at("word"), "must be upper-case letters, got " + in_quotes(cw.word));
      cw.decimals = w.integer("decimals", cw.decimals, 0, 9);
      cw.every_move = w.boolean("every_move", cw.every_move);
      cw.required = w.boolean("required", cw.required);
      g.channel_words.push_back(std::move(cw));
    }
  }
  if (r.has("type_names"))
    g.type_names = r.choice("type_names", GcodeTypeNames::Prusa,
                            {{"prusa", GcodeTypeNames::Prusa}, {"cura", GcodeTypeNames::Cura}});
  g.process_on_code = r.string("process_on_code", g.process_on_code, 256);
  g.process_off_code = r.string("process_off_code", g.process_off_code, 256);
  g.travel_speed_mm_s =
      r.number("travel_speed_mm_s", g.travel_speed_mm_s, Range::non_negative(10000));
  g.z_hop_mm = r.number("z_hop_mm", g.z_hop_mm, Range::non_negative(1000));
  g.filament_diameter_mm =
      r.number("filament_diameter_mm", g.filament_diameter_mm, Range::positive(50));
  g.relative_extrusion = r.boolean("relative_extrusion", g.relative_extrusion);
  g.bead_area = r.choice("bead_area", g.bead_area,
                         {{"stadium", BeadArea::Stadium}, {"rectangle", BeadArea::Rectangle}});
  g.extrusion_decimals = r.integer("extrusion_decimals", g.extrusion_decimals, 0, 9);
  g.retract_length_mm =
      r.number("retract_length_mm", g.retract_length_mm, Range::non_negative(100));
  g.retract_speed_mm_s =
      r.number("retract_speed_mm_s", g.retract_speed_mm_s, Range::positive(1000));
  g.retract_min_travel_mm =
      r.number("retract_min_travel_mm", g.retract_min_travel_mm, Range::non_negative(1e4));
  g.hotend_temperature_c =
      r.number("hotend_temperature_c", g.hotend_temperature_c, Range::closed(0, 500));
  g.bed_temperature_c = r.number("bed_temperature_c", g.bed_temperature_c, Range::closed(0, 200));
  if (r.has("start_code")) g.start_code = code_block(ctx, r, "start_code");
  if (r.has("end_code")) g.end_code = code_block(ctx, r, "end_code");
  g.header = r.boolean("header", g.header);
  return out;
}

fields::SdfSettings parse_sdf(const Context& ctx, const Json& j) {
  ObjectReader r(
      ctx, j, "fields",
      {"voxel_mm", "band_voxels", "exterior_band_voxels", "interior_band_voxels", "fill_interior",
       "exact_sections", "exact_distances"});
  fields::SdfSettings s;
  s.voxel_mm = r.number("voxel_mm", s.voxel_mm, Range::closed(0.001, 100));
  // band_voxels sets both half-widths; the specific keys override it.
  const double band = r.number("band_voxels", s.exterior_band_voxels, Range::closed(1, 1000));
  if (r.has("band_voxels")) s.exterior_band_voxels = s.interior_band_voxels = band;
  s.exterior_band_voxels =
      r.number("exterior_band_voxels", s.exterior_band_voxels, Range::closed(1, 1000));
  s.interior_band_voxels =
      r.number("interior_band_voxels", s.interior_band_voxels, Range::closed(1, 1000));
  s.fill_interior = r.boolean("fill_interior", s.fill_interior);
  s.exact_sections = r.boolean("exact_sections", s.exact_sections);
  s.exact_distances = r.boolean("exact_distances", s.exact_distances);
  return s;
}

fields::Continuity parse_continuity(const ObjectReader& r) {
  return r.choice("continuity", fields::Continuity::Linear,
                  {{"linear", fields::Continuity::Linear},
                   {"smoothstep", fields::Continuity::Smoothstep},
                   {"smootherstep", fields::Continuity::Smootherstep}});
}

struct PartNames {
  std::vector<std::string> names;
  bool contains(const std::string& n) const {
    return std::find(names.begin(), names.end(), n) != names.end();
  }
};

std::string part_reference(const Context& ctx, const ObjectReader& r, const std::string& key,
                           const PartNames& parts, bool required) {
  const std::string name = required ? r.required_string(key, 64) : r.string(key, "", 64);
  if (!name.empty() && !parts.contains(name))
    ctx.fail(r.at(key), "no part is named " + in_quotes(name) + did_you_mean(name, parts.names) +
                            "; parts: " + join(parts.names));
  return name;
}

// Identifiers in a muParser expression that refer to parts (d_<name>) must name parts.
void check_expression(const Context& ctx, const std::string& path, const std::string& expr,
                      const PartNames& parts) {
  auto ident_start = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; };
  auto ident_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (std::size_t i = 0; i < expr.size();) {
    const bool after_digit =
        i > 0 && (std::isdigit(static_cast<unsigned char>(expr[i - 1])) || expr[i - 1] == '.');
    if (ident_start(expr[i]) && !after_digit) {  // skip exponents such as 1e5
      std::size_t j = i;
      while (j < expr.size() && ident_char(expr[j])) ++j;
      const std::string id = expr.substr(i, j - i);
      if (id.size() > 2 && id.rfind("d_", 0) == 0 && !parts.contains(id.substr(2)))
        ctx.fail(path, in_quotes(id) + " refers to no part" +
                           did_you_mean(id.substr(2), parts.names) +
                           "; parts: " + join(parts.names));
      i = j;
    } else {
      ++i;
    }
  }
}

fields::FieldSpec parse_field(const Context& ctx, const Json& j, const std::string& path,
                              const PartNames& parts) {
  if (!j.is_object()) ctx.fail(path, "expected a field object, got " + type_phrase(j));
  if (!j.contains("type"))
    ctx.fail(child(path, "type"),
             "missing (required): region | ramp | expression | volume | image");
  const Json& type_json = j.at("type");
  if (!type_json.is_string())
    ctx.fail(child(path, "type"), "expected a string, got " + type_phrase(type_json));
  const std::string type = type_json.get<std::string>();
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"region", {"mesh", "value", "blend_mm", "continuity"}},
      {"ramp", {"mesh", "d_from_mm", "d_to_mm", "value_from", "value_to", "clamp", "continuity"}},
      {"expression", {"expression", "constants", "distance_band_mm"}},
      {"volume", {"file", "grid", "transform"}},
      {"image",
       {"file", "origin", "u_axis", "v_axis", "direction", "width_mm", "height_mm", "depth_mm",
        "value_black", "value_white"}}};
  const auto kind = keys.find(type);
  if (kind == keys.end()) {
    std::vector<std::string> names;
    for (const auto& [n, k] : keys) names.push_back(n);
    ctx.fail(child(path, "type"),
             in_quotes(type) + " is not one of " + join(names, " | ") + did_you_mean(type, names));
  }
  std::vector<std::string> allowed = {"type", "name"};
  allowed.insert(allowed.end(), kind->second.begin(), kind->second.end());
  ObjectReader r(ctx, j, path, allowed);
  fields::FieldSpec spec;
  spec.name = r.string("name", path, 128);
  const Range value_range = Range::closed(-1e9, 1e9);
  if (type == "region") {
    fields::RegionField f;
    f.mesh = part_reference(ctx, r, "mesh", parts, true);
    f.value = r.required_number("value", value_range);
    f.blend_mm = r.number("blend_mm", f.blend_mm, Range::non_negative(1e4));
    f.continuity = parse_continuity(r);
    spec.kind = f;
  } else if (type == "ramp") {
    fields::RampField f;
    f.mesh = part_reference(ctx, r, "mesh", parts, false);
    f.d_from_mm = r.required_number("d_from_mm", Range::closed(-1e6, 1e6));
    f.d_to_mm = r.required_number("d_to_mm", Range::closed(-1e6, 1e6));
    if (f.d_from_mm == f.d_to_mm) ctx.fail(r.at("d_to_mm"), "must differ from d_from_mm");
    f.value_from = r.required_number("value_from", value_range);
    f.value_to = r.required_number("value_to", value_range);
    f.clamp = r.boolean("clamp", f.clamp);
    f.continuity = parse_continuity(r);
    spec.kind = f;
  } else if (type == "expression") {
    fields::ExpressionField f;
    f.expression = r.required_string("expression", 4096);
    check_expression(ctx, r.at("expression"), f.expression, parts);
    f.distance_band_mm = r.number("distance_band_mm", 0.0, Range::closed(0, 10000));
    if (r.has("constants")) {
      const Json& c = r.get("constants");
      if (!c.is_object())
        ctx.fail(r.at("constants"), "expected an object {name: number}, got " + type_phrase(c));
      for (auto it = c.begin(); it != c.end(); ++it) {
        const std::string where = child(r.at("constants"), it.key());
        if (!is_identifier(it.key()) || it.key() == "x" || it.key() == "y" || it.key() == "z" ||
            it.key() == "layer" || it.key().rfind("d_", 0) == 0)
          ctx.fail(where, "constant names are identifiers other than x, y, z, layer and d_*");
        f.constants[it.key()] = number_at(ctx, it.value(), where, value_range);
      }
    }
    spec.kind = f;
  } else if (type == "volume") {
    fields::VolumeField f;
    f.file = resolve_file(ctx, r.at("file"), r.required_string("file"));
    f.grid = r.string("grid", "", 256);
    if (r.has("transform"))
      f.transform = parse_transform(ctx, r.get("transform"), r.at("transform")).matrix();
    spec.kind = f;
  } else {
    fields::ImageField f;
    f.file = resolve_file(ctx, r.at("file"), r.required_string("file"));
    f.origin = r.vec3("origin", f.origin);
    f.u_axis = normalized(r.vec3("u_axis", f.u_axis, true));
    f.v_axis = normalized(r.vec3("v_axis", f.v_axis, true));
    f.direction = normalized(r.vec3("direction", f.direction, true));
    if (length(cross(f.u_axis, f.v_axis)) < 1e-6)
      ctx.fail(r.at("v_axis"), "must not be parallel to u_axis");
    f.width_mm = r.number("width_mm", f.width_mm, Range::positive(1e5));
    f.height_mm = r.number("height_mm", f.height_mm, Range::positive(1e5));
    f.depth_mm = r.number("depth_mm", f.depth_mm, Range::positive(1e5));
    f.value_black = r.number("value_black", f.value_black, value_range);
    f.value_white = r.number("value_white", f.value_white, value_range);
    spec.kind = f;
  }
  return spec;
}

std::vector<fields::ChannelSpec> parse_channels(const Context& ctx, const Json& j,
                                                const PartNames& parts) {
  const std::string path = "channels";
  if (!j.is_object())
    ctx.fail(path, "expected an object {channel name: {...}}, got " + type_phrase(j));
  if (j.size() > 64) ctx.fail(path, "more than 64 channels");
  std::vector<fields::ChannelSpec> channels;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = child(path, it.key());
    if (!is_identifier(it.key()))
      ctx.fail(p, in_quotes(it.key()) + " is not a valid channel name (letters, digits and _)");
    ObjectReader r(ctx, it.value(), p, {"unit", "nominal", "resolve", "tolerance", "fields"});
    fields::ChannelSpec c;
    c.name = it.key();
    c.unit = r.string("unit", "", 32);
    c.nominal = r.required_number("nominal", Range::closed(-1e9, 1e9));
    c.resolve = r.choice("resolve", c.resolve,
                         {{"first", fields::Resolve::FirstWins},
                          {"max", fields::Resolve::Max},
                          {"min", fields::Resolve::Min},
                          {"average", fields::Resolve::Average},
                          {"add", fields::Resolve::Add},
                          {"multiply", fields::Resolve::Multiply}});
    c.tolerance = r.number("tolerance", c.tolerance, Range::positive(1e9));
    if (r.has("fields")) {
      const Json& list = r.get("fields");
      if (!list.is_array())
        ctx.fail(r.at("fields"), "expected an array of fields, got " + type_phrase(list));
      if (list.size() > 256) ctx.fail(r.at("fields"), "more than 256 fields");
      for (std::size_t i = 0; i < list.size(); ++i)
        c.fields.push_back(parse_field(ctx, list[i], element(r.at("fields"), i), parts));
    }
    channels.push_back(std::move(c));
  }
  return channels;
}

}  // namespace

// -------------------------------------------------------------------------------------------------

std::string_view to_string(PartRole role) {
  switch (role) {
    case PartRole::Build:
      return "build";
    case PartRole::Settings:
      return "settings";
    case PartRole::Child:
      return "child";
    case PartRole::Clipping:
      return "clipping";
  }
  return "?";
}

std::string_view to_string(InfillPattern pattern) {
  switch (pattern) {
    case InfillPattern::Lines:
      return "lines";
    case InfillPattern::Grid:
      return "grid";
    case InfillPattern::Concentric:
      return "concentric";
  }
  return "?";
}

Affine3 PartTransform::matrix() const {
  Affine3 m = Affine3::scale(scale);
  for (const AxisRotation& r : rotations) m = Affine3::rotate(r.axis, r.deg * M_PI / 180.0) * m;
  return Affine3::translate(translate_mm) * m;
}

int Job::find_part(std::string_view name) const {
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (parts[i].name == name) return static_cast<int>(i);
  return -1;
}

const Part& Job::build_part() const {
  for (const Part& p : parts)
    if (p.role == PartRole::Build) return p;
  throw InternalError("job has no build part (validation should have caught this)");
}

std::string json_error_text(const std::exception& e) {
  const std::string what = e.what();
  const std::size_t bracket = what.rfind("[json.exception.", 0) == 0 ? what.find("] ") : std::string::npos;
  return bracket == std::string::npos ? what : what.substr(bracket + 2);
}

Job parse_job(std::string_view text, const std::string& source, const std::filesystem::path& folder,
              const JobParseOptions& options) {
  if (text.size() > options.max_bytes)
    throw InputError(source, "",
                     "job file is larger than " + std::to_string(options.max_bytes) + " bytes");
  const PositionMap positions = prescan(text, source, options.max_depth);
  Json root;
  try {
    root = Json::parse(text.begin(), text.end());
  } catch (const Json::parse_error& e) {
    // nlohmann's text starts "[json.exception.parse_error.101] parse error at line L, column C: ".
    std::string what = e.what();
    const std::size_t colon = what.find(": ", what.find("column"));
    std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    const std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
    throw InputError(source, line_column_text(text, offset), "JSON syntax error: " + detail);
  } catch (const Json::exception& e) {
    // E.g. out_of_range.406 "number overflow parsing '1e999'" (no position is given).
    throw InputError(source, "", "JSON error: " + json_error_text(e));
  }

  Context ctx{source, folder, options, text, &positions};
  ObjectReader r(
      ctx, root, "",
      {"version", "name", "description", "parts", "process", "output", "fields", "channels"},
      "a job object");
  Job job;
  job.source = source;
  job.folder = folder;
  const Json& version = r.required("version");
  if (!version.is_number() || version.get<double>() != 1.0)
    ctx.fail("version", "unsupported version " + version.dump() + "; this vgrade reads version 1");
  job.name = r.required_string("name", 128);
  if (!std::all_of(job.name.begin(), job.name.end(),
                   [](char c) {
                     return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ||
                            c == '.';
                   }) ||
      job.name.front() == '.')
    ctx.fail("name", "use letters, digits, '_', '-' and '.' only (it names output files)");
  r.string("description", "", 1 << 16);
  job.parts = parse_parts(ctx, r.required("parts"));
  if (r.has("process")) job.process = parse_process(ctx, r.get("process"));
  if (r.has("output")) {
    job.output = parse_output(ctx, r.get("output"), job.name);
  } else {
    job.output.gcode_file = job.name + ".gcode";
  }
  if (r.has("fields")) job.sdf = parse_sdf(ctx, r.get("fields"));
  for (const Part& p : job.parts)
    if (p.voxel_mm) job.sdf.mesh_voxel_mm[p.name] = *p.voxel_mm;
  PartNames names;
  for (const Part& p : job.parts) names.names.push_back(p.name);
  if (r.has("channels")) job.channels = parse_channels(ctx, r.get("channels"), names);
  return job;
}

Job load_job(const std::filesystem::path& path, const JobParseOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec) &&
      std::filesystem::file_size(path, ec) > options.max_bytes)
    throw InputError(path.string(), "",
                     "job file is larger than " + std::to_string(options.max_bytes) + " bytes");
  const std::string text = read_file(path);
  std::filesystem::path folder = path.parent_path();
  if (folder.empty()) folder = ".";
  return parse_job(text, path.string(), folder, options);
}

std::vector<Affine3> placed_transforms(const Job& job) {
  const std::size_t n = job.parts.size();
  std::vector<Affine3> world(n);
  std::vector<int> state(n, 0);  // 0 = to do, 1 = in progress, 2 = done
  for (std::size_t start = 0; start < n; ++start) {
    // Walk up to the first finished ancestor (or a root), then fill in downwards.
    std::vector<std::size_t> chain;
    std::size_t k = start;
    while (state[k] != 2) {
      if (state[k] == 1) throw InternalError("parent cycle at part " + job.parts[k].name);
      state[k] = 1;
      chain.push_back(k);
      if (job.parts[k].parent.empty()) break;
      const int p = job.find_part(job.parts[k].parent);
      if (p < 0) throw InternalError("unknown parent " + job.parts[k].parent);
      k = static_cast<std::size_t>(p);
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const Part& part = job.parts[*it];
      const Affine3 own = part.transform.matrix();
      world[*it] = part.parent.empty()
                       ? own
                       : world[static_cast<std::size_t>(job.find_part(part.parent))] * own;
      state[*it] = 2;
    }
  }
  return world;
}

}  // namespace vgrade::io

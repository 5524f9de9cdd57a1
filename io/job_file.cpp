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
#include "io/json_checks.hpp"
#include "io/settings_reader.hpp"

namespace vgrade::io {

namespace {

using namespace json_checks;

// ---------------------------------------------------------------------------------------------
// Small helpers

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

SettingFail fail_with_place(const Context& ctx) {
  return [&ctx](const std::string& path, const std::string& message) { ctx.fail(path, message); };
}

RegionOverrides parse_overrides(const Context& ctx, const Json& j, const std::string& path) {
  RegionOverrides o;
  SettingTargets targets;
  targets.region = &o;
  read_settings(SettingGroup::Region, j, path, targets, fail_with_place(ctx));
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
  ProcessSettings p;
  SettingTargets targets;
  targets.process = &p;
  read_settings(SettingGroup::Process, j, "process", targets, fail_with_place(ctx));
  return p;
}

OutputSettings parse_output(const Context& ctx, const Json& j, const std::string& job_name) {
  OutputSettings out;
  out.gcode_file = job_name + ".gcode";
  SettingTargets targets;
  targets.output = &out;
  read_settings(SettingGroup::Output, j, "output", targets, fail_with_place(ctx));
  return out;
}

fields::SdfSettings parse_sdf(const Context& ctx, const Json& j) {
  fields::SdfSettings s;
  SettingTargets targets;
  targets.fields = &s;
  read_settings(SettingGroup::Fields, j, "fields", targets, fail_with_place(ctx));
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

/// Every channel a required G-code word writes is declared (ded-esp's `esp` defaults to 1.0,
/// so only laser-power's `power_w` and the job's own channel_words can be missing).
void check_dialect_channels(const Context& ctx, const Job& job) {
  const GcodeOptions& g = job.output.gcode;
  const bool own = !g.channel_words.empty();
  const std::vector<ChannelWord> words = own ? g.channel_words : dialect_rules(g.dialect).words;
  for (std::size_t i = 0; i < words.size(); ++i) {
    const ChannelWord& w = words[i];
    const bool declared = std::any_of(job.channels.begin(), job.channels.end(),
                                      [&](const fields::ChannelSpec& c) { return c.name == w.channel; });
    if (declared || !w.required || (g.dialect == GcodeDialect::DedEsp && w.channel == "esp"))
      continue;
    ctx.fail(own ? "output.channel_words[" + std::to_string(i) + "]" : "output.dialect",
             std::string(to_string(g.dialect)) + " writes " + w.word + " from channel '" +
                 w.channel + "', which the job does not declare: add channels." + w.channel +
                 " with its nominal value" + (own ? " (or set required to false)" : ""));
  }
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
  check_dialect_channels(ctx, job);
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

// The job's channels and the fields that make them up.
#include <cctype>
#include <map>

#include "io/job_file_impl.hpp"

namespace vgrade::io::job_file_impl {

namespace {

// Field values are only sanity-bounded: what makes sense depends on the channel.
const Range kValueRange = Range::closed(-1e9, 1e9);

fields::Continuity parse_continuity(const ObjectReader& r) {
  return r.choice("continuity", fields::Continuity::Linear,
                  {{"linear", fields::Continuity::Linear},
                   {"smoothstep", fields::Continuity::Smoothstep},
                   {"smootherstep", fields::Continuity::Smootherstep}});
}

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

fields::RegionField parse_region_field(const Context& ctx, const ObjectReader& r,
                                       const PartNames& parts) {
  fields::RegionField f;
  f.mesh = part_reference(ctx, r, "mesh", parts, true);
  f.value = r.required_number("value", kValueRange);
  f.blend_mm = r.number("blend_mm", f.blend_mm, Range::non_negative(1e4));
  f.continuity = parse_continuity(r);
  return f;
}

fields::RampField parse_ramp_field(const Context& ctx, const ObjectReader& r,
                                   const PartNames& parts) {
  fields::RampField f;
  f.mesh = part_reference(ctx, r, "mesh", parts, false);
  f.d_from_mm = r.required_number("d_from_mm", Range::closed(-1e6, 1e6));
  f.d_to_mm = r.required_number("d_to_mm", Range::closed(-1e6, 1e6));
  if (f.d_from_mm == f.d_to_mm) ctx.fail(r.at("d_to_mm"), "must differ from d_from_mm");
  f.value_from = r.required_number("value_from", kValueRange);
  f.value_to = r.required_number("value_to", kValueRange);
  f.clamp = r.boolean("clamp", f.clamp);
  f.continuity = parse_continuity(r);
  return f;
}

fields::ExpressionField parse_expression_field(const Context& ctx, const ObjectReader& r,
                                               const PartNames& parts) {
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
      f.constants[it.key()] = number_at(ctx, it.value(), where, kValueRange);
    }
  }
  return f;
}

fields::VolumeField parse_volume_field(const Context& ctx, const ObjectReader& r) {
  fields::VolumeField f;
  f.file = resolve_file(ctx, r.at("file"), r.required_string("file"));
  f.grid = r.string("grid", "", 256);
  if (r.has("transform"))
    f.transform = parse_transform(ctx, r.get("transform"), r.at("transform")).matrix();
  return f;
}

fields::ImageField parse_image_field(const Context& ctx, const ObjectReader& r) {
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
  f.value_black = r.number("value_black", f.value_black, kValueRange);
  f.value_white = r.number("value_white", f.value_white, kValueRange);
  return f;
}

// The keys each field type takes besides "type" and "name".
const std::map<std::string, std::vector<std::string>>& field_type_keys() {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"region", {"mesh", "value", "blend_mm", "continuity"}},
      {"ramp", {"mesh", "d_from_mm", "d_to_mm", "value_from", "value_to", "clamp", "continuity"}},
      {"expression", {"expression", "constants", "distance_band_mm"}},
      {"volume", {"file", "grid", "transform"}},
      {"image",
       {"file", "origin", "u_axis", "v_axis", "direction", "width_mm", "height_mm", "depth_mm",
        "value_black", "value_white"}}};
  return keys;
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
  const auto& keys = field_type_keys();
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
  if (type == "region") {
    spec.kind = parse_region_field(ctx, r, parts);
  } else if (type == "ramp") {
    spec.kind = parse_ramp_field(ctx, r, parts);
  } else if (type == "expression") {
    spec.kind = parse_expression_field(ctx, r, parts);
  } else if (type == "volume") {
    spec.kind = parse_volume_field(ctx, r);
  } else {
    spec.kind = parse_image_field(ctx, r);
  }
  return spec;
}

// The physical bounds of the channels whose meaning is certain: laser power is never
// negative, a melt-pool set-point (a ratio to the nominal pool) is positive.
ChannelRange default_range(const std::string& name) {
  ChannelRange r;
  if (name == "power_w") r.min = 0.0;
  if (name == "esp") {
    r.min = 0.0;
    r.min_open = true;
  }
  return r;
}

// The values a field contributes as they are (regions, ramp ends, image black and white).
void add_field_constants(const fields::FieldSpec& f, std::size_t channel, const std::string& path,
                         std::vector<ChannelConstant>& constants) {
  if (const auto* region = std::get_if<fields::RegionField>(&f.kind)) {
    constants.push_back({channel, child(path, "value"), region->value});
  } else if (const auto* ramp = std::get_if<fields::RampField>(&f.kind)) {
    constants.push_back({channel, child(path, "value_from"), ramp->value_from});
    constants.push_back({channel, child(path, "value_to"), ramp->value_to});
  } else if (const auto* image = std::get_if<fields::ImageField>(&f.kind)) {
    constants.push_back({channel, child(path, "value_black"), image->value_black});
    constants.push_back({channel, child(path, "value_white"), image->value_white});
  }
}

}  // namespace

std::vector<fields::ChannelSpec> parse_channels(const Context& ctx, const Json& j,
                                                const PartNames& parts, ChannelRanges& ranges,
                                                std::vector<ChannelConstant>& constants) {
  const std::string path = "channels";
  if (!j.is_object())
    ctx.fail(path, "expected an object {channel name: {...}}, got " + type_phrase(j));
  if (j.size() > 64) ctx.fail(path, "more than 64 channels");
  std::vector<fields::ChannelSpec> channels;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = child(path, it.key());
    if (!is_identifier(it.key()))
      ctx.fail(p, in_quotes(it.key()) + " is not a valid channel name (letters, digits and _)");
    ObjectReader r(ctx, it.value(), p,
                   {"unit", "nominal", "min", "max", "resolve", "tolerance", "fields"});
    fields::ChannelSpec c;
    c.name = it.key();
    c.unit = r.string("unit", "", 32);
    c.nominal = r.required_number("nominal", Range::closed(-1e9, 1e9));
    ChannelRange range = default_range(c.name);
    if (const auto min = r.optional_number("min", kValueRange)) range = {*min, range.max, false};
    if (const auto max = r.optional_number("max", kValueRange)) {
      if (!range.contains(*max) && !(range.min == *max && !range.min_open))
        ctx.fail(r.at("max"), "must not be below " +
                                  (r.has("min") ? std::string("min") : "the default min of " + c.name) +
                                  " (" + format_number(range.min) + "), got " + format_number(*max));
      range.max = *max;
    }
    ranges.names.push_back(c.name);
    ranges.ranges.push_back(range);
    const std::size_t index = channels.size();
    constants.push_back({index, r.at("nominal"), c.nominal});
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
      // With first/max/min/average a field's constant values are channel values; with add and
      // multiply they are terms, checked only as graded values.
      if (c.resolve != fields::Resolve::Add && c.resolve != fields::Resolve::Multiply)
        for (std::size_t i = 0; i < c.fields.size(); ++i)
          add_field_constants(c.fields[i], index, element(r.at("fields"), i), constants);
    }
    channels.push_back(std::move(c));
  }
  return channels;
}

}  // namespace vgrade::io::job_file_impl

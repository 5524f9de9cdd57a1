// Typed access to the job's JSON values, with JSON paths in every error.
#include <cmath>

#include "core/error.hpp"
#include "io/job_file_impl.hpp"

namespace vgrade::io::job_file_impl {

bool is_identifier(std::string_view s) {
  if (s.empty() || s.size() > 64) return false;
  auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(s[0])) return false;
  return std::all_of(s.begin(), s.end(),
                     [&](char c) { return alpha(c) || (c >= '0' && c <= '9'); });
}

std::string Context::place(const std::string& path) const {
  if (!positions) return "";
  std::string p = path;
  while (!p.empty()) {
    if (const auto it = positions->find(p); it != positions->end())
      return " (" + line_column_text(text, it->second) + ")";
    const std::size_t cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
  }
  return "";
}

void Context::fail(const std::string& path, const std::string& message) const {
  throw InputError(source, path, message + place(path));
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
             double limit) {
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

SettingFail fail_with_place(const Context& ctx) {
  return [&ctx](const std::string& path, const std::string& message) { ctx.fail(path, message); };
}

}  // namespace vgrade::io::job_file_impl

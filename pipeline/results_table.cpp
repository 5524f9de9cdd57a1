#include "pipeline/results_table.hpp"

#include <cmath>
#include <set>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/format.hpp"
#include "io/json_limits.hpp"

namespace vgrade::pipeline {

namespace {

using Json = nlohmann::ordered_json;

/// One CSV cell, quoted when it holds a comma, a quote or a line break.
std::string cell(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// A JSON value as a cell: strings as they are, numbers and the rest as JSON text.
std::string value_cell(const Json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return cell(v.get<std::string>());
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return std::isfinite(d) ? cell(v.dump()) : "";
  }
  return cell(v.dump());
}

void add_row(std::string& out, const std::vector<std::string>& cells) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) out += ',';
    out += cells[i];
  }
  out += '\n';
}

/// report.json of a variant, or null (failed, missing or unreadable).
Json read_report(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return nullptr;
  try {
    return io::parse_json_limited<Json>(read_file(file), file.string(), 64);
  } catch (const std::exception&) {
    return nullptr;
  }
}

const Json& at_path(const Json& j, std::initializer_list<const char*> keys) {
  static const Json null_value;
  const Json* p = &j;
  for (const char* k : keys) {
    if (!p->is_object() || !p->contains(k)) return null_value;
    p = &(*p)[k];
  }
  return *p;
}

}  // namespace

std::string results_csv(const Json& manifest, const std::filesystem::path& output_dir) {
  const Json& variants = manifest.at("variants");
  // Columns: the union of the variants' parameter paths and graded channels, first seen first.
  std::vector<std::string> params, channels;
  std::set<std::string> seen_params, seen_channels;
  std::vector<Json> reports;
  for (const Json& v : variants) {
    for (const auto& [path, value] : v.at("parameters").items())
      if (seen_params.insert(path).second) params.push_back(path);
    // A failed variant's folder may hold an earlier run's report: not this variant's figures.
    const std::string status = v.at("status").get<std::string>();
    reports.push_back(status == "ok" || status == "skipped"
                          ? read_report(output_dir / v.at("id").get<std::string>() / "report.json")
                          : Json());
    const Json& ch = at_path(reports.back(), {"channels"});
    if (ch.is_object())
      for (const auto& [name, c] : ch.items())
        if (c.contains("grading") && seen_channels.insert(name).second) channels.push_back(name);
  }
  std::vector<std::string> header{"index", "id", "status"};
  for (const std::string& p : params) header.push_back(cell(p));
  for (const char* h : {"layers", "deposition_length_mm"}) header.emplace_back(h);
  for (const std::string& c : channels)
    for (const char* h : {".modulated_length_mm", ".modulated_fraction",
                          ".within_tolerance_fraction", ".max_deviation"})
      header.push_back(cell(c + h));
  for (const char* h : {"warnings", "error", "total_s"}) header.emplace_back(h);
  std::string out;
  add_row(out, header);
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const Json& v = variants[i];
    const Json& r = reports[i];
    std::vector<std::string> row{value_cell(v.at("index")), value_cell(v.at("id")),
                                 value_cell(v.at("status"))};
    const Json& pv = v.at("parameters");
    for (const std::string& p : params) row.push_back(pv.contains(p) ? value_cell(pv[p]) : "");
    row.push_back(value_cell(at_path(r, {"layers"})));
    row.push_back(value_cell(at_path(r, {"deposition_length_mm"})));
    for (const std::string& c : channels) {
      const Json& ch = at_path(r, {"channels"});
      const Json& one = ch.is_object() && ch.contains(c) ? ch[c] : Json();
      row.push_back(value_cell(at_path(one, {"modulated_length_mm"})));
      row.push_back(value_cell(at_path(one, {"modulated_fraction"})));
      row.push_back(value_cell(at_path(one, {"grading", "within_tolerance_fraction"})));
      row.push_back(value_cell(at_path(one, {"grading", "max_deviation"})));
    }
    const Json& warnings = at_path(r, {"warnings"});
    row.push_back(warnings.is_array() ? std::to_string(warnings.size()) : "");
    row.push_back(v.contains("error") ? value_cell(v["error"]) : "");
    row.push_back(value_cell(at_path(v, {"timings_s", "total"})));
    add_row(out, row);
  }
  return out;
}

}  // namespace vgrade::pipeline

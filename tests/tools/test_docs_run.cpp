// Docs that run: every ```json block of README.md and docs/*.md is extracted and checked
// according to the `doc-test` annotation that must directly precede it (only blank lines
// between). The annotation is an HTML comment, invisible in rendered Markdown:
//
//   <!-- doc-test: DIRECTIVE; DIRECTIVE ... -->     (directives separated by ';' or newlines)
//
// Exactly one mode directive:
//   run in DIR         a complete job (has "parts"). Relative file paths in it (parts[].mesh,
//                      channels.*.fields[].file) resolve against DIR, a folder of the repository
//                      (e.g. examples/emboss-wall); the test copies those files next to the job in a
//                      scratch folder, runs `vgrade validate` (exit 0) and `vgrade run
//                      --export-meshes` and then checks the claims below.
//   fragment fields    a JSON array of field objects: wrapped as channels.c.fields of a minimal job
//                      with parts `wall` (build) and `leaf` (child), a 16 × 16 gray image for each of the
//                      `.png` files it names, and validated (exit 0: only keys the format knows).
//   same as FILE       the block is the JSON of that repository file (parsed, compared whole).
//   output             an example of an output file: it must parse as JSON; nothing is run.
// Claims (only after `run in`), each must hold:
//   report PATH OP NUMBER   the number at PATH in report.json (keys separated by '.', array
//                           elements as [i]) compared with OP: = (within 1e-6), <, <=, >, >=.
//   gcode WORD inside|outside PART OP NUMBER
//                           every deposition move of the written G-code whose start, midpoint
//                           and end, lowered by half its layer's ;HEIGHT: (the grader samples at
//                           mid-bead), all lie inside (outside) PART as placed (--export-meshes,
//                           exact ray-parity test) has WORD OP NUMBER (a move that straddles the
//                           surface, e.g. where the grader merged a piece shorter than
//                           min_segment_mm into its neighbour, is not judged), and at least one
//                           move must qualify, so a doc that claims a value inside a part fails
//                           when nothing is there.
// Anything else is a test failure: an unknown directive, a block without an annotation, a claim
// without `run in`.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "io/gcode_reader.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "render/png_writer.hpp"
#include "test_support.hpp"

using namespace vgrade;
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

struct Claim {
  std::string text;  // as written, for messages
  bool gcode = false;
  std::string path;  // report: JSON path
  std::string word, part;
  bool inside = true;
  std::string op;
  double value = 0.0;
};

struct DocBlock {
  std::string where;  // "docs/job-format.md:33"
  std::string json;
  std::string mode;  // "run", "fragment fields", "same as", "output"
  std::string argument;
  std::vector<Claim> claims;
};

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r\n") + 1 - a);
}

std::vector<std::string> words_of(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  return w;
}

bool is_op(const std::string& op) {
  return op == "=" || op == "<" || op == "<=" || op == ">" || op == ">=";
}

double number(const std::string& s, const std::string& context) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v))
    throw std::runtime_error(context + ": not a number: '" + s + "'");
  return v;
}

bool compare(double actual, const std::string& op, double expected) {
  if (op == "=") return std::fabs(actual - expected) <= 1e-6;
  if (op == "<") return actual < expected;
  if (op == "<=") return actual <= expected;
  if (op == ">") return actual > expected;
  return actual >= expected;
}

/// The annotation's directives into `block`; throws std::runtime_error on anything unknown.
void parse_annotation(const std::string& body, DocBlock& block) {
  std::string text = body;
  for (char& c : text)
    if (c == ';') c = '\n';
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    line = trim(line);
    if (line.empty()) continue;
    const std::string context = block.where + ": doc-test '" + line + "'";
    const std::vector<std::string> w = words_of(line);
    if (w.size() == 3 && w[0] == "run" && w[1] == "in") {
      block.mode = "run", block.argument = w[2];
    } else if (w.size() == 2 && w[0] == "fragment" && w[1] == "fields") {
      block.mode = "fragment fields";
    } else if (w.size() == 3 && w[0] == "same" && w[1] == "as") {
      block.mode = "same as", block.argument = w[2];
    } else if (w.size() == 1 && w[0] == "output") {
      block.mode = "output";
    } else if (w.size() == 4 && w[0] == "report" && is_op(w[2])) {
      block.claims.push_back({line, false, w[1], "", "", true, w[2], number(w[3], context)});
    } else if (w.size() == 6 && w[0] == "gcode" && (w[2] == "inside" || w[2] == "outside") &&
               is_op(w[4])) {
      block.claims.push_back(
          {line, true, "", w[1], w[3], w[2] == "inside", w[4], number(w[5], context)});
    } else {
      throw std::runtime_error(context + ": unknown directive");
    }
  }
  if (block.mode.empty()) throw std::runtime_error(block.where + ": doc-test names no mode");
  if (!block.claims.empty() && block.mode != "run")
    throw std::runtime_error(block.where + ": claims need 'run in DIR'");
}

/// Every ```json block of `text` with its annotation. Throws std::runtime_error naming
/// `name:line` for a block without one or a bad annotation.
std::vector<DocBlock> doc_blocks(const std::string& text, const std::string& name) {
  std::vector<DocBlock> blocks;
  const std::string fence = "```json\n";
  for (std::size_t at = text.find(fence); at != std::string::npos;
       at = text.find(fence, at + fence.size())) {
    if (at > 0 && text[at - 1] != '\n') continue;  // only fences that open a line
    DocBlock b;
    b.where = name + ":" + std::to_string(1 + std::count(text.begin(), text.begin() + at, '\n'));
    const std::size_t end = text.find("\n```", at + fence.size() - 1);
    if (end == std::string::npos) throw std::runtime_error(b.where + ": unterminated block");
    b.json = text.substr(at + fence.size(), end + 1 - at - fence.size());
    const std::string before = text.substr(0, at);
    const std::size_t close = before.rfind("-->");
    const std::size_t open = before.rfind("<!-- doc-test");
    if (close == std::string::npos || open == std::string::npos || open > close ||
        !trim(before.substr(close + 3)).empty())
      throw std::runtime_error(b.where + ": ```json block without a <!-- doc-test: ... --> "
                                         "annotation directly before it");
    std::string body = before.substr(open + 13, close - open - 13);
    if (!body.empty() && body.front() == ':') body.erase(0, 1);
    parse_annotation(body, b);
    blocks.push_back(std::move(b));
  }
  return blocks;
}

/// Exact inside test by the parity of crossings along a fixed skew ray (no edge or vertex of
/// an axis-aligned or lattice mesh lies on it in practice).
bool inside_mesh(const TriangleMesh& m, Vec3 p) {
  const Vec3 d = normalized({1.0, 0.0012345678, 0.0023456789});
  int crossings = 0;
  for (const auto& f : m.faces) {
    const Vec3 a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
    const Vec3 e1 = b - a, e2 = c - a, h = cross(d, e2);
    const double det = dot(e1, h);
    if (std::fabs(det) < 1e-15) continue;
    const Vec3 s = p - a;
    const double u = dot(s, h) / det;
    if (u < 0 || u > 1) continue;
    const Vec3 q = cross(s, e1);
    const double v = dot(d, q) / det;
    if (v < 0 || u + v > 1) continue;
    if (dot(e2, q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

std::optional<double> report_value(const Json& report, const std::string& path) {
  const Json* at = &report;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos || !at->is_array()) return std::nullopt;
      const std::size_t k = std::stoul(path.substr(i + 1, close - i - 1));
      if (k >= at->size()) return std::nullopt;
      at = &(*at)[k];
      i = close + 1;
      continue;
    }
    std::size_t j = path.find_first_of(".[", i);
    if (j == std::string::npos) j = path.size();
    const std::string key = path.substr(i, j - i);
    if (!at->is_object() || !at->contains(key)) return std::nullopt;
    at = &(*at)[key];
    i = j;
  }
  if (!at->is_number()) return std::nullopt;
  return at->get<double>();
}

/// Repository-relative files a job names (meshes, field files).
std::vector<std::string> named_files(const Json& job) {
  std::vector<std::string> files;
  if (job.contains("parts"))
    for (const Json& p : job["parts"])
      if (p.contains("mesh") && p["mesh"].is_string()) files.push_back(p["mesh"]);
  if (job.contains("channels") && job["channels"].is_object())
    for (const auto& [name, c] : job["channels"].items())
      if (c.contains("fields"))
        for (const Json& f : c["fields"])
          if (f.contains("file") && f["file"].is_string()) files.push_back(f["file"]);
  return files;
}

void check_run_block(const DocBlock& b, const fs::path& scratch) {
  const Json job = Json::parse(b.json);
  REQUIRE(job.is_object());
  REQUIRE(job.contains("parts"));
  const fs::path from = test::source_path(b.argument);
  REQUIRE(fs::is_directory(from));
  for (const std::string& f : named_files(job)) {
    INFO("file " << f << " named by the block, resolved against " << b.argument);
    REQUIRE(fs::path(f).is_relative());
    REQUIRE(fs::exists(from / f));
    fs::create_directories((scratch / f).parent_path());
    fs::copy_file(from / f, scratch / f, fs::copy_options::overwrite_existing);
  }
  std::ofstream(scratch / "job.json") << b.json;
  const auto validate = test::run_vgrade("validate " + test::quoted(scratch / "job.json"));
  INFO(validate.output);
  REQUIRE(validate.exit_code == 0);
  const fs::path out = scratch / "out";
  const auto run = test::run_vgrade("run " + test::quoted(scratch / "job.json") + " -o " +
                                    test::quoted(out) + " --export-meshes " +
                                    test::quoted(out / "meshes") + " --no-previews -q");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const Json report = Json::parse(test::read_bytes(out / "report.json"));
  const std::string name = job.value("name", "job");
  std::string gcode_file = name + ".gcode";
  if (job.contains("output") && job["output"].contains("gcode_file"))
    gcode_file = job["output"]["gcode_file"];
  std::optional<io::GcodeProgram> program;
  for (const Claim& c : b.claims) {
    INFO(b.where << ": " << c.text);
    if (!c.gcode) {
      const std::optional<double> v = report_value(report, c.path);
      REQUIRE(v.has_value());
      INFO("report.json " << c.path << " = " << *v);
      CHECK(compare(*v, c.op, c.value));
      continue;
    }
    if (!program) program = io::read_gcode_file(out / gcode_file);
    const int w = program->word_index(c.word);
    REQUIRE(w >= 0);
    REQUIRE(fs::exists(out / "meshes" / (c.part + ".stl")));
    const TriangleMesh part = io::read_mesh(out / "meshes" / (c.part + ".stl"));
    std::size_t qualifying = 0, failing = 0;
    double first_bad = 0.0;
    for (const io::GcodeLayer& layer : program->layers) {
      REQUIRE(std::isfinite(layer.height_mm));
      for (const io::GcodeMove& m : layer.moves) {
        if (!m.deposition) continue;
        const Vec3 down{0, 0, 0.5 * layer.height_mm};
        if (inside_mesh(part, m.start - down) != c.inside ||
            inside_mesh(part, (m.start + m.end) * 0.5 - down) != c.inside ||
            inside_mesh(part, m.end - down) != c.inside)
          continue;
        ++qualifying;
        const double v = m.values[static_cast<std::size_t>(w)];
        if (!compare(v, c.op, c.value) && failing++ == 0) first_bad = v;
      }
    }
    INFO(qualifying << " moves " << (c.inside ? "inside " : "outside ") << c.part << ", "
                    << failing << " fail (first: " << first_bad << ")");
    CHECK(qualifying > 0);
    CHECK(failing == 0);
  }
}

void check_fragment_fields(const DocBlock& b, const fs::path& scratch) {
  const Json fields = Json::parse(b.json);
  REQUIRE(fields.is_array());
  io::write_binary_stl(scratch / "wall.stl", test::make_box({0, 0, 0}, {60, 12, 60}), "wall");
  io::write_binary_stl(scratch / "leaf.stl", test::make_box({20, -1, 20}, {40, 2, 40}), "leaf");
  for (const Json& f : fields)
    if (f.contains("file") && f["file"].is_string()) {
      const fs::path file = f["file"].get<std::string>();
      INFO(b.where << ": stand-in image for " << file);
      REQUIRE(file.extension() == ".png");
      render::Image8 gray(16, 16, 1);
      vgrade::write_file_atomically(scratch / file, render::encode_png(gray));
    }
  const Json job = {{"version", 1},
                    {"name", "fragment"},
                    {"parts",
                     {{{"name", "wall"}, {"role", "build"}, {"mesh", "wall.stl"}},
                      {{"name", "leaf"}, {"role", "child"}, {"mesh", "leaf.stl"}}}},
                    {"channels", {{"c", {{"nominal", 1.0}, {"fields", fields}}}}}};
  std::ofstream(scratch / "job.json") << job.dump(2);
  const auto validate = test::run_vgrade("validate " + test::quoted(scratch / "job.json"));
  INFO(b.where << ": " << validate.output);
  CHECK(validate.exit_code == 0);
}

std::vector<std::pair<std::string, std::string>> docs() {
  std::vector<std::pair<std::string, std::string>> all;
  all.emplace_back("README.md", test::read_bytes(test::source_path("README.md")));
  std::vector<fs::path> md;
  for (const auto& e : fs::directory_iterator(test::source_path("docs")))
    if (e.path().extension() == ".md") md.push_back(e.path());
  std::sort(md.begin(), md.end());
  for (const fs::path& p : md) all.emplace_back("docs/" + p.filename().string(), test::read_bytes(p));
  return all;
}

}  // namespace

TEST_CASE("doc-test annotations are strict", "[tools][docs]") {
  const std::string ok = "<!-- doc-test: run in examples/emboss-wall; report a.b[0] > 0\n"
                         "  gcode ESP inside leaf = 1.5 -->\n\n```json\n{}\n```\n";
  const auto blocks = doc_blocks(ok, "t.md");
  REQUIRE(blocks.size() == 1);
  CHECK(blocks[0].mode == "run");
  REQUIRE(blocks[0].claims.size() == 2);
  CHECK(blocks[0].claims[1].gcode);
  CHECK(blocks[0].claims[1].value == 1.5);
  const Json report = {{"a", {{"b", {3.0}}}}};
  CHECK(report_value(report, "a.b[0]") == 3.0);
  CHECK_FALSE(report_value(report, "a.c").has_value());
  // Each of these must be refused.
  for (const std::string bad :
       {"```json\n{}\n```\n",                                                  // no annotation
        "<!-- doc-test: run in x; gcode ESP near leaf = 1 -->\n```json\n{}\n```\n",  // unknown
        "<!-- doc-test: run in x; report a ~ 1 -->\n```json\n{}\n```\n",        // bad operator
        "<!-- doc-test: output; report a > 1 -->\n```json\n{}\n```\n",          // claim, no run
        "<!-- doc-test: report a > 1x -->\n```json\n{}\n```\n",                 // not a number
        "<!-- doc-test: output -->\ntext\n```json\n{}\n```\n"}) {               // not directly
    INFO(bad);
    CHECK_THROWS_AS(doc_blocks(bad, "t.md"), std::runtime_error);
  }
}

TEST_CASE("every JSON block of README.md and docs/*.md runs and its claims hold",
          "[tools][docs][slow]") {
  const fs::path scratch = test::scratch_dir("docs-run");
  std::size_t runs = 0, claims = 0, blocks = 0;
  for (const auto& [name, text] : docs()) {
    std::vector<DocBlock> found;
    try {
      found = doc_blocks(text, name);
    } catch (const std::runtime_error& e) {
      FAIL(e.what());
    }
    for (const DocBlock& b : found) {
      INFO(b.where << " (" << b.mode << " " << b.argument << ")");
      ++blocks;
      const fs::path dir = scratch / std::to_string(blocks);
      fs::create_directories(dir);
      const Json parsed = Json::parse(b.json, nullptr, false);
      REQUIRE_FALSE(parsed.is_discarded());
      if (b.mode == "run") {
        check_run_block(b, dir);
        ++runs;
        claims += b.claims.size();
      } else if (b.mode == "fragment fields") {
        check_fragment_fields(b, dir);
      } else if (b.mode == "same as") {
        CHECK(parsed == Json::parse(test::read_bytes(test::source_path(b.argument))));
      } else {
        CHECK(b.mode == "output");
      }
    }
  }
  CHECK(runs >= 1);
  CHECK(claims >= 3);
  fs::remove_all(scratch);
}

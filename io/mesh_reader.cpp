#include "io/mesh_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <string_view>
#include <system_error>
#include <utility>

#include "core/error.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::io {

namespace {

constexpr std::size_t kStlHeaderBytes = 84;
constexpr std::size_t kStlTriangleBytes = 50;

std::string coord_text(double v) {
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

bool finite(const Vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

double first_nonfinite(const Vec3& p) {
  if (!std::isfinite(p.x)) return p.x;
  if (!std::isfinite(p.y)) return p.y;
  return p.z;
}

// Welds corners with bit-identical coordinates (after folding -0 into +0) into shared vertices,
// numbered in first-seen order, so the result does not depend on the hash function.
class VertexWelder {
 public:
  explicit VertexWelder(std::size_t expected) {
    std::size_t capacity = 16;
    while (capacity < expected * 2) capacity <<= 1;
    slots_.assign(capacity, kEmpty);
    mask_ = capacity - 1;
    vertices_.reserve(expected);
  }

  std::uint32_t insert(Vec3 p) {
    p = {p.x + 0.0, p.y + 0.0, p.z + 0.0};  // -0.0 + 0.0 == +0.0
    if (vertices_.size() * 2 >= slots_.size()) grow();
    std::size_t slot = hash(p) & mask_;
    while (true) {
      const std::uint32_t index = slots_[slot];
      if (index == kEmpty) {
        const auto fresh = static_cast<std::uint32_t>(vertices_.size());
        slots_[slot] = fresh;
        vertices_.push_back(p);
        return fresh;
      }
      if (vertices_[index] == p) return index;
      slot = (slot + 1) & mask_;
    }
  }

  std::vector<Vec3> take() { return std::move(vertices_); }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;

  static std::size_t hash(const Vec3& p) {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (double c : {p.x, p.y, p.z}) {
      h ^= std::bit_cast<std::uint64_t>(c);
      h *= 0xff51afd7ed558ccdull;
      h ^= h >> 32;
    }
    return static_cast<std::size_t>(h);
  }

  void grow() {
    std::vector<std::uint32_t> bigger(slots_.size() * 2, kEmpty);
    mask_ = bigger.size() - 1;
    for (std::uint32_t i = 0; i < vertices_.size(); ++i) {
      std::size_t slot = hash(vertices_[i]) & mask_;
      while (bigger[slot] != kEmpty) slot = (slot + 1) & mask_;
      bigger[slot] = i;
    }
    slots_ = std::move(bigger);
  }

  std::vector<std::uint32_t> slots_;
  std::size_t mask_ = 0;
  std::vector<Vec3> vertices_;
};

// Re-indexes `mesh` so vertices with identical coordinates become one; returns how many merged.
std::size_t weld(TriangleMesh& mesh) {
  VertexWelder welder(mesh.vertices.size());
  std::vector<std::uint32_t> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) remap[i] = welder.insert(mesh.vertices[i]);
  for (auto& f : mesh.faces)
    for (auto& v : f) v = remap[v];
  const std::size_t before = mesh.vertices.size();
  mesh.vertices = welder.take();
  return before - mesh.vertices.size();
}

// ---------------------------------------------------------------------------------------------
// Binary STL: a small direct reader, because it validates the size and is the hot path.

bool looks_like_text(std::string_view data) {
  const std::size_t n = std::min<std::size_t>(data.size(), 1024);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(data[i]);
    if (c == 0 || c > 126 || (c < 32 && c != '\n' && c != '\r' && c != '\t')) return false;
  }
  return true;
}

bool starts_with_solid(std::string_view data) {
  std::size_t i = 0;
  while (i < data.size() && std::isspace(static_cast<unsigned char>(data[i]))) ++i;
  return data.substr(i, 5) == "solid";
}

enum class StlKind { Binary, Ascii };

// `text` is `data` without a UTF-8 byte-order mark.
StlKind detect_stl(const std::string& file, std::string_view data, std::string_view text) {
  const bool ascii = starts_with_solid(text) && looks_like_text(text);
  if (data.size() >= kStlHeaderBytes) {
    std::uint32_t count = 0;
    std::memcpy(&count, data.data() + 80, 4);
    const std::uint64_t expected = kStlHeaderBytes + std::uint64_t{kStlTriangleBytes} * count;
    const bool size_matches = expected == data.size();
    // Many exporters write "solid ..." into binary headers: trust the size, then the bytes.
    if (size_matches && (!starts_with_solid(data) || !looks_like_text(data.substr(80)))) {
      return StlKind::Binary;
    }
    if (ascii) return StlKind::Ascii;
    throw InputError(file, "",
                     "binary STL header announces " + std::to_string(count) + " triangles (" +
                         std::to_string(expected) + " bytes) but the file has " +
                         std::to_string(data.size()) + " bytes (" +
                         (expected > data.size() ? "truncated" : "trailing data") + ")");
  }
  if (ascii) return StlKind::Ascii;
  throw InputError(file, "",
                   "too short for a binary STL (" + std::to_string(data.size()) +
                       " bytes, the header alone is 84) and not an ASCII STL");
}

TriangleMesh read_binary_stl(const std::string& file, std::string_view data,
                             MeshReadReport& report) {
  std::uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  if (count == 0) throw InputError(file, "", "binary STL with no triangles");
  TriangleMesh mesh;
  mesh.faces.resize(count);
  VertexWelder welder(std::size_t{count} / 2 + 16);
  const char* record = data.data() + kStlHeaderBytes;
  for (std::uint32_t t = 0; t < count; ++t, record += kStlTriangleBytes) {
    float xyz[9];
    std::memcpy(xyz, record + 12, sizeof xyz);  // skip the facet normal, recomputed on demand
    for (int c = 0; c < 3; ++c) {
      const Vec3 p{xyz[3 * c], xyz[3 * c + 1], xyz[3 * c + 2]};
      if (!finite(p)) {
        throw InputError(file, "triangle " + std::to_string(t + 1),
                         "vertex " + std::to_string(c + 1) + " has a non-finite coordinate (" +
                             coord_text(first_nonfinite(p)) + ")");
      }
      mesh.faces[t][c] = welder.insert(p);
    }
  }
  mesh.vertices = welder.take();
  report.format = "stl-binary";
  report.input_triangles = count;
  report.merged_vertices = std::size_t{count} * 3 - mesh.vertices.size();
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// A face soup as parsed, before welding: what every reader below produces.
struct Soup {
  std::vector<Vec3> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::size_t polygons = 0;     // faces with more than 3 corners, fan-triangulated
  std::size_t short_faces = 0;  // faces with fewer than 3 corners, dropped

  void add_polygon(const std::vector<std::uint32_t>& corners) {
    if (corners.size() < 3) {
      ++short_faces;
      return;
    }
    if (corners.size() > 3) ++polygons;
    for (std::size_t i = 1; i + 1 < corners.size(); ++i)
      triangles.push_back({corners[0], corners[i], corners[i + 1]});
  }
};

TriangleMesh finish(const std::string& file, const std::string& format, Soup soup,
                    MeshReadReport& report) {
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    if (!finite(soup.points[i])) {
      throw InputError(
          file, "vertex " + std::to_string(i + 1),
          "non-finite coordinate (" + coord_text(first_nonfinite(soup.points[i])) + ")");
    }
  }
  if (soup.triangles.empty()) {
    throw InputError(file, "",
                     "no triangles (" + std::to_string(soup.points.size()) + " vertices, " +
                         std::to_string(soup.short_faces) + " faces with under 3 corners)");
  }
  if (soup.polygons > 0) {
    report.warnings.push_back(std::to_string(soup.polygons) +
                              " polygons with more than 3 corners were fan-triangulated");
  }
  if (soup.short_faces > 0) {
    report.warnings.push_back(std::to_string(soup.short_faces) +
                              " faces with fewer than 3 corners were dropped");
  }
  TriangleMesh mesh;
  mesh.vertices = std::move(soup.points);
  mesh.faces = std::move(soup.triangles);
  report.format = format;
  report.input_triangles = mesh.faces.size();
  report.merged_vertices = weld(mesh);
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Text formats (ASCII STL, OBJ, OFF) have small parsers of their own: OpenMesh's readers skip
// unparsable vertex lines (shifting every later index), drop faces with a repeated corner and
// accept truncated files without a word, and they read coordinates as float.

// Walks a text file line by line; tokens are separated by blanks, `#` starts a comment.
class LineReader {
 public:
  explicit LineReader(std::string_view text, bool hash_comments = true)
      : text_(text), hash_comments_(hash_comments) {}

  /// Advances to the next line; false at the end of the file.
  bool next() {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
    line_ = text_.substr(pos_, end - pos_);
    if (hash_comments_) line_ = line_.substr(0, std::min(line_.find('#'), line_.size()));
    pos_ = end + 1;
    ++line_number_;
    return true;
  }
  /// The next token on the current line, empty when the line is used up.
  std::string_view token() {
    std::size_t i = 0;
    while (i < line_.size() && is_blank(line_[i])) ++i;
    std::size_t j = i;
    while (j < line_.size() && !is_blank(line_[j])) ++j;
    const std::string_view t = line_.substr(i, j - i);
    line_ = line_.substr(j);
    return t;
  }
  /// True when nothing but blanks is left on the current line.
  bool blank() const {
    for (char c : line_)
      if (!is_blank(c)) return false;
    return true;
  }
  std::size_t line_number() const { return line_number_; }
  std::string where() const { return "line " + std::to_string(line_number_); }

 private:
  static bool is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
  }
  std::string_view text_;
  std::string_view line_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
  bool hash_comments_;
};

// A coordinate. "nan", "inf" and overflowing values are read and reported as non-finite.
double parse_coordinate(const std::string& file, const LineReader& lines, std::string_view t) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc::result_out_of_range) {
    const bool tiny = t.find_first_of("eE") != std::string_view::npos &&
                      t.find('-', t.find_first_of("eE")) != std::string_view::npos;
    if (tiny) return 0.0;  // underflow to zero is harmless
    throw InputError(file, lines.where(),
                     "non-finite coordinate ('" + std::string(t) + "' overflows)");
  }
  if (ec != std::errc() || ptr != t.data() + t.size()) {
    throw InputError(file, lines.where(),
                     t.empty() ? "missing coordinate" : "not a number: '" + std::string(t) + "'");
  }
  if (!std::isfinite(value)) {
    throw InputError(file, lines.where(), "non-finite coordinate (" + std::string(t) + ")");
  }
  return value;
}

Vec3 parse_point(const std::string& file, LineReader& lines) {
  const double x = parse_coordinate(file, lines, lines.token());
  const double y = parse_coordinate(file, lines, lines.token());
  const double z = parse_coordinate(file, lines, lines.token());
  return {x, y, z};
}

long long parse_integer(const std::string& file, const LineReader& lines, std::string_view t,
                        const char* what) {
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) {
    throw InputError(file, lines.where(),
                     std::string("expected ") + what + ", found '" + std::string(t) + "'");
  }
  return value;
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

Soup parse_ascii_stl(const std::string& file, std::string_view text) {
  Soup soup;
  LineReader lines(text, false);
  std::vector<std::uint32_t> loop;
  bool in_solid = false;
  bool in_loop = false;
  std::size_t solids = 0;
  while (lines.next()) {
    for (std::string_view t = lines.token(); !t.empty(); t = lines.token()) {
      if (equals_ignoring_case(t, "vertex")) {
        if (!in_loop) throw InputError(file, lines.where(), "'vertex' outside 'outer loop'");
        const Vec3 p = parse_point(file, lines);
        loop.push_back(static_cast<std::uint32_t>(soup.points.size()));
        soup.points.push_back(p);
      } else if (equals_ignoring_case(t, "facet")) {
        if (!in_solid) throw InputError(file, lines.where(), "'facet' outside 'solid'");
        // "facet normal nx ny nz": the normal is recomputed from the winding, so it is skipped
        // (some exporters write nan there for degenerate facets).
        break;
      } else if (equals_ignoring_case(t, "outer")) {
        if (in_loop) throw InputError(file, lines.where(), "'outer loop' inside a loop");
        in_loop = true;
        loop.clear();
        break;
      } else if (equals_ignoring_case(t, "endloop")) {
        if (!in_loop) throw InputError(file, lines.where(), "'endloop' without 'outer loop'");
        in_loop = false;
        soup.add_polygon(loop);
      } else if (equals_ignoring_case(t, "endfacet")) {
        if (in_loop) throw InputError(file, lines.where(), "'endfacet' before 'endloop'");
      } else if (equals_ignoring_case(t, "solid")) {
        if (in_solid) throw InputError(file, lines.where(), "'solid' inside a solid");
        in_solid = true;
        ++solids;
        break;  // the rest of the line is the solid's name
      } else if (equals_ignoring_case(t, "endsolid")) {
        if (!in_solid || in_loop) throw InputError(file, lines.where(), "unexpected 'endsolid'");
        in_solid = false;
        break;
      } else {
        throw InputError(file, lines.where(), "unexpected '" + std::string(t.substr(0, 40)) + "'");
      }
    }
  }
  if (solids == 0) throw InputError(file, "", "ASCII STL without 'solid'");
  if (in_solid || in_loop) {
    throw InputError(file, lines.where(),
                     "truncated ASCII STL: file ends inside a " +
                         std::string(in_loop ? "facet" : "solid") + " (no 'endsolid')");
  }
  return soup;
}

Soup parse_obj(const std::string& file, std::string_view text) {
  Soup soup;
  LineReader lines(text);
  std::vector<std::uint32_t> corners;
  // Positive indices may point forward; they are checked once every vertex is known.
  std::size_t first_bad_line = 0;
  long long first_bad_index = 0;
  std::vector<std::pair<std::size_t, std::size_t>> face_lines;  // (first triangle, line)
  while (lines.next()) {
    const std::string_view kind = lines.token();
    if (kind == "v") {
      soup.points.push_back(parse_point(file, lines));
    } else if (kind == "f" || kind == "fo") {
      corners.clear();
      for (std::string_view t = lines.token(); !t.empty(); t = lines.token()) {
        const long long index = parse_integer(
            file, lines, t.substr(0, std::min(t.find('/'), t.size())), "a vertex index");
        const auto count = static_cast<long long>(soup.points.size());
        const long long resolved = index < 0 ? count + index : index - 1;
        if (index == 0 || resolved < 0 || resolved > 0xfffffffeLL) {
          throw InputError(file, lines.where(),
                           "vertex index " + std::to_string(index) + " out of range");
        }
        corners.push_back(static_cast<std::uint32_t>(resolved));
      }
      face_lines.emplace_back(soup.triangles.size(), lines.line_number());
      soup.add_polygon(corners);
    }
    // vn, vt, g, o, s, l, usemtl, mtllib...: not geometry we use.
  }
  for (std::size_t k = 0; k < face_lines.size() && first_bad_line == 0; ++k) {
    const std::size_t end =
        k + 1 < face_lines.size() ? face_lines[k + 1].first : soup.triangles.size();
    for (std::size_t t = face_lines[k].first; t < end && first_bad_line == 0; ++t)
      for (std::uint32_t v : soup.triangles[t])
        if (v >= soup.points.size()) {
          first_bad_line = face_lines[k].second;
          first_bad_index = static_cast<long long>(v) + 1;
        }
  }
  if (first_bad_line != 0) {
    throw InputError(file, "line " + std::to_string(first_bad_line),
                     "vertex index " + std::to_string(first_bad_index) + " out of range (" +
                         std::to_string(soup.points.size()) + " vertices)");
  }
  return soup;
}

Soup parse_off(const std::string& file, std::string_view text) {
  Soup soup;
  LineReader lines(text);
  auto next_token = [&](const char* what) {
    while (true) {
      const std::string_view t = lines.token();
      if (!t.empty()) return t;
      if (!lines.next())
        throw InputError(file, lines.where(), std::string("truncated OFF: missing ") + what);
    }
  };
  if (!lines.next()) throw InputError(file, "", "empty OFF file");
  const std::string_view magic = next_token("the OFF header");
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF" ||
      magic.find('4') != std::string_view::npos || magic.find('n') != std::string_view::npos) {
    throw InputError(file, lines.where(),
                     "not an OFF file (header '" + std::string(magic.substr(0, 20)) + "')");
  }
  std::string_view first = next_token("the vertex count");
  if (first == "BINARY") throw InputError(file, lines.where(), "binary OFF is not supported");
  const long long n_vertices = parse_integer(file, lines, first, "the vertex count");
  const long long n_faces =
      parse_integer(file, lines, next_token("the face count"), "the face count");
  parse_integer(file, lines, next_token("the edge count"), "the edge count");
  if (n_vertices < 0 || n_faces < 0 || n_vertices > 0xfffffffeLL)
    throw InputError(file, lines.where(), "negative or too large element counts");

  // A vertex line takes at least 6 bytes ("0 0 0\n"): never reserve more than the file can
  // hold, whatever the header announces (a count of 4e9 would ask for ~100 GB).
  soup.points.reserve(std::min(static_cast<std::size_t>(n_vertices), text.size() / 6 + 1));
  for (long long i = 0; i < n_vertices; ++i) {
    // One vertex per line; anything after x y z (normal, colour, texture) is ignored.
    do {
      if (!lines.next()) {
        throw InputError(file, lines.where(),
                         "truncated OFF: header announces " + std::to_string(n_vertices) +
                             " vertices, file ends after " + std::to_string(i));
      }
    } while (lines.blank());
    soup.points.push_back(parse_point(file, lines));
  }
  std::vector<std::uint32_t> corners;
  for (long long i = 0; i < n_faces; ++i) {
    do {
      if (!lines.next()) {
        throw InputError(file, lines.where(),
                         "truncated OFF: header announces " + std::to_string(n_faces) +
                             " faces, file ends after " + std::to_string(i));
      }
    } while (lines.blank());
    const long long n = parse_integer(file, lines, lines.token(), "a corner count");
    if (n < 0) throw InputError(file, lines.where(), "negative corner count");
    corners.clear();
    for (long long k = 0; k < n; ++k) {
      const std::string_view t = lines.token();
      if (t.empty()) throw InputError(file, lines.where(), "face has fewer indices than its count");
      const long long index = parse_integer(file, lines, t, "a vertex index");
      if (index < 0 || index >= n_vertices) {
        throw InputError(file, lines.where(),
                         "vertex index " + std::to_string(index) + " out of range (" +
                             std::to_string(n_vertices) + " vertices)");
      }
      corners.push_back(static_cast<std::uint32_t>(index));
    }
    soup.add_polygon(corners);  // a trailing face colour is ignored
  }
  return soup;
}

// ---------------------------------------------------------------------------------------------
// PLY (ASCII and binary, many property layouts) goes through OpenMesh's reader into a face soup:
// no half-edge structure, so nothing is dropped for being non-manifold.

class SoupImporter final : public OpenMesh::IO::BaseImporter {
 public:
  Soup soup;
  std::size_t faces_seen = 0;
  std::size_t bad_references = 0;  // faces naming a vertex that does not exist

  using VH = OpenMesh::VertexHandle;
  using HH = OpenMesh::HalfedgeHandle;
  using FH = OpenMesh::FaceHandle;
  using EH = OpenMesh::EdgeHandle;

  VH add_vertex(const OpenMesh::Vec3f& p) override { return push({p[0], p[1], p[2]}); }
  VH add_vertex(const OpenMesh::Vec3d& p) override { return push({p[0], p[1], p[2]}); }
  VH add_vertex() override { return push({}); }
  void set_point(VH v, const OpenMesh::Vec3f& p) override {
    if (v.is_valid() && static_cast<std::size_t>(v.idx()) < soup.points.size())
      soup.points[static_cast<std::size_t>(v.idx())] = {p[0], p[1], p[2]};
  }

  FH add_face(const VHandles& handles) override {
    ++faces_seen;
    corners_.clear();
    for (const VH& v : handles) {
      if (!v.is_valid() || static_cast<std::size_t>(v.idx()) >= soup.points.size()) {
        ++bad_references;
        return FH();
      }
      corners_.push_back(static_cast<std::uint32_t>(v.idx()));
    }
    soup.add_polygon(corners_);
    return FH(static_cast<int>(faces_seen - 1));
  }

  // Half-edge level construction and attributes are not needed for a face soup.
  HH add_edge(VH, VH) override { return HH(); }
  FH add_face(HH) override { return FH(); }
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FH, int) override {}
  void set_halfedge(VH, HH) override {}
  void set_normal(VH, const OpenMesh::Vec3f&) override {}
  void set_normal(VH, const OpenMesh::Vec3d&) override {}
  void set_color(VH, const OpenMesh::Vec3uc&) override {}
  void set_color(VH, const OpenMesh::Vec4uc&) override {}
  void set_color(VH, const OpenMesh::Vec3f&) override {}
  void set_color(VH, const OpenMesh::Vec4f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec2f&) override {}
  void set_status(VH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HH, HH) override {}
  void set_face(HH, FH) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HH, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HH, const OpenMesh::Vec3f&) override {}
  void set_status(HH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(EH, const OpenMesh::Vec3uc&) override {}
  void set_color(EH, const OpenMesh::Vec4uc&) override {}
  void set_color(EH, const OpenMesh::Vec3f&) override {}
  void set_color(EH, const OpenMesh::Vec4f&) override {}
  void set_status(EH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FH, const OpenMesh::Vec3f&) override {}
  void set_normal(FH, const OpenMesh::Vec3d&) override {}
  void set_color(FH, const OpenMesh::Vec3uc&) override {}
  void set_color(FH, const OpenMesh::Vec4uc&) override {}
  void set_color(FH, const OpenMesh::Vec3f&) override {}
  void set_color(FH, const OpenMesh::Vec4f&) override {}
  void set_status(FH, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

  void reserve(unsigned int n_vertices, unsigned int, unsigned int n_faces) override {
    // The counts come from the file's header: trust them only as far as the file is long.
    soup.points.reserve(std::min<std::size_t>(n_vertices, max_elements));
    soup.triangles.reserve(std::min<std::size_t>(n_faces, max_elements));
  }
  std::size_t max_elements = 0;  ///< file size in bytes: no element takes less than a byte
  std::size_t n_vertices() const override { return soup.points.size(); }
  std::size_t n_faces() const override { return faces_seen; }
  std::size_t n_edges() const override { return 0; }

 private:
  VH push(Vec3 p) {
    soup.points.push_back(p);
    return VH(static_cast<int>(soup.points.size() - 1));
  }
  std::vector<std::uint32_t> corners_;
};

// OpenMesh's reader registry and its log streams are process-wide; library code must not
// print, so the streams are switched off once and reads are serialised.
std::mutex& openmesh_mutex() {
  static std::mutex mutex;
  static std::once_flag silenced;
  std::call_once(silenced, [] {
    ::omerr().disable();
    ::omlog().disable();
    ::omout().disable();
  });
  return mutex;
}

// The element counts a PLY header announces, and whether the body is ASCII.
struct PlyHeader {
  long long vertices = -1;
  long long faces = -1;
  long long all_elements = 0;  // sum over every element's count
  bool ascii = false;
  std::size_t body_offset = 0;
};

bool is_ply_type(std::string_view t) {
  for (const char* known : {"char", "uchar", "short", "ushort", "int", "uint", "float", "double",
                            "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32",
                            "float64"})
    if (t == known) return true;
  return false;
}

bool is_whole_number(std::string_view t, double* value = nullptr) {
  double v = 0.0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (value) *value = v;
  return !t.empty() && res.ec == std::errc{} && res.ptr == t.data() + t.size();
}

PlyHeader parse_ply_header(const std::string& file, std::string_view data) {
  PlyHeader header;
  bool have_format = false;
  // OpenMesh's header parser loops without end on some malformed headers (an unparsable
  // version, stray words), so only headers of the documented grammar reach it.
  auto bad_line = [&file](std::size_t line_number, const std::string& why) {
    return InputError(file, "line " + std::to_string(line_number), "malformed PLY header: " + why);
  };
  std::size_t line_number = 0;
  LineReader lines(data, false);
  if (!lines.next() || lines.token() != "ply")
    throw InputError(file, "line 1", "not a PLY file (no 'ply' magic)");
  std::size_t offset = 0;
  while (true) {
    const std::size_t line_start = offset;
    const std::size_t end = data.find('\n', line_start);
    if (end == std::string_view::npos)
      throw InputError(file, "", "truncated PLY header (no 'end_header')");
    offset = end + 1;
    // OpenMesh's header parser can spin on control bytes inside a header line; refuse them.
    for (std::size_t i = line_start; i < end; ++i) {
      const auto c = static_cast<unsigned char>(data[i]);
      if (c < 0x20 && c != '\t' && c != '\r')
        throw InputError(file, "", "PLY header holds a control byte (" + std::to_string(c) +
                                       ") at offset " + std::to_string(i) + "; malformed header");
    }
    LineReader line(data.substr(line_start, end - line_start), false);
    line.next();
    ++line_number;
    if (line_start == 0) continue;  // the "ply" magic, checked above
    const std::string_view key = line.token();
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      const std::string_view kind = line.token();
      if (have_format || (kind != "ascii" && kind != "binary_little_endian" &&
                          kind != "binary_big_endian") ||
          !is_whole_number(line.token()) || !line.token().empty())
        throw bad_line(line_number, "expected one 'format ascii|binary_little_endian|"
                                    "binary_big_endian <version>' line");
      have_format = true;
      header.ascii = kind == "ascii";
    } else if (key == "property") {
      const std::string_view type = line.token();
      bool ok = false;
      if (type == "list") {
        ok = is_ply_type(line.token()) && is_ply_type(line.token()) && !line.token().empty();
      } else {
        ok = is_ply_type(type) && !line.token().empty();
      }
      if (!ok || !line.token().empty())
        throw bad_line(line_number, "expected 'property <type> <name>' or "
                                    "'property list <type> <type> <name>'");
    } else if (key == "element") {
      if (!have_format) throw bad_line(line_number, "'element' before 'format'");
      const std::string_view name = line.token();
      const std::string_view count = line.token();
      if (!is_whole_number(count) || !line.token().empty())
        throw bad_line(line_number, "expected 'element <name> <count>'");
      long long n = -1;
      std::from_chars(count.data(), count.data() + count.size(), n);
      if (n < 0)
        throw InputError(file, "", "PLY element '" + std::string(name) + "' has no valid count");
      header.all_elements += n;
      if (name == "vertex") header.vertices = n;
      if (name == "face") header.faces = n;
    } else if (key == "end_header") {
      if (!have_format) throw bad_line(line_number, "no 'format' line");
      header.body_offset = offset;
      return header;
    } else {
      throw bad_line(line_number, "unknown keyword '" + std::string(key.substr(0, 32)) + "'");
    }
  }
}

Soup read_ply(const std::filesystem::path& path, std::string_view data) {
  const std::string file = path.string();
  const PlyHeader header = parse_ply_header(file, data);
  if (header.vertices < 0 || header.faces < 0)
    throw InputError(file, "", "PLY header lacks a vertex or face element");
  if (header.ascii) {
    // OpenMesh's ASCII parser stops quietly at "nan"/"inf" and reads past the end of a
    // truncated body; find both first. An ASCII PLY has one element per line.
    LineReader lines(data.substr(header.body_offset), false);
    long long element_lines = 0;
    while (lines.next()) {
      if (!lines.blank()) ++element_lines;
      for (std::string_view t = lines.token(); !t.empty(); t = lines.token()) {
        if (t.find_first_of("nNiI") != std::string_view::npos) {
          double value = 0.0;
          std::from_chars(t.data() + (t.front() == '+'), t.data() + t.size(), value);
          if (!std::isfinite(value)) {
            throw InputError(file, "body line " + std::to_string(lines.line_number()),
                             "non-finite coordinate (" + std::string(t) + ")");
          }
        }
      }
    }
    if (element_lines < header.all_elements) {
      throw InputError(file, "",
                       "truncated PLY: header announces " + std::to_string(header.all_elements) +
                           " elements, body has " + std::to_string(element_lines) + " lines");
    }
  }
  SoupImporter importer;
  importer.max_elements = data.size();
  bool ok = false;
  {
    std::lock_guard lock(openmesh_mutex());
    OpenMesh::IO::Options options;
    ok = OpenMesh::IO::IOManager().read(file, importer, options);
  }
  if (!ok) throw InputError(file, "", "cannot parse as PLY (malformed file)");
  if (importer.bad_references > 0) {
    throw InputError(
        file, "",
        std::to_string(importer.bad_references) + " faces reference vertices that do not exist");
  }
  if (static_cast<long long>(importer.soup.points.size()) != header.vertices ||
      static_cast<long long>(importer.faces_seen) != header.faces) {
    throw InputError(file, "",
                     "PLY header announces " + std::to_string(header.vertices) + " vertices and " +
                         std::to_string(header.faces) + " faces, read " +
                         std::to_string(importer.soup.points.size()) + " and " +
                         std::to_string(importer.faces_seen) + " (truncated or malformed)");
  }
  return std::move(importer.soup);
}

// The file's bytes, memory-mapped (no copy: meshes are read once, front to back) or, where
// mapping is not possible, read into memory.
class FileBytes {
 public:
  explicit FileBytes(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd >= 0 && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p =
          ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
      if (p != MAP_FAILED) {
        mapped_ = p;
        size_ = static_cast<std::size_t>(st.st_size);
        ::madvise(p, size_, MADV_SEQUENTIAL);
      }
    }
    if (fd >= 0) ::close(fd);
    if (!mapped_) copy_ = read_file(path);  // names the file when missing or unreadable
  }
  ~FileBytes() {
    if (mapped_) ::munmap(mapped_, size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  std::string_view view() const {
    return mapped_ ? std::string_view(static_cast<const char*>(mapped_), size_)
                   : std::string_view(copy_);
  }

 private:
  void* mapped_ = nullptr;
  std::size_t size_ = 0;
  std::string copy_;
};

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

TriangleMesh read_mesh(const std::filesystem::path& path, MeshReadReport* report) {
  const std::string file = path.string();
  const std::string ext = lower_extension(path);
  if (ext != ".stl" && ext != ".obj" && ext != ".ply" && ext != ".off") {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw InputError(file, "", "file not found");
    throw InputError(file, "",
                     "unknown mesh format '" + ext + "' (expected .stl, .obj, .ply or .off)");
  }
  MeshReadReport local;
  MeshReadReport& out = report ? *report : local;
  out = {};

  const FileBytes bytes(path);
  const std::string_view data = bytes.view();
  if (data.empty()) throw InputError(file, "", "empty file (0 bytes)");

  // A UTF-8 byte-order mark would otherwise hide the first line of a text format.
  std::string_view text = data;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  if (ext == ".stl") {
    if (detect_stl(file, data, text) == StlKind::Binary) return read_binary_stl(file, data, out);
    return finish(file, "stl-ascii", parse_ascii_stl(file, text), out);
  }
  if (ext == ".obj") return finish(file, "obj", parse_obj(file, text), out);
  if (ext == ".off") return finish(file, "off", parse_off(file, text), out);
  return finish(file, "ply", read_ply(path, data), out);
}

}  // namespace vgrade::io

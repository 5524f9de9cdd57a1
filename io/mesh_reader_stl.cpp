// STL, binary and ASCII.
#include <cctype>
#include <cstring>

#include "core/error.hpp"
#include "io/mesh_reader_impl.hpp"

namespace vgrade::io::detail {

namespace {

constexpr std::size_t kStlHeaderBytes = 84;
constexpr std::size_t kStlTriangleBytes = 50;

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

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

}  // namespace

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

// Binary STL: a small direct reader, because it validates the size and is the hot path.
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

}  // namespace vgrade::io::detail

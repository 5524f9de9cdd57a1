// Wavefront OBJ: vertices and faces; normals, texture coordinates and groups are skipped.
#include "core/error.hpp"
#include "io/mesh_reader_impl.hpp"

namespace vgrade::io::detail {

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

}  // namespace vgrade::io::detail

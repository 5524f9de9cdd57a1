#include <charconv>
#include <system_error>

#include "core/error.hpp"
#include "core/module_loader.hpp"
#include "io/mesh_reader_impl.hpp"
#include "io/ply_module.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (io/CMakeLists.txt)"
#endif

namespace vgrade::io::detail {

namespace {

// PLY bodies go through OpenMesh's reader, in the PLY module (io/ply_module.hpp), loaded on
// first use; the header is checked here first.
#ifdef VGRADE_PLY_LINKED

const PlyModule* load_module() { return vgrade_ply_module(); }

#else

const PlyModule* load_module() {
  return static_cast<const PlyModule*>(load_vgrade_module(
      VGRADE_MODULE_SPEC(VGRADE_PLY, "PLY module", "vgrade_ply_module",
                         "reading PLY files needs", &ply_module_loaded)));
}

#endif

LazyModule<PlyModule> g_module{load_module};

// The element counts a PLY header announces, and whether the body is ASCII.
struct PlyElement {
  std::string name;
  long long count = 0;
  std::size_t min_bytes = 0;  // in a binary body: its scalars, and each list's count
  std::size_t line = 0;
};

struct PlyHeader {
  long long vertices = -1;
  long long faces = -1;
  long long all_elements = 0;  // sum over every element's count
  bool ascii = false;
  std::size_t body_offset = 0;
  std::vector<PlyElement> elements;
};

// The size in bytes of a PLY scalar type, 0 for a word that is none.
std::size_t ply_type_bytes(std::string_view t) {
  static constexpr std::pair<const char*, std::size_t> kTypes[] = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  for (const auto& [name, bytes] : kTypes)
    if (t == name) return bytes;
  return 0;
}

bool is_ply_type(std::string_view t) { return ply_type_bytes(t) > 0; }

bool is_whole_number(std::string_view t, double* value = nullptr) {
  double v = 0.0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (value) *value = v;
  return !t.empty() && res.ec == std::errc{} && res.ptr == t.data() + t.size();
}

PlyHeader parse_ply_header(const std::string& file, std::string_view data) {
  PlyHeader header;
  bool have_format = false;
  bool have_element = false;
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
      // PLY has one version, 1.0. Any other number once reached OpenMesh, whose reader looped
      // forever on "format ascii 1e39" (found by fuzz_mesh_ply).
      const std::string_view version = line.token();
      if (have_format || (kind != "ascii" && kind != "binary_little_endian" &&
                          kind != "binary_big_endian") ||
          (version != "1.0" && version != "1") || !line.token().empty())
        throw bad_line(line_number, "expected one 'format ascii|binary_little_endian|"
                                    "binary_big_endian 1.0' line");
      have_format = true;
      header.ascii = kind == "ascii";
    } else if (key == "property") {
      // A property belongs to the element before it; OpenMesh wrote through an empty element
      // list for one that comes first (a segfault, found by fuzz_ply_header).
      if (!have_element) throw bad_line(line_number, "'property' before any 'element'");
      const std::string_view type = line.token();
      bool ok = false;
      if (type == "list") {
        const std::size_t count_bytes = ply_type_bytes(line.token());
        ok = count_bytes > 0 && is_ply_type(line.token()) && !line.token().empty();
        header.elements.back().min_bytes += count_bytes;
      } else {
        ok = is_ply_type(type) && !line.token().empty();
        header.elements.back().min_bytes += ply_type_bytes(type);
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
      have_element = true;
      header.elements.push_back({std::string(name.substr(0, 32)), n, 0, line_number});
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

}  // namespace

Soup read_ply(const std::filesystem::path& path, std::string_view data) {
  const std::string file = path.string();
  const PlyHeader header = parse_ply_header(file, data);
  if (header.vertices < 0 || header.faces < 0)
    throw InputError(file, "", "PLY header lacks a vertex or face element");
  // OpenMesh reads (and allocates for) every element a header announces, past the end of the
  // file: one with 1e16 vertices, or 1e16 of an element without properties, ran for minutes
  // and took 9 GB (found by fuzz_mesh_ply). Each element takes a line of an ASCII body (counted
  // below) and at least its scalars' and list counts' bytes of a binary one.
  const std::size_t body_bytes = data.size() - header.body_offset;
  std::size_t needed = 0;
  for (const PlyElement& e : header.elements) {
    if (e.count > 0 && e.min_bytes == 0)
      throw InputError(file, "line " + std::to_string(e.line),
                       "malformed PLY header: element '" + e.name + "' has no properties");
    // An element with no entries needs no bytes, and may have no properties (it divided by
    // zero here: SIGFPE, found by fuzz_mesh_ply).
    if (header.ascii || e.count == 0) continue;
    const std::size_t left = body_bytes - std::min(needed, body_bytes);
    if (static_cast<unsigned long long>(e.count) > left / e.min_bytes)
      throw InputError(file, "line " + std::to_string(e.line),
                       "truncated PLY: element '" + e.name + "' announces " +
                           std::to_string(e.count) + " entries of at least " +
                           std::to_string(e.min_bytes) + " bytes, the binary body has " +
                           std::to_string(left) + " bytes left for them");
    needed += static_cast<std::size_t>(e.count) * e.min_bytes;
  }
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
  PlyBody importer = g_module.get().read(file, data.size());
  if (!importer.ok) throw InputError(file, "", "cannot parse as PLY (malformed file)");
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

}  // namespace vgrade::io::detail

namespace vgrade::io {

bool ply_module_loaded() { return detail::g_module.loaded(); }

}  // namespace vgrade::io

// The 3MF module (io/project_3mf_module.hpp), libvgrade_3mf.so: reads 3MF projects. libzip
// opens the package (and mends dangling relationships, which lib3mf refuses), lib3mf reads
// the model, expat reads PrusaSlicer's volume config.
#include "io/project_3mf_module.hpp"

#include <Model/COM/NMR_DLLInterfaces.h>
#include <expat.h>
#include <zip.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/module_loader.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (io/CMakeLists.txt)"
#endif

namespace vgrade::io {

namespace {

// The largest part read out of a package (the model itself is read by lib3mf from the whole
// package's bytes): configs and relationships are a few kilobytes.
constexpr zip_uint64_t kMaxSidePartBytes = 64u << 20;
constexpr int kMaxComponentDepth = 32;
// lib3mf 1.8's NMR_ERROR_NAMESPACE_INVALID_ATTRIBUTE ("Invalid Attribute in namespace.").
constexpr unsigned kInvalidAttributeInNamespace = 32935;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------------------------------------
// The zip package.

std::string zip_error_text(zip_error_t* error) {
  const char* s = zip_error_strerror(error);
  return s ? s : "unknown zip error";
}

// A read-only zip archive over bytes that outlive it.
class ZipArchive {
 public:
  ZipArchive(std::string_view bytes, const std::string& file) : file_(file) {
    zip_error_t error;
    zip_error_init(&error);
    zip_source_t* source = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &error);
    if (!source) {
      const std::string text = zip_error_text(&error);
      zip_error_fini(&error);
      throw InputError(file, "", "cannot read the 3MF package: " + text);
    }
    archive_ = zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &error);
    if (!archive_) {
      zip_source_free(source);
      const std::string text = zip_error_text(&error);
      zip_error_fini(&error);
      throw InputError(file, "",
                       "not a 3MF file: not a readable zip package (libzip: " + text +
                           "); the file is truncated or not a 3MF");
    }
    zip_error_fini(&error);
  }
  ~ZipArchive() {
    if (archive_) zip_discard(archive_);
  }
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  zip_t* get() const { return archive_; }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    const zip_int64_t n = zip_get_num_entries(archive_, 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      const char* name = zip_get_name(archive_, static_cast<zip_uint64_t>(i), 0);
      out.push_back(name ? name : "");
    }
    return out;
  }

  /// The part named `name` (no leading '/', case-insensitive as OPC part names are), or
  /// nullopt when the package has none.
  std::optional<std::string> read(const std::string& name) const {
    const zip_int64_t index = zip_name_locate(archive_, name.c_str(), ZIP_FL_NOCASE);
    if (index < 0) return std::nullopt;
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(archive_, static_cast<zip_uint64_t>(index), 0, &st) != 0 ||
        !(st.valid & ZIP_STAT_SIZE))
      throw InputError(file_, name, "unreadable zip entry");
    if (st.size > kMaxSidePartBytes)
      throw InputError(file_, name,
                       "part of " + std::to_string(st.size) + " bytes, over the limit of " +
                           std::to_string(kMaxSidePartBytes));
    zip_file_t* f = zip_fopen_index(archive_, static_cast<zip_uint64_t>(index), 0);
    if (!f)
      throw InputError(file_, name,
                       "cannot open zip entry: " + std::string(zip_strerror(archive_)));
    std::string data(static_cast<std::size_t>(st.size), '\0');
    const zip_int64_t got = zip_fread(f, data.data(), st.size);
    const bool ok = got == static_cast<zip_int64_t>(st.size);
    const std::string reason = ok ? "" : zip_file_strerror(f);
    zip_fclose(f);
    if (!ok) throw InputError(file_, name, "zip entry cut short or corrupt (" + reason + ")");
    return data;
  }

 private:
  std::string file_;
  zip_t* archive_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// XML through expat: a start-element callback with the attributes as a map.

using Attributes = std::map<std::string, std::string>;
using StartElement = std::function<void(const std::string& name, const Attributes& attributes)>;
using EndElement = std::function<void(const std::string& name)>;

struct XmlHandlers {
  StartElement start;
  EndElement end;
};

// The element name without its namespace prefix ("slic3rpe:foo" -> "foo").
std::string local_name(const char* name) {
  std::string s = name;
  const std::size_t colon = s.rfind(':');
  return colon == std::string::npos ? s : s.substr(colon + 1);
}

/// Parses `text`; returns an error message, empty when the XML is well formed.
std::string parse_xml(const std::string& text, XmlHandlers& handlers) {
  XML_Parser parser = XML_ParserCreate("UTF-8");
  if (!parser) throw std::bad_alloc();
  XML_SetUserData(parser, &handlers);
  XML_SetElementHandler(
      parser,
      [](void* data, const XML_Char* name, const XML_Char** atts) {
        auto* h = static_cast<XmlHandlers*>(data);
        if (!h->start) return;
        Attributes a;
        for (int i = 0; atts[i] && atts[i + 1]; i += 2) a[local_name(atts[i])] = atts[i + 1];
        h->start(local_name(name), a);
      },
      [](void* data, const XML_Char* name) {
        auto* h = static_cast<XmlHandlers*>(data);
        if (h->end) h->end(local_name(name));
      });
  std::string error;
  if (XML_Parse(parser, text.data(), static_cast<int>(text.size()), XML_TRUE) == XML_STATUS_ERROR)
    error = std::string(XML_ErrorString(XML_GetErrorCode(parser))) + " at line " +
            std::to_string(XML_GetCurrentLineNumber(parser));
  XML_ParserFree(parser);
  return error;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Relationships to parts the package does not hold. lib3mf 1.8 refuses the whole package for
// one (PrusaSlicer's command line lists /Metadata/thumbnail.png and writes no thumbnail), so
// such relationships are dropped and lib3mf reads a copy of the package without them.

// The part a relationship of `rels_name` ("3D/_rels/3dmodel.model.rels") points at.
std::string relationship_target(const std::string& rels_name, const std::string& target) {
  if (!target.empty() && target.front() == '/') return target.substr(1);
  // Relative to the folder of the source part: "3D/_rels/x.rels" is about "3D/x".
  std::string folder = rels_name.substr(0, rels_name.rfind("_rels/"));
  std::vector<std::string> parts;
  std::string path = folder + target, piece;
  for (std::size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (piece == "..") {
        if (!parts.empty()) parts.pop_back();
      } else if (!piece.empty() && piece != ".") {
        parts.push_back(piece);
      }
      piece.clear();
    } else {
      piece += path[i];
    }
  }
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : "/") + p;
  return out;
}

// The package with every dangling relationship dropped (nullopt: none dangles).
std::optional<std::string> without_dangling_relationships(const ZipArchive& zip,
                                                          const std::string& file,
                                                          std::vector<std::string>& warnings) {
  const std::vector<std::string> names = zip.names();
  std::set<std::string> present;
  for (const std::string& n : names) present.insert(lower(n));
  std::map<std::string, std::string> replaced;  // rels part -> its new text
  for (const std::string& name : names) {
    const std::string lname = lower(name);
    if (lname.size() < 5 || lname.compare(lname.size() - 5, 5, ".rels") != 0) continue;
    const std::optional<std::string> text = zip.read(name);
    if (!text) continue;
    std::vector<Attributes> kept;
    std::vector<std::string> dropped;
    std::size_t dangling = 0;
    XmlHandlers h;
    h.start = [&](const std::string& element, const Attributes& a) {
      if (element != "Relationship") return;
      const auto target = a.find("Target");
      const auto mode = a.find("TargetMode");
      const bool external = mode != a.end() && mode->second == "External";
      if (target != a.end() && !external &&
          !present.count(lower(relationship_target(name, target->second)))) {
        // A missing thumbnail loses nothing vgrade reads; anything else is worth a warning.
        const auto type = a.find("Type");
        const bool thumbnail =
            type != a.end() && type->second.size() >= 10 &&
            type->second.compare(type->second.size() - 10, 10, "/thumbnail") == 0;
        if (!thumbnail) dropped.push_back(target->second);
        ++dangling;
      } else {
        kept.push_back(a);
      }
    };
    if (!parse_xml(*text, h).empty() || dangling == 0) continue;  // lib3mf judges bad XML
    std::string xml =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships "
        "xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n";
    for (const Attributes& a : kept) {
      xml += " <Relationship";
      for (const auto& [key, value] : a) xml += " " + key + "=\"" + xml_escape(value) + "\"";
      xml += "/>\n";
    }
    xml += "</Relationships>\n";
    replaced[name] = std::move(xml);
    for (const std::string& d : dropped)
      warnings.push_back(name + " names " + d + ", which the package does not hold (ignored)");
  }
  if (replaced.empty()) return std::nullopt;

  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &error);
  zip_t* out = buffer ? zip_open_from_source(buffer, ZIP_TRUNCATE, &error) : nullptr;
  if (!out) {
    if (buffer) zip_source_free(buffer);
    const std::string text = zip_error_text(&error);
    zip_error_fini(&error);
    throw InputError(file, "", "cannot rebuild the 3MF package in memory: " + text);
  }
  zip_error_fini(&error);
  zip_source_keep(buffer);
  const auto fail = [&](const std::string& what) {
    const std::string text = zip_strerror(out);
    zip_discard(out);
    zip_source_free(buffer);
    throw InputError(file, what, "cannot copy the 3MF package: " + text);
  };
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    if (name.empty() || name.back() == '/') continue;  // folders: OPC has none of its own
    zip_source_t* s = nullptr;
    if (const auto it = replaced.find(name); it != replaced.end())
      s = zip_source_buffer(out, it->second.data(), it->second.size(), 0);
    else
      s = zip_source_zip(out, zip.get(), i, 0, 0, -1);
    if (!s) fail(name);
    if (zip_file_add(out, name.c_str(), s, ZIP_FL_ENC_UTF_8) < 0) {
      zip_source_free(s);
      fail(name);
    }
  }
  if (zip_close(out) != 0) fail("");
  std::string bytes;
  if (zip_source_open(buffer) == 0) {
    zip_source_seek(buffer, 0, SEEK_END);
    const zip_int64_t size = zip_source_tell(buffer);
    zip_source_seek(buffer, 0, SEEK_SET);
    if (size > 0) {
      bytes.resize(static_cast<std::size_t>(size));
      if (zip_source_read(buffer, bytes.data(), static_cast<zip_uint64_t>(size)) != size)
        bytes.clear();
    }
    zip_source_close(buffer);
  }
  zip_source_free(buffer);
  if (bytes.empty()) throw InputError(file, "", "cannot rebuild the 3MF package in memory");
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// PrusaSlicer's Metadata/Slic3r_PE_model.config: per object, its name and volumes.

struct PrusaVolume {
  std::size_t first = 0, last = 0;  // triangle indices, inclusive
  std::string name;
  std::string type;  // volume_type, or "ParameterModifier" for an old file's modifier=1
  std::vector<std::pair<std::string, std::string>> settings;
};

struct PrusaObject {
  std::size_t instances = 1;
  std::string name;
  std::vector<std::pair<std::string, std::string>> settings;
  std::vector<PrusaVolume> volumes;
};

// Keys of a volume's metadata that describe it rather than set a print setting.
bool is_volume_property(const std::string& key) {
  static const std::set<std::string> kProperties = {"name",
                                                    "volume_type",
                                                    "modifier",
                                                    "matrix",
                                                    "source_file",
                                                    "source_object_id",
                                                    "source_volume_id",
                                                    "source_offset_x",
                                                    "source_offset_y",
                                                    "source_offset_z",
                                                    "source_in_inches",
                                                    "source_in_meters",
                                                    "mesh_stat"};
  return kProperties.count(key) > 0;
}

std::optional<std::size_t> parse_index(const std::string& s) {
  if (s.empty() || s.size() > 12) return std::nullopt;
  std::size_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<std::size_t>(c - '0');
  }
  return v;
}

std::map<std::uint32_t, PrusaObject> read_prusa_config(const std::string& text,
                                                       std::vector<std::string>& warnings) {
  std::map<std::uint32_t, PrusaObject> objects;
  PrusaObject* object = nullptr;
  PrusaVolume* volume = nullptr;
  bool bad = false;
  XmlHandlers h;
  h.start = [&](const std::string& element, const Attributes& a) {
    const auto get = [&](const char* k) {
      const auto it = a.find(k);
      return it == a.end() ? std::string() : it->second;
    };
    if (element == "object") {
      const auto id = parse_index(get("id"));
      if (!id || *id > 0xffffffffu) {
        bad = true;
        object = nullptr;
        return;
      }
      object = &objects[static_cast<std::uint32_t>(*id)];
      object->instances = parse_index(get("instances_count")).value_or(1);
      volume = nullptr;
    } else if (element == "volume" && object) {
      const auto first = parse_index(get("firstid")), last = parse_index(get("lastid"));
      if (!first || !last || *first > *last) {
        bad = true;
        return;
      }
      object->volumes.push_back({*first, *last, "", "ModelPart", {}});
      volume = &object->volumes.back();
    } else if (element == "metadata" && object) {
      const std::string key = get("key"), value = get("value");
      if (get("type") == "volume" && volume) {
        if (key == "name")
          volume->name = value;
        else if (key == "volume_type")
          volume->type = value;
        else if (key == "modifier" && value == "1" && volume->type == "ModelPart")
          volume->type = "ParameterModifier";
        else if (!is_volume_property(key))
          volume->settings.emplace_back(key, value);
      } else if (get("type") == "object") {
        if (key == "name")
          object->name = value;
        else
          object->settings.emplace_back(key, value);
      }
    }
  };
  h.end = [&](const std::string& element) {
    if (element == "volume") volume = nullptr;
    if (element == "object") object = nullptr, volume = nullptr;
  };
  const std::string error = parse_xml(text, h);
  if (!error.empty() || bad) {
    warnings.push_back("Metadata/Slic3r_PE_model.config is malformed (" +
                       (error.empty() ? std::string("a bad object id or triangle range") : error) +
                       "): PrusaSlicer's volumes and their types are ignored");
    return {};
  }
  // PrusaSlicer writes each further instance of an object as the next resource id, with the
  // same mesh, and describes only the first (instances_count): the others share its volumes.
  std::map<std::uint32_t, PrusaObject> instances;
  for (const auto& [id, o] : objects)
    for (std::size_t k = 1; k < o.instances && k < 100000; ++k) {
      const std::uint64_t alias = std::uint64_t{id} + k;
      if (alias <= 0xffffffffu && !objects.count(static_cast<std::uint32_t>(alias)))
        instances.emplace(static_cast<std::uint32_t>(alias), o);
    }
  objects.merge(instances);
  return objects;
}

ProjectObjectKind prusa_kind(const std::string& type) {
  if (type == "ParameterModifier") return ProjectObjectKind::Modifier;
  if (type == "NegativeVolume") return ProjectObjectKind::Negative;
  if (type == "SupportBlocker") return ProjectObjectKind::SupportBlocker;
  if (type == "SupportEnforcer") return ProjectObjectKind::SupportEnforcer;
  return ProjectObjectKind::Model;
}

// ---------------------------------------------------------------------------------------------
// lib3mf.

using namespace NMR;

// Owns one lib3mf instance.
// lib3mf's C interface passes instances as PLib3MFBase* (a pointer to void*).
using Instance = PLib3MFBase*;
struct Lib3mfDeleter {
  void operator()(Instance p) const {
    if (p) lib3mf_release(p);
  }
};
using Handle = std::unique_ptr<PLib3MFBase, Lib3mfDeleter>;

class Lib3mf {
 public:
  explicit Lib3mf(std::string file) : file_(std::move(file)) {}

  void check(HRESULT result, Instance instance, const std::string& what) const {
    if (result == LIB3MF_OK) return;
    DWORD code = 0;
    LPCSTR message = nullptr;
    if (instance) lib3mf_getlasterror(instance, &code, &message);
    std::string text = message && *message ? message : "error " + std::to_string(result);
    throw InputError(file_, what, "lib3mf refused the 3MF: " + text);
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

std::string object_name(Instance object) {
  ULONG needed = 0;
  if (lib3mf_object_getnameutf8(object, nullptr, 0, &needed) != LIB3MF_OK || needed == 0) return "";
  std::string name(needed + 1, '\0');
  if (lib3mf_object_getnameutf8(object, name.data(), needed + 1, &needed) != LIB3MF_OK) return "";
  name.resize(std::min<std::size_t>(needed, name.size()));
  while (!name.empty() && name.back() == '\0') name.pop_back();
  return name;
}

Affine3 to_affine(const MODELTRANSFORM& t) {
  Affine3 a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.linear[r * 3 + c] = t.m_fFields[r][c];
  a.translation = {t.m_fFields[0][3], t.m_fFields[1][3], t.m_fFields[2][3]};
  return a;
}

// A mesh object's geometry as lib3mf gives it (model units, object frame).
struct ObjectGeometry {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

ObjectGeometry read_geometry(const Lib3mf& lib, Instance object, std::uint32_t id) {
  const std::string where = "object " + std::to_string(id);
  DWORD nv = 0, nt = 0;
  lib.check(lib3mf_meshobject_getvertexcount(object, &nv), object, where);
  lib.check(lib3mf_meshobject_gettrianglecount(object, &nt), object, where);
  ObjectGeometry g;
  std::vector<MODELMESHVERTEX> vertices(nv);
  std::vector<MODELMESHTRIANGLE> triangles(nt);
  DWORD got = 0;
  if (nv > 0)
    lib.check(lib3mf_meshobject_getvertices(object, vertices.data(), nv, &got), object, where);
  if (nt > 0)
    lib.check(lib3mf_meshobject_gettriangleindices(object, triangles.data(), nt, &got), object,
              where);
  g.vertices.reserve(nv);
  for (DWORD i = 0; i < nv; ++i) {
    const auto& p = vertices[i].m_fPosition;
    const Vec3 v{p[0], p[1], p[2]};
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      throw InputError(lib.file(), where + " vertex " + std::to_string(i), "non-finite coordinate");
    g.vertices.push_back(v);
  }
  g.triangles.reserve(nt);
  for (DWORD i = 0; i < nt; ++i) {
    const auto& t = triangles[i].m_nIndices;
    for (int k = 0; k < 3; ++k)
      if (t[k] >= nv)
        throw InputError(
            lib.file(), where + " triangle " + std::to_string(i),
            "vertex index " + std::to_string(t[k]) + " of " + std::to_string(nv) + " vertices");
    g.triangles.push_back({t[0], t[1], t[2]});
  }
  return g;
}

double unit_in_mm(DWORD unit, std::string& name) {
  switch (unit) {
    case MODELUNIT_MICROMETER:
      name = "micron";
      return 0.001;
    case MODELUNIT_MILLIMETER:
      name = "millimeter";
      return 1.0;
    case MODELUNIT_CENTIMETER:
      name = "centimeter";
      return 10.0;
    case MODELUNIT_INCH:
      name = "inch";
      return 25.4;
    case MODELUNIT_FOOT:
      name = "foot";
      return 304.8;
    case MODELUNIT_METER:
      name = "meter";
      return 1000.0;
    default:
      name = "millimeter";
      return 1.0;
  }
}

ProjectObjectKind kind_of_type(DWORD type, std::string& source) {
  switch (type) {
    case MODELOBJECTTYPE_SUPPORT:
      source = "3MF object type support";
      return ProjectObjectKind::Support;
    case MODELOBJECTTYPE_SOLIDSUPPORT:
      source = "3MF object type solidsupport";
      return ProjectObjectKind::Support;
    case MODELOBJECTTYPE_OTHER:
      source = "3MF object type other";
      return ProjectObjectKind::Other;
    case MODELOBJECTTYPE_SURFACE:
      source = "3MF object type surface";
      return ProjectObjectKind::Other;
    default:
      return ProjectObjectKind::Model;
  }
}

// The triangles [first, last] of `g` in the plate frame, mm.
TriangleMesh placed_mesh(const ObjectGeometry& g, std::size_t first, std::size_t last,
                         const Affine3& transform, double unit_mm) {
  TriangleMesh m;
  std::vector<std::uint32_t> remap(g.vertices.size(), 0xffffffffu);
  const Affine3 xf = Affine3::scale({unit_mm, unit_mm, unit_mm}) * transform;
  const bool mirrored = xf.determinant() < 0;
  for (std::size_t t = first; t <= last && t < g.triangles.size(); ++t) {
    std::array<std::uint32_t, 3> face{};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = g.triangles[t][k];
      if (remap[v] == 0xffffffffu) {
        remap[v] = static_cast<std::uint32_t>(m.vertices.size());
        m.vertices.push_back(xf.apply(g.vertices[v]));
      }
      face[k] = remap[v];
    }
    if (mirrored) std::swap(face[1], face[2]);
    m.faces.push_back(face);
  }
  return m;
}

// A mesh object reached from a build item, with its transform to the plate.
struct Leaf {
  Instance object = nullptr;  // kept alive by the caller
  std::uint32_t id = 0;
  std::string name;
  Affine3 transform;
};

void collect_leaves(const Lib3mf& lib, Instance model, Instance object, const Affine3& transform,
                    int depth, std::vector<Leaf>& leaves, std::vector<Handle>& keep) {
  DWORD id = 0;
  lib.check(lib3mf_resource_getresourceid(object, &id), object, "object");
  if (depth > kMaxComponentDepth)
    throw InputError(
        lib.file(), "object " + std::to_string(id),
        "components nested deeper than " + std::to_string(kMaxComponentDepth) + " levels");
  BOOL is_mesh = 0, is_components = 0;
  lib.check(lib3mf_object_ismeshobject(object, &is_mesh), object, "object");
  lib.check(lib3mf_object_iscomponentsobject(object, &is_components), object, "object");
  if (is_mesh) {
    leaves.push_back({object, static_cast<std::uint32_t>(id), object_name(object), transform});
    return;
  }
  if (!is_components) return;
  DWORD count = 0;
  lib.check(lib3mf_componentsobject_getcomponentcount(object, &count), object, "object");
  for (DWORD i = 0; i < count; ++i) {
    PLib3MFModelComponent* component = nullptr;
    lib.check(lib3mf_componentsobject_getcomponent(object, i, &component), object, "component");
    Handle component_handle(component);
    PLib3MFModelObjectResource* child = nullptr;
    lib.check(lib3mf_component_getobjectresource(component, &child), component, "component");
    keep.emplace_back(child);
    BOOL has = 0;
    MODELTRANSFORM t;
    lib.check(lib3mf_component_hastransform(component, &has), component, "component");
    Affine3 local;
    if (has) {
      lib.check(lib3mf_component_gettransform(component, &t), component, "component");
      local = to_affine(t);
    }
    collect_leaves(lib, model, child, transform * local, depth + 1, leaves, keep);
  }
}

std::string model_metadata(Instance model, const std::string& wanted) {
  DWORD count = 0;
  if (lib3mf_model_getmetadatacount(model, &count) != LIB3MF_OK) return "";
  for (DWORD i = 0; i < count; ++i) {
    ULONG n = 0;
    std::string key(256, '\0');
    if (lib3mf_model_getmetadatakeyutf8(model, i, key.data(), 256, &n) != LIB3MF_OK) continue;
    key.resize(std::min<std::size_t>(n, 255));
    if (local_name(key.c_str()) != wanted) continue;
    if (lib3mf_model_getmetadatavalueutf8(model, i, nullptr, 0, &n) != LIB3MF_OK) return "";
    std::string value(n + 1, '\0');
    if (lib3mf_model_getmetadatavalueutf8(model, i, value.data(), n + 1, &n) != LIB3MF_OK)
      return "";
    value.resize(std::min<std::size_t>(n, value.size()));
    while (!value.empty() && value.back() == '\0') value.pop_back();
    return value;
  }
  return "";
}

// Gives repeated names "#2", "#3" ... in order, so every object can be named.
void make_names_unique(std::vector<ProjectObject>& objects) {
  std::map<std::string, int> seen, total;
  for (const ProjectObject& o : objects) ++total[o.name];
  std::set<std::string> taken;
  for (const ProjectObject& o : objects) taken.insert(o.name);
  for (ProjectObject& o : objects) {
    if (total[o.name] < 2) continue;
    const int k = ++seen[o.name];
    if (k == 1) continue;
    std::string candidate;
    int n = k;
    do candidate = o.name + "#" + std::to_string(n++);
    while (taken.count(candidate));
    taken.insert(candidate);
    o.name = candidate;
  }
}

}  // namespace

namespace m3mf {

Project3mf read_project(std::string_view bytes, const std::string& file) {
  if (bytes.empty()) throw InputError(file, "", "empty file (0 bytes)");
  Project3mf project;
  const ZipArchive zip(bytes, file);
  std::optional<std::string> mended = without_dangling_relationships(zip, file, project.warnings);
  std::map<std::uint32_t, PrusaObject> prusa_objects;
  if (const auto config = zip.read("Metadata/Slic3r_PE_model.config"))
    prusa_objects = read_prusa_config(*config, project.warnings);

  const Lib3mf lib(file);
  PLib3MFModel* model_ptr = nullptr;
  lib.check(lib3mf_createmodel(&model_ptr), nullptr, "");
  const Handle model(model_ptr);
  PLib3MFModelReader* reader_ptr = nullptr;
  lib.check(lib3mf_model_queryreader(model_ptr, "3mf", &reader_ptr), model_ptr, "");
  const Handle reader(reader_ptr);
  // lib3mf takes a non-const buffer; it reads it only, from a copy that it may keep.
  std::string package = mended ? std::move(*mended) : std::string(bytes);
  lib.check(lib3mf_reader_readfrombuffer(reader_ptr, reinterpret_cast<BYTE*>(package.data()),
                                         package.size()),
            reader_ptr, "");
  project.application = model_metadata(model_ptr, "Application");
  // lib3mf's warnings, each text once with its count. PrusaSlicer writes a `printable`
  // attribute on build items outside any namespace, which lib3mf flags on every item; it is
  // not read (an instance PrusaSlicer marks unprintable is read like the others).
  const bool prusa = project.application.rfind("PrusaSlicer", 0) == 0;
  DWORD warnings = 0;
  std::map<std::string, std::size_t> warning_counts;
  if (lib3mf_reader_getwarningcount(reader_ptr, &warnings) == LIB3MF_OK) {
    for (DWORD i = 0; i < warnings; ++i) {
      DWORD code = 0;
      ULONG needed = 0;
      std::string text(512, '\0');
      if (lib3mf_reader_getwarningutf8(reader_ptr, i, &code, text.data(), 512, &needed) !=
          LIB3MF_OK)
        continue;
      text.resize(std::min<std::size_t>(text.find('\0'), text.size()));
      if (prusa && code == kInvalidAttributeInNamespace) continue;
      ++warning_counts[text.empty() ? "warning " + std::to_string(code) : text];
    }
  }
  for (const auto& [text, count] : warning_counts)
    project.warnings.push_back("lib3mf: " + text +
                               (count > 1 ? " (" + std::to_string(count) + " times)" : ""));

  DWORD unit = MODELUNIT_MILLIMETER;
  lib.check(lib3mf_model_getunit(model_ptr, &unit), model_ptr, "unit");
  const double unit_mm = unit_in_mm(unit, project.unit);

  PLib3MFModelBuildItemIterator* items_ptr = nullptr;
  lib.check(lib3mf_model_getbuilditems(model_ptr, &items_ptr), model_ptr, "build");
  const Handle items(items_ptr);
  std::map<std::uint32_t, ObjectGeometry> geometry;  // mesh objects read once
  std::vector<Handle> keep;
  BOOL has_next = 0;
  std::size_t item_index = 0;
  while (lib3mf_builditemiterator_movenext(items_ptr, &has_next) == LIB3MF_OK && has_next) {
    PLib3MFModelBuildItem* item_ptr = nullptr;
    lib.check(lib3mf_builditemiterator_getcurrent(items_ptr, &item_ptr), items_ptr, "build");
    const Handle item(item_ptr);
    const std::string where = "build item " + std::to_string(item_index + 1);
    PLib3MFModelObjectResource* top_ptr = nullptr;
    lib.check(lib3mf_builditem_getobjectresource(item_ptr, &top_ptr), item_ptr, where);
    keep.emplace_back(top_ptr);
    DWORD top_id = 0;
    lib.check(lib3mf_resource_getresourceid(top_ptr, &top_id), top_ptr, where);
    BOOL has_transform = 0;
    lib.check(lib3mf_builditem_hasobjecttransform(item_ptr, &has_transform), item_ptr, where);
    Affine3 item_transform;
    if (has_transform) {
      MODELTRANSFORM t;
      lib.check(lib3mf_builditem_getobjecttransform(item_ptr, &t), item_ptr, where);
      item_transform = to_affine(t);
    }
    std::vector<Leaf> leaves;
    collect_leaves(lib, model_ptr, top_ptr, item_transform, 0, leaves, keep);
    const std::string top_name = object_name(top_ptr);
    const auto prusa_it = prusa_objects.find(static_cast<std::uint32_t>(top_id));
    const PrusaObject* po = prusa_it == prusa_objects.end() ? nullptr : &prusa_it->second;
    std::string base_name = !top_name.empty()         ? top_name
                            : po && !po->name.empty() ? po->name
                                                      : "object_" + std::to_string(top_id);

    for (std::size_t l = 0; l < leaves.size(); ++l) {
      const Leaf& leaf = leaves[l];
      auto g = geometry.find(leaf.id);
      if (g == geometry.end())
        g = geometry.emplace(leaf.id, read_geometry(lib, leaf.object, leaf.id)).first;
      DWORD type = MODELOBJECTTYPE_MODEL;
      lib.check(lib3mf_object_gettype(leaf.object, &type), leaf.object, where);
      std::string type_source;
      const ProjectObjectKind type_kind = kind_of_type(type, type_source);
      const std::string leaf_name =
          leaves.size() == 1
              ? base_name
              : (!leaf.name.empty() ? leaf.name : base_name + "_" + std::to_string(l + 1));

      // PrusaSlicer's volumes split a mesh object placed directly by the item.
      std::vector<PrusaVolume> volumes;
      if (po && leaves.size() == 1 && leaf.id == top_id && !po->volumes.empty()) {
        volumes = po->volumes;
        std::sort(volumes.begin(), volumes.end(),
                  [](const PrusaVolume& a, const PrusaVolume& b) { return a.first < b.first; });
        bool valid = volumes.back().last < g->second.triangles.size();
        for (std::size_t v = 1; v < volumes.size(); ++v)
          valid = valid && volumes[v].first > volumes[v - 1].last;
        if (!valid) {
          project.warnings.push_back("Metadata/Slic3r_PE_model.config: the volumes of object " +
                                     std::to_string(top_id) + " do not fit its " +
                                     std::to_string(g->second.triangles.size()) +
                                     " triangles: read as one object");
          volumes.clear();
        }
      }
      const bool split =
          volumes.size() > 1 ||
          (volumes.size() == 1 && prusa_kind(volumes[0].type) != ProjectObjectKind::Model);
      if (!split) {
        ProjectObject o;
        o.name = leaf_name;
        o.object_name = leaves.size() == 1 ? base_name : leaf.name;
        o.object_id = leaf.id;
        o.build_item = item_index;
        o.transform = leaf.transform;
        o.kind = type_kind;
        o.kind_source = type_source;
        if (po && leaves.size() == 1) {
          o.slicer_settings = po->settings;
          if (volumes.size() == 1)
            o.slicer_settings.insert(o.slicer_settings.end(), volumes[0].settings.begin(),
                                     volumes[0].settings.end());
        }
        if (!g->second.triangles.empty())
          o.mesh =
              placed_mesh(g->second, 0, g->second.triangles.size() - 1, leaf.transform, unit_mm);
        project.objects.push_back(std::move(o));
        continue;
      }
      for (std::size_t v = 0; v < volumes.size(); ++v) {
        const PrusaVolume& pv = volumes[v];
        ProjectObject o;
        o.volume_name = pv.name.empty() ? base_name + "_volume_" + std::to_string(v + 1) : pv.name;
        o.name = o.volume_name;
        o.object_name = base_name;
        o.object_id = leaf.id;
        o.build_item = item_index;
        o.transform = leaf.transform;
        o.kind = prusa_kind(pv.type);
        o.kind_source = "PrusaSlicer volume_type " + pv.type;
        if (type_kind != ProjectObjectKind::Model && o.kind == ProjectObjectKind::Model) {
          o.kind = type_kind;
          o.kind_source = type_source;
        }
        o.slicer_settings = pv.settings;
        o.mesh = placed_mesh(g->second, pv.first, pv.last, leaf.transform, unit_mm);
        project.objects.push_back(std::move(o));
      }
    }
    ++item_index;
  }
  project.build_items = item_index;
  if (project.build_items == 0)
    throw InputError(file, "build", "no build items: the 3MF places no object on its plate");
  std::size_t triangles = 0;
  for (const ProjectObject& o : project.objects) triangles += o.mesh.faces.size();
  if (triangles == 0)
    throw InputError(
        file, "",
        "no triangles (" + std::to_string(project.build_items) + " build items, none with a mesh)");
  make_names_unique(project.objects);
  return project;
}

namespace {

class Module final : public Project3mfModule {
 public:
  Project3mf read(const std::filesystem::path& path) const override {
    return read_project(read_file(path), path.string());
  }
  Project3mf read(std::string_view bytes, const std::string& file) const override {
    return read_project(bytes, file);
  }
};

}  // namespace

}  // namespace m3mf

}  // namespace vgrade::io

VGRADE_MODULE_ENTRY_POINTS(vgrade_3mf_module, vgrade::io::Project3mfModule,
                           vgrade::io::m3mf::Module)

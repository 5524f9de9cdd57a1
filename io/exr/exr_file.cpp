// The OpenEXR module (io/exr_module.hpp), libvgrade_exr.so: float EXR images written and read
// through OpenEXR.
#include "io/exr_module.hpp"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <set>
#include <system_error>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/module_loader.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (cmake/VgradeOptions.cmake vgrade_add_module)"
#endif

namespace vgrade::io::exr {

namespace {

// Stores the caller's channel order (EXR sorts channels by name).
constexpr const char* kChannelOrderAttribute = "vgradeChannelOrder";

bool is_reserved_attribute(const std::string& name) {
  static const std::set<std::string> reserved = {"channels",
                                                 "compression",
                                                 "dataWindow",
                                                 "displayWindow",
                                                 "lineOrder",
                                                 "pixelAspectRatio",
                                                 "screenWindowCenter",
                                                 "screenWindowWidth",
                                                 "tiles",
                                                 "type",
                                                 "name",
                                                 "version",
                                                 "chunkCount",
                                                 kChannelOrderAttribute};
  return reserved.count(name) > 0;
}

std::string join_names(const std::vector<ExrChannel>& channels) {
  std::string s;
  for (const ExrChannel& c : channels) {
    if (!s.empty()) s += '\n';
    s += c.name;
  }
  return s;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = s.find('\n', start);
    out.push_back(s.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

}  // namespace

void write_file(const std::filesystem::path& path, int width, int height,
               const std::vector<ExrChannel>& channels, const ExrAttributes& attributes) {
  const std::string source = path.string();
  if (width <= 0 || height <= 0)
    throw InputError(
        source, "",
        "EXR size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  if (channels.empty()) throw InputError(source, "", "an EXR needs at least one channel");
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::set<std::string> seen;
  for (const ExrChannel& c : channels) {
    if (c.name.empty() || c.name.find('\n') != std::string::npos)
      throw InputError(source, "", "EXR channel names must be non-empty single-line text");
    if (!seen.insert(c.name).second) throw InputError(source, c.name, "channel name appears twice");
    if (c.values.size() != pixels)
      throw InputError(source, c.name,
                       "channel has " + std::to_string(c.values.size()) + " values, expected " +
                           std::to_string(pixels) + " (" + std::to_string(width) + "x" +
                           std::to_string(height) + ")");
  }
  for (const auto& [name, value] : attributes) {
    (void)value;
    if (name.empty() || is_reserved_attribute(name))
      throw InputError(source, name, "attribute name is empty or reserved by EXR");
  }

  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.lineOrder() = Imf::INCREASING_Y;
  for (const ExrChannel& c : channels) header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
  for (const auto& [name, value] : attributes) {
    if (const int* i = std::get_if<int>(&value)) {
      header.insert(name, Imf::IntAttribute(*i));
    } else if (const double* d = std::get_if<double>(&value)) {
      header.insert(name, Imf::DoubleAttribute(*d));
    } else if (const std::string* s = std::get_if<std::string>(&value)) {
      header.insert(name, Imf::StringAttribute(*s));
    } else {
      const Vec3& v = std::get<Vec3>(value);
      header.insert(name, Imf::V3dAttribute(Imath::V3d(v.x, v.y, v.z)));
    }
  }
  header.insert(kChannelOrderAttribute, Imf::StringAttribute(join_names(channels)));

  Imf::FrameBuffer frame;
  for (const ExrChannel& c : channels)
    frame.insert(
        c.name,
        Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(c.values.data())),
                   sizeof(float), sizeof(float) * static_cast<std::size_t>(width)));

  AtomicPath temp(path);
  try {
    Imf::OutputFile file(temp.path().c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(height);
  } catch (const std::exception& e) {
    const auto folder =
        path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
    if (!std::filesystem::is_directory(folder))
      throw InputError(source, "",
                       "cannot write here: folder " + folder.string() + " does not exist");
    throw InputError(source, "", std::string("cannot write EXR: ") + e.what());
  }
  temp.commit();
}

ExrImage read_file(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(source, "", "file not found");
  ExrImage image;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const std::int64_t w = std::int64_t{window.max.x} - window.min.x + 1;
    const std::int64_t h = std::int64_t{window.max.y} - window.min.y + 1;
    if (w <= 0 || h <= 0) throw InputError(source, "", "EXR has an empty data window");
    if (w > (1 << 24) || h > (1 << 24))
      throw InputError(source, "", "EXR data window is too large");
    image.width = static_cast<int>(w);
    image.height = static_cast<int>(h);
    const std::size_t pixels =
        static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);

    std::vector<std::string> names;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
      names.emplace_back(it.name());
    if (const auto* order =
            header.findTypedAttribute<Imf::StringAttribute>(kChannelOrderAttribute)) {
      std::vector<std::string> wanted = split_lines(order->value());
      std::vector<std::string> sorted_wanted = wanted;
      std::sort(sorted_wanted.begin(), sorted_wanted.end());
      if (sorted_wanted == names)
        names = std::move(wanted);  // else: file was edited; keep EXR order
    }

    // A corrupt or hostile header must not make us allocate without bound.
    constexpr double kMaxFloats = 1u << 30;
    if (static_cast<double>(pixels) * static_cast<double>(names.size()) > kMaxFloats)
      throw InputError(source, "",
                       "EXR is too large (" + std::to_string(image.width) + "x" +
                           std::to_string(image.height) + " pixels, " +
                           std::to_string(names.size()) + " channels)");
    image.channels.resize(names.size());
    Imf::FrameBuffer frame;
    for (std::size_t i = 0; i < names.size(); ++i) {
      image.channels[i].name = names[i];
      image.channels[i].values.assign(pixels, 0.0f);
      frame.insert(names[i], Imf::Slice::Make(
                                 Imf::FLOAT, image.channels[i].values.data(), window, sizeof(float),
                                 sizeof(float) * static_cast<std::size_t>(image.width)));
    }
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);

    for (auto it = header.begin(); it != header.end(); ++it) {
      const std::string name = it.name();
      if (is_reserved_attribute(name)) continue;
      const Imf::Attribute& a = it.attribute();
      if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&a)) {
        image.attributes[name] = i->value();
      } else if (const auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&a)) {
        image.attributes[name] = d->value();
      } else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a)) {
        image.attributes[name] = static_cast<double>(f->value());
      } else if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a)) {
        image.attributes[name] = s->value();
      } else if (const auto* v = dynamic_cast<const Imf::V3dAttribute*>(&a)) {
        image.attributes[name] = Vec3{v->value().x, v->value().y, v->value().z};
      } else if (const auto* vf = dynamic_cast<const Imf::V3fAttribute*>(&a)) {
        image.attributes[name] = Vec3{vf->value().x, vf->value().y, vf->value().z};
      }
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(source, "", std::string("cannot read EXR: ") + e.what());
  }
  return image;
}

namespace {

class Module final : public ExrModule {
 public:
  void write(const std::filesystem::path& path, int width, int height,
             const std::vector<ExrChannel>& channels,
             const ExrAttributes& attributes) const override {
    write_file(path, width, height, channels, attributes);
  }
  ExrImage read(const std::filesystem::path& path) const override { return read_file(path); }
};

}  // namespace

}  // namespace vgrade::io::exr

VGRADE_MODULE_ENTRY_POINTS(vgrade_exr_module, vgrade::io::ExrModule, vgrade::io::exr::Module)

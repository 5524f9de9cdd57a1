#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "core/atomic_file.hpp"
#include "io/exr_io.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {
std::size_t file_count(const std::filesystem::path& dir) {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir),
                                                std::filesystem::directory_iterator()));
}
}  // namespace

TEST_CASE("EXR round trip: channels, known pixels and attributes", "[io][exr]") {
  const int w = 19, h = 11;
  // Deliberately not in alphabetical order: read_exr must give the written order back.
  std::vector<io::ExrChannel> channels = {{"sdf_leaf", {}}, {"esp", {}}, {"B", {}}};
  for (auto& c : channels) c.values.resize(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * w + x);
      channels[0].values[i] = static_cast<float>(x - 0.5 * y);  // signed distance-like
      channels[1].values[i] = 1.0f + 0.01f * static_cast<float>(x * y);
      channels[2].values[i] = static_cast<float>(i);
    }
  channels[1].values[0] = std::numeric_limits<float>::quiet_NaN();  // "no value" marker survives
  channels[0].values[static_cast<std::size_t>(5 * w + 7)] = -1234.5f;

  const io::ExrAttributes attributes = {{"planeOrigin", Vec3{-87.5, 6.0, 0.25}},
                                        {"planeU", Vec3{1, 0, 0}},
                                        {"planeV", Vec3{0, 0, 1}},
                                        {"pixelSizeMm", 0.125},
                                        {"layer", 42},
                                        {"channelUnits", std::string("mm;ratio;index")}};

  const auto dir = test::scratch_dir("exr");
  const auto path = dir / "slice.exr";
  io::write_exr(path, w, h, channels, attributes);
  CHECK(file_count(dir) == 1);

  const io::ExrImage img = io::read_exr(path);
  REQUIRE(img.width == w);
  REQUIRE(img.height == h);
  REQUIRE(img.channels.size() == 3);
  CHECK(img.channels[0].name == "sdf_leaf");
  CHECK(img.channels[1].name == "esp");
  CHECK(img.channels[2].name == "B");
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t i = 1; i < channels[c].values.size(); ++i)
      REQUIRE(img.channels[c].values[i] == channels[c].values[i]);  // FLOAT + ZIP is lossless
  CHECK(std::isnan(img.find("esp")->values[0]));
  CHECK(img.find("sdf_leaf")->values[static_cast<std::size_t>(5 * w + 7)] == -1234.5f);
  CHECK(img.find("B")->values[static_cast<std::size_t>(10 * w + 18)] ==
        static_cast<float>(10 * w + 18));
  CHECK(img.find("missing") == nullptr);

  CHECK(img.attributes.size() == attributes.size());
  CHECK(std::get<Vec3>(img.attributes.at("planeOrigin")) == Vec3{-87.5, 6.0, 0.25});
  CHECK(std::get<Vec3>(img.attributes.at("planeV")) == Vec3{0, 0, 1});
  CHECK(std::get<double>(img.attributes.at("pixelSizeMm")) == 0.125);
  CHECK(std::get<int>(img.attributes.at("layer")) == 42);
  CHECK(std::get<std::string>(img.attributes.at("channelUnits")) == "mm;ratio;index");

  // Same input, same bytes.
  io::write_exr(dir / "again.exr", w, h, channels, attributes);
  CHECK(vgrade::read_file(path) == vgrade::read_file(dir / "again.exr"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("EXR rejects inconsistent input and leaves no file behind", "[io][exr]") {
  const auto dir = test::scratch_dir("exr-bad");
  const auto path = dir / "bad.exr";
  std::vector<io::ExrChannel> ok = {{"a", std::vector<float>(6, 1.0f)}};
  CHECK_THROWS_AS(io::write_exr(path, 3, 3, ok), InputError);  // 6 values, 9 pixels
  CHECK_THROWS_AS(io::write_exr(path, 0, 2, ok), InputError);
  CHECK_THROWS_AS(io::write_exr(path, 3, 2, {}), InputError);
  std::vector<io::ExrChannel> twice = {{"a", std::vector<float>(6)}, {"a", std::vector<float>(6)}};
  CHECK_THROWS_AS(io::write_exr(path, 3, 2, twice), InputError);
  CHECK_THROWS_AS(io::write_exr(path, 3, 2, ok, {{"compression", 1}}), InputError);
  CHECK(file_count(dir) == 0);
  CHECK_THROWS_AS(io::write_exr(dir / "no" / "such" / "x.exr", 3, 2, ok), InputError);
  CHECK(file_count(dir) == 0);

  CHECK_THROWS_AS(io::read_exr(dir / "missing.exr"), InputError);
  { std::ofstream(dir / "junk.exr") << "this is not an EXR file"; }
  CHECK_THROWS_AS(io::read_exr(dir / "junk.exr"), InputError);
  std::filesystem::remove_all(dir);
}

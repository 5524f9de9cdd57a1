#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <random>

#include "core/error.hpp"
#include "core/atomic_file.hpp"
#include "render/png_writer.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {
render::Image8 random_image(int w, int h, int channels, unsigned seed) {
  render::Image8 img(w, h, channels);
  std::mt19937 rng(seed);
  for (auto& p : img.pixels) p = static_cast<std::uint8_t>(rng() & 0xff);
  return img;
}
}  // namespace

TEST_CASE("PNG round trip keeps every pixel for gray, RGB and RGBA", "[io][png]") {
  for (int channels : {1, 3, 4}) {
    const render::Image8 img = random_image(37, 23, channels, 1234u + static_cast<unsigned>(channels));
    const std::string bytes = render::encode_png(img);
    REQUIRE(bytes.size() > 8);
    CHECK(std::memcmp(bytes.data(), "\x89PNG\r\n\x1a\n", 8) == 0);
    const render::Image8 back = render::decode_png(bytes);
    CHECK(back.width == 37);
    CHECK(back.height == 23);
    CHECK(back.channels == channels);
    CHECK(back.pixels == img.pixels);
  }
}

TEST_CASE("PNG bytes are deterministic and carry no time chunk", "[io][png]") {
  const render::Image8 img = random_image(64, 48, 3, 7u);
  const std::string a = render::encode_png(img);
  const std::string b = render::encode_png(img);
  CHECK(a == b);
  CHECK(a.find("tIME") == std::string::npos);
  CHECK(a.find("tEXt") == std::string::npos);

  const auto dir = test::scratch_dir("png");
  render::write_png(dir / "a.png", img);
  render::write_png(dir / "b.png", img);
  CHECK(vgrade::read_file(dir / "a.png") == vgrade::read_file(dir / "b.png"));
  CHECK(vgrade::read_file(dir / "a.png") == a);
  // Only the two files: the temporaries were renamed away.
  CHECK(std::distance(std::filesystem::directory_iterator(dir),
                      std::filesystem::directory_iterator()) == 2);
  CHECK(render::read_png(dir / "a.png").pixels == img.pixels);
  std::filesystem::remove_all(dir);
}

TEST_CASE("PNG rejects bad images and corrupt files", "[io][png]") {
  render::Image8 bad(4, 4, 3);
  bad.pixels.pop_back();
  CHECK_THROWS_AS(render::encode_png(bad), InputError);
  CHECK_THROWS_AS(render::encode_png(render::Image8(4, 4, 2)), InputError);
  CHECK_THROWS_AS(render::encode_png(render::Image8(0, 4, 3)), InputError);

  const std::string good = render::encode_png(random_image(16, 16, 3, 3u));
  CHECK_THROWS_AS(render::decode_png("not a png at all"), InputError);
  // Truncated in the middle of the image data: libpng's longjmp must become an InputError.
  CHECK_THROWS_AS(render::decode_png(good.substr(0, good.size() / 2)), InputError);
  std::string flipped = good;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5a);
  CHECK_THROWS_AS(render::decode_png(flipped), InputError);  // CRC mismatch
  CHECK_THROWS_AS(render::read_png("/nonexistent/folder/x.png"), InputError);
  CHECK_THROWS_AS(render::write_png("/nonexistent/folder/x.png", random_image(2, 2, 3, 1u)),
                  InputError);
}

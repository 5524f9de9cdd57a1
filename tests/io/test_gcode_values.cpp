// io/gcode_values: what the G-code writer may write. Each case is a value that was written
// wrong with no error (clamped at ±9e15 units, the nominal instead of inf, float noise in the
// last decimals) and must now be refused before any byte is written, naming channel, layer
// and point; or, for 1000.1, written as the user meant it.
#include <catch2/catch.hpp>

#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "engine/toolpath.hpp"
#include "io/gcode_values.hpp"
#include "io/gcode_writer.hpp"

using namespace vgrade;

namespace {

/// Two layers with one square perimeter each, channel power_w; the third segment of the
/// second layer gets `power` (every other segment 500 W). Placed at `x0` along X.
Toolpaths square_job(float power, double x0 = 0.0) {
  Toolpaths tp;
  tp.channels.add("power_w", 500.0);
  for (int l = 0; l < 2; ++l) {
    LayerToolpaths layer;
    layer.index = l;
    layer.height_mm = 0.5;
    layer.z_mm = 0.5 * (l + 1);
    layer.channel_count = 1;
    const std::vector<Vec2> square{{x0, 0}, {x0 + 10, 0}, {x0 + 10, 10}, {x0, 10}};
    const std::vector<float> nominal{500.0f};
    REQUIRE(layer.add_path(PathKind::OuterPerimeter, true, square, 1.0f, 10.0f, nominal) == 0);
    if (l == 1) layer.channel_values[2] = power;
    tp.layers.push_back(std::move(layer));
  }
  return tp;
}

io::GcodeOptions laser(int decimals) {
  io::GcodeOptions opt;
  opt.dialect = io::GcodeDialect::LaserPower;
  opt.power_decimals = decimals;
  return opt;
}

/// The InputError's what() of `f`, or "<no error>".
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

io::ChannelRanges power_range(double min, double max) {
  io::ChannelRanges r;
  r.names.push_back("power_w");
  r.ranges.push_back({min, max, false});
  return r;
}

}  // namespace

TEST_CASE("1000.1 W is written as 1000.1, not as the float's binary value", "[io][gcode]") {
  const Toolpaths tp = square_job(1000.1f);
  REQUIRE(static_cast<double>(1000.1f) != 1000.1);  // the float is 1000.0999755859375
  const std::string text = io::gcode_to_string(tp, laser(9));
  CHECK(text.find(" S1000.100000000\n") != std::string::npos);
  CHECK(text.find("1000.099975586") == std::string::npos);
  CHECK(text.find(" S500.000000000\n") != std::string::npos);
  // The header's channel range reads the same.
  CHECK(text.find("500.000000000 .. 1000.100000000") != std::string::npos);
  CHECK(io::channel_value_as_written(1000.1f) == 1000.1);
  CHECK(io::channel_value_as_written(0.3f) == 0.3);
}

TEST_CASE("a value the dialect cannot write with its decimals is an error, not a clamp",
          "[io][gcode]") {
  // 1e8 W at 9 decimals is 1e17 units: it was written S9000000.000000000.
  const Toolpaths tp = square_job(1e8f);
  const std::string message = error_of([&] { io::gcode_to_string(tp, laser(9)); });
  INFO(message);
  CHECK(message.find("channels.power_w") != std::string::npos);
  CHECK(message.find("layer 1, point (10, 10, 1) mm") != std::string::npos);
  CHECK(message.find("cannot be written as S with 9 decimals") != std::string::npos);
  // With one decimal it fits (1e9 units): written as it is.
  CHECK(io::gcode_to_string(tp, laser(1)).find(" S100000000.0\n") != std::string::npos);
  CHECK(io::gcode_representable(9e6, 9));
  CHECK_FALSE(io::gcode_representable(9.1e6, 9));
  CHECK_FALSE(io::gcode_representable(std::numeric_limits<double>::infinity(), 0));
}

TEST_CASE("a non-finite graded value is an error, not the nominal", "[io][gcode]") {
  // 1e300 stored as a float is inf; the writer wrote the nominal instead.
  const Toolpaths tp = square_job(std::numeric_limits<float>::infinity());
  const std::string message = error_of([&] { io::gcode_to_string(tp, laser(1)); });
  INFO(message);
  CHECK(message.find("channels.power_w") != std::string::npos);
  CHECK(message.find("layer 1") != std::string::npos);
  CHECK(message.find("not a finite number") != std::string::npos);
  const Toolpaths nan = square_job(std::numeric_limits<float>::quiet_NaN());
  CHECK(error_of([&] { io::gcode_to_string(nan, laser(1)); }).find("not a finite number") !=
        std::string::npos);
}

TEST_CASE("graded values outside the channel's range are refused with layer and point",
          "[io][gcode]") {
  const io::GcodeOptions opt = laser(1);
  // Negative power: the writer alone writes it (it has no ranges); the job's range refuses it.
  const Toolpaths negative = square_job(-250.0f);
  CHECK(io::gcode_to_string(negative, opt).find(" S-250.0\n") != std::string::npos);
  std::string message = error_of(
      [&] { io::check_gcode_values(negative, opt, power_range(0, 4000), "job.json"); });
  INFO(message);
  CHECK(message.find("job.json: channels.power_w: layer 1, point (10, 10, 1) mm") !=
        std::string::npos);
  CHECK(message.find("-250 must be in [0, 4000]") != std::string::npos);
  // Above max.
  const Toolpaths hot = square_job(4000.5f);
  CHECK(error_of([&] { io::check_gcode_values(hot, opt, power_range(0, 4000), "job.json"); })
            .find("4000.5 must be in [0, 4000]") != std::string::npos);
  // The bounds themselves are inside; an open minimum excludes itself.
  const Toolpaths edge = square_job(4000.0f);
  CHECK(error_of([&] { io::check_gcode_values(edge, opt, power_range(500, 4000), "j"); }) ==
        "<no error>");
  io::ChannelRanges open = power_range(500, 4000);
  open.ranges[0].min_open = true;
  CHECK(error_of([&] { io::check_gcode_values(edge, opt, open, "j"); })
            .find("must be in (500, 4000]") != std::string::npos);
  // A channel no word writes is still bounded.
  io::GcodeOptions esp_only;
  CHECK(error_of([&] { io::check_gcode_values(hot, esp_only, power_range(0, 4000), "j"); })
            .find("channels.power_w") != std::string::npos);
}

TEST_CASE("coordinates past 1 km are refused with layer and point", "[io][gcode]") {
  // A part at 1.2e7 mm was written with every X clamped to 9000000.000000000 (9 decimals).
  io::GcodeOptions opt = laser(1);
  opt.coordinate_decimals = 9;
  const Toolpaths far = square_job(500.0f, 1.2e7);
  const std::string message = error_of([&] { io::gcode_to_string(far, opt); });
  INFO(message);
  CHECK(message.find("coordinates: layer 0, point (12000000, 0, 0.5) mm") != std::string::npos);
  CHECK(message.find("beyond 1000000 mm") != std::string::npos);
  // Just inside: written exactly.
  const Toolpaths near = square_job(500.0f, 1e6 - 10);
  CHECK(io::gcode_to_string(near, opt).find(" X999990.000000000") != std::string::npos);
}

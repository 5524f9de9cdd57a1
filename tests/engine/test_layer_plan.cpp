// Layer plan: counts, heights and option validation.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "engine/layer_plan.hpp"

using namespace vgrade;

TEST_CASE("constant layers cover the extent exactly", "[engine][layer_plan]") {
  LayerPlanOptions opt;
  opt.layer_height_mm = 0.2;
  const auto layers = plan_layers(0.0, 48.0, opt);
  REQUIRE(layers.size() == 240);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    CHECK(layers[i].index == static_cast<int>(i));
    CHECK(layers[i].height() == Approx(0.2));
    CHECK(layers[i].z_slice == Approx(0.1 + 0.2 * static_cast<double>(i)));
  }
  CHECK(layers.back().z_top == Approx(48.0));
}

TEST_CASE("first layer has its own height and the plan starts at z_min", "[engine][layer_plan]") {
  LayerPlanOptions opt;
  opt.layer_height_mm = 0.25;
  opt.first_layer_height_mm = 0.5;
  const auto layers = plan_layers(-1.0, 1.1, opt);  // 0.5 + 7 · 0.25 = 2.25 ≥ 2.1
  REQUIRE(layers.size() == 8);
  CHECK(layers[0].z_bottom == -1.0);
  CHECK(layers[0].z_top == -0.5);
  CHECK(layers[0].z_slice == -0.75);
  CHECK(layers[1].z_bottom == -0.5);
  CHECK(layers[1].z_slice == -0.375);
  CHECK(layers[7].z_top == 1.25);
  for (std::size_t i = 1; i < layers.size(); ++i) CHECK(layers[i].z_bottom == layers[i - 1].z_top);
}

TEST_CASE("thin and flat extents", "[engine][layer_plan]") {
  LayerPlanOptions opt;
  opt.layer_height_mm = 0.3;
  CHECK(plan_layers(0.0, 0.05, opt).size() == 1);
  CHECK(plan_layers(2.0, 2.0, opt).empty());
  CHECK(plan_layers(0.0, 0.6, opt).size() == 2);        // exact multiple: no extra layer
  CHECK(plan_layers(0.0, 0.60005, opt).size() == 2);    // below kLayerSliverMm: ignored
  CHECK(plan_layers(0.0, 0.6002, opt).size() == 3);     // more needs a layer
  CHECK(plan_layers(-7.8e-8, 48.0, LayerPlanOptions{}).size() == 240);  // Benchy's extent
}

TEST_CASE("bad heights throw InputError naming the parameter, not a flag or a key",
          "[engine][layer_plan]") {
  auto field_of = [](const LayerPlanOptions& opt) {
    try {
      plan_layers(0.0, 10.0, opt);
    } catch (const InputError& e) {
      if (e.param() == Param::LayerHeight) return std::string("layer height");
      if (e.param() == Param::FirstLayerHeight) return std::string("first layer height");
      return "unexpected " + e.field();
    }
    return std::string("none");
  };
  LayerPlanOptions opt;
  opt.layer_height_mm = 0.0;
  CHECK(field_of(opt) == "layer height");
  opt.layer_height_mm = -0.2;
  CHECK(field_of(opt) == "layer height");
  opt.layer_height_mm = std::numeric_limits<double>::quiet_NaN();
  CHECK(field_of(opt) == "layer height");
  opt.layer_height_mm = 0.2;
  opt.first_layer_height_mm = -0.1;
  CHECK(field_of(opt) == "first layer height");
  opt.first_layer_height_mm = 0.3;
  CHECK(field_of(opt) == "none");
  opt.layer_height_mm = 1e-9;  // 1e10 layers
  CHECK(field_of(opt) == "layer height");
}

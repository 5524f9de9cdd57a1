// libFuzzer target: an expression field (muParser formula) through fields::build_field_set
// and FieldSet::sample. Input: the expression text. No meshes take part, so d_<part> names
// are unknown variables and no distance grid is built (fast).
// Contract checked: InputError, or a field set whose samples at a few points either all
// succeed (any double, NaN included) or throw InputError; nothing else escapes.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "fields/field_set.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // muParser's cost grows with length; long inputs add nothing
  vgrade::fields::ExpressionField e;
  e.expression.assign(reinterpret_cast<const char*>(data), size);
  e.constants = {{"k", 2.5}, {"base", 1.0}};
  vgrade::fields::ChannelSpec channel;
  channel.name = "esp";
  channel.nominal = 1.0;
  channel.fields.push_back({"fuzz", e});
  const std::map<std::string, const vgrade::TriangleMesh*> meshes;
  try {
    const vgrade::fields::FieldSet set =
        vgrade::fields::build_field_set({channel}, meshes, {}, "build");
    const std::vector<vgrade::Vec3> points = {{0, 0, 0}, {1.5, -2, 3}, {1e6, 1e-6, -7}};
    std::vector<double> out(points.size());
    vgrade::fields::Sampler sampler(set);
    for (int layer : {0, 7}) set.sample(0, points, layer, out, sampler);
  } catch (const vgrade::InputError&) {
  }
  return 0;
}

#include "pipeline/attribution.hpp"

namespace vgrade::pipeline {

void rethrow_attributed(const io::Job& job, const std::string& fallback_field,
                        const InputError& e) {
  static const std::pair<const char*, const char*> kFieldNames[] = {
      {"--layer-height", "process.layer_height_mm"},
      {"--first-layer-height", "process.first_layer_height_mm"},
      {"--direction", "process.slicing_direction"},
      {"--close-gap", "process"},
      {"sdf.voxel_mm", "fields.voxel_mm"}};
  const std::string src = job.source.string();
  if (e.source() == src) throw e;
  std::string field = e.field();
  for (const auto& [from, to] : kFieldNames)
    if (field == from) field = to;
  if (field.empty() || (field.rfind("channels", 0) != 0 && field.rfind("process", 0) != 0 &&
                        field.rfind("fields", 0) != 0 && field.rfind("parts", 0) != 0)) {
    // Not a job key (a mesh file's line, a triangle): keep it in the message.
    const std::string where = e.source().empty() ? e.field()
                              : e.field().empty() ? e.source()
                                                  : e.source() + ": " + e.field();
    throw InputError(src, fallback_field, (where.empty() ? "" : where + ": ") + e.message());
  }
  if (!e.source().empty() && field.rfind("channels", 0) != 0)
    throw InputError(src, field, e.source() + ": " + e.message());
  throw InputError(src, field, e.message());
}

}  // namespace vgrade::pipeline

#include "pipeline/attribution.hpp"

namespace vgrade::pipeline {

void rethrow_attributed(const io::Job& job, const std::string& fallback_field,
                        const InputError& e) {
  const std::string src = job.source.string();
  if (e.source() == src) throw e;
  // A library parameter: the job key that sets it.
  switch (e.param()) {
    case Param::LayerHeight: throw InputError(src, "process.layer_height_mm", e.message());
    case Param::FirstLayerHeight:
      throw InputError(src, "process.first_layer_height_mm", e.message());
    case Param::SlicingDirection:
      throw InputError(src, "process.slicing_direction", e.message());
    case Param::VoxelSize: throw InputError(src, "fields.voxel_mm", e.message());
    case Param::Dialect: throw InputError(src, "output.dialect", e.message());
    case Param::PartVoxelSize: {
      const int i = job.find_part(e.subject());
      throw InputError(src, i < 0 ? "parts" : part_field(static_cast<std::size_t>(i), "voxel_mm"),
                       e.message());
    }
    case Param::SliceResolution:  // a field slice's own option, not a job key
      throw e;
    case Param::CloseGap:  // not a job key: the job's slicing uses the default
      throw InternalError("slicing gap closing: " + e.message());
    case Param::None: break;
  }
  const std::string& field = e.field();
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

#pragma once
/// \file error.hpp
/// The error hierarchy. Library code throws; only tools/ catches, prints and maps to exit codes.
///
/// - InputError: the user's input is wrong (a file, a JSON field, an option). Exit code 2.
/// - InternalError: a bug or an impossible state inside vgrade. Exit code 3.
/// - Cancelled: the progress hook asked a long operation to stop. Not bad input; the
///   operation leaves no result and writes nothing. Exit code 130.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace vgrade {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parameter of a library call that an error is about. Library code names the parameter,
/// never a command-line flag or a job key; the boundary (the pipeline for job files, tools/
/// for flags) maps it to what the user wrote.
enum class Param : std::uint8_t {
  None,
  LayerHeight,       ///< engine LayerPlanOptions::layer_height_mm
  FirstLayerHeight,  ///< engine LayerPlanOptions::first_layer_height_mm
  SlicingDirection,  ///< engine SliceOptions::direction
  CloseGap,          ///< engine SliceOptions::close_gap_mm
  VoxelSize,         ///< fields SdfSettings::voxel_mm
  PartVoxelSize,     ///< fields SdfSettings::mesh_voxel_mm[subject]
  Dialect,           ///< io GcodeOptions::dialect
  SliceResolution,   ///< pipeline FieldSliceOptions::resolution_mm
};

/// The parameter's stable id as the library spells it ("layer_height_mm").
inline const char* param_id(Param p) {
  switch (p) {
    case Param::LayerHeight: return "layer_height_mm";
    case Param::FirstLayerHeight: return "first_layer_height_mm";
    case Param::SlicingDirection: return "direction";
    case Param::CloseGap: return "close_gap_mm";
    case Param::VoxelSize: return "voxel_mm";
    case Param::PartVoxelSize: return "mesh_voxel_mm";
    case Param::Dialect: return "dialect";
    case Param::SliceResolution: return "resolution_mm";
    case Param::None: break;
  }
  return "";
}

/// Bad input. `source` names the file (or option), `field` the JSON path, line or key at fault
/// (may be empty). what() reads "source: field: message". An error about a library parameter
/// carries its Param (and the part it is about, for per-part parameters) and names the
/// parameter's id as its field until the boundary maps it.
class InputError : public Error {
 public:
  InputError(std::string source, std::string field, const std::string& message)
      : Error(compose(source, field, message)),
        source_(std::move(source)),
        field_(std::move(field)),
        message_(message) {}
  InputError(Param param, std::string subject, const std::string& message)
      : InputError("", subject.empty() ? param_id(param) : subject + "." + param_id(param),
                   message) {
    param_ = param;
    subject_ = std::move(subject);
  }

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }
  /// The library parameter at fault, or Param::None.
  Param param() const { return param_; }
  /// The part a per-part parameter belongs to (empty otherwise).
  const std::string& subject() const { return subject_; }

 private:
  static std::string compose(const std::string& source, const std::string& field,
                             const std::string& message) {
    std::string s = source;
    if (!field.empty()) s += (s.empty() ? "" : ": ") + field;
    if (!s.empty()) s += ": ";
    return s + message;
  }
  std::string source_;
  std::string field_;
  std::string message_;
  Param param_ = Param::None;
  std::string subject_;
};

/// A bug: an invariant inside vgrade did not hold.
class InternalError : public Error {
 public:
  using Error::Error;
};

/// A long operation stopped because its progress hook returned false. `stage` names it.
class Cancelled : public Error {
 public:
  explicit Cancelled(const std::string& stage)
      : Error(stage.empty() ? "cancelled" : stage + ": cancelled"), stage_(stage) {}
  const std::string& stage() const { return stage_; }

 private:
  std::string stage_;
};

}  // namespace vgrade

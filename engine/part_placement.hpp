#pragma once
/// \file part_placement.hpp
/// Places a job's parts in the job frame, in dependency order: a part placed onto another
/// part's surface (engine/placement.hpp) waits for that part. Pure geometry: parts are given
/// by index, and failures name the part's index and what went wrong (the caller names the key).

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "core/transform.hpp"
#include "engine/placement.hpp"

namespace vgrade {

/// Put a part onto the surface of part `target` at the surface point nearest `point`, or
/// where the ray from `ray_origin` along `ray_direction` first hits it, sunk `embed_depth_mm`,
/// with its contact face, up and handedness as `options` say (its embed_depth_mm is ignored).
struct SurfacePlacement {
  std::size_t target = 0;
  std::optional<Vec3> point;          ///< job frame, mm
  std::optional<Vec3> ray_origin;     ///< job frame, mm (with ray_direction)
  std::optional<Vec3> ray_direction;  ///< unit vector
  double embed_depth_mm = 0.0;
  std::optional<Vec3> face;  ///< contact face direction in the part's frame (unset: largest)
  std::optional<Vec3> up;    ///< job frame (unset: +Z, +Y on a horizontal surface)
  bool mirror = false;
};

/// One part to place.
struct PlacementRequest {
  const TriangleMesh* mesh = nullptr;  ///< in its file's coordinates
  Affine3 world;   ///< its transform without a surface placement (parents composed)
  Affine3 shape;   ///< its own scale and rotations only (no translation, no parent)
  std::optional<SurfacePlacement> onto;
};

/// A placed part: its mesh in the job frame and the file → job frame transform.
struct PlacedMesh {
  TriangleMesh mesh;
  Affine3 transform;
  /// For a part placed onto a surface: what the placement chose (its transform is the one from
  /// the shaped part's frame, `transform` = surface->transform · shape).
  std::optional<SurfacePlacementResult> surface;
};

/// Why a part could not be placed.
enum class PlacementFault {
  Cycle,          ///< placed onto itself through a chain of `onto` parts
  RayMisses,      ///< the ray does not hit the target
  NoSurface,      ///< the target has no surface (no faces)
  NoFlatFace,     ///< the part has no face of non-zero area
  NoFaceTowards,  ///< the part has no flat face in the requested `face` direction
  UpAlongNormal,  ///< the requested `up` is (within 1°) the surface normal at the contact
};

/// A part that cannot be placed: `part` is its index in the request list.
class PlacementError : public Error {
 public:
  PlacementError(std::size_t part, PlacementFault fault, const std::string& message)
      : Error(message), part_(part), fault_(fault) {}
  std::size_t part() const { return part_; }
  PlacementFault fault() const { return fault_; }

 private:
  std::size_t part_;
  PlacementFault fault_;
};

/// Places every part (index-aligned with `requests`). Throws PlacementError.
std::vector<PlacedMesh> place_parts(std::span<const PlacementRequest> requests);

}  // namespace vgrade

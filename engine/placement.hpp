#pragma once
/// \file placement.hpp
/// Placing a child mesh onto its parent's surface: the child's largest flat face is turned to
/// face the parent's surface at a point (or where a ray hits it) and sunk in by an embed depth.
/// All coordinates are millimetres in the job frame.

#include <optional>

#include "core/geometry.hpp"
#include "core/mesh.hpp"
#include "core/transform.hpp"

namespace vgrade {

/// The largest planar face group of a mesh (coplanar triangles, normals within ~1°).
struct FlatFace {
  Vec3 normal{};    ///< outward unit normal
  Vec3 centroid{};  ///< area-weighted centroid of the group
  double area_mm2 = 0.0;
};

/// Largest flat face of `mesh`; among faces within 1% of the largest area, the one whose normal
/// points most downwards (-Z). Area 0 when the mesh has no faces.
FlatFace largest_flat_face(const TriangleMesh& mesh);

/// A point on a surface and its outward unit normal.
struct SurfaceHit {
  Vec3 point{};
  Vec3 normal{};
  double distance = 0.0;  ///< along the ray, or from the query point
};

/// First hit of the ray origin + t·direction (t > 0) with `mesh`, if any.
std::optional<SurfaceHit> raycast(const TriangleMesh& mesh, Vec3 origin, Vec3 direction);

/// The point of `mesh` closest to `query`, with the normal of its triangle.
std::optional<SurfaceHit> closest_point(const TriangleMesh& mesh, Vec3 query);

/// The transform that takes `child` (as given, already scaled as wanted) so that its largest
/// flat face lies against the parent's surface at `hit`, facing the surface (child normal =
/// −surface normal), centred on the hit point, then moved `embed_depth_mm` into the parent.
/// The child is spun about the normal so that its own +Y (its picture's "up", projected into
/// the flat face) points along `up` projected onto the surface (+Y of the job when the surface
/// faces up or down); `spin_deg` turns it further, counter-clockwise seen from outside.
Affine3 place_on_surface(const TriangleMesh& child, const SurfaceHit& hit, double embed_depth_mm,
                         double spin_deg = 0.0, Vec3 up = {0, 0, 1});

}  // namespace vgrade

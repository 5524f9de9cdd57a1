#pragma once
/// \file placement.hpp
/// Placing a child mesh onto its parent's surface: one flat face of the child (its contact face)
/// is turned against the parent's surface at a point, the child is spun about the surface normal
/// so that its own "up" points along a chosen direction, and it is sunk in by an embed depth.
/// All coordinates are millimetres; the child's frame is its mesh after its own scale and
/// rotations, the parent's is the job frame.
///
/// Reading the right way round: the viewer stands outside the parent and looks at the contact
/// point along −(surface normal). The child's side opposite its contact face faces the viewer,
/// and the child looks exactly as it does when seen in its own frame from that side, looking
/// along the contact face's normal c with the child's own up u_c pointing up: the child's
/// c × u_c ("right" in that view) goes to the viewer's right, u_c goes up. A lying-flat child
/// (c = −Z, u_c = +Y) is thus read as seen from above, its +X to the right. Only proper
/// rotations (determinant +1) are used unless `mirror` asks for the reflection.

#include <optional>
#include <vector>

#include "core/geometry.hpp"
#include "core/mesh.hpp"
#include "core/transform.hpp"

namespace vgrade {

/// A planar face group of a mesh (coplanar triangles, normals within ~1° of the first one's).
struct FlatFace {
  Vec3 normal{};    ///< outward unit normal (that of the group's first triangle)
  Vec3 centroid{};  ///< area-weighted centroid of the group
  double area_mm2 = 0.0;
};

/// Every flat face group of `mesh`, in the order of each group's first triangle.
std::vector<FlatFace> flat_faces(const TriangleMesh& mesh);

/// Largest flat face of `mesh`. Ties (groups within 1% of the largest area, e.g. a plate's top
/// and bottom) go to the normal with the lowest z, then the highest y, then the lowest x (each
/// compared with a 1e-9 margin), then to the first group. Area 0 when the mesh has no faces.
FlatFace largest_flat_face(const TriangleMesh& mesh);

/// Cone around a requested face direction within which a flat face's normal must lie, degrees.
inline constexpr double kFaceDirectionToleranceDeg = 5.0;

/// The largest flat face whose normal is within kFaceDirectionToleranceDeg of `direction`
/// (any non-zero vector); ties (within 1% of its area) go to the normal nearer `direction`,
/// then to the first group. Area 0 when no face points that way.
FlatFace flat_face_towards(const TriangleMesh& mesh, Vec3 direction);

/// The child's own up in its contact face: its +Z projected onto the face plane, or its +Y when
/// the face normal is within 1° of ±Z (a face it lies on). Unit vector, child frame.
Vec3 child_up_in_face(Vec3 face_normal);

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

/// How a child goes onto a surface.
struct SurfacePlacementOptions {
  /// Child frame direction of the contact face (flat_face_towards); unset = largest_flat_face.
  std::optional<Vec3> face;
  /// Job frame direction the child's up is turned towards, projected onto the surface's tangent
  /// plane. Unset: job +Z, or job +Y when the surface normal is within 1° of ±Z.
  std::optional<Vec3> up;
  /// Reflect the child left-right (about the plane of its contact normal and its up) before
  /// placing it: seen from outside it then reads mirrored. Determinant −1.
  bool mirror = false;
  double embed_depth_mm = 0.0;  ///< how far the contact face is moved into the parent, ≥ 0
};

/// Why a child could not be placed on a surface.
enum class SurfacePlacementFault {
  None,
  NoFlatFace,     ///< the child has no face of non-zero area
  NoFaceTowards,  ///< no flat face within kFaceDirectionToleranceDeg of options.face
  UpAlongNormal,  ///< options.up lies within 1° of the surface normal: no direction in the plane
};

/// What place_on_surface did, in the frames named.
struct SurfacePlacementResult {
  SurfacePlacementFault fault = SurfacePlacementFault::None;
  Affine3 transform;      ///< child frame → job frame
  FlatFace face;          ///< the contact face, child frame
  Vec3 child_up{};        ///< unit, child frame, in the contact face's plane
  Vec3 contact_point{};   ///< job frame, on the parent's surface (the face centroid goes to
                          ///< contact_point − embed_depth_mm · surface_normal)
  Vec3 surface_normal{};  ///< unit, job frame, out of the parent
  Vec3 up{};              ///< unit, job frame, in the tangent plane: where child_up points
  Vec3 right{};           ///< up × surface_normal: the viewer's right, where the child's
                          ///< face.normal × child_up points (its opposite when mirrored)
  bool mirrored = false;  ///< transform has determinant −1
};

/// The transform that takes `child` (as given, already scaled as wanted) so that its contact
/// face lies against the parent's surface at `hit`, facing it (contact normal = −surface
/// normal), its centroid on the hit point, the child's up (child_up_in_face) along the
/// requested up, then moved `embed_depth_mm` into the parent. See the file comment for what
/// "reads the right way round" means. A fault leaves the transform the identity.
SurfacePlacementResult place_on_surface(const TriangleMesh& child, const SurfaceHit& hit,
                                        const SurfacePlacementOptions& options = {});

}  // namespace vgrade

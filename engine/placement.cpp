#include "engine/placement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace vgrade {

namespace {

struct FaceGroup {
  Vec3 normal{};
  double offset = 0.0;  // plane: dot(normal, p) = offset
  double area = 0.0;
  Vec3 weighted_centroid{};
};

std::vector<FaceGroup> face_groups(const TriangleMesh& mesh) {
  const BBox3 box = mesh.bbox();
  const double plane_tol = 1e-4 * std::max(1.0, length(box.size()));
  const double cos_tol = std::cos(M_PI / 180.0);
  std::vector<FaceGroup> groups;
  for (const auto& f : mesh.faces) {
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const Vec3 n2 = cross(b - a, c - a);
    const double twice = length(n2);
    if (twice <= 0.0) continue;
    const Vec3 n = n2 * (1.0 / twice);
    const double off = dot(n, a);
    const Vec3 centroid = (a + b + c) * (1.0 / 3.0);
    FaceGroup* match = nullptr;
    for (FaceGroup& g : groups)
      if (dot(g.normal, n) >= cos_tol && std::fabs(g.offset - off) <= plane_tol) {
        match = &g;
        break;
      }
    if (!match) {
      groups.push_back({n, off, 0.0, {}});
      match = &groups.back();
    }
    match->area += 0.5 * twice;
    match->weighted_centroid = match->weighted_centroid + centroid * (0.5 * twice);
  }
  return groups;
}

FlatFace to_flat_face(const FaceGroup& g) {
  return {g.normal, g.weighted_centroid * (1.0 / g.area), g.area};
}

// The tie order of largest_flat_face: lowest z, then highest y, then lowest x.
bool ranks_before(Vec3 a, Vec3 b) {
  constexpr double kMargin = 1e-9;
  if (a.z < b.z - kMargin) return true;
  if (a.z > b.z + kMargin) return false;
  if (a.y > b.y + kMargin) return true;
  if (a.y < b.y - kMargin) return false;
  return a.x < b.x - kMargin;
}

Vec3 in_plane(Vec3 v, Vec3 n) { return v - n * dot(v, n); }

Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  // Ericson, Real-Time Collision Detection, 5.1.5.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// A direction within 1° of ±Z counts as vertical (a horizontal face or surface).
bool is_vertical(Vec3 unit) { return std::fabs(unit.z) >= std::cos(M_PI / 180.0); }

}  // namespace

std::vector<FlatFace> flat_faces(const TriangleMesh& mesh) {
  std::vector<FlatFace> faces;
  for (const FaceGroup& g : face_groups(mesh)) faces.push_back(to_flat_face(g));
  return faces;
}

FlatFace largest_flat_face(const TriangleMesh& mesh) {
  const std::vector<FaceGroup> groups = face_groups(mesh);
  // A plate has two equal big faces: the tie order puts the one facing down (-Z) first, so a
  // child modelled lying flat, picture up, shows its picture (its bottom goes against the
  // surface).
  double largest = 0.0;
  for (const FaceGroup& g : groups) largest = std::max(largest, g.area);
  const FaceGroup* best = nullptr;
  for (const FaceGroup& g : groups)
    if (g.area >= 0.99 * largest && (!best || ranks_before(g.normal, best->normal))) best = &g;
  return best ? to_flat_face(*best) : FlatFace{};
}

FlatFace flat_face_towards(const TriangleMesh& mesh, Vec3 direction) {
  const Vec3 d = normalized(direction);
  const double cos_tol = std::cos(kFaceDirectionToleranceDeg * M_PI / 180.0);
  const std::vector<FaceGroup> groups = face_groups(mesh);
  double largest = 0.0;
  for (const FaceGroup& g : groups)
    if (dot(g.normal, d) >= cos_tol) largest = std::max(largest, g.area);
  const FaceGroup* best = nullptr;
  for (const FaceGroup& g : groups)
    if (dot(g.normal, d) >= cos_tol && g.area >= 0.99 * largest &&
        (!best || dot(g.normal, d) > dot(best->normal, d) + 1e-12))
      best = &g;
  return best ? to_flat_face(*best) : FlatFace{};
}

Vec3 child_up_in_face(Vec3 face_normal) {
  const Vec3 n = normalized(face_normal);
  return normalized(in_plane(is_vertical(n) ? Vec3{0, 1, 0} : Vec3{0, 0, 1}, n));
}

std::optional<SurfaceHit> raycast(const TriangleMesh& mesh, Vec3 origin, Vec3 direction) {
  const Vec3 d = normalized(direction);
  std::optional<SurfaceHit> best;
  for (const auto& f : mesh.faces) {
    // Möller–Trumbore.
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const Vec3 e1 = b - a, e2 = c - a;
    const Vec3 p = cross(d, e2);
    const double det = dot(e1, p);
    if (std::fabs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const Vec3 s = origin - a;
    const double u = dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 q = cross(s, e1);
    const double v = dot(d, q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = dot(e2, q) * inv;
    if (t <= 1e-9 || (best && t >= best->distance)) continue;
    best = SurfaceHit{origin + d * t, normalized(cross(e1, e2)), t};
  }
  return best;
}

std::optional<SurfaceHit> closest_point(const TriangleMesh& mesh, Vec3 query) {
  std::optional<SurfaceHit> best;
  for (const auto& f : mesh.faces) {
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const Vec3 n = cross(b - a, c - a);
    if (length(n) <= 0.0) continue;
    const Vec3 p = closest_on_triangle(query, a, b, c);
    const double dist = length(p - query);
    if (!best || dist < best->distance) best = SurfaceHit{p, normalized(n), dist};
  }
  return best;
}

SurfacePlacementResult place_on_surface(const TriangleMesh& child, const SurfaceHit& hit,
                                        const SurfacePlacementOptions& options) {
  SurfacePlacementResult result;
  result.face = options.face ? flat_face_towards(child, *options.face) : largest_flat_face(child);
  if (!(result.face.area_mm2 > 0.0)) {
    result.fault = options.face ? SurfacePlacementFault::NoFaceTowards
                                : SurfacePlacementFault::NoFlatFace;
    return result;
  }
  const Vec3 surface_n = normalized(hit.normal);
  result.contact_point = hit.point;
  result.surface_normal = surface_n;
  // The requested up, in the surface's tangent plane.
  Vec3 up = options.up ? normalized(*options.up)
                       : (is_vertical(surface_n) ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
  Vec3 target = in_plane(up, surface_n);
  if (length(target) < std::sin(M_PI / 180.0)) {
    result.fault = SurfacePlacementFault::UpAlongNormal;
    return result;
  }
  target = normalized(target);
  // Turn the contact face to look into the parent (against the surface), then spin the child
  // about the normal so that its own up points along the target. Both are rotations, so the
  // child's right (face normal × up) lands on target × surface normal: the viewer's right.
  const Affine3 turn = Affine3::rotate_onto(result.face.normal, surface_n * -1.0);
  result.child_up = child_up_in_face(result.face.normal);
  const Vec3 child_up = normalized(turn.apply_linear(result.child_up));
  const double align = std::atan2(dot(cross(child_up, target), surface_n), dot(child_up, target));
  const Affine3 spin = Affine3::rotate(surface_n, align);
  Affine3 linear = spin * turn;
  if (options.mirror) {
    // Reflect about the plane of the contact normal and the child's up: left and right swap,
    // the face and the up stay.
    const Vec3 r = normalized(cross(result.face.normal, result.child_up));
    Affine3 reflect;
    reflect.linear = {1 - 2 * r.x * r.x, -2 * r.x * r.y,    -2 * r.x * r.z,
                      -2 * r.y * r.x,    1 - 2 * r.y * r.y, -2 * r.y * r.z,
                      -2 * r.z * r.x,    -2 * r.z * r.y,    1 - 2 * r.z * r.z};
    linear = linear * reflect;
  }
  const Affine3 to_origin = Affine3::translate(result.face.centroid * -1.0);
  const Affine3 to_hit = Affine3::translate(hit.point - surface_n * options.embed_depth_mm);
  result.transform = to_hit * linear * to_origin;
  result.up = target;
  result.right = cross(target, surface_n);
  result.mirrored = result.transform.determinant() < 0.0;
  return result;
}

}  // namespace vgrade

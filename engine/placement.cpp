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

}  // namespace

FlatFace largest_flat_face(const TriangleMesh& mesh) {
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
  // Plates have two equal big faces: among groups within 1% of the largest, take the one
  // facing down (-Z), so a child modelled lying flat, picture up, reads the same way on the
  // parent's surface (its bottom goes against the surface).
  double largest = 0.0;
  for (const FaceGroup& g : groups) largest = std::max(largest, g.area);
  FlatFace best;
  bool have = false;
  for (const FaceGroup& g : groups)
    if (g.area >= 0.99 * largest && (!have || g.normal.z < best.normal.z - 1e-9)) {
      have = true;
      best.area_mm2 = g.area;
      best.normal = g.normal;
      best.centroid = g.weighted_centroid * (1.0 / g.area);
    }
  return best;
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

Affine3 place_on_surface(const TriangleMesh& child, const SurfaceHit& hit, double embed_depth_mm,
                         double spin_deg, Vec3 up) {
  const FlatFace face = largest_flat_face(child);
  const Vec3 surface_n = normalized(hit.normal);
  // Turn the child's flat face to look into the parent (against the surface).
  const Affine3 turn = Affine3::rotate_onto(face.normal, surface_n * -1.0);
  // Then spin it about the normal so its own "up" (+Y projected into the face) points along the
  // job's up projected onto the surface: a leaf drawn upright stays upright on a wall.
  auto in_plane = [](Vec3 v, Vec3 n) { return v - n * dot(v, n); };
  Vec3 child_up = in_plane({0, 1, 0}, face.normal);
  if (length(child_up) < 1e-6) child_up = in_plane({1, 0, 0}, face.normal);
  child_up = normalized(turn.apply_linear(child_up));
  Vec3 target = in_plane(normalized(up), surface_n);
  if (length(target) < 1e-6) target = in_plane({0, 1, 0}, surface_n);
  target = normalized(target);
  const double align = std::atan2(dot(cross(child_up, target), surface_n), dot(child_up, target));
  const Affine3 spin = Affine3::rotate(surface_n, align + spin_deg * M_PI / 180.0);
  const Affine3 to_origin = Affine3::translate(face.centroid * -1.0);
  const Affine3 to_hit = Affine3::translate(hit.point - surface_n * embed_depth_mm);
  return to_hit * spin * turn * to_origin;
}

}  // namespace vgrade

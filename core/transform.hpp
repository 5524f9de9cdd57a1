#pragma once
/// \file transform.hpp
/// Rigid and affine transforms in millimetres (row-major 3x4: p' = R p + t).

#include <array>
#include <cmath>

#include "core/geometry.hpp"
#include "core/mesh.hpp"

namespace vgrade {

struct Affine3 {
  /// Row-major linear part.
  std::array<double, 9> linear{1, 0, 0, 0, 1, 0, 0, 0, 1};
  Vec3 translation{};

  static Affine3 identity() { return {}; }
  static Affine3 translate(Vec3 t) {
    Affine3 a;
    a.translation = t;
    return a;
  }
  static Affine3 scale(Vec3 s) {
    Affine3 a;
    a.linear = {s.x, 0, 0, 0, s.y, 0, 0, 0, s.z};
    return a;
  }
  /// Rotation by `angle_rad` about the unit `axis` (Rodrigues).
  static Affine3 rotate(Vec3 axis, double angle_rad) {
    const Vec3 u = normalized(axis);
    const double c = std::cos(angle_rad), s = std::sin(angle_rad), t = 1.0 - c;
    Affine3 a;
    a.linear = {t * u.x * u.x + c,       t * u.x * u.y - s * u.z, t * u.x * u.z + s * u.y,
                t * u.x * u.y + s * u.z, t * u.y * u.y + c,       t * u.y * u.z - s * u.x,
                t * u.x * u.z - s * u.y, t * u.y * u.z + s * u.x, t * u.z * u.z + c};
    return a;
  }
  /// The rotation that maps unit vector `from` onto unit vector `to` (shortest arc).
  static Affine3 rotate_onto(Vec3 from, Vec3 to) {
    const Vec3 f = normalized(from), g = normalized(to);
    const Vec3 axis = cross(f, g);
    const double s = length(axis), c = dot(f, g);
    if (s < 1e-12) {
      if (c > 0) return identity();
      // Opposite: rotate by pi about any axis perpendicular to f.
      const Vec3 perp = std::fabs(f.x) < 0.9 ? cross(f, Vec3{1, 0, 0}) : cross(f, Vec3{0, 1, 0});
      return rotate(perp, M_PI);
    }
    return rotate(axis, std::atan2(s, c));
  }

  Vec3 apply_linear(Vec3 p) const {
    return {linear[0] * p.x + linear[1] * p.y + linear[2] * p.z,
            linear[3] * p.x + linear[4] * p.y + linear[5] * p.z,
            linear[6] * p.x + linear[7] * p.y + linear[8] * p.z};
  }
  Vec3 apply(Vec3 p) const { return apply_linear(p) + translation; }

  double determinant() const {
    const auto& m = linear;
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
  }

  /// Inverse; the linear part must be invertible.
  Affine3 inverse() const {
    const auto& m = linear;
    const double inv_det = 1.0 / determinant();
    Affine3 r;
    r.linear = {(m[4] * m[8] - m[5] * m[7]) * inv_det, (m[2] * m[7] - m[1] * m[8]) * inv_det,
                (m[1] * m[5] - m[2] * m[4]) * inv_det, (m[5] * m[6] - m[3] * m[8]) * inv_det,
                (m[0] * m[8] - m[2] * m[6]) * inv_det, (m[2] * m[3] - m[0] * m[5]) * inv_det,
                (m[3] * m[7] - m[4] * m[6]) * inv_det, (m[1] * m[6] - m[0] * m[7]) * inv_det,
                (m[0] * m[4] - m[1] * m[3]) * inv_det};
    r.translation = r.apply_linear(translation) * -1.0;
    return r;
  }

  /// this ∘ other: apply `other` first, then this.
  Affine3 operator*(const Affine3& o) const {
    Affine3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r.linear[i * 3 + j] = linear[i * 3 + 0] * o.linear[0 + j] +
                              linear[i * 3 + 1] * o.linear[3 + j] +
                              linear[i * 3 + 2] * o.linear[6 + j];
    r.translation = apply(o.translation);
    return r;
  }
};

/// Returns a copy of `mesh` with every vertex transformed; flips winding if the transform
/// mirrors (negative determinant) so outward orientation is kept.
inline TriangleMesh transformed(const TriangleMesh& mesh, const Affine3& xf) {
  TriangleMesh out;
  out.vertices.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) out.vertices.push_back(xf.apply(v));
  out.faces = mesh.faces;
  if (xf.determinant() < 0)
    for (auto& f : out.faces) std::swap(f[1], f[2]);
  return out;
}

}  // namespace vgrade

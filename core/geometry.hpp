#pragma once
/// \file geometry.hpp
/// Small geometry value types shared by every vgrade library.
///
/// Frame convention: millimetres, right-handed, Z up in the job frame. 2D types live in a
/// layer's plane (the slicing frame after any slicing-direction rotation).

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vgrade {

/// A 2D point or vector in millimetres.
struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator*(double s, Vec2 a) { return {a.x * s, a.y * s}; }
  friend constexpr bool operator==(Vec2 a, Vec2 b) { return a.x == b.x && a.y == b.y; }
};

constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double length(Vec2 a) { return std::hypot(a.x, a.y); }

/// A 3D point or vector in millimetres.
struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3 operator*(double s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr bool operator==(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
};

constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(Vec3 a) {
  const double l = length(a);
  return l > 0.0 ? a * (1.0 / l) : Vec3{};
}

/// Axis-aligned box in millimetres; empty when min > max.
struct BBox3 {
  Vec3 min{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3 max{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity()};

  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  void extend(Vec3 p) {
    min = {std::fmin(min.x, p.x), std::fmin(min.y, p.y), std::fmin(min.z, p.z)};
    max = {std::fmax(max.x, p.x), std::fmax(max.y, p.y), std::fmax(max.z, p.z)};
  }
  Vec3 size() const { return empty() ? Vec3{} : max - min; }
  /// True when both boxes are non-empty and share at least a point (touching counts).
  bool overlaps(const BBox3& o) const {
    return !(empty() || o.empty() || max.x < o.min.x || o.max.x < min.x || max.y < o.min.y ||
             o.max.y < min.y || max.z < o.min.z || o.max.z < min.z);
  }
};

/// A closed polygon ring in millimetres. The last point is not repeated. Outer contours are
/// counter-clockwise (positive signed area), holes clockwise.
using Polygon = std::vector<Vec2>;

/// A polygon with holes: one counter-clockwise contour and clockwise holes inside it.
struct ExPolygon {
  Polygon contour;
  std::vector<Polygon> holes;
};
using ExPolygons = std::vector<ExPolygon>;

/// An open polyline in millimetres (first and last point distinct).
using Polyline = std::vector<Vec2>;

/// Signed area in mm² (shoelace); positive for counter-clockwise rings.
inline double signed_area(const Polygon& ring) {
  const std::size_t n = ring.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) twice += cross(ring[j], ring[i]);
  return 0.5 * twice;
}

/// Area in mm² of a polygon with holes (contour minus holes, orientation-independent).
inline double area(const ExPolygon& poly) {
  double a = std::fabs(signed_area(poly.contour));
  for (const Polygon& hole : poly.holes) a -= std::fabs(signed_area(hole));
  return a;
}

inline double area(const ExPolygons& polys) {
  double a = 0.0;
  for (const ExPolygon& p : polys) a += area(p);
  return a;
}

}  // namespace vgrade

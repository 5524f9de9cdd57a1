#pragma once
// Helpers for the fields tests: a small binary-STL loader (welds identical positions, so the
// tests do not depend on io/), and an independent ray-parity inside test.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "core/mesh.hpp"

namespace vgrade::test {

inline TriangleMesh load_binary_stl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  char header[80];
  in.read(header, 80);
  std::uint32_t n = 0;
  in.read(reinterpret_cast<char*>(&n), 4);
  TriangleMesh m;
  std::map<std::tuple<float, float, float>, std::uint32_t> index;
  for (std::uint32_t t = 0; t < n; ++t) {
    char rec[50];
    in.read(rec, 50);
    if (!in) throw std::runtime_error("truncated " + path);
    std::array<std::uint32_t, 3> f{};
    for (int v = 0; v < 3; ++v) {
      float xyz[3];
      std::memcpy(xyz, rec + 12 + 12 * v, 12);
      auto key = std::make_tuple(xyz[0], xyz[1], xyz[2]);
      auto [it, fresh] = index.emplace(key, static_cast<std::uint32_t>(m.vertices.size()));
      if (fresh) m.vertices.push_back({xyz[0], xyz[1], xyz[2]});
      f[v] = it->second;
    }
    m.faces.push_back(f);
  }
  return m;
}

// Möller–Trumbore: does the ray o + t·d, t > 0, cross triangle (a, b, c)?
inline bool ray_hits(Vec3 o, Vec3 d, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 p = cross(d, e2);
  const double det = dot(e1, p);
  if (std::fabs(det) < 1e-14) return false;
  const double inv = 1.0 / det;
  const Vec3 s = o - a;
  const double u = dot(s, p) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 q = cross(s, e1);
  const double v = dot(d, q) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  return dot(e2, q) * inv > 0.0;
}

// Inside by the majority of three ray-parity tests in fixed, skewed directions. Triangles are
// bucketed by their projection along each ray direction so a query tests only a few.
class RayParityOracle {
 public:
  explicit RayParityOracle(const TriangleMesh& m) : mesh_(m) {
    const std::array<Vec3, 3> dirs = {normalized(Vec3{0.5377, 0.1834, 0.8223}),
                                      normalized(Vec3{-0.7193, 0.6312, -0.2901}),
                                      normalized(Vec3{0.1187, -0.9473, 0.2975})};
    for (int k = 0; k < 3; ++k) {
      Dir& d = dirs_[k];
      d.d = dirs[k];
      d.e1 = normalized(cross(d.d, std::fabs(d.d.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
      d.e2 = cross(d.d, d.e1);
      std::vector<std::array<double, 4>> boxes;
      for (const auto& f : m.faces) {
        std::array<double, 4> b{1e300, 1e300, -1e300, -1e300};
        for (auto v : f) {
          const double u = dot(m.vertices[v], d.e1), w = dot(m.vertices[v], d.e2);
          b = {std::fmin(b[0], u), std::fmin(b[1], w), std::fmax(b[2], u), std::fmax(b[3], w)};
        }
        d.lo_u = std::fmin(d.lo_u, b[0]);
        d.lo_v = std::fmin(d.lo_v, b[1]);
        d.hi_u = std::fmax(d.hi_u, b[2]);
        d.hi_v = std::fmax(d.hi_v, b[3]);
        boxes.push_back(b);
      }
      d.cell = std::fmax(d.hi_u - d.lo_u, d.hi_v - d.lo_v) / kCells + 1e-9;
      d.buckets.assign(kCells * kCells, {});
      for (std::size_t t = 0; t < boxes.size(); ++t) {
        const auto& b = boxes[t];
        for (int i = d.cu(b[0]); i <= d.cu(b[2]); ++i)
          for (int j = d.cv(b[1]); j <= d.cv(b[3]); ++j)
            d.buckets[i * kCells + j].push_back(static_cast<std::uint32_t>(t));
      }
    }
  }

  bool inside(Vec3 p) const {
    int votes = 0;
    for (const Dir& d : dirs_) {
      const double u = dot(p, d.e1), w = dot(p, d.e2);
      if (u < d.lo_u || u > d.hi_u || w < d.lo_v || w > d.hi_v) continue;
      int hits = 0;
      for (auto t : d.buckets[d.cu(u) * kCells + d.cv(w)]) {
        const auto& f = mesh_.faces[t];
        hits += ray_hits(p, d.d, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
      }
      votes += hits & 1;
    }
    return votes >= 2;
  }

 private:
  static constexpr int kCells = 128;
  struct Dir {
    Vec3 d, e1, e2;
    double lo_u = 1e300, lo_v = 1e300, hi_u = -1e300, hi_v = -1e300, cell = 1;
    std::vector<std::vector<std::uint32_t>> buckets;
    int cu(double u) const { return std::clamp(static_cast<int>((u - lo_u) / cell), 0, kCells - 1); }
    int cv(double v) const { return std::clamp(static_cast<int>((v - lo_v) / cell), 0, kCells - 1); }
  };
  const TriangleMesh& mesh_;
  std::array<Dir, 3> dirs_;
};

// True when some triangle's bounding box grown by `r` contains p (a superset of "within r of
// the surface").
class NearSurfaceOracle {
 public:
  NearSurfaceOracle(const TriangleMesh& m, double r) : r_(r) {
    box_ = m.bbox();
    cell_ = std::fmax(box_.size().x, std::fmax(box_.size().y, box_.size().z)) / kCells + 1e-9;
    buckets_.assign(kCells * kCells * kCells, {});
    for (const auto& f : m.faces) {
      BBox3 b;
      for (auto v : f) b.extend(m.vertices[v]);
      b.min = b.min - Vec3{r, r, r};
      b.max = b.max + Vec3{r, r, r};
      boxes_.push_back(b);
      const auto t = static_cast<std::uint32_t>(boxes_.size() - 1);
      for (int i = c(b.min.x, 0); i <= c(b.max.x, 0); ++i)
        for (int j = c(b.min.y, 1); j <= c(b.max.y, 1); ++j)
          for (int k = c(b.min.z, 2); k <= c(b.max.z, 2); ++k)
            buckets_[(i * kCells + j) * kCells + k].push_back(t);
    }
  }
  bool near(Vec3 p) const {
    for (auto t : buckets_[(c(p.x, 0) * kCells + c(p.y, 1)) * kCells + c(p.z, 2)]) {
      const BBox3& b = boxes_[t];
      if (p.x >= b.min.x && p.x <= b.max.x && p.y >= b.min.y && p.y <= b.max.y &&
          p.z >= b.min.z && p.z <= b.max.z)
        return true;
    }
    return false;
  }

 private:
  static constexpr int kCells = 48;
  int c(double x, int axis) const {
    return std::clamp(static_cast<int>((x - box_.min[axis]) / cell_), 0, kCells - 1);
  }
  double r_;
  BBox3 box_;
  double cell_ = 1;
  std::vector<BBox3> boxes_;
  std::vector<std::vector<std::uint32_t>> buckets_;
};

}  // namespace vgrade::test

#include "fields/voxel_budget.hpp"

#include <cmath>

namespace vgrade::fields {

namespace {
// A float LeafNode<8^3> costs ~2.1 kB for 512 values plus masks; narrow bands fill leaves
// partly, so count ~6 bytes per active voxel including tree overhead.
constexpr double kBytesPerActiveVoxel = 6.0;
}  // namespace

VoxelEstimate estimate_sdf_cost(double surface_area_mm2, const BBox3& bbox, double voxel_mm,
                                double exterior_band_voxels, double interior_band_voxels,
                                bool fill_interior) {
  VoxelEstimate e;
  if (!(voxel_mm > 0.0)) return e;
  const double band = exterior_band_voxels + interior_band_voxels;
  double voxels = surface_area_mm2 / (voxel_mm * voxel_mm) * band;
  if (fill_interior && !bbox.empty()) {
    const Vec3 s = bbox.size();
    voxels += (s.x / voxel_mm + 1.0) * (s.y / voxel_mm + 1.0) * (s.z / voxel_mm + 1.0);
  }
  e.voxels = static_cast<std::uint64_t>(std::ceil(voxels));
  e.bytes = static_cast<std::uint64_t>(std::ceil(voxels * kBytesPerActiveVoxel));
  return e;
}

double voxel_size_that_fits(double surface_area_mm2, const BBox3& bbox,
                            double exterior_band_voxels, double interior_band_voxels,
                            bool fill_interior, std::uint64_t max_voxels) {
  double lo = 1e-4, hi = 1e4;
  for (int i = 0; i < 100; ++i) {
    const double mid = std::sqrt(lo * hi);
    const auto e = estimate_sdf_cost(surface_area_mm2, bbox, mid, exterior_band_voxels,
                                     interior_band_voxels, fill_interior);
    (e.voxels <= max_voxels ? hi : lo) = mid;
  }
  // Round up to two significant digits so the suggestion is easy to type and still fits.
  const double mag = std::pow(10.0, std::floor(std::log10(hi)) - 1.0);
  return std::ceil(hi / mag) * mag;
}

}  // namespace vgrade::fields

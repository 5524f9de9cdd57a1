#pragma once
/// \file voxel_budget.hpp
/// Up-front voxel and memory estimates, checked before any grid is allocated.

#include <cstdint>
#include <string>

#include "core/geometry.hpp"

namespace vgrade::fields {

/// Limits for one job's grids.
struct VoxelBudget {
  std::uint64_t max_voxels = 200'000'000;  ///< active voxels over all grids
  std::uint64_t max_bytes = 8ull << 30;    ///< estimated bytes over all grids
};

/// Estimated cost of a narrow-band (or interior-filled) SDF of a mesh.
struct VoxelEstimate {
  std::uint64_t voxels = 0;  ///< estimated active voxels
  std::uint64_t bytes = 0;   ///< estimated memory in bytes
};

/// Estimates a narrow-band level set's voxels from the mesh's surface area: a band of
/// (interior + exterior) half-widths around the surface, plus, when `fill_interior` is set,
/// the voxels of the bounding box interior (upper bound).
VoxelEstimate estimate_sdf_cost(double surface_area_mm2, const BBox3& bbox, double voxel_mm,
                                double exterior_band_voxels, double interior_band_voxels,
                                bool fill_interior);

/// The smallest voxel size (mm, rounded up to 2 significant digits) whose estimate fits
/// `max_voxels` for the same mesh and bands.
double voxel_size_that_fits(double surface_area_mm2, const BBox3& bbox,
                            double exterior_band_voxels, double interior_band_voxels,
                            bool fill_interior, std::uint64_t max_voxels);

}  // namespace vgrade::fields

#pragma once
/// \file clipping.hpp
/// Clipping parts: volumes removed from the build part before planning (CuraEngine's cutting
/// meshes, PrusaSlicer's negative volumes).
///
/// Method. Each clipping part is cut at exactly the build's layer planes (slice_mesh_at_layers,
/// so its sections share the build's slicing frame, heights and indices), and each build layer
/// becomes layer − ∪(clipping sections) through polygon_ops. Layers no clipping part overlaps
/// are left untouched, bit for bit. Planning runs on the clipped stack, so perimeters follow
/// the cut and top/bottom skins appear where material was removed above or below.
///
/// Layers that clipping leaves empty: those above the last layer with material are removed
/// from the stack (nothing is left to print there); the others are kept as empty layers, so
/// every layer keeps its index and height (fields and settings parts are indexed by layer),
/// and clipping_warnings says that what is printed above them has nothing under it.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/parallel.hpp"
#include "engine/layer_stack.hpp"
#include "engine/slicer.hpp"

namespace vgrade {

/// A clipping part's cross-sections at the planes of the build's stack.
struct ClippingPart {
  std::string name;
  std::vector<ExPolygons> layers;  ///< one entry per build layer, slicing frame, mm
  SliceReport slice;               ///< what slicing the part's mesh had to do
};

/// Cuts `mesh` (machine frame, mm) at the planes of `build` (slice_mesh_at_layers with
/// `options.close_gap_mm` and `options.policy`).
ClippingPart slice_clipping_part(std::string name, const TriangleMesh& mesh,
                                 const LayerStack& build, const SliceOptions& options = {});

/// Options for clip_layers.
struct ClippingOptions {
  /// Pieces of a clipped layer smaller than this are dropped (a clipping face grazing a wall
  /// leaves slivers that are no printable material), mm². Layers not clipped keep every piece.
  double min_area_mm2 = 1e-4;
  ExecutionPolicy policy = ExecutionPolicy::Par;
};

/// What one clipping part removed. Where clipping parts overlap, each counts the shared area.
struct ClippingPartReport {
  std::string name;
  double area_removed_mm2 = 0.0;    ///< build cross-section inside the part, summed over layers
  double volume_removed_mm3 = 0.0;  ///< Σ over layers of that area × the layer's height
  std::size_t layers_touched = 0;   ///< layers where it removes a non-zero area
  std::size_t layers_reached = 0;   ///< layers where its own cross-section is not empty
  double section_area_mm2 = 0.0;    ///< its own cross-section, summed over the layers it reaches
  std::vector<double> area_removed_mm2_by_layer;  ///< per input layer, mm²
  SliceReport slice;
};

/// One input layer before and after clipping.
struct ClippedLayer {
  double z_bottom = 0.0, z_top = 0.0;  ///< the layer's heights, mm (slicing frame)
  double area_before_mm2 = 0.0;        ///< the build's cross-section before clipping
  double area_removed_mm2 = 0.0;       ///< by all clipping parts together (their union)
  bool emptied = false;                ///< had material, has none after clipping
};

/// What clip_layers did, measured on the clipped stack.
struct ClippingReport {
  std::vector<ClippingPartReport> parts;  ///< input order
  std::vector<ClippedLayer> layers;       ///< one per input layer
  double area_removed_mm2 = 0.0;          ///< Σ ClippedLayer::area_removed_mm2
  double volume_removed_mm3 = 0.0;        ///< Σ area removed × layer height
  std::size_t layers_emptied = 0;         ///< input layers with material left empty
  std::size_t top_layers_removed = 0;     ///< empty layers above the last printed one, removed
};

/// Removes every clipping part's volume from `stack` (in place): each layer becomes
/// layer − ∪ parts[k].layers[i]. Each part has one cross-section per layer of `stack`
/// (InternalError otherwise). Empty layers left at the top are removed (the others are kept:
/// see the file comment); a stack whose every layer is emptied comes back with no layers. The
/// result is identical at any thread count.
ClippingReport clip_layers(LayerStack& stack, std::span<const ClippingPart> parts,
                           const ClippingOptions& options = {});

/// Warnings for the user, with numbers: a clipping part that removes nothing, layers emptied
/// below printed ones (material printed onto nothing), open loops in a clipping part's slices.
/// `build_name` names the build part in the messages.
std::vector<std::string> clipping_warnings(const ClippingReport& report,
                                           const std::string& build_name);

}  // namespace vgrade

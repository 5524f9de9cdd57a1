#include "engine/part_placement.hpp"

#include <cmath>

#include "core/format.hpp"

namespace vgrade {

namespace {

std::string vector_text(Vec3 v) {
  const auto g = [](double c) { return format_g(std::fabs(c) < 5e-5 ? 0.0 : c, 4); };
  return "[" + g(v.x) + ", " + g(v.y) + ", " + g(v.z) + "]";
}

class Placer {
 public:
  explicit Placer(std::span<const PlacementRequest> requests)
      : requests_(requests), placed_(requests.size()), state_(requests.size(), 0) {}

  std::vector<PlacedMesh> run() {
    for (std::size_t i = 0; i < requests_.size(); ++i) place(i);
    return std::move(placed_);
  }

 private:
  void place(std::size_t i) {
    if (state_[i] == 2) return;
    if (state_[i] == 1) throw PlacementError(i, PlacementFault::Cycle, "placement cycle");
    state_[i] = 1;
    const PlacementRequest& r = requests_[i];
    Affine3 xf = r.world;
    if (r.onto) {
      const SurfacePlacement& on = *r.onto;
      place(on.target);
      const TriangleMesh& target = placed_[on.target].mesh;
      // The part's own scale and rotations shape it; the placement decides where it goes.
      const TriangleMesh shaped = transformed(*r.mesh, r.shape);
      std::optional<SurfaceHit> hit;
      if (on.point) {
        hit = closest_point(target, *on.point);
      } else if (on.ray_origin && on.ray_direction) {
        hit = raycast(target, *on.ray_origin, *on.ray_direction);
        if (!hit) throw PlacementError(i, PlacementFault::RayMisses, "the ray misses");
      }
      if (!hit) throw PlacementError(i, PlacementFault::NoSurface, "no surface to place onto");
      SurfacePlacementOptions options;
      options.face = on.face;
      options.up = on.up;
      options.mirror = on.mirror;
      options.embed_depth_mm = on.embed_depth_mm;
      SurfacePlacementResult fit = place_on_surface(shaped, *hit, options);
      switch (fit.fault) {
        case SurfacePlacementFault::None:
          break;
        case SurfacePlacementFault::NoFlatFace:
          throw PlacementError(i, PlacementFault::NoFlatFace, "the part has no face of non-zero area");
        case SurfacePlacementFault::NoFaceTowards: {
          const FlatFace largest = largest_flat_face(shaped);
          throw PlacementError(i, PlacementFault::NoFaceTowards,
                               "the part has no flat face whose normal is within " +
                                   std::to_string(static_cast<int>(kFaceDirectionToleranceDeg)) +
                                   " degrees of " + vector_text(normalized(*on.face)) +
                                   " (its largest flat face points along " +
                                   vector_text(largest.normal) + ")");
        }
        case SurfacePlacementFault::UpAlongNormal:
          throw PlacementError(i, PlacementFault::UpAlongNormal,
                               "up " + vector_text(normalized(*on.up)) +
                                   " is along the surface normal " +
                                   vector_text(fit.surface_normal) + " at " +
                                   vector_text(fit.contact_point) +
                                   ", so it gives no direction on the surface");
      }
      xf = fit.transform * r.shape;
      placed_[i].surface = std::move(fit);
    }
    placed_[i].transform = xf;
    placed_[i].mesh = transformed(*r.mesh, xf);
    state_[i] = 2;
  }

  std::span<const PlacementRequest> requests_;
  std::vector<PlacedMesh> placed_;
  std::vector<int> state_;  // 0 to do, 1 in progress, 2 done
};

}  // namespace

std::vector<PlacedMesh> place_parts(std::span<const PlacementRequest> requests) {
  return Placer(requests).run();
}

}  // namespace vgrade

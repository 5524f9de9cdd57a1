#include "engine/part_placement.hpp"

#include "engine/placement.hpp"

namespace vgrade {

namespace {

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
      xf = place_on_surface(shaped, *hit, on.embed_depth_mm) * r.shape;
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

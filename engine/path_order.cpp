#include "engine/path_order.hpp"

#include <algorithm>
#include <limits>

namespace vgrade {
namespace {

double distance2(Vec2 a, Vec2 b) {
  const Vec2 d = a - b;
  return dot(d, d);
}

struct Entry {
  double d2 = std::numeric_limits<double>::infinity();
  std::size_t start = 0;  // vertex index for closed loops
  bool reversed = false;
};

Entry best_entry(const OrderablePath& p, Vec2 from) {
  Entry e;
  if (p.points.empty()) return e;
  if (p.closed) {
    for (std::size_t i = 0; i < p.points.size(); ++i) {
      const double d2 = distance2(p.points[i], from);
      if (d2 < e.d2) {
        e.d2 = d2;
        e.start = i;
      }
    }
    return e;
  }
  e.d2 = distance2(p.points.front(), from);
  const double back = distance2(p.points.back(), from);
  if (back < e.d2) {
    e.d2 = back;
    e.reversed = true;
  }
  return e;
}

}  // namespace

std::vector<OrderablePath> order_nearest_neighbour(std::vector<OrderablePath> paths,
                                                   Vec2& position) {
  std::vector<OrderablePath> out;
  out.reserve(paths.size());
  std::vector<bool> done(paths.size(), false);
  for (std::size_t step = 0; step < paths.size(); ++step) {
    std::size_t best = paths.size();
    Entry best_entry_found;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      if (done[i]) continue;
      const Entry e = best_entry(paths[i], position);
      if (best == paths.size() || e.d2 < best_entry_found.d2) {
        best = i;
        best_entry_found = e;
      }
    }
    done[best] = true;
    OrderablePath p = std::move(paths[best]);
    const bool has_width = p.width_mm.size() == p.points.size();
    if (p.closed) {
      const auto shift = static_cast<std::ptrdiff_t>(best_entry_found.start);
      std::rotate(p.points.begin(), p.points.begin() + shift, p.points.end());
      if (has_width) std::rotate(p.width_mm.begin(), p.width_mm.begin() + shift, p.width_mm.end());
    } else if (best_entry_found.reversed) {
      std::reverse(p.points.begin(), p.points.end());
      if (has_width) std::reverse(p.width_mm.begin(), p.width_mm.end());
    }
    if (!p.points.empty()) position = p.closed ? p.points.front() : p.points.back();
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace vgrade

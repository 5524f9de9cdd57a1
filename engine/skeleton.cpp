#include "engine/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <boost/polygon/voronoi.hpp>

namespace vgrade::skeleton_detail {
struct VPoint {
  int x = 0;
  int y = 0;
};
struct VSegment {
  VPoint a;
  VPoint b;
};
}  // namespace vgrade::skeleton_detail

namespace boost::polygon {
template <>
struct geometry_concept<vgrade::skeleton_detail::VPoint> {
  using type = point_concept;
};
template <>
struct point_traits<vgrade::skeleton_detail::VPoint> {
  using coordinate_type = int;
  static coordinate_type get(const vgrade::skeleton_detail::VPoint& p, orientation_2d o) {
    return o == HORIZONTAL ? p.x : p.y;
  }
};
template <>
struct geometry_concept<vgrade::skeleton_detail::VSegment> {
  using type = segment_concept;
};
template <>
struct segment_traits<vgrade::skeleton_detail::VSegment> {
  using coordinate_type = int;
  using point_type = vgrade::skeleton_detail::VPoint;
  static point_type get(const vgrade::skeleton_detail::VSegment& s, direction_1d d) {
    return d.to_int() ? s.b : s.a;
  }
};
}  // namespace boost::polygon

namespace vgrade {
namespace {

using skeleton_detail::VPoint;
using skeleton_detail::VSegment;
using Diagram = boost::polygon::voronoi_diagram<double>;

// Voronoi input is 32-bit integers: 0.1 µm units relative to the region's bounding-box centre
// cover ±214 m.
constexpr double kUnitsPerMm = 1e4;
// Spokes between two edges meeting at a convex corner wider than this are not axis: they run
// from the corner into the wall. Sharper tips keep their centre line.
constexpr double kMaxTipAngleRad = std::numbers::pi / 3.0;

struct Segment {
  Vec2 a;  // mm, relative to origin
  Vec2 b;
  int prev = -1;  // neighbouring segments along the ring
  int next = -1;
};

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = dot(ab, ab);
  double t = len2 > 0.0 ? dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return length(p - (a + ab * t));
}

Vec2 unit(Vec2 v) {
  const double l = length(v);
  return l > 0.0 ? v * (1.0 / l) : Vec2{};
}

Vec2 left_normal(Vec2 d) { return {-d.y, d.x}; }

struct AxisEdge {
  int n0 = -1;
  int n1 = -1;
  std::vector<Vec2> pts;
  std::vector<double> radius;
  std::vector<Vec2> foot_left;   // nearest boundary point left of n0 → n1
  std::vector<Vec2> foot_right;  // and right of it
  bool removed = false;
};

// A spoke removed at a convex corner: its inner end is an axis node.
struct Spoke {
  Vec2 corner;
  double radius = 0.0;  // at the node
};

// A chained branch with what bead placement needs: the feet on both sides of every sample, and
// the node a sample sits on (-1 inside an edge). Edge junctions appear twice, once per edge.
struct RichBranch {
  std::vector<Vec2> pts;
  std::vector<double> radius;
  std::vector<Vec2> foot_left;
  std::vector<Vec2> foot_right;
  std::vector<int> node;
  bool closed = false;
  bool free_front = false;
  bool free_back = false;
};

class AxisBuilder {
 public:
  AxisBuilder(const ExPolygon& region, const SkeletonOptions& options) : options_(options) {
    BBox3 box;
    for (const Vec2& p : region.contour) box.extend({p.x, p.y, 0.0});
    origin_ = {0.5 * (box.min.x + box.max.x), 0.5 * (box.min.y + box.max.y)};
    add_ring(region.contour);
    for (const Polygon& h : region.holes) add_ring(h);
  }

  /// Branches in the region's own coordinates (origin added back).
  std::vector<RichBranch> run() {
    if (segments_.size() < 3) return {};
    Diagram vd;
    boost::polygon::construct_voronoi(input_.begin(), input_.end(), &vd);
    collect_edges(vd);
    auto branches = chain();
    if (prune(branches)) branches = chain();
    for (RichBranch& b : branches) {
      for (Vec2& p : b.pts) p = p + origin_;
      for (Vec2& p : b.foot_left) p = p + origin_;
      for (Vec2& p : b.foot_right) p = p + origin_;
    }
    return branches;
  }

  /// Spokes removed at node `node` (corners in the region's own coordinates).
  std::vector<Spoke> spokes(int node) const {
    std::vector<Spoke> out;
    if (node < 0 || static_cast<std::size_t>(node) >= spokes_.size()) return out;
    for (Spoke sp : spokes_[static_cast<std::size_t>(node)]) {
      sp.corner = sp.corner + origin_;
      out.push_back(sp);
    }
    return out;
  }

 private:
  void add_ring(const Polygon& ring) {
    const std::size_t n = ring.size();
    if (n < 3) return;
    std::vector<VPoint> q;
    q.reserve(n);
    for (const Vec2& p : ring) {
      const VPoint v{static_cast<int>(std::lround((p.x - origin_.x) * kUnitsPerMm)),
                     static_cast<int>(std::lround((p.y - origin_.y) * kUnitsPerMm))};
      if (!q.empty() && q.back().x == v.x && q.back().y == v.y) continue;
      q.push_back(v);
    }
    while (q.size() > 1 && q.back().x == q.front().x && q.back().y == q.front().y) q.pop_back();
    if (q.size() < 3) return;
    const int first = static_cast<int>(segments_.size());
    const int m = static_cast<int>(q.size());
    for (int i = 0; i < m; ++i) {
      const VPoint a = q[static_cast<std::size_t>(i)];
      const VPoint b = q[static_cast<std::size_t>((i + 1) % m)];
      input_.push_back({a, b});
      Segment s;
      s.a = {a.x / kUnitsPerMm, a.y / kUnitsPerMm};
      s.b = {b.x / kUnitsPerMm, b.y / kUnitsPerMm};
      s.prev = first + (i + m - 1) % m;
      s.next = first + (i + 1) % m;
      segments_.push_back(s);
    }
  }

  static Vec2 to_mm(const Diagram::vertex_type& v) {
    return {v.x() / kUnitsPerMm, v.y() / kUnitsPerMm};
  }

  bool inside(Vec2 p) const {
    bool in = false;
    for (const Segment& s : segments_) {
      if ((s.a.y > p.y) != (s.b.y > p.y)) {
        const double x = s.a.x + (p.y - s.a.y) * (s.b.x - s.a.x) / (s.b.y - s.a.y);
        if (x > p.x) in = !in;
      }
    }
    return in;
  }

  double site_distance(const Diagram::cell_type& cell, Vec2 p) const {
    const Segment& s = segments_[cell.source_index()];
    if (cell.contains_segment()) return point_segment_distance(p, s.a, s.b);
    const Vec2 site = cell.source_category() == boost::polygon::SOURCE_CATEGORY_SEGMENT_START_POINT
                          ? s.a
                          : s.b;
    return length(p - site);
  }

  Vec2 site_foot(const Diagram::cell_type& cell, Vec2 p) const {
    const Segment& s = segments_[cell.source_index()];
    if (!cell.contains_segment()) return site_point(cell);
    const Vec2 ab = s.b - s.a;
    const double len2 = dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(dot(p - s.a, ab) / len2, 0.0, 1.0) : 0.0;
    return s.a + ab * t;
  }

  Vec2 site_point(const Diagram::cell_type& cell) const {
    const Segment& s = segments_[cell.source_index()];
    return cell.source_category() == boost::polygon::SOURCE_CATEGORY_SEGMENT_START_POINT ? s.a
                                                                                         : s.b;
  }

  // A spoke from a convex corner wider than kMaxTipAngleRad: the two cells are consecutive
  // segments of one ring.
  bool corner_spoke(const Diagram::cell_type& c1, const Diagram::cell_type& c2,
                    Vec2* corner = nullptr) const {
    if (!c1.contains_segment() || !c2.contains_segment()) return false;
    int i = static_cast<int>(c1.source_index());
    int j = static_cast<int>(c2.source_index());
    if (segments_[static_cast<std::size_t>(i)].next != j) std::swap(i, j);
    if (segments_[static_cast<std::size_t>(i)].next != j) return false;
    const Segment& s1 = segments_[static_cast<std::size_t>(i)];
    const Segment& s2 = segments_[static_cast<std::size_t>(j)];
    const Vec2 d1 = unit(s1.b - s1.a);
    const Vec2 d2 = unit(s2.b - s2.a);
    const double turn = std::atan2(cross(d1, d2), dot(d1, d2));
    if (turn <= 0.0) return false;  // reflex corners have no spokes inside
    if (corner) *corner = s1.b;
    return std::numbers::pi - turn > kMaxTipAngleRad;
  }

  void collect_edges(const Diagram& vd) {
    const auto& edges = vd.edges();
    const auto& vertices = vd.vertices();
    const double r_min = 0.5 * options_.min_width_mm;
    std::vector<std::int8_t> inside_cache(vertices.size(), -1);
    auto vertex_index = [&](const Diagram::vertex_type* v) {
      return static_cast<std::size_t>(v - vertices.data());
    };
    auto vertex_inside = [&](const Diagram::vertex_type* v) {
      std::int8_t& c = inside_cache[vertex_index(v)];
      if (c < 0) c = inside(to_mm(*v)) ? 1 : 0;
      return c == 1;
    };
    next_node_ = static_cast<int>(vertices.size());
    spokes_.assign(vertices.size(), {});
    for (std::size_t ei = 0; ei < edges.size(); ++ei) {
      const Diagram::edge_type& e = edges[ei];
      const auto ti = static_cast<std::size_t>(e.twin() - edges.data());
      if (ti < ei || !e.is_primary() || !e.is_finite()) continue;
      const Diagram::cell_type& c1 = *e.cell();
      const Diagram::cell_type& c2 = *e.twin()->cell();
      const Vec2 v0 = to_mm(*e.vertex0());
      const Vec2 v1 = to_mm(*e.vertex1());
      Vec2 corner;
      if (corner_spoke(c1, c2, &corner)) {
        // Remember the spoke at its inner node: beads turn the corner along it.
        const double r0 = site_distance(c1, v0), r1 = site_distance(c1, v1);
        const Diagram::vertex_type* inner = r0 > r1 ? e.vertex0() : e.vertex1();
        const double r = std::max(r0, r1);
        if (r >= r_min && vertex_inside(inner)) spokes_[vertex_index(inner)].push_back({corner, r});
        continue;
      }
      AxisEdge ax;
      sample_edge(e, c1, c2, v0, v1, ax.pts);
      for (const Vec2& p : ax.pts) ax.radius.push_back(site_distance(c1, p));
      const bool ok0 = ax.radius.front() < r_min || vertex_inside(e.vertex0());
      const bool ok1 = ax.radius.back() < r_min || vertex_inside(e.vertex1());
      if (!ok0 || !ok1) continue;
      ax.n0 = static_cast<int>(vertex_index(e.vertex0()));
      ax.n1 = static_cast<int>(vertex_index(e.vertex1()));
      if (!trim(ax, r_min)) continue;
      add_feet(ax, c1, c2);
      edges_.push_back(std::move(ax));
    }
  }

  void sample_edge(const Diagram::edge_type& e, const Diagram::cell_type& c1,
                   const Diagram::cell_type& c2, Vec2 v0, Vec2 v1, std::vector<Vec2>& pts) const {
    pts.push_back(v0);
    if (e.is_curved()) {
      const Diagram::cell_type& point_cell = c1.contains_point() ? c1 : c2;
      const Diagram::cell_type& seg_cell = c1.contains_point() ? c2 : c1;
      const Vec2 focus = site_point(point_cell);
      const Segment& s = segments_[seg_cell.source_index()];
      const Vec2 d = unit(s.b - s.a);
      const Vec2 n = left_normal(d);
      const double hp = dot(focus - s.a, n);
      if (std::fabs(hp) > 1e-9) {
        const double up = dot(focus - s.a, d);
        const double u0 = dot(v0 - s.a, d);
        const double u1 = dot(v1 - s.a, d);
        const int steps = std::clamp(static_cast<int>(std::ceil(std::fabs(u1 - u0) / 0.05)), 1, 32);
        for (int k = 1; k < steps; ++k) {
          const double u = u0 + (u1 - u0) * k / steps;
          const double y = ((u - up) * (u - up) + hp * hp) / (2.0 * hp);
          pts.push_back(s.a + d * u + n * y);
        }
      }
    }
    pts.push_back(v1);
  }

  void add_feet(AxisEdge& ax, const Diagram::cell_type& c1, const Diagram::cell_type& c2) const {
    const std::size_t m = ax.pts.size();
    const std::size_t mid = m / 2;
    const Vec2 dir = ax.pts[std::min(mid + 1, m - 1)] - ax.pts[mid > 0 ? mid - 1 : 0];
    const bool c1_left = cross(dir, site_foot(c1, ax.pts[mid]) - ax.pts[mid]) >= 0.0;
    const Diagram::cell_type& left = c1_left ? c1 : c2;
    const Diagram::cell_type& right = c1_left ? c2 : c1;
    for (const Vec2& p : ax.pts) {
      ax.foot_left.push_back(site_foot(left, p));
      ax.foot_right.push_back(site_foot(right, p));
    }
  }

  // Cuts the edge where the radius drops below r_min at either end; false if nothing is left.
  bool trim(AxisEdge& ax, double r_min) {
    auto& p = ax.pts;
    auto& r = ax.radius;
    std::size_t lo = 0, hi = p.size() - 1;
    while (lo < hi && r[lo] < r_min && r[lo + 1] < r_min) ++lo;
    while (hi > lo && r[hi] < r_min && r[hi - 1] < r_min) --hi;
    if (lo >= hi) return false;
    if (r[lo] < r_min && r[lo + 1] < r_min) return false;
    std::vector<Vec2> np(p.begin() + static_cast<std::ptrdiff_t>(lo),
                         p.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
    std::vector<double> nr(r.begin() + static_cast<std::ptrdiff_t>(lo),
                           r.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
    auto cut = [&](std::size_t at, std::size_t toward) {
      const double t = (r_min - nr[at]) / (nr[toward] - nr[at]);
      np[at] = np[at] + (np[toward] - np[at]) * t;
      nr[at] = r_min;
    };
    bool new0 = lo > 0, new1 = hi + 1 < p.size();
    if (nr.front() < r_min) {
      if (nr[1] < r_min) return false;
      cut(0, 1);
      new0 = true;
    }
    if (nr.back() < r_min) {
      if (nr[nr.size() - 2] < r_min) return false;
      cut(nr.size() - 1, nr.size() - 2);
      new1 = true;
    }
    if (new0) ax.n0 = next_node_++;
    if (new1) ax.n1 = next_node_++;
    p = std::move(np);
    r = std::move(nr);
    return length(p.back() - p.front()) > 0.0 || p.size() > 2;
  }

  struct Chain {
    int start_node = -1;
    int end_node = -1;
    std::vector<std::size_t> edges;
  };

  std::vector<int> degrees() const {
    std::vector<int> deg(static_cast<std::size_t>(next_node_), 0);
    for (const AxisEdge& e : edges_) {
      if (e.removed) continue;
      ++deg[static_cast<std::size_t>(e.n0)];
      ++deg[static_cast<std::size_t>(e.n1)];
    }
    return deg;
  }

  std::vector<RichBranch> chain() {
    chains_.clear();
    const std::vector<int> deg = degrees();
    std::vector<std::vector<std::size_t>> incident(static_cast<std::size_t>(next_node_));
    for (std::size_t i = 0; i < edges_.size(); ++i) {
      if (edges_[i].removed) continue;
      incident[static_cast<std::size_t>(edges_[i].n0)].push_back(i);
      incident[static_cast<std::size_t>(edges_[i].n1)].push_back(i);
    }
    std::vector<bool> used(edges_.size(), false);
    std::vector<RichBranch> out;
    auto walk = [&](int node, std::size_t first_edge) {
      Chain c;
      RichBranch b;
      c.start_node = node;
      std::size_t edge = first_edge;
      for (;;) {
        used[edge] = true;
        c.edges.push_back(edge);
        const AxisEdge& e = edges_[edge];
        const bool forward = e.n0 == node;
        const std::size_t m = e.pts.size();
        for (std::size_t k = 0; k < m; ++k) {
          const std::size_t idx = forward ? k : m - 1 - k;
          b.pts.push_back(e.pts[idx]);
          b.radius.push_back(e.radius[idx]);
          b.foot_left.push_back(forward ? e.foot_left[idx] : e.foot_right[idx]);
          b.foot_right.push_back(forward ? e.foot_right[idx] : e.foot_left[idx]);
          b.node.push_back(k == 0 ? node : (k + 1 == m ? (forward ? e.n1 : e.n0) : -1));
        }
        node = forward ? e.n1 : e.n0;
        if (deg[static_cast<std::size_t>(node)] != 2 || node == c.start_node) break;
        std::size_t next = edges_.size();
        for (std::size_t cand : incident[static_cast<std::size_t>(node)])
          if (!used[cand]) {
            next = cand;
            break;
          }
        if (next == edges_.size()) break;
        edge = next;
      }
      c.end_node = node;
      b.closed = node == c.start_node && deg[static_cast<std::size_t>(node)] == 2;
      b.free_front = !b.closed && deg[static_cast<std::size_t>(c.start_node)] == 1;
      b.free_back = !b.closed && deg[static_cast<std::size_t>(c.end_node)] == 1;
      chains_.push_back(std::move(c));
      out.push_back(std::move(b));
    };
    for (std::size_t node = 0; node < incident.size(); ++node) {
      if (deg[node] == 2 || deg[node] == 0) continue;
      for (std::size_t edge : incident[node])
        if (!used[edge]) walk(static_cast<int>(node), edge);
    }
    for (std::size_t edge = 0; edge < edges_.size(); ++edge)
      if (!edges_[edge].removed && !used[edge]) walk(edges_[edge].n0, edge);
    return out;
  }

  // Removes leaf branches shorter than the wall is wide (corner and noise spurs); true if any.
  bool prune(const std::vector<RichBranch>& branches) {
    bool any = false;
    for (std::size_t i = 0; i < branches.size(); ++i) {
      if (branches[i].free_front == branches[i].free_back) continue;  // isolated or inner
      const double len = polyline_length(branches[i].pts);
      const double widest =
          2.0 * *std::max_element(branches[i].radius.begin(), branches[i].radius.end());
      if (len < widest) {
        for (std::size_t e : chains_[i].edges) edges_[e].removed = true;
        any = true;
      }
    }
    return any;
  }

  const SkeletonOptions& options_;
  Vec2 origin_;
  std::vector<VSegment> input_;
  std::vector<Segment> segments_;
  std::vector<AxisEdge> edges_;
  std::vector<Chain> chains_;
  std::vector<std::vector<Spoke>> spokes_;
  int next_node_ = 0;
};

AxisBranch plain(const RichBranch& r) {
  AxisBranch b;
  b.closed = r.closed;
  for (std::size_t i = 0; i < r.pts.size(); ++i) {
    if (!b.points.empty() && length(r.pts[i] - b.points.back()) < 1e-7) continue;
    b.points.push_back(r.pts[i]);
    b.width_mm.push_back(2.0 * r.radius[i]);
  }
  if (b.closed && b.points.size() > 1 && length(b.points.back() - b.points.front()) < 1e-7) {
    b.points.pop_back();
    b.width_mm.pop_back();
  }
  return b;
}

// Extends a free end along its last step by `distance_mm`, same width, feet moved along.
void extend_end(RichBranch& b, bool at_front, double distance_mm) {
  const std::size_t n = b.pts.size();
  if (distance_mm <= 0.0 || n < 2) return;
  const std::size_t end = at_front ? 0 : n - 1;
  // The last step of non-zero length (edge junctions repeat points).
  std::size_t other = end;
  for (std::size_t k = 1; k < n; ++k) {
    other = at_front ? k : n - 1 - k;
    if (length(b.pts[end] - b.pts[other]) > 1e-9) break;
  }
  const Vec2 shift = unit(b.pts[end] - b.pts[other]) * distance_mm;
  const auto at = static_cast<std::ptrdiff_t>(at_front ? 0 : n);
  b.pts.insert(b.pts.begin() + at, b.pts[end] + shift);
  b.radius.insert(b.radius.begin() + at, b.radius[end]);
  b.foot_left.insert(b.foot_left.begin() + at, b.foot_left[end] + shift);
  b.foot_right.insert(b.foot_right.begin() + at, b.foot_right[end] + shift);
  b.node.insert(b.node.begin() + at, -1);
}

// Bead at fraction f across the wall: from the right foot (f = 0) through the axis (f = 1/2)
// to the left foot (f = 1). On straight walls this is the plain parallel offset; around a
// reflex corner the beads on its side arc around it at their distance from the wall.
Vec2 across(const RichBranch& b, std::size_t i, double f) {
  if (f <= 0.5) return b.foot_right[i] + (b.pts[i] - b.foot_right[i]) * (2.0 * f);
  return b.pts[i] + (b.foot_left[i] - b.pts[i]) * (2.0 * f - 1.0);
}

}  // namespace

double polyline_length(const Polyline& points, bool closed) {
  double l = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) l += length(points[i] - points[i - 1]);
  if (closed && points.size() > 2) l += length(points.front() - points.back());
  return l;
}

std::vector<AxisBranch> medial_axis(const ExPolygon& region, const SkeletonOptions& options) {
  AxisBuilder builder(region, options);
  std::vector<AxisBranch> out;
  for (const RichBranch& r : builder.run()) {
    AxisBranch b = plain(r);
    if (b.points.size() >= 2) out.push_back(std::move(b));
  }
  return out;
}

std::vector<SkeletonBead> make_skeleton_beads(const ExPolygons& thin,
                                              const SkeletonOptions& options) {
  std::vector<SkeletonBead> beads;
  for (const ExPolygon& region : thin) {
    AxisBuilder builder(region, options);
    for (RichBranch& b : builder.run()) {
      if (b.pts.size() < 2) continue;
      // Bead count from the length-weighted median width (corner bulges do not count).
      std::vector<std::pair<double, double>> width_length;
      double total = 0.0;
      for (std::size_t i = 0; i + 1 < b.pts.size(); ++i) {
        const double l = length(b.pts[i + 1] - b.pts[i]);
        width_length.push_back({b.radius[i] + b.radius[i + 1], l});
        total += l;
      }
      if (total <= 0.0) continue;
      std::sort(width_length.begin(), width_length.end());
      double typical_width = width_length.back().first, acc = 0.0;
      for (const auto& [width, l] : width_length) {
        acc += l;
        if (acc >= 0.5 * total) {
          typical_width = width;
          break;
        }
      }
      const int n = std::clamp(static_cast<int>(std::lround(typical_width / options.bead_width_mm)),
                               1, std::max(options.max_beads, 1));
      // Beads stop half their width short of an end face: the axis ends one radius short.
      const double keep = 1.0 - 1.0 / n;
      if (b.free_front) extend_end(b, true, b.radius.front() * keep);
      if (b.free_back) extend_end(b, false, b.radius.back() * keep);
      const std::size_t count = b.pts.size();
      for (int k = 0; k < n; ++k) {
        const double f = (k + 0.5) / n;
        SkeletonBead bead;
        bead.closed = b.closed;
        auto push = [&](Vec2 p, double width) {
          if (!bead.points.empty() && length(p - bead.points.back()) < 1e-7) return;
          bead.points.push_back(p);
          bead.width_mm.push_back(width);
        };
        // Corner points of this bead at junctions (the same node twice) with corner spokes:
        // beads on the spoke's side turn the corner along it, at their own distance from the
        // wall, instead of following the axis' bulge into the corner.
        std::vector<std::vector<Vec2>> corner_at(count);
        for (std::size_t i = 0; i < count; ++i) {
          const std::size_t j = i + 1 < count ? i + 1 : 0;
          if ((j == 0 && !b.closed) || b.node[i] < 0 || b.node[i] != b.node[j]) continue;
          const Vec2 v = b.pts[i];
          const Vec2 before = b.pts[i > 0 ? i - 1 : count - 1];
          const Vec2 after = b.pts[j + 1 < count ? j + 1 : 0];
          for (const Spoke& sp : builder.spokes(b.node[i])) {
            // Distance from the wall by the branch's typical width: the axis bulges at corners.
            const bool left = cross(after - before, sp.corner - v) > 0.0;
            const double d = (left ? 1.0 - f : f) * typical_width;
            if (d < sp.radius) corner_at[i].push_back(sp.corner + (v - sp.corner) * (d / sp.radius));
          }
        }
        for (std::size_t i = 0; i < count; ++i) {
          const std::size_t prev = i > 0 ? i - 1 : count - 1;
          if ((i > 0 || b.closed) && !corner_at[prev].empty()) continue;  // replaced
          if (!corner_at[i].empty()) {
            for (const Vec2& c : corner_at[i]) push(c, typical_width / n);
            continue;
          }
          push(across(b, i, f), 2.0 * b.radius[i] / n);
        }
        if (bead.closed && bead.points.size() > 1 &&
            length(bead.points.back() - bead.points.front()) < 1e-7) {
          bead.points.pop_back();
          bead.width_mm.pop_back();
        }
        if (bead.points.size() < 2) continue;
        if (polyline_length(bead.points, bead.closed) < options.min_length_mm) continue;
        beads.push_back(std::move(bead));
      }
    }
  }
  return beads;
}

}  // namespace vgrade

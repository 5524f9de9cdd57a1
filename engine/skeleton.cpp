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
  bool removed = false;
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

  std::vector<AxisBranch> run() {
    if (segments_.size() < 3) return {};
    Diagram vd;
    boost::polygon::construct_voronoi(input_.begin(), input_.end(), &vd);
    collect_edges(vd);
    auto branches = chain();
    if (prune(branches)) branches = chain();
    std::vector<AxisBranch> out;
    for (auto& b : branches) {
      for (Vec2& p : b.points) p = p + origin_;
      out.push_back(std::move(b));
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

  Vec2 site_point(const Diagram::cell_type& cell) const {
    const Segment& s = segments_[cell.source_index()];
    return cell.source_category() == boost::polygon::SOURCE_CATEGORY_SEGMENT_START_POINT ? s.a
                                                                                         : s.b;
  }

  // A spoke from a convex corner wider than kMaxTipAngleRad: the two cells are consecutive
  // segments of one ring.
  bool corner_spoke(const Diagram::cell_type& c1, const Diagram::cell_type& c2) const {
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
    for (std::size_t ei = 0; ei < edges.size(); ++ei) {
      const Diagram::edge_type& e = edges[ei];
      const auto ti = static_cast<std::size_t>(e.twin() - edges.data());
      if (ti < ei || !e.is_primary() || !e.is_finite()) continue;
      const Diagram::cell_type& c1 = *e.cell();
      const Diagram::cell_type& c2 = *e.twin()->cell();
      if (corner_spoke(c1, c2)) continue;
      const Vec2 v0 = to_mm(*e.vertex0());
      const Vec2 v1 = to_mm(*e.vertex1());
      AxisEdge ax;
      sample_edge(e, c1, c2, v0, v1, ax.pts);
      for (const Vec2& p : ax.pts) ax.radius.push_back(site_distance(c1, p));
      const bool ok0 = ax.radius.front() < r_min || vertex_inside(e.vertex0());
      const bool ok1 = ax.radius.back() < r_min || vertex_inside(e.vertex1());
      if (!ok0 || !ok1) continue;
      ax.n0 = static_cast<int>(vertex_index(e.vertex0()));
      ax.n1 = static_cast<int>(vertex_index(e.vertex1()));
      if (!trim(ax, r_min)) continue;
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
    AxisBranch branch;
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

  std::vector<AxisBranch> chain() {
    chains_.clear();
    const std::vector<int> deg = degrees();
    std::vector<std::vector<std::size_t>> incident(static_cast<std::size_t>(next_node_));
    for (std::size_t i = 0; i < edges_.size(); ++i) {
      if (edges_[i].removed) continue;
      incident[static_cast<std::size_t>(edges_[i].n0)].push_back(i);
      incident[static_cast<std::size_t>(edges_[i].n1)].push_back(i);
    }
    std::vector<bool> used(edges_.size(), false);
    auto walk = [&](int node, std::size_t first_edge) {
      Chain c;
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
          if (k == 0 && !c.branch.points.empty()) continue;
          c.branch.points.push_back(e.pts[idx]);
          c.branch.width_mm.push_back(2.0 * e.radius[idx]);
        }
        node = forward ? e.n1 : e.n0;
        if (deg[static_cast<std::size_t>(node)] != 2 || node == c.start_node) break;
        std::size_t next = edges_.size();
        for (std::size_t cand : incident[static_cast<std::size_t>(node)])
          if (!used[cand]) { next = cand; break; }
        if (next == edges_.size()) break;
        edge = next;
      }
      c.end_node = node;
      if (node == c.start_node && deg[static_cast<std::size_t>(node)] == 2) {
        c.branch.closed = true;
        c.branch.points.pop_back();
        c.branch.width_mm.pop_back();
      }
      chains_.push_back(std::move(c));
    };
    for (std::size_t node = 0; node < incident.size(); ++node) {
      if (deg[node] == 2 || deg[node] == 0) continue;
      for (std::size_t edge : incident[node])
        if (!used[edge]) walk(static_cast<int>(node), edge);
    }
    for (std::size_t edge = 0; edge < edges_.size(); ++edge)
      if (!edges_[edge].removed && !used[edge]) walk(edges_[edge].n0, edge);
    std::vector<AxisBranch> out;
    free_end_.clear();
    for (const Chain& c : chains_) {
      out.push_back(c.branch);
      free_end_.push_back({!c.branch.closed && deg[static_cast<std::size_t>(c.start_node)] == 1,
                           !c.branch.closed && deg[static_cast<std::size_t>(c.end_node)] == 1});
    }
    return out;
  }

  // Removes leaf branches shorter than the wall is wide (corner and noise spurs); true if any.
  bool prune(const std::vector<AxisBranch>& branches) {
    bool any = false;
    for (std::size_t i = 0; i < branches.size(); ++i) {
      const auto [free0, free1] = free_end_[i];
      if (free0 == free1) continue;  // isolated segment or inner branch
      const double len = polyline_length(branches[i].points);
      const double widest = *std::max_element(branches[i].width_mm.begin(),
                                              branches[i].width_mm.end());
      if (len < widest) {
        for (std::size_t e : chains_[i].edges) edges_[e].removed = true;
        any = true;
      }
    }
    return any;
  }

 public:
  std::vector<std::pair<bool, bool>> free_end_;

 private:
  const SkeletonOptions& options_;
  Vec2 origin_;
  std::vector<VSegment> input_;
  std::vector<Segment> segments_;
  std::vector<AxisEdge> edges_;
  std::vector<Chain> chains_;
  int next_node_ = 0;
};

void remove_duplicate_points(AxisBranch& b) {
  Polyline pts;
  std::vector<double> w;
  for (std::size_t i = 0; i < b.points.size(); ++i) {
    if (!pts.empty() && length(b.points[i] - pts.back()) < 1e-7) continue;
    pts.push_back(b.points[i]);
    w.push_back(b.width_mm[i]);
  }
  if (b.closed && pts.size() > 1 && length(pts.back() - pts.front()) < 1e-7) {
    pts.pop_back();
    w.pop_back();
  }
  b.points = std::move(pts);
  b.width_mm = std::move(w);
}

// Extends a free end along its last segment by `distance_mm` (same local width).
void extend_end(AxisBranch& b, bool at_front, double distance_mm) {
  if (distance_mm <= 0.0 || b.points.size() < 2) return;
  if (at_front) {
    const Vec2 d = unit(b.points[0] - b.points[1]);
    b.points.insert(b.points.begin(), b.points[0] + d * distance_mm);
    b.width_mm.insert(b.width_mm.begin(), b.width_mm[0]);
  } else {
    const std::size_t n = b.points.size();
    const Vec2 d = unit(b.points[n - 1] - b.points[n - 2]);
    b.points.push_back(b.points[n - 1] + d * distance_mm);
    b.width_mm.push_back(b.width_mm[n - 1]);
  }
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
  std::vector<AxisBranch> branches = builder.run();
  for (AxisBranch& b : branches) remove_duplicate_points(b);
  std::erase_if(branches, [](const AxisBranch& b) { return b.points.size() < 2; });
  return branches;
}

std::vector<SkeletonBead> make_skeleton_beads(const ExPolygons& thin,
                                              const SkeletonOptions& options) {
  std::vector<SkeletonBead> beads;
  for (const ExPolygon& region : thin) {
    AxisBuilder builder(region, options);
    std::vector<AxisBranch> branches = builder.run();
    const auto free_end = builder.free_end_;
    for (std::size_t bi = 0; bi < branches.size(); ++bi) {
      AxisBranch& b = branches[bi];
      remove_duplicate_points(b);
      if (b.points.size() < 2) continue;
      // Bead count from the length-weighted mean width.
      double weighted = 0.0, total = 0.0;
      const std::size_t m = b.points.size();
      const std::size_t segs = b.closed ? m : m - 1;
      for (std::size_t i = 0; i < segs; ++i) {
        const std::size_t j = (i + 1) % m;
        const double l = length(b.points[j] - b.points[i]);
        weighted += l * 0.5 * (b.width_mm[i] + b.width_mm[j]);
        total += l;
      }
      const double mean_width = total > 0.0 ? weighted / total : b.width_mm[0];
      const int n = std::clamp(static_cast<int>(std::lround(mean_width / options.bead_width_mm)),
                               1, std::max(options.max_beads, 1));
      if (!b.closed) {
        // Beads stop half their width short of an end face: the axis ends one radius short.
        const double keep = 1.0 - 1.0 / n;
        if (free_end[bi].first) extend_end(b, true, 0.5 * b.width_mm.front() * keep);
        if (free_end[bi].second) extend_end(b, false, 0.5 * b.width_mm.back() * keep);
      }
      const std::size_t count = b.points.size();
      std::vector<Vec2> normal(count);
      for (std::size_t i = 0; i < count; ++i) {
        const bool has_prev = b.closed || i > 0;
        const bool has_next = b.closed || i + 1 < count;
        Vec2 n_prev{}, n_next{};
        if (has_prev) n_prev = left_normal(unit(b.points[i] - b.points[(i + count - 1) % count]));
        if (has_next) n_next = left_normal(unit(b.points[(i + 1) % count] - b.points[i]));
        if (!has_prev) n_prev = n_next;
        if (!has_next) n_next = n_prev;
        Vec2 mid = unit(n_prev + n_next);
        if (length(mid) == 0.0) mid = n_next;
        const double c = std::max(dot(mid, n_next), 0.5);  // miter, limited to 2×
        normal[i] = mid * (1.0 / c);
      }
      for (int k = 0; k < n; ++k) {
        SkeletonBead bead;
        bead.closed = b.closed;
        for (std::size_t i = 0; i < count; ++i) {
          const double w = b.width_mm[i];
          const double offset = -0.5 * w + (k + 0.5) * w / n;
          bead.points.push_back(b.points[i] + normal[i] * offset);
          bead.width_mm.push_back(w / n);
        }
        if (polyline_length(bead.points, bead.closed) < options.min_length_mm) continue;
        beads.push_back(std::move(bead));
      }
    }
  }
  return beads;
}

}  // namespace vgrade

// gcode_compare A.gcode B.gcode WORD TOL [NOMINAL]: how far the graded value WORD (S, ESP, ...)
// of program A is from program B's along A's deposition paths, for the same toolpaths graded
// two ways (e.g. a coarse and a fine distance grid). Prints `key=value` lines:
//   compared_mm  A's deposition length that lies on a B move of the same layer (within 1 µm)
//   over_tol_mm  of that, where |value_A − value_B| > TOL
//   over_tol_fraction, worst
//   unmatched_mm A's deposition length with no B move under it (the paths differ there)
// With NOMINAL, stretches where both programs are exactly at it are left out, so the figures
// are over the graded part of the path only.
//
// A's moves are sampled every 0.2 mm (at the middle of each step); B's moves of each layer are
// bucketed in a 1 mm grid.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/gcode_reader.hpp"

namespace {

using namespace vgrade;

struct Totals {
  double compared = 0, over = 0, unmatched = 0, worst = 0;
};

/// B's deposition moves of one layer in a uniform grid over x, y.
class MoveGrid {
 public:
  MoveGrid(const io::GcodeLayer& layer, int word) : word_(word) {
    for (const io::GcodeMove& m : layer.moves) {
      if (!m.deposition) continue;
      const auto i = moves_.size();
      moves_.push_back(&m);
      for (long gx = cell(std::fmin(m.start.x, m.end.x)); gx <= cell(std::fmax(m.start.x, m.end.x)); ++gx)
        for (long gy = cell(std::fmin(m.start.y, m.end.y)); gy <= cell(std::fmax(m.start.y, m.end.y)); ++gy)
          buckets_[{gx, gy}].push_back(i);
    }
  }

  /// The value of the B move under p, or NaN when none lies within 1 µm.
  double value_at(Vec3 p) const {
    const auto it = buckets_.find({cell(p.x), cell(p.y)});
    if (it == buckets_.end()) return NAN;
    double best = 1e-3, value = NAN;
    for (std::size_t i : it->second) {
      const io::GcodeMove& m = *moves_[i];
      const Vec3 d = m.end - m.start;
      const double l2 = dot(d, d);
      const double t = l2 > 0 ? std::fmin(1.0, std::fmax(0.0, dot(p - m.start, d) / l2)) : 0.0;
      const double dist = length(p - (m.start + d * t));
      if (dist < best) {
        best = dist;
        value = m.values[static_cast<std::size_t>(word_)];
      }
    }
    return value;
  }

 private:
  static long cell(double v) { return static_cast<long>(std::floor(v)); }
  int word_;
  std::vector<const io::GcodeMove*> moves_;
  std::map<std::pair<long, long>, std::vector<std::size_t>> buckets_;
};

Totals compare(const io::GcodeProgram& a, const io::GcodeProgram& b, int wa, int wb, double tol,
               const double* nominal) {
  Totals t;
  std::map<double, const io::GcodeLayer*> b_layers;  // by the height of their first move
  for (const io::GcodeLayer& l : b.layers)
    for (const io::GcodeMove& m : l.moves)
      if (m.deposition) {
        b_layers.emplace(std::round(m.end.z * 1e4) / 1e4, &l);
        break;
      }
  for (const io::GcodeLayer& la : a.layers) {
    const io::GcodeLayer* lb = nullptr;
    for (const io::GcodeMove& m : la.moves)
      if (m.deposition) {
        const auto it = b_layers.find(std::round(m.end.z * 1e4) / 1e4);
        if (it != b_layers.end()) lb = it->second;
        break;
      }
    if (!lb) continue;
    const MoveGrid grid(*lb, wb);
    for (const io::GcodeMove& m : la.moves) {
      if (!m.deposition) continue;
      const double len = m.length_mm();
      const int n = std::max(1, static_cast<int>(len / 0.2));
      const double va = m.values[static_cast<std::size_t>(wa)];
      for (int k = 0; k < n; ++k) {
        const Vec3 p = m.start + (m.end - m.start) * ((k + 0.5) / n);
        const double vb = grid.value_at(p);
        const double piece = len / n;
        if (std::isnan(vb)) {
          t.unmatched += piece;
          continue;
        }
        if (nominal && va == *nominal && vb == *nominal) continue;
        const double e = std::fabs(va - vb);
        t.compared += piece;
        t.worst = std::fmax(t.worst, e);
        if (e > tol) t.over += piece;
      }
    }
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    std::cerr << "usage: gcode_compare A.gcode B.gcode WORD TOL [NOMINAL]\n";
    return 2;
  }
  try {
    const io::GcodeProgram a = io::read_gcode_file(argv[1]);
    const io::GcodeProgram b = io::read_gcode_file(argv[2]);
    const std::string word = argv[3];
    const int wa = a.word_index(word), wb = b.word_index(word);
    if (wa < 0 || wb < 0) {
      std::cerr << "gcode_compare: word " << word << " is not in both programs\n";
      return 2;
    }
    const double tol = std::strtod(argv[4], nullptr);
    const double nominal = argc == 6 ? std::strtod(argv[5], nullptr) : 0.0;
    const Totals t = compare(a, b, wa, wb, tol, argc == 6 ? &nominal : nullptr);
    std::printf("compared_mm=%.3f\nover_tol_mm=%.3f\nover_tol_fraction=%.6f\nworst=%.6g\n"
                "unmatched_mm=%.3f\n",
                t.compared, t.over, t.compared > 0 ? t.over / t.compared : 0.0, t.worst,
                t.unmatched);
    return 0;
  } catch (const vgrade::InputError& e) {
    std::cerr << "gcode_compare: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "gcode_compare: " << e.what() << "\n";
    return 1;
  }
}

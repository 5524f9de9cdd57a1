// gcode_layers_png A.gcode B.gcode -o out.png [--layer N]... [--labels "A,B"]
// Draws layer N of two G-code programs side by side (one row per --layer), deposition moves
// coloured by their `;TYPE:`. Each program is centred on its own whole-print XY extent, so
// parts placed differently on the bed (PrusaSlicer and CuraEngine centre them) line up; both
// panels of a row share one scale.
#include <algorithm>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/format.hpp"
#include "io/gcode_reader.hpp"
#include "render/raster.hpp"

namespace {

using vgrade::Vec2;
using vgrade::render::Canvas;
using vgrade::io::GcodeProgram;
using vgrade::render::Rgb;

struct Extent {
  Vec2 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Vec2 hi{-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  void add(Vec2 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  Vec2 centre() const { return {(lo.x + hi.x) / 2, (lo.y + hi.y) / 2}; }
  Vec2 size() const { return {hi.x - lo.x, hi.y - lo.y}; }
};

Extent deposition_extent(const GcodeProgram& program) {
  Extent e;
  for (const auto& layer : program.layers)
    for (const auto& m : layer.moves)
      if (m.deposition) {
        e.add({m.start.x, m.start.y});
        e.add({m.end.x, m.end.y});
      }
  return e;
}

Rgb kind_colour(vgrade::PathKind kind) {
  switch (kind) {
    case vgrade::PathKind::OuterPerimeter: return {214, 86, 30};
    case vgrade::PathKind::Inset: return {235, 170, 40};
    case vgrade::PathKind::Skin: return {150, 60, 170};
    case vgrade::PathKind::Infill: return {40, 120, 200};
    case vgrade::PathKind::Skeleton: return {40, 160, 80};
    case vgrade::PathKind::Travel: break;
  }
  return {120, 120, 120};
}

struct Args {
  std::vector<std::string> files;
  std::vector<std::string> labels;
  std::vector<int> layers;
  std::string output;
};

Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw vgrade::InputError("", s, "needs a value");
      return argv[++i];
    };
    if (s == "-o") {
      a.output = next();
    } else if (s == "--layer") {
      a.layers.push_back(std::atoi(next().c_str()));
    } else if (s == "--labels") {
      std::string l = next();
      std::size_t start = 0;
      for (std::size_t k = 0; k <= l.size(); ++k)
        if (k == l.size() || l[k] == ',') {
          a.labels.push_back(l.substr(start, k - start));
          start = k + 1;
        }
    } else {
      a.files.push_back(s);
    }
  }
  if (a.files.size() != 2 || a.output.empty())
    throw vgrade::InputError("", "arguments",
                             "usage: gcode_layers_png A.gcode B.gcode -o out.png [--layer N]... "
                             "[--labels A,B]");
  if (a.layers.empty()) a.layers.push_back(0);
  while (a.labels.size() < a.files.size()) a.labels.push_back(a.files[a.labels.size()]);
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = parse_args(argc, argv);
    std::vector<GcodeProgram> programs;
    std::vector<Extent> extents;
    for (const std::string& f : args.files) {
      programs.push_back(vgrade::io::read_gcode_file(f));
      extents.push_back(deposition_extent(programs.back()));
    }
    constexpr int kPanel = 640;
    constexpr int kTitle = 28;
    constexpr int kMargin = 16;
    const int rows = static_cast<int>(args.layers.size());
    Canvas canvas(2 * kPanel, rows * (kPanel + kTitle) + 34, {255, 255, 255});
    // One scale for every panel: the larger of the two prints fits.
    double span_mm = 1.0;
    for (const Extent& e : extents) span_mm = std::max({span_mm, e.size().x, e.size().y});
    const double px_per_mm = (kPanel - 2.0 * kMargin) / span_mm;
    for (int r = 0; r < rows; ++r) {
      const int layer = args.layers[static_cast<std::size_t>(r)];
      const int top = r * (kPanel + kTitle);
      for (std::size_t f = 0; f < 2; ++f) {
        const int left = static_cast<int>(f) * kPanel;
        const GcodeProgram& p = programs[f];
        std::string title = args.labels[f] + "  LAYER " + std::to_string(layer);
        if (layer >= 0 && static_cast<std::size_t>(layer) < p.layers.size()) {
          const auto& l = p.layers[static_cast<std::size_t>(layer)];
          double z = l.z_mm;
          if (!(z == z))  // no ;Z: tag: the highest deposition Z
            for (const auto& m : l.moves)
              if (m.deposition) z = (z == z) ? std::max(z, m.end.z) : m.end.z;
          title += "  Z " + vgrade::format_fixed(z, 2) + " MM";
          const Vec2 c = extents[f].centre();
          const Vec2 panel_centre{left + kPanel / 2.0, top + kTitle + kPanel / 2.0};
          double length_mm = 0.0;
          for (const auto& m : l.moves) {
            if (!m.deposition) continue;
            length_mm += m.length_mm();
            auto px = [&](vgrade::Vec3 q) {
              return Vec2{panel_centre.x + (q.x - c.x) * px_per_mm,
                          panel_centre.y - (q.y - c.y) * px_per_mm};
            };
            const double w = (m.width_mm == m.width_mm) ? m.width_mm : 0.45;
            canvas.draw_line(px(m.start), px(m.end), std::max(1.0, w * px_per_mm * 0.8),
                             kind_colour(m.kind));
          }
          title += "  " + vgrade::format_fixed(length_mm, 0) + " MM DEPOSITED";
        } else {
          title += "  (NO SUCH LAYER)";
        }
        canvas.draw_text(left + 10, top + 8, title, {20, 20, 20}, 2);
      }
      canvas.fill_rect(kPanel - 1, top, kPanel + 1, top + kTitle + kPanel, {180, 180, 180});
    }
    // Legend.
    int x = 10;
    const int y = rows * (kPanel + kTitle) + 10;
    for (auto kind : {vgrade::PathKind::OuterPerimeter, vgrade::PathKind::Inset,
                      vgrade::PathKind::Skin, vgrade::PathKind::Infill,
                      vgrade::PathKind::Skeleton}) {
      canvas.fill_rect(x, y, x + 14, y + 14, kind_colour(kind));
      const std::string name(vgrade::to_string(kind));
      canvas.draw_text(x + 20, y, name, {20, 20, 20}, 2);
      x += 20 + Canvas::text_width(name, 2) + 24;
    }
    canvas.write_png(args.output);
  } catch (const vgrade::InputError& e) {
    std::cerr << "gcode_layers_png: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "gcode_layers_png: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}

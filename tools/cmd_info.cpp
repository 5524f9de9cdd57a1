// `vgrade info MESH [--json]`: reads a mesh and reports its size, volume and topology.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "core/format.hpp"
#include "io/mesh_info.hpp"
#include "io/mesh_reader.hpp"
#include "tools/commands.hpp"

namespace vgrade::cli {

namespace {

struct InfoOptions {
  std::string mesh_path;
  bool json = false;
};

std::string vec_text(const Vec3& v, int decimals) {
  return format_fixed(v.x, decimals) + " x " + format_fixed(v.y, decimals) + " x " +
         format_fixed(v.z, decimals);
}

std::string point_text(const Vec3& v, int decimals) {
  return "(" + format_fixed(v.x, decimals) + ", " + format_fixed(v.y, decimals) + ", " +
         format_fixed(v.z, decimals) + ")";
}

void run_info(const InfoOptions& options) {
  io::MeshReadReport report;
  const TriangleMesh mesh = io::read_mesh(options.mesh_path, &report);
  const io::MeshInfo info = io::analyze_mesh(mesh);

  const std::vector<std::string> warnings = io::mesh_warnings(report, info);

  if (options.json) {
    std::cout << io::mesh_info_json(options.mesh_path, report, info) << "\n";
  } else {
    std::cout << "file:               " << options.mesh_path << "\n"
              << "format:             " << report.format << "\n"
              << "triangles:          " << info.triangles << "\n"
              << "vertices:           " << info.vertices << " (" << report.merged_vertices
              << " duplicates welded)\n"
              << "size:               " << vec_text(info.bbox.size(), 3) << " mm\n"
              << "bounds:             " << point_text(info.bbox.min, 3) << " .. "
              << point_text(info.bbox.max, 3) << " mm\n"
              << "volume:             " << format_fixed(info.volume_mm3, 3) << " mm^3\n"
              << "surface area:       " << format_fixed(info.area_mm2, 3) << " mm^2\n"
              << "components:         " << info.components << "\n"
              << "watertight:         " << (info.watertight ? "yes" : "no") << "\n"
              << "boundary edges:     " << info.boundary_edges << "\n"
              << "non-manifold edges: " << info.non_manifold_edges << "\n"
              << "inconsistent edges: " << info.inconsistent_edges << "\n"
              << "degenerate faces:   " << info.degenerate_faces << "\n"
              << "normals:            "
              << (info.inverted ? "inverted (negative volume)" : "outward") << "\n";
  }
  std::cout.flush();
  // Problems with the mesh are worth knowing but not an error: the command still succeeds.
  for (const std::string& w : warnings) warn(options.mesh_path + ": " + w);
}

}  // namespace

void add_info_command(CLI::App& app, Context& ctx) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Read a mesh and report its size, volume and topology.\n"
      "Formats: binary/ASCII STL, OBJ, PLY, OFF (units: millimetres). Vertices with identical\n"
      "coordinates are welded, polygons fan-triangulated. Reports triangles, vertices, bounding\n"
      "box, signed volume (mm^3), surface area (mm^2), connected components, boundary and\n"
      "non-manifold edges, inconsistently oriented edges and degenerate faces.\n"
      "An open, non-manifold or inverted mesh prints warnings on stderr but exits 0;\n"
      "an unreadable file exits 2.");
  cmd->add_option("mesh", options->mesh_path, "Mesh file (.stl, .obj, .ply, .off)")->required();
  cmd->add_flag("--json", ctx.json,
                "Print one JSON object (triangles, vertices, bbox_min, bbox_max, volume_mm3,\n"
                "area_mm2, components, boundary_edges, non_manifold_edges, degenerate_faces,\n"
                "inconsistent_edges, watertight, format, warnings) on stdout");
  cmd->footer(
      "Examples:\n"
      "  vgrade info part.stl\n"
      "  vgrade info --json part.obj > part-info.json\n");
  cmd->callback([options, &ctx] {
    options->json = ctx.json;
    run_info(*options);
    ctx.exit_code = 0;
  });
}

}  // namespace vgrade::cli

#pragma once
// Shared helpers for the test suite: paths to data, procedural meshes with known answers,
// scratch folders and running the vgrade binary.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "engine/layer_stack.hpp"
#include "fields/field_spec.hpp"

namespace vgrade::test {

/// ../shared/models (configured by CMake); `name` appended.
std::filesystem::path model_path(const std::string& name);
/// The source tree root.
std::filesystem::path source_path(const std::string& relative);
/// A fresh empty folder under the system temp dir, unique per call.
std::filesystem::path scratch_dir(const std::string& tag);
/// A whole file's bytes ("" when it cannot be read).
std::string read_bytes(const std::filesystem::path& p);
/// Every regular file below `dir`: relative path (generic, '/') → bytes.
std::map<std::string, std::string> files_below(const std::filesystem::path& dir);

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};
/// `p` single-quoted for a POSIX shell (embedded quotes escaped), for run_vgrade arguments.
std::string quoted(const std::filesystem::path& p);
/// Runs `command` through /bin/sh; its stdout and stderr together.
CommandResult run_shell(const std::string& command);
/// Runs the built vgrade executable with `args` (a shell-quoted string).
CommandResult run_vgrade(const std::string& args);
/// Starts the vgrade executable with `args` (argv, no shell), its output discarded, and
/// returns at once with its process id.
int start_vgrade(const std::vector<std::string>& args);
/// Waits for a process started by start_vgrade: its exit code, or −signal when a signal ended
/// it. With `timeout_s` ≥ 0 it is killed (SIGKILL) when still running after that long.
int wait_vgrade(int pid, double timeout_s = -1.0);

/// Axis-aligned box [min, max], outward-facing, 12 triangles.
TriangleMesh make_box(Vec3 min, Vec3 max);
/// Closed cylinder along +Z, `segments` around; volume → π r² h as segments grow.
TriangleMesh make_cylinder(double radius, double height, int segments, Vec3 base = {});
/// UV sphere with `rings` latitude bands and `segments` longitude bands.
TriangleMesh make_sphere(double radius, int rings, int segments, Vec3 center = {});
/// Torus around +Z with major radius R and minor radius r.
TriangleMesh make_torus(double major_radius, double minor_radius, int major_segments,
                        int minor_segments, Vec3 center = {});
/// Axis-aligned rectangle [x0, x1] × [y0, y1], counter-clockwise.
Polygon rect(double x0, double y0, double x1, double y1);
/// `layers` layers of `section`, `height` thick each, from z = 0.
LayerStack prism_stack(const ExPolygons& section, int layers, double height);
/// The ring in the opposite orientation (a hole from a contour).
Polygon reversed(Polygon ring);
/// A letter F lying flat, readable from above (+Z): stem at x 0..2 (y 0..10), top bar to x 7
/// at y 8..10, middle bar to x 5 at y 4..6, z 0..thickness; closed and outward (36 mm² faces).
TriangleMesh make_letter_f(double thickness = 1.0);
/// Exact volume of the polyhedral mesh (divergence theorem), mm³.
double mesh_volume(const TriangleMesh& mesh);

/// A `power_w` channel (nominal 1000 W, tolerance 10 W) with one ramp named "halo" on part
/// `mesh`: 1200 W on its surface falling to 1000 W 2 mm out; with clamp off nothing beyond
/// that and nothing inside.
fields::ChannelSpec halo_channel(const std::string& mesh, bool clamp = false);

}  // namespace vgrade::test

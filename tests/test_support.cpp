#include "test_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace vgrade::test {

std::filesystem::path model_path(const std::string& name) {
  return std::filesystem::path(VGRADE_MODELS_DIR) / name;
}

std::filesystem::path source_path(const std::string& relative) {
  return std::filesystem::path(VGRADE_SOURCE_DIR) / relative;
}

std::filesystem::path scratch_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  auto dir = std::filesystem::temp_directory_path() /
             ("vgrade-test-" + tag + "-" + std::to_string(::getpid()) + "-" +
              std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::map<std::string, std::string> files_below(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).generic_string()] = read_bytes(e.path());
  return out;
}

std::string quoted(const std::filesystem::path& p) {
  // Appended piecewise: GCC 12 flags `"'" + s + "'"` with a false -Wrestrict.
  std::string out;
  out.reserve(p.native().size() + 2);
  out.push_back('\'');
  for (const char c : p.native()) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

CommandResult run_shell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  CommandResult result;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed: " + cmd);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) result.output.append(buf, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

CommandResult run_vgrade(const std::string& args) {
  return run_shell(std::string("'") + VGRADE_BINARY + "' " + args);
}

int start_vgrade(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s = {VGRADE_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("posix_spawn failed for " + argv_s[0]);
  return pid;
}

int wait_vgrade(int pid, double timeout_s) {
  int status = 0;
  if (timeout_s >= 0.0) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid, &status, WNOHANG) == pid)
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ::kill(pid, SIGKILL);
  }
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

TriangleMesh make_box(Vec3 lo, Vec3 hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  // Outward-facing, counter-clockwise seen from outside.
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TriangleMesh make_cylinder(double r, double h, int segments, Vec3 base) {
  TriangleMesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * M_PI * i / segments;
      m.vertices.push_back({base.x + r * std::cos(a), base.y + r * std::sin(a), base.z + k * h});
    }
  const auto bottom_c = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.push_back({base.x, base.y, base.z});
  m.vertices.push_back({base.x, base.y, base.z + h});
  const auto top_c = bottom_c + 1;
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    m.faces.push_back({i, j, n + j});
    m.faces.push_back({i, n + j, n + i});
    m.faces.push_back({bottom_c, j, i});
    m.faces.push_back({top_c, n + i, n + j});
  }
  return m;
}

TriangleMesh make_sphere(double r, int rings, int segments, Vec3 c) {
  TriangleMesh m;
  m.vertices.push_back({c.x, c.y, c.z - r});  // south pole
  for (int i = 1; i < rings; ++i) {
    const double phi = -M_PI / 2 + M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double th = 2.0 * M_PI * j / segments;
      m.vertices.push_back({c.x + r * std::cos(phi) * std::cos(th),
                            c.y + r * std::cos(phi) * std::sin(th), c.z + r * std::sin(phi)});
    }
  }
  m.vertices.push_back({c.x, c.y, c.z + r});  // north pole
  const auto s = static_cast<std::uint32_t>(segments);
  const auto north = static_cast<std::uint32_t>(m.vertices.size() - 1);
  auto ring = [&](int i, std::uint32_t j) { return 1 + static_cast<std::uint32_t>(i) * s + j % s; };
  for (std::uint32_t j = 0; j < s; ++j) m.faces.push_back({0, ring(0, j + 1), ring(0, j)});
  for (int i = 0; i + 1 < rings - 1; ++i)
    for (std::uint32_t j = 0; j < s; ++j) {
      m.faces.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)});
      m.faces.push_back({ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)});
    }
  for (std::uint32_t j = 0; j < s; ++j)
    m.faces.push_back({north, ring(rings - 2, j), ring(rings - 2, j + 1)});
  return m;
}

TriangleMesh make_torus(double R, double r, int nu, int nv, Vec3 c) {
  TriangleMesh m;
  for (int i = 0; i < nu; ++i) {
    const double u = 2.0 * M_PI * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = 2.0 * M_PI * j / nv;
      m.vertices.push_back({c.x + (R + r * std::cos(v)) * std::cos(u),
                            c.y + (R + r * std::cos(v)) * std::sin(u), c.z + r * std::sin(v)});
    }
  }
  auto idx = [&](int i, int j) {
    return static_cast<std::uint32_t>(((i % nu) * nv) + (j % nv));
  };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.faces.push_back({idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)});
      m.faces.push_back({idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)});
    }
  return m;
}

LayerStack prism_stack(const ExPolygons& section, int layers, double height) {
  LayerStack stack;
  for (int i = 0; i < layers; ++i) {
    Layer l;
    l.index = i;
    l.z_bottom = i * height;
    l.z_top = (i + 1) * height;
    l.z_slice = (i + 0.5) * height;
    l.polygons = section;
    stack.layers.push_back(l);
  }
  return stack;
}

Polygon rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

Polygon reversed(Polygon ring) {
  std::reverse(ring.begin(), ring.end());
  return ring;
}

double mesh_volume(const TriangleMesh& mesh) {
  double v6 = 0.0;
  for (const auto& f : mesh.faces)
    v6 += dot(mesh.vertices[f[0]], cross(mesh.vertices[f[1]], mesh.vertices[f[2]]));
  return v6 / 6.0;
}

fields::ChannelSpec halo_channel(const std::string& mesh, bool clamp) {
  fields::ChannelSpec ch;
  ch.name = "power_w";
  ch.nominal = 1000.0;
  ch.tolerance = 10.0;
  fields::RampField r;
  r.mesh = mesh;
  r.d_from_mm = 0.0;
  r.d_to_mm = 2.0;
  r.value_from = 1200.0;
  r.value_to = 1000.0;
  r.clamp = clamp;
  ch.fields.push_back({"halo", r});
  return ch;
}

// The caps are convex cells sharing the outline's vertices, so the mesh is watertight.
TriangleMesh make_letter_f(double thickness) {
  const std::vector<Vec2> outline = {{0, 0}, {2, 0}, {2, 4}, {5, 4},  {5, 6},  {2, 6}, {2, 8},
                                     {7, 8}, {7, 10}, {0, 10}, {0, 8}, {0, 6}, {0, 4}};
  // Convex cells of the cap, counter-clockwise, as indices into the outline.
  const std::vector<std::vector<int>> cells = {
      {0, 1, 2, 12}, {12, 2, 5, 11}, {2, 3, 4, 5}, {11, 5, 6, 10}, {9, 10, 6, 7, 8}};
  TriangleMesh m;
  const int n = static_cast<int>(outline.size());
  for (double z : {0.0, thickness})
    for (const Vec2& p : outline) m.vertices.push_back({p.x, p.y, z});
  const auto bottom = [](int i) { return static_cast<std::uint32_t>(i); };
  const auto top = [n](int i) { return static_cast<std::uint32_t>(i + n); };
  for (const auto& cell : cells)
    for (std::size_t k = 1; k + 1 < cell.size(); ++k) {
      m.faces.push_back({top(cell[0]), top(cell[k]), top(cell[k + 1])});
      m.faces.push_back({bottom(cell[0]), bottom(cell[k + 1]), bottom(cell[k])});
    }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.faces.push_back({bottom(i), bottom(j), top(j)});
    m.faces.push_back({bottom(i), top(j), top(i)});
  }
  return m;
}

}  // namespace vgrade::test

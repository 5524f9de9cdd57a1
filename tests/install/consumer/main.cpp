// Reads a mesh and computes a job through the installed libraries, printing what
// `vgrade info --json` and `vgrade run`'s report.json say about the same files, so the test can
// compare the two.
#include <cstdio>
#include <exception>

#include "core/mesh.hpp"
#include "io/job_file.hpp"
#include "io/mesh_reader.hpp"
#include "pipeline/job_runner.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: vgrade_consumer MESH JOB\n");
    return 2;
  }
  try {
    const vgrade::TriangleMesh mesh = vgrade::io::read_mesh(argv[1]);
    std::printf("headers %d\n", VGRADE_INSTALLED_HEADERS);
    std::printf("triangles %zu\n", mesh.faces.size());
    std::printf("volume_mm3 %.6f\n", vgrade::signed_volume_mm3(mesh));

    const vgrade::io::Job job = vgrade::io::load_job(argv[2]);
    const vgrade::pipeline::JobResult result = vgrade::pipeline::compute_job(job);
    std::printf("layers %zu\n", result.summary.layers);
    std::printf("segments_planned %zu\n", result.summary.segments_planned);
    std::printf("segments_graded %zu\n", result.summary.segments_graded);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vgrade_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}

// sample_points: the C++ side of benchmarks/bench_python_sampling.py. Builds a job's fields as
// vgrade.FieldSet does (pipeline::JobFields), samples one channel at N points spread over the
// build part's box (grown by 1 mm) by a SplitMix64 sequence the script reproduces in numpy,
// and prints one JSON line: seconds, samples per second, and the XOR of the values' bits (the
// script checks that Python computed the same values).
//
//   sample_points JOB CHANNEL N [THREADS=1] [SEED=1]
#include <bit>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "core/parallel.hpp"
#include "io/job_file.hpp"
#include "pipeline/field_slice.hpp"

namespace {

std::uint64_t splitmix64(std::uint64_t seed, std::uint64_t i) {
  std::uint64_t z = seed + (i + 1) * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: sample_points JOB CHANNEL N [THREADS=1] [SEED=1]\n");
    return 2;
  }
  try {
    const std::size_t n = std::strtoull(argv[3], nullptr, 10);
    const int threads = argc > 4 ? std::atoi(argv[4]) : 1;
    const std::uint64_t seed = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 1;
    vgrade::ThreadLimit limit(threads);
    const vgrade::io::Job job = vgrade::io::load_job(argv[1]);
    const vgrade::pipeline::JobFields fields(job);
    const auto channel = fields.find_channel(argv[2]);
    if (!channel) {
      std::fprintf(stderr, "no channel %s\n", argv[2]);
      return 2;
    }
    vgrade::BBox3 box = fields.build_part().mesh.bbox();
    const double lo[3] = {box.min.x - 1, box.min.y - 1, box.min.z - 1};
    const double hi[3] = {box.max.x + 1, box.max.y + 1, box.max.z + 1};
    std::vector<vgrade::Vec3> pts(n);
    for (std::size_t i = 0; i < n; ++i) {
      double c[3];
      for (int k = 0; k < 3; ++k) {
        const double u = static_cast<double>(splitmix64(seed, 3 * i + k) >> 11) * 0x1p-53;
        c[k] = lo[k] + (hi[k] - lo[k]) * u;
      }
      pts[i] = {c[0], c[1], c[2]};
    }
    std::vector<double> out(n);
    const auto policy = threads == 1 ? vgrade::ExecutionPolicy::Seq : vgrade::ExecutionPolicy::Par;
    const auto t0 = std::chrono::steady_clock::now();
    fields.sample(*channel, pts, out, std::nullopt, policy);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::uint64_t x = 0;
    for (double v : out) x ^= std::bit_cast<std::uint64_t>(v);
    std::printf("{\"seconds\": %.6f, \"samples_per_s\": %.1f, \"xor\": \"%016llx\"}\n", s,
                static_cast<double>(n) / s, static_cast<unsigned long long>(x));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sample_points: %s\n", e.what());
    return 2;
  }
  return 0;
}

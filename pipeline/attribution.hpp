#pragma once
/// \file attribution.hpp
/// Errors raised below the pipeline (the slicer names its option, fields name JSON-like paths
/// without a file, the mesh reader names the mesh) re-attributed to the job file and the job
/// key the user has to change. Internal to the pipeline.

#include <string>
#include <utility>

#include "core/error.hpp"
#include "io/job_file.hpp"

namespace vgrade::pipeline {

/// "parts[i]" or "parts[i].key".
inline std::string part_field(std::size_t i, const std::string& key = "") {
  std::string f = "parts[" + std::to_string(i) + "]";
  if (!key.empty()) f += "." + key;
  return f;
}

/// Rethrows `e` naming `job.source` and the job key it is about (`fallback_field` when the
/// error names no job key).
[[noreturn]] void rethrow_attributed(const io::Job& job, const std::string& fallback_field,
                                     const InputError& e);

/// Runs `f`; an InputError it throws is rethrown by rethrow_attributed.
template <typename F>
auto attributed(const io::Job& job, const std::string& fallback_field, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    rethrow_attributed(job, fallback_field, e);
  }
}

}  // namespace vgrade::pipeline

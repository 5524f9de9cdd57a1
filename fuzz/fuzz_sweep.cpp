// libFuzzer target: io::parse_sweep on arbitrary text, against the shipped wall job as the
// base (the folder is examples/sweep-esp, so "base_job": "../emboss-wall/job.json" resolves).
// Contract checked: a Sweep comes back or vgrade::InputError is thrown; nothing else escapes.
// parse_sweep expands the variants and checks every override path against the base job, so
// that runs too.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)vgrade::io::parse_sweep(text, "fuzz-sweep.json", VGRADE_FUZZ_SWEEP_FOLDER);
  } catch (const vgrade::InputError&) {
  }
  return 0;
}

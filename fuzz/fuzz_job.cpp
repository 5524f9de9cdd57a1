// libFuzzer target: io::parse_job on arbitrary text (files are not checked for existence, so
// every path the parser accepts is exercised without touching the disk).
// Contract checked: a Job comes back or vgrade::InputError is thrown; nothing else escapes.
// A valid job must also give placed_transforms without throwing.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/job_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  vgrade::io::JobParseOptions options;
  options.check_files_exist = false;
  try {
    const vgrade::io::Job job = vgrade::io::parse_job(text, "fuzz.json", "/nonexistent", options);
    try {
      (void)vgrade::io::placed_transforms(job);
    } catch (const vgrade::InputError&) {
      // Parent cycles are found here, not in parse_job.
    }
  } catch (const vgrade::InputError&) {
  }
  return 0;
}

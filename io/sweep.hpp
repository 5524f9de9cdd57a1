#pragma once
/// \file sweep.hpp
/// A parameter sweep (docs/batch.md): a base job file plus axes of overrides, expanded into
/// variants. Each variant is the base job's JSON with values replaced at JSON paths such as
/// `channels.esp.fields[0].value`, parsed by parse_job into a typed Job.
///
/// Errors in the sweep file are InputError(sweep file, JSON path, message), like the job
/// parser's; errors of one variant's job (a value that makes the job invalid) are that
/// variant's failure and come from variant_job.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/hash.hpp"
#include "io/job_file.hpp"

namespace vgrade::io {

/// "product": the Cartesian product of the axes (first axis slowest); "list": explicit variants.
enum class SweepMode { Product, List };

/// One override: a JSON path into the job and the value as compact JSON text.
struct SweepOverride {
  std::string path;        ///< e.g. "process.lead_mm", "channels.esp.fields[0].value"
  std::string value_json;  ///< e.g. "1.5", "\"grid\"", "[0,0,1]"
};

/// One axis of a product sweep: every value in order.
struct SweepAxis {
  std::string path;
  std::vector<std::string> values_json;
};

/// One expanded variant.
struct SweepVariant {
  std::size_t index = 0;                 ///< position in the sweep, 0-based
  std::string id;                        ///< variant_id(overrides): 12 hex digits
  std::vector<SweepOverride> overrides;  ///< axis order (product) or file order (list)
};

/// A parsed, validated sweep with its variants expanded.
struct Sweep {
  std::filesystem::path source;    ///< the sweep file (for messages)
  std::filesystem::path base_job;  ///< resolved against the sweep file's folder
  std::string base_text;           ///< the base job file's text
  SweepMode mode = SweepMode::Product;
  std::vector<SweepAxis> axes;  ///< product mode
  bool previews = true;         ///< write previews/*.png for every variant
  std::vector<SweepVariant> variants;
};

/// Limits of the sweep parser.
struct SweepParseOptions {
  std::size_t max_variants = 100000;
  std::size_t max_bytes = 16u << 20;
  int max_depth = 32;  ///< deepest [ / { nesting accepted (as for job files)
};

/// Reads a sweep file; the base job path resolves against its folder.
Sweep load_sweep(const std::filesystem::path& path, const SweepParseOptions& options = {});

/// Parses sweep text; `folder` resolves the base job path. Reads the base job's text and
/// checks that every override path can be applied to it (InputError otherwise).
Sweep parse_sweep(std::string_view text, const std::string& source,
                  const std::filesystem::path& folder, const SweepParseOptions& options = {});

/// The stable id of a set of overrides: the first 12 hex digits of mix64(FNV-1a 64) of their
/// canonical JSON (an object path → value with sorted keys, compact). Independent of override
/// order and of the base job. (Plain FNV-1a barely changes its high digits when only the last
/// characters differ; the mixer spreads every input bit over all digits.)
std::string variant_id(const std::vector<SweepOverride>& overrides);

/// The canonical JSON object of the overrides (path → value, sorted keys, compact).
std::string overrides_json(const std::vector<SweepOverride>& overrides);

/// The base job text with `overrides` applied (a missing last key is added; a missing
/// intermediate key becomes an object). Throws InputError(source, path, ...) when a path
/// does not fit the job (indexing a non-array, index out of range, descending into a value).
std::string apply_overrides(std::string_view job_text, const std::vector<SweepOverride>& overrides,
                            const std::string& source);

/// The variant's full job JSON text.
std::string variant_job_text(const Sweep& sweep, const SweepVariant& variant);

/// The variant as a typed Job: variant_job_text parsed with the base job's folder. Errors name
/// "<base job> [variant <id>]" as the source.
Job variant_job(const Sweep& sweep, const SweepVariant& variant);

/// 64-bit FNV-1a (core/hash.hpp), also as io::fnv1a64.
using vgrade::fnv1a64;

/// The MurmurHash3 64-bit finalizer (a bijection with full avalanche).
std::uint64_t mix64(std::uint64_t v);

/// 16 lower-case hex digits (core/hash.hpp), also as io::hex64.
using vgrade::hex64;

}  // namespace vgrade::io

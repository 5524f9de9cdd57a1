#pragma once
/// \file results_table.hpp
/// `results.csv`: a batch's variants as one table, beside its manifest, so that a sweep plots in
/// one line of pandas or a spreadsheet. One row per variant of the manifest, in its order:
/// index, id, status, one column per swept parameter (its JSON path), then the headline figures
/// of the variant's report.json (layers, deposition length, per graded channel the modulated
/// length and fraction, the fraction within tolerance and the worst deviation), its warning
/// count, error and wall time. Cells a variant lacks (a failed one) are empty.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace vgrade::pipeline {

/// The table of `manifest` (a batch's manifest.json), reading each listed variant's
/// `<output_dir>/<id>/report.json` when it exists. RFC 4180 quoting, '\n' line ends.
std::string results_csv(const nlohmann::ordered_json& manifest,
                        const std::filesystem::path& output_dir);

}  // namespace vgrade::pipeline

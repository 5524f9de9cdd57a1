#pragma once
/// \file gcode_reader.hpp
/// Parses G-code text (what io/gcode_writer.hpp writes, and similar slicer output) into layers
/// of moves, for tests that re-parse written programs and for reports.
///
/// Understood: G0/G1 with X Y Z F E and any other words (ESP, S, ...), G90/G91, M82/M83,
/// G92, G28, G20 (rejected), process-on/off lines, and the comment tags `;LAYER_CHANGE`,
/// `;LAYER:n`, `;Z:`, `;HEIGHT:`, `;WIDTH:`, `;TYPE:` (Prusa and Cura names), `;LAYER_COUNT:`.
/// Everything else (blank lines, other comments, other commands) is skipped. Coordinates are
/// machine millimetres, feeds mm/min.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.hpp"
#include "engine/toolpath.hpp"

namespace vgrade::io {

/// Number of distinct extra words (beyond G X Y Z F E) a program may use; more are ignored.
inline constexpr std::size_t kMaxGcodeWords = 8;

/// One G0 or G1 line.
struct GcodeMove {
  Vec3 start;                    ///< machine position before the move, mm
  Vec3 end;                      ///< machine position after the move, mm
  double feed_mm_min = std::numeric_limits<double>::quiet_NaN();  ///< modal F after the line
  double e_delta_mm = 0.0;       ///< filament advanced by this line (negative: retraction)
  float width_mm = std::numeric_limits<float>::quiet_NaN();       ///< last `;WIDTH:`
  PathKind kind = PathKind::Travel;  ///< last `;TYPE:` (Travel when none or unknown)
  bool rapid = false;            ///< G0
  bool process_on = false;       ///< a process-on code was active
  bool deposition = false;       ///< G1 that moves and deposits (process on or E > 0)
  std::uint32_t line = 0;        ///< 1-based line number
  std::uint32_t present = 0;     ///< bit w set when extra word w appeared on this line
  /// Modal value of each extra word after this line (NaN when never set), in
  /// GcodeProgram::words order.
  std::array<double, kMaxGcodeWords> values{};

  double length_mm() const { return length(end - start); }
  bool has(std::size_t word) const { return (present >> word) & 1u; }
};

struct GcodeLayer {
  int index = -1;  ///< from `;LAYER:n` (-1 when the file has only `;LAYER_CHANGE`)
  double z_mm = std::numeric_limits<double>::quiet_NaN();       ///< from `;Z:`
  double height_mm = std::numeric_limits<double>::quiet_NaN();  ///< from `;HEIGHT:`
  std::uint32_t line = 0;  ///< line of the marker that opened it
  std::vector<GcodeMove> moves;
};

struct GcodeProgram {
  std::vector<std::string> words;  ///< extra word names in first-seen order ("ESP", "S")
  GcodeLayer prelude;              ///< moves before the first layer marker
  std::vector<GcodeLayer> layers;
  int declared_layer_count = -1;   ///< from `;LAYER_COUNT:` (-1 when absent)
  bool relative_extrusion = false; ///< M83 was active at the end
  std::size_t ignored_words = 0;   ///< occurrences of words beyond kMaxGcodeWords

  /// Index of `word` in `words`, or -1.
  int word_index(std::string_view word) const;
};

struct GcodeReadOptions {
  /// Lines that switch the process on / off (matched on the command text without comments,
  /// either exactly or followed by a space and more words).
  std::vector<std::string> process_on_codes = {"M3", "M4"};
  std::vector<std::string> process_off_codes = {"M5"};
};

/// Parses G-code text. Throws InputError(source, "line N", ...) for malformed numbers or
/// inch units.
GcodeProgram parse_gcode(std::string_view text, const GcodeReadOptions& options = {},
                         const std::string& source = "gcode");
/// Reads and parses a file (InputError naming the file when unreadable).
GcodeProgram read_gcode_file(const std::filesystem::path& path,
                             const GcodeReadOptions& options = {});

/// Summary helpers over all layers (the prelude is not counted).
std::size_t layer_count(const GcodeProgram& program);
std::size_t deposition_move_count(const GcodeProgram& program);
std::size_t travel_move_count(const GcodeProgram& program);
/// Total length of deposition moves, mm.
double deposition_length_mm(const GcodeProgram& program);
/// Total length of non-depositing moves (G0 and G1 without deposition), mm.
double travel_length_mm(const GcodeProgram& program);
/// Sum of all E changes (net filament, retractions cancel), mm.
double net_extrusion_mm(const GcodeProgram& program);
/// Sum of E over deposition moves only, mm.
double deposition_extrusion_mm(const GcodeProgram& program);

/// Modal values of `word` on every deposition move, in file order (empty when unknown).
std::vector<double> word_values(const GcodeProgram& program, std::string_view word);

struct WordRange {
  double min = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;  ///< deposition moves with a value
};
/// Range of `word` over deposition moves.
WordRange word_range(const GcodeProgram& program, std::string_view word);

}  // namespace vgrade::io

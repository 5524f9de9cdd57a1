#pragma once
/// \file gcode_dialect.hpp
/// G-code dialects: which machine a program is for, which channels become which words, which
/// `;TYPE:` names a viewer expects. Shared by the writer (io/gcode_writer.hpp) and the reader
/// (io/gcode_reader.hpp). See docs/gcode-dialects.md for excerpts of each dialect.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/toolpath.hpp"

namespace vgrade::io {

/// The machine family a program is written for.
enum class GcodeDialect {
  DedEsp,      ///< "ded-esp": melt-pool-controlled DED (ORNL Slicer 2 style), `ESP` on every G1
  LaserPower,  ///< "laser-power": laser DED / cladding, `S<watts>` on deposition moves
  Marlin,      ///< "marlin": FDM, `E` filament length computed from the bead cross-section
};

/// "ded-esp", "laser-power" or "marlin".
std::string_view to_string(GcodeDialect dialect);
/// Parses a dialect name; throws InputError naming `--syntax` for anything else.
GcodeDialect parse_gcode_dialect(std::string_view name);

/// Which slicer's `;TYPE:` names are written (a viewer recognises one set).
enum class GcodeTypeNames {
  Prusa,  ///< "External perimeter", "Perimeter", "Solid infill", "Internal infill", "Gap fill"
  Cura,   ///< "WALL-OUTER", "WALL-INNER", "SKIN", "FILL"
};

/// "prusa" or "cura".
std::string_view to_string(GcodeTypeNames names);
/// Parses "prusa" or "cura"; throws InputError naming `--gcode-types` otherwise.
GcodeTypeNames parse_gcode_type_names(std::string_view name);

/// The `;TYPE:` text for a deposition path kind (empty for Travel). Cura has no gap-fill type,
/// so Skeleton is written as WALL-INNER there.
std::string_view type_comment(PathKind kind, GcodeTypeNames names);
/// The path kind for a `;TYPE:` text of either convention (case-sensitive, as the viewers are),
/// or nullopt when unknown. "Top solid infill" and "Bridge infill" read as Skin.
std::optional<PathKind> path_kind_from_type_comment(std::string_view text);

/// One channel written as one word on deposition moves.
struct ChannelWord {
  std::string channel;      ///< channel name in the ChannelSchema (e.g. "esp")
  std::string word;         ///< G-code word letters (e.g. "ESP", "S")
  int decimals = 2;         ///< fixed digits after the point
  bool every_move = true;   ///< write on every deposition move; false: only when it changes
                            ///< and on the first move of each path
  bool required = true;     ///< throw InputError when the schema lacks the channel
};

/// The fixed behaviour of a dialect (the user-tunable parts live in GcodeOptions).
struct DialectRules {
  GcodeDialect dialect = GcodeDialect::DedEsp;
  bool every_move_xyz = false;        ///< write X, Y and Z on every move (ORNL style)
  bool extrusion = false;             ///< deposition is metered by an `E` word
  bool process_codes = false;         ///< process-on / process-off codes around each path
  std::string process_on_code;        ///< default process-on line (e.g. "M3")
  std::string process_off_code;       ///< default process-off line (e.g. "M5")
  GcodeTypeNames type_names = GcodeTypeNames::Prusa;
  std::vector<ChannelWord> words;     ///< default channel → word mapping
  std::string start_code;             ///< default start block, '\n'-separated lines
  std::string end_code;               ///< default end block, '\n'-separated lines
};

/// The defaults of `dialect`. `esp_decimals` and `power_decimals` set the decimals of the
/// default ESP and S words.
DialectRules dialect_rules(GcodeDialect dialect, int esp_decimals = 2, int power_decimals = 1);

}  // namespace vgrade::io

#include "io/gcode_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::io {

namespace {

constexpr std::int64_t kUnset = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kPow10[] = {1,      10,      100,      1000,      10000,
                                   100000, 1000000, 10000000, 100000000, 1000000000};
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxDecimals = 9;
constexpr int kWidthDecimals = 3;

/// Rounds like vgrade::append_fixed: to nearest, ties to even (the default FP rounding mode).
/// Values beyond ±9e15 units are clamped (and NaN becomes 0) so the conversion is defined;
/// toolpath coordinates are checked to be finite before writing.
inline std::int64_t quantize(double value, double scale) {
  constexpr double kLimit = 9.0e15;
  const double r = std::nearbyint(value * scale);
  if (r >= -kLimit && r <= kLimit) return static_cast<std::int64_t>(r);
  if (std::isnan(r)) return 0;
  return r > 0 ? static_cast<std::int64_t>(kLimit) : -static_cast<std::int64_t>(kLimit);
}

/// Writes q / 10^decimals with exactly `decimals` digits at `p`; returns the end.
inline char* write_fixed(char* p, std::int64_t q, int decimals) {
  if (q < 0) {
    *p++ = '-';
    q = -q;
  }
  if (decimals == 0) return std::to_chars(p, p + 24, q).ptr;
  const std::int64_t scale = kPow10[decimals];
  p = std::to_chars(p, p + 24, q / scale).ptr;
  *p++ = '.';
  std::int64_t frac = q % scale;
  for (int i = decimals; i > 0; --i) {
    p[i - 1] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  return p + decimals;
}

/// A large output buffer written through a raw pointer and flushed to the stream in big
/// blocks. Before writing a line, callers reserve room for all of it with `reserve`.
class Buffer {
 public:
  explicit Buffer(std::ostream& os) : os_(os) {
    data_.resize(kCapacity);
    p_ = data_.data();
  }

  void reserve(std::size_t bytes) {
    if (static_cast<std::size_t>(data_.data() + data_.size() - p_) >= bytes) return;
    flush();
    if (data_.size() < bytes) {
      data_.resize(bytes);
      p_ = data_.data();
    }
  }
  void put(char c) { *p_++ = c; }
  void put(std::string_view s) {
    p_ = std::copy(s.begin(), s.end(), p_);
  }
  void integer(std::int64_t v) { p_ = std::to_chars(p_, p_ + 24, v).ptr; }
  void fixed(std::int64_t q, int decimals) { p_ = write_fixed(p_, q, decimals); }
  void fixed_value(double v, int decimals) {
    fixed(quantize(v, static_cast<double>(kPow10[decimals])), decimals);
  }
  /// One whole line of text of any length.
  void text_line(std::string_view s) {
    reserve(s.size() + 1);
    put(s);
    put('\n');
  }
  void flush() {
    const auto n = static_cast<std::streamsize>(p_ - data_.data());
    if (n > 0) os_.write(data_.data(), n);
    p_ = data_.data();
  }

 private:
  static constexpr std::size_t kCapacity = std::size_t{1} << 20;
  std::ostream& os_;
  std::string data_;
  char* p_ = nullptr;
};

/// A channel word resolved against the schema.
struct ResolvedWord {
  std::string prefix;       ///< " ESP"
  std::size_t channel = 0;  ///< index in the schema
  int decimals = 2;
  double scale = 100.0;
  double nominal = 0.0;
  bool every_move = true;
  std::int64_t last = kUnset;
};

struct MachinePoint {
  Vec3 p;
  std::int64_t qx = 0, qy = 0, qz = 0;
};

void validate_decimals(int value, const char* field, int max = kMaxDecimals) {
  if (value < 0 || value > max)
    throw InputError("gcode options", field,
                     "decimals must be between 0 and " + std::to_string(max));
}

void validate_non_negative(double value, const char* field) {
  if (!(value >= 0.0) || !std::isfinite(value))
    throw InputError("gcode options", field, "must be a finite number >= 0");
}

void validate_code(const std::string& code, const char* field) {
  if (code.find('\n') != std::string::npos || code.find('\r') != std::string::npos)
    throw InputError("gcode options", field, "must be a single line");
}

/// Min / max accumulator for the header.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

class Writer {
 public:
  Writer(const Toolpaths& tp, const GcodeOptions& opt, std::ostream& os)
      : tp_(tp), opt_(opt), out_(os) {
    validate();
    rules_ = dialect_rules(opt.dialect, opt.esp_decimals, opt.power_decimals);
    type_names_ = opt.type_names.value_or(rules_.type_names);
    process_on_ = opt.process_on_code.empty() ? rules_.process_on_code : opt.process_on_code;
    process_off_ = opt.process_off_code.empty() ? rules_.process_off_code : opt.process_off_code;
    coord_scale_ = static_cast<double>(kPow10[opt.coordinate_decimals]);
    feed_scale_ = static_cast<double>(kPow10[opt.feed_decimals]);
    e_scale_ = static_cast<double>(kPow10[opt.extrusion_decimals]);
    const std::vector<ChannelWord>& words =
        opt.channel_words.empty() ? rules_.words : opt.channel_words;
    for (const ChannelWord& w : words) {
      validate_decimals(w.decimals, "channel_words.decimals");
      if (w.word.empty() || w.word.size() > 8)
        throw InputError("gcode options", "channel_words.word",
                         "word for channel '" + w.channel + "' must have 1 to 8 letters");
      const int c = tp.channels.index_of(w.channel);
      if (c < 0) {
        if (w.required)
          throw InputError("--syntax", std::string(to_string(opt.dialect)),
                           "dialect needs channel '" + w.channel +
                               "', which the toolpaths do not have");
        continue;
      }
      ResolvedWord r;
      r.prefix = " " + w.word;
      r.channel = static_cast<std::size_t>(c);
      r.decimals = w.decimals;
      r.scale = static_cast<double>(kPow10[w.decimals]);
      r.nominal = tp.channels.nominal[r.channel];
      r.every_move = w.every_move;
      words_.push_back(std::move(r));
    }
    // "G1", five words of at most 2 + 30 characters each, the channel words and a newline.
    move_line_bytes_ = 256;
    for (const ResolvedWord& w : words_) move_line_bytes_ += w.prefix.size() + 32;
    filament_area_mm2_ = kPi * 0.25 * opt.filament_diameter_mm * opt.filament_diameter_mm;
    for (const LayerToolpaths& layer : tp.layers) check_layer(layer);
  }

  void run() {
    if (opt_.header) write_header();
    write_start();
    for (const LayerToolpaths& layer : tp_.layers) write_layer(layer);
    write_end();
    out_.flush();
  }

 private:
  void validate() const {
    validate_decimals(opt_.coordinate_decimals, "coordinate_decimals");
    validate_decimals(opt_.feed_decimals, "feed_decimals", 6);
    validate_decimals(opt_.esp_decimals, "esp_decimals");
    validate_decimals(opt_.power_decimals, "power_decimals");
    validate_decimals(opt_.extrusion_decimals, "extrusion_decimals");
    validate_non_negative(opt_.travel_speed_mm_s, "travel_speed_mm_s");
    validate_non_negative(opt_.z_hop_mm, "z_hop_mm");
    validate_non_negative(opt_.retract_length_mm, "retract_length_mm");
    validate_non_negative(opt_.retract_min_travel_mm, "retract_min_travel_mm");
    validate_non_negative(opt_.hotend_temperature_c, "hotend_temperature_c");
    validate_non_negative(opt_.bed_temperature_c, "bed_temperature_c");
    if (!(opt_.filament_diameter_mm > 0.0) || !std::isfinite(opt_.filament_diameter_mm))
      throw InputError("gcode options", "filament_diameter_mm", "must be > 0");
    if (opt_.retract_length_mm > 0.0 && !(opt_.retract_speed_mm_s > 0.0))
      throw InputError("gcode options", "retract_speed_mm_s", "must be > 0 when retracting");
    validate_code(opt_.process_on_code, "process_on_code");
    validate_code(opt_.process_off_code, "process_off_code");
  }

  void check_layer(const LayerToolpaths& layer) const {
    const std::size_t n = layer.points.size();
    if (layer.width_mm.size() != n || layer.speed_mm_s.size() != n ||
        layer.channel_count != tp_.channels.size() ||
        layer.channel_values.size() != n * layer.channel_count)
      throw InternalError("write_gcode: layer " + std::to_string(layer.index) +
                          " has per-point arrays of inconsistent size");
    for (const Path& p : layer.paths)
      if (std::size_t{p.first} + p.count > n)
        throw InternalError("write_gcode: path outside the point array in layer " +
                            std::to_string(layer.index));
    for (const Vec2& p : layer.points)
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        throw InternalError("write_gcode: non-finite point in layer " +
                            std::to_string(layer.index));
    if (!std::isfinite(layer.z_mm))
      throw InternalError("write_gcode: non-finite z in layer " + std::to_string(layer.index));
    if (rules_.extrusion && !(layer.height_mm > 0.0) && !layer.paths.empty())
      throw InputError("--syntax", "marlin",
                       "layer " + std::to_string(layer.index) +
                           " has no height; E cannot be computed");
  }

  MachinePoint machine(Vec2 xy, double z) const {
    MachinePoint m;
    m.p = tp_.to_machine.apply(Vec3{xy.x, xy.y, z});
    m.qx = quantize(m.p.x, coord_scale_);
    m.qy = quantize(m.p.y, coord_scale_);
    m.qz = quantize(m.p.z, coord_scale_);
    return m;
  }

  /// Machine Z of a layer when the frame keeps layers horizontal, else the slicing-frame z.
  double layer_marker_z(double z) const {
    const auto& m = tp_.to_machine.linear;
    if (m[6] == 0.0 && m[7] == 0.0) return m[8] * z + tp_.to_machine.translation.z;
    return z;
  }

  // ---- header, start, end -------------------------------------------------------------

  void comment_line(std::string_view text) {
    out_.reserve(text.size() + 4);
    out_.put("; ");
    out_.put(text);
    out_.put('\n');
  }

  void write_header() {
    std::size_t paths = 0, segment_total = 0;
    Range speed, width;
    std::vector<Range> channel(tp_.channels.size());
    for (const LayerToolpaths& layer : tp_.layers) {
      for (const Path& path : layer.paths) {
        ++paths;
        segment_total += path.segment_count();
        if (path.kind == PathKind::Travel) continue;
        for (const Segment& seg : segments(layer, path)) {
          speed.add(layer.speed_mm_s[seg.i]);
          width.add(layer.width_mm[seg.i]);
          for (std::size_t c = 0; c < channel.size(); ++c) channel[c].add(layer.channel(seg.i, c));
        }
      }
    }
    std::string s;
    s = "generated by " + opt_.generator + " (G-code dialect " +
        std::string(to_string(opt_.dialect)) + ")";
    comment_line(s);
    comment_line("dialect: " + std::string(to_string(opt_.dialect)));
    comment_line("type names: " + std::string(to_string(type_names_)));
    comment_line("layers: " + std::to_string(tp_.layers.size()));
    comment_line("paths: " + std::to_string(paths));
    comment_line("segments: " + std::to_string(segment_total));
    s = "deposition length: ";
    append_fixed(s, tp_.deposition_length_mm(), 3);
    comment_line(s + " mm");
    auto range_line = [&](const std::string& name, const Range& r, int decimals,
                          const std::string& unit, const double* nominal) {
      std::string t = name + ": ";
      if (r.empty()) {
        t += "none";
      } else {
        append_fixed(t, r.lo, decimals);
        t += " .. ";
        append_fixed(t, r.hi, decimals);
        t += unit;
      }
      if (nominal) {
        t += " (nominal ";
        append_fixed(t, *nominal, decimals);
        t += ")";
      }
      comment_line(t);
    };
    range_line("speed", speed, 3, " mm/s", nullptr);
    range_line("width", width, 3, " mm", nullptr);
    for (std::size_t c = 0; c < channel.size(); ++c) {
      int decimals = 3;
      std::string written = "not written";
      for (const ResolvedWord& w : words_)
        if (w.channel == c) {
          decimals = w.decimals;
          written = "word" + w.prefix;
        }
      range_line("channel " + tp_.channels.names[c] + " [" + written + "]", channel[c], decimals,
                 "", &tp_.channels.nominal[c]);
    }
    if (rules_.extrusion) {
      std::string t = "filament diameter: ";
      append_fixed(t, opt_.filament_diameter_mm, 3);
      t += " mm, bead area: ";
      t += opt_.bead_area == BeadArea::Stadium ? "stadium (w - h) h + pi (h/2)^2" : "w x h";
      t += opt_.relative_extrusion ? ", relative E" : ", absolute E";
      comment_line(t);
      out_.text_line(";FLAVOR:Marlin");
    }
    out_.text_line(";LAYER_COUNT:" + std::to_string(tp_.layers.size()));
  }

  void write_block(const std::string& block) {
    std::size_t begin = 0;
    while (begin <= block.size()) {
      std::size_t end = block.find('\n', begin);
      if (end == std::string::npos) end = block.size();
      std::string_view line(block.data() + begin, end - begin);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (!line.empty()) out_.text_line(line);
      begin = end + 1;
    }
  }

  /// "M140 S60" and the like; nothing when the temperature is not set (0).
  void temperature_line(const char* code, double celsius) {
    if (!(celsius > 0)) return;
    std::string t = code;
    t += " S";
    append_fixed(t, celsius, 0);
    out_.text_line(t);
  }

  void write_start() {
    if (rules_.extrusion) {
      temperature_line("M140", opt_.bed_temperature_c);     // heat both at once,
      temperature_line("M104", opt_.hotend_temperature_c);
    }
    write_block(opt_.start_code.value_or(rules_.start_code));
    if (rules_.extrusion) {
      temperature_line("M190", opt_.bed_temperature_c);     // then wait for both
      temperature_line("M109", opt_.hotend_temperature_c);
      out_.text_line(opt_.relative_extrusion ? "M83 ; relative E" : "M82 ; absolute E");
      out_.text_line("G92 E0");
    }
  }

  void write_end() {
    if (process_on_state_) set_process(false);
    if (rules_.extrusion && opt_.retract_length_mm > 0.0 && !retracted_) retract();
    write_block(opt_.end_code.value_or(rules_.end_code));
  }

  // ---- state changes ------------------------------------------------------------------

  void set_process(bool on) {
    if (!rules_.process_codes || process_on_state_ == on) return;
    const std::string& code = on ? process_on_ : process_off_;
    if (!code.empty()) out_.text_line(code);
    process_on_state_ = on;
    for (ResolvedWord& w : words_) w.last = kUnset;
  }

  /// Writes " F<feed>" when the quantized feed differs from the modal one.
  void feed_word(double speed_mm_s) {
    if (!(speed_mm_s > 0.0) || !std::isfinite(speed_mm_s)) return;
    const std::int64_t q = quantize(speed_mm_s * 60.0, feed_scale_);
    if (q == feed_q_ || q <= 0) return;
    feed_q_ = q;
    out_.put(" F");
    out_.fixed(q, opt_.feed_decimals);
  }

  void xyz_words(const MachinePoint& m, bool all) {
    if (all || !pos_known_ || m.qx != pos_.qx) {
      out_.put(" X");
      out_.fixed(m.qx, opt_.coordinate_decimals);
    }
    if (all || !pos_known_ || m.qy != pos_.qy) {
      out_.put(" Y");
      out_.fixed(m.qy, opt_.coordinate_decimals);
    }
    if (all || !pos_known_ || m.qz != pos_.qz) {
      out_.put(" Z");
      out_.fixed(m.qz, opt_.coordinate_decimals);
    }
  }

  bool same_position(const MachinePoint& m) const {
    return pos_known_ && m.qx == pos_.qx && m.qy == pos_.qy && m.qz == pos_.qz;
  }

  /// One rapid move to `m`.
  void rapid(const MachinePoint& m, double speed_mm_s) {
    if (same_position(m)) return;
    out_.reserve(move_line_bytes_);
    out_.put("G0");
    xyz_words(m, rules_.every_move_xyz);
    feed_word(speed_mm_s);
    out_.put('\n');
    pos_ = m;
    pos_known_ = true;
  }

  void retract() {
    const std::int64_t r = quantize(opt_.retract_length_mm, e_scale_);
    out_.reserve(96);
    out_.put("G1 E");
    out_.fixed(opt_.relative_extrusion ? -r : e_q_ - r, opt_.extrusion_decimals);
    feed_q_ = kUnset;
    feed_word(opt_.retract_speed_mm_s);
    out_.put('\n');
    retracted_ = true;
  }

  void unretract() {
    const std::int64_t r = quantize(opt_.retract_length_mm, e_scale_);
    out_.reserve(96);
    out_.put("G1 E");
    out_.fixed(opt_.relative_extrusion ? r : e_q_, opt_.extrusion_decimals);
    feed_word(opt_.retract_speed_mm_s);
    out_.put('\n');
    retracted_ = false;
  }

  bool should_retract(double distance_mm) const {
    return rules_.extrusion && opt_.retract_length_mm > 0.0 && !retracted_ &&
           distance_mm >= opt_.retract_min_travel_mm;
  }

  /// Travel from the current position to `to`: up to the higher end (plus z-hop) first, across,
  /// then down, so the nozzle never drags through deposited beads.
  void travel_to(const MachinePoint& to) {
    if (same_position(to)) return;
    set_process(false);
    const bool retracting = pos_known_ && should_retract(length(to.p - pos_.p));
    if (retracting) retract();
    const double v = opt_.travel_speed_mm_s;
    const double hop = opt_.z_hop_mm;
    const double safe_z = (pos_known_ ? std::max(pos_.p.z, to.p.z) : to.p.z) + hop;
    const std::int64_t safe_qz = quantize(safe_z, coord_scale_);
    if (pos_known_ && safe_qz != pos_.qz) {
      MachinePoint up = pos_;
      up.p.z = safe_z;
      up.qz = safe_qz;
      rapid(up, v);
    }
    MachinePoint across = to;
    across.p.z = safe_z;
    across.qz = safe_qz;
    if (!pos_known_ && !rules_.every_move_xyz) {
      // Unknown start: set the height on its own line before moving across.
      out_.reserve(move_line_bytes_);
      out_.put("G0 Z");
      out_.fixed(safe_qz, opt_.coordinate_decimals);
      feed_word(v);
      out_.put('\n');
      pos_ = across;
      pos_.qx = kUnset;
      pos_.qy = kUnset;
      pos_known_ = true;
    }
    rapid(across, v);
    rapid(to, v);
    if (retracting) unretract();
  }

  void type_comment_line(PathKind kind) {
    if (kind == current_type_) return;
    current_type_ = kind;
    const std::string_view name = type_comment(kind, type_names_);
    if (name.empty()) return;
    out_.reserve(name.size() + 8);
    out_.put(";TYPE:");
    out_.put(name);
    out_.put('\n');
  }

  void width_comment(float width_mm) {
    const std::int64_t q = quantize(width_mm, static_cast<double>(kPow10[kWidthDecimals]));
    if (q == width_q_) return;
    width_q_ = q;
    out_.reserve(32);
    out_.put(";WIDTH:");
    out_.fixed(q, kWidthDecimals);
    out_.put('\n');
  }

  // ---- layers and paths ---------------------------------------------------------------

  void write_layer(const LayerToolpaths& layer) {
    out_.reserve(128);
    out_.put(";LAYER_CHANGE\n;Z:");
    out_.fixed_value(layer_marker_z(layer.z_mm), opt_.coordinate_decimals);
    out_.put("\n;HEIGHT:");
    out_.fixed_value(layer.height_mm, opt_.coordinate_decimals);
    out_.put("\n;LAYER:");
    out_.integer(layer.index);
    out_.put('\n');
    current_type_ = PathKind::Travel;
    const double area_scale = rules_.extrusion ? 1.0 / filament_area_mm2_ : 0.0;
    for (const Path& path : layer.paths) {
      if (path.count < 2) continue;
      if (path.kind == PathKind::Travel)
        write_travel_path(layer, path);
      else
        write_deposition_path(layer, path, area_scale);
    }
  }

  void write_travel_path(const LayerToolpaths& layer, const Path& path) {
    set_process(false);
    const MachinePoint first = machine(layer.points[path.first], layer.z_mm);
    travel_to(first);
    const bool retracting = should_retract(path_length_mm(layer, path));
    if (retracting) retract();
    for (const Segment& seg : segments(layer, path)) {
      const float speed = layer.speed_mm_s[seg.i];
      rapid(machine(seg.b, layer.z_mm), speed > 0 ? speed : opt_.travel_speed_mm_s);
    }
    if (retracting) unretract();
  }

  void write_deposition_path(const LayerToolpaths& layer, const Path& path, double area_scale) {
    const double z = layer.z_mm;
    travel_to(machine(layer.points[path.first], z));
    type_comment_line(path.kind);
    width_comment(layer.width_mm[path.first]);
    set_process(true);
    for (ResolvedWord& w : words_) w.last = kUnset;
    const std::size_t cc = layer.channel_count;
    const bool all_xyz = rules_.every_move_xyz;
    for (const Segment& seg : segments(layer, path)) {
      const std::size_t i = seg.i;
      const MachinePoint to = machine(seg.b, z);
      if (rules_.extrusion)
        e_exact_ += seg.length_mm() *
                    bead_area_mm2(layer.width_mm[i], layer.height_mm, opt_.bead_area) * area_scale;
      // A move that rounds to no motion is dropped; its filament goes with the next move.
      if (same_position(to)) continue;
      if (layer.width_mm[i] != last_width_seen_) {
        last_width_seen_ = layer.width_mm[i];
        width_comment(layer.width_mm[i]);
      }
      out_.reserve(move_line_bytes_);
      out_.put("G1");
      xyz_words(to, all_xyz);
      feed_word(layer.speed_mm_s[i]);
      if (rules_.extrusion) {
        const std::int64_t q = quantize(e_exact_, e_scale_);
        out_.put(" E");
        out_.fixed(opt_.relative_extrusion ? q - e_q_ : q, opt_.extrusion_decimals);
        e_q_ = q;
      }
      const float* values = layer.channel_values.data() + i * cc;
      for (ResolvedWord& w : words_) {
        double v = values[w.channel];
        if (!std::isfinite(v)) v = w.nominal;
        const std::int64_t q = quantize(v, w.scale);
        if (!w.every_move && q == w.last) continue;
        w.last = q;
        out_.put(w.prefix);
        out_.fixed(q, w.decimals);
      }
      out_.put('\n');
      pos_ = to;
      pos_known_ = true;
    }
    set_process(false);
  }

  const Toolpaths& tp_;
  const GcodeOptions& opt_;
  Buffer out_;
  DialectRules rules_;
  GcodeTypeNames type_names_ = GcodeTypeNames::Prusa;
  std::string process_on_;
  std::string process_off_;
  std::vector<ResolvedWord> words_;
  std::size_t move_line_bytes_ = 128;
  double coord_scale_ = 1000.0;
  double feed_scale_ = 1.0;
  double e_scale_ = 100000.0;
  double filament_area_mm2_ = 1.0;

  MachinePoint pos_;
  bool pos_known_ = false;
  std::int64_t feed_q_ = kUnset;
  std::int64_t width_q_ = kUnset;
  float last_width_seen_ = std::numeric_limits<float>::quiet_NaN();
  PathKind current_type_ = PathKind::Travel;
  bool process_on_state_ = false;
  double e_exact_ = 0.0;     ///< cumulative filament, exact, mm
  std::int64_t e_q_ = 0;     ///< cumulative filament as written, in E units
  bool retracted_ = false;
};

}  // namespace

double bead_area_mm2(double width_mm, double height_mm, BeadArea shape) {
  if (!(width_mm > 0.0) || !(height_mm > 0.0)) return 0.0;
  if (shape == BeadArea::Rectangle) return width_mm * height_mm;
  if (width_mm < height_mm) return kPi * width_mm * height_mm * 0.25;
  return (width_mm - height_mm) * height_mm + kPi * 0.25 * height_mm * height_mm;
}

void append_fixed_fast(std::string& out, double value, int decimals) {
  if (decimals < 0 || decimals > kMaxDecimals) {
    append_fixed(out, value, decimals);
    return;
  }
  char buf[48];
  char* end = write_fixed(buf, quantize(value, static_cast<double>(kPow10[decimals])), decimals);
  out.append(buf, end);
}

void write_gcode(const Toolpaths& toolpaths, const GcodeOptions& options, std::ostream& out) {
  Writer writer(toolpaths, options, out);
  writer.run();
  if (!out) throw InputError("gcode", "", "writing the G-code stream failed");
}

void write_gcode_file(const Toolpaths& toolpaths, const GcodeOptions& options,
                      const std::filesystem::path& path) {
  AtomicFile file(path, true);
  write_gcode(toolpaths, options, file.stream());
  file.commit();
}

std::string gcode_to_string(const Toolpaths& toolpaths, const GcodeOptions& options) {
  std::ostringstream os;
  write_gcode(toolpaths, options, os);
  return std::move(os).str();
}

}  // namespace vgrade::io

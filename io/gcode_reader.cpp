#include "io/gcode_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/error.hpp"
#include "core/atomic_file.hpp"
#include "io/gcode_dialect.hpp"

namespace vgrade::io {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
char upper(char c) { return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c; }

struct Word {
  char letters[9] = {};
  std::size_t size = 0;
  double value = 0.0;
  std::string_view name() const { return {letters, size}; }
};

class Parser {
 public:
  Parser(const GcodeReadOptions& options, const std::string& source)
      : opt_(options), source_(source) {
    modal_.fill(kNaN);
  }

  GcodeProgram finish() {
    program_.relative_extrusion = relative_e_;
    return std::move(program_);
  }

  void parse(std::string_view text) {
    std::size_t begin = 0;
    while (begin < text.size()) {
      std::size_t end = text.find('\n', begin);
      if (end == std::string_view::npos) end = text.size();
      ++line_;
      parse_line(text.substr(begin, end - begin));
      begin = end + 1;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(source_, "line " + std::to_string(line_), message);
  }

  GcodeLayer& current() {
    return program_.layers.empty() ? program_.prelude : program_.layers.back();
  }

  double number(std::string_view s) const {
    double v = 0.0;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    auto res = std::from_chars(s.data(), s.data() + s.size(), v);
    if (res.ec != std::errc() || res.ptr != s.data() + s.size())
      fail("not a number: '" + std::string(s) + "'");
    return v;
  }

  /// Opens a new layer unless the current one is still empty and has not seen this marker
  /// (`;LAYER_CHANGE` and `;LAYER:n` written together describe one layer).
  void layer_marker(unsigned bit) {
    const bool merge = !program_.layers.empty() && program_.layers.back().moves.empty() &&
                       !(markers_ & bit);
    if (!merge) {
      program_.layers.emplace_back();
      program_.layers.back().line = line_;
      markers_ = 0;
    }
    markers_ |= bit;
  }

  void parse_comment(std::string_view c) {
    c = trim(c);
    if (c == "LAYER_CHANGE") {
      layer_marker(1u);
    } else if (starts_with(c, "LAYER_COUNT:")) {
      program_.declared_layer_count = static_cast<int>(number(trim(c.substr(12))));
    } else if (starts_with(c, "LAYER:")) {
      layer_marker(2u);
      program_.layers.back().index = static_cast<int>(number(trim(c.substr(6))));
    } else if (starts_with(c, "Z:")) {
      if (!program_.layers.empty()) program_.layers.back().z_mm = number(trim(c.substr(2)));
    } else if (starts_with(c, "HEIGHT:")) {
      if (!program_.layers.empty()) program_.layers.back().height_mm = number(trim(c.substr(7)));
    } else if (starts_with(c, "WIDTH:")) {
      width_ = static_cast<float>(number(trim(c.substr(6))));
    } else if (starts_with(c, "TYPE:")) {
      kind_ = path_kind_from_type_comment(trim(c.substr(5))).value_or(PathKind::Travel);
    }
  }

  static bool matches_code(std::string_view code, const std::vector<std::string>& codes) {
    for (const std::string& k : codes)
      if (code == k || (starts_with(code, k) && code.size() > k.size() && code[k.size()] == ' '))
        return true;
    return false;
  }

  void tokenize(std::string_view code) {
    words_.clear();
    std::size_t i = 0;
    while (i < code.size()) {
      const char c = code[i];
      if (c == ' ' || c == '\t') {
        ++i;
        continue;
      }
      if (!is_letter(c)) fail("expected a word letter at '" + std::string(code.substr(i)) + "'");
      Word w;
      while (i < code.size() && is_letter(code[i])) {
        if (w.size < 8) w.letters[w.size] = upper(code[i]);
        ++w.size;
        ++i;
      }
      if (w.size > 8) fail("word longer than 8 letters");
      const std::size_t start = i;
      while (i < code.size() &&
             ((code[i] >= '0' && code[i] <= '9') || code[i] == '.' || code[i] == '-' ||
              code[i] == '+'))
        ++i;
      if (start == i) fail("word '" + std::string(w.name()) + "' has no value");
      w.value = number(code.substr(start, i - start));
      words_.push_back(w);
    }
  }

  int word_slot(std::string_view name) {
    for (std::size_t k = 0; k < program_.words.size(); ++k)
      if (program_.words[k] == name) return static_cast<int>(k);
    if (program_.words.size() >= kMaxGcodeWords) return -1;
    program_.words.emplace_back(name);
    return static_cast<int>(program_.words.size() - 1);
  }

  void motion(bool rapid) {
    GcodeMove m;
    m.start = pos_;
    m.rapid = rapid;
    m.line = line_;
    Vec3 target = pos_;
    bool has_e = false;
    double e = 0.0;
    for (std::size_t k = 1; k < words_.size(); ++k) {
      const Word& w = words_[k];
      const std::string_view n = w.name();
      if (n == "X") {
        target.x = relative_xyz_ ? target.x + w.value : w.value;
      } else if (n == "Y") {
        target.y = relative_xyz_ ? target.y + w.value : w.value;
      } else if (n == "Z") {
        target.z = relative_xyz_ ? target.z + w.value : w.value;
      } else if (n == "F") {
        feed_ = w.value;
      } else if (n == "E") {
        has_e = true;
        e = w.value;
      } else {
        const int slot = word_slot(n);
        if (slot < 0) {
          ++program_.ignored_words;
          continue;
        }
        modal_[static_cast<std::size_t>(slot)] = w.value;
        m.present |= 1u << slot;
      }
    }
    if (has_e) {
      if (relative_e_ || relative_xyz_) {
        m.e_delta_mm = e;
        e_pos_ += e;
      } else {
        m.e_delta_mm = e - e_pos_;
        e_pos_ = e;
      }
    }
    m.end = target;
    m.feed_mm_min = feed_;
    m.width_mm = width_;
    m.kind = kind_;
    m.process_on = process_on_;
    m.values = modal_;
    m.deposition = !rapid && !(target == pos_) && (process_on_ || m.e_delta_mm > 0.0);
    pos_ = target;
    current().moves.push_back(m);
  }

  void set_position() {
    for (std::size_t k = 1; k < words_.size(); ++k) {
      const Word& w = words_[k];
      const std::string_view n = w.name();
      if (n == "X") pos_.x = w.value;
      else if (n == "Y") pos_.y = w.value;
      else if (n == "Z") pos_.z = w.value;
      else if (n == "E") e_pos_ = w.value;
    }
    if (words_.size() == 1) {
      pos_ = {};
      e_pos_ = 0.0;
    }
  }

  void home() {
    bool any = false;
    for (std::size_t k = 1; k < words_.size(); ++k) {
      const std::string_view n = words_[k].name();
      if (n == "X") pos_.x = 0.0, any = true;
      if (n == "Y") pos_.y = 0.0, any = true;
      if (n == "Z") pos_.z = 0.0, any = true;
    }
    if (!any) pos_ = {};
  }

  void parse_line(std::string_view raw) {
    std::string_view s = trim(raw);
    if (s.empty()) return;
    if (s.front() == ';') {
      parse_comment(s.substr(1));
      return;
    }
    std::string_view code = s.substr(0, s.find(';'));
    std::string stripped;
    if (code.find('(') != std::string_view::npos) {
      // CNC-style (parenthesised) comments.
      int depth = 0;
      for (char c : code) {
        if (c == '(') ++depth;
        else if (c == ')') depth = std::max(0, depth - 1);
        else if (depth == 0) stripped.push_back(c);
      }
      code = stripped;
    }
    code = trim(code);
    if (code.empty()) return;
    if (matches_code(code, opt_.process_off_codes)) {
      process_on_ = false;
      return;
    }
    if (matches_code(code, opt_.process_on_codes)) {
      process_on_ = true;
      return;
    }
    tokenize(code);
    if (words_.empty()) return;
    const Word& cmd = words_.front();
    const std::string_view letter = cmd.name();
    const double v = cmd.value;
    if (letter == "G") {
      if (v == 0.0 || v == 1.0) motion(v == 0.0);
      else if (v == 90.0) relative_xyz_ = false;
      else if (v == 91.0) relative_xyz_ = true;
      else if (v == 92.0) set_position();
      else if (v == 28.0) home();
      else if (v == 20.0) fail("G20 (inch units) is not supported");
    } else if (letter == "M") {
      if (v == 82.0) relative_e_ = false;
      else if (v == 83.0) relative_e_ = true;
    }
  }

  const GcodeReadOptions& opt_;
  const std::string& source_;
  GcodeProgram program_;
  std::vector<Word> words_;
  std::array<double, kMaxGcodeWords> modal_{};
  std::uint32_t line_ = 0;
  unsigned markers_ = 0;
  Vec3 pos_{};
  double e_pos_ = 0.0;
  double feed_ = kNaN;
  float width_ = std::numeric_limits<float>::quiet_NaN();
  PathKind kind_ = PathKind::Travel;
  bool process_on_ = false;
  bool relative_e_ = false;
  bool relative_xyz_ = false;
};

template <typename F>
void for_each_move(const GcodeProgram& program, F&& f) {
  for (const GcodeLayer& layer : program.layers)
    for (const GcodeMove& m : layer.moves) f(m);
}

}  // namespace

int GcodeProgram::word_index(std::string_view word) const {
  for (std::size_t k = 0; k < words.size(); ++k)
    if (words[k] == word) return static_cast<int>(k);
  return -1;
}

GcodeProgram parse_gcode(std::string_view text, const GcodeReadOptions& options,
                         const std::string& source) {
  Parser parser(options, source);
  parser.parse(text);
  return parser.finish();
}

GcodeProgram read_gcode_file(const std::filesystem::path& path,
                             const GcodeReadOptions& options) {
  const std::string text = read_file(path);
  return parse_gcode(text, options, path.string());
}

std::size_t layer_count(const GcodeProgram& program) { return program.layers.size(); }

std::size_t deposition_move_count(const GcodeProgram& program) {
  std::size_t n = 0;
  for_each_move(program, [&](const GcodeMove& m) { n += m.deposition ? 1 : 0; });
  return n;
}

std::size_t travel_move_count(const GcodeProgram& program) {
  std::size_t n = 0;
  for_each_move(program, [&](const GcodeMove& m) {
    n += (!m.deposition && m.length_mm() > 0.0) ? 1 : 0;
  });
  return n;
}

double deposition_length_mm(const GcodeProgram& program) {
  double total = 0.0;
  for_each_move(program, [&](const GcodeMove& m) {
    if (m.deposition) total += m.length_mm();
  });
  return total;
}

double travel_length_mm(const GcodeProgram& program) {
  double total = 0.0;
  for_each_move(program, [&](const GcodeMove& m) {
    if (!m.deposition) total += m.length_mm();
  });
  return total;
}

double net_extrusion_mm(const GcodeProgram& program) {
  double total = 0.0;
  for_each_move(program, [&](const GcodeMove& m) { total += m.e_delta_mm; });
  return total;
}

double deposition_extrusion_mm(const GcodeProgram& program) {
  double total = 0.0;
  for_each_move(program, [&](const GcodeMove& m) {
    if (m.deposition) total += m.e_delta_mm;
  });
  return total;
}

std::vector<double> word_values(const GcodeProgram& program, std::string_view word) {
  std::vector<double> values;
  const int w = program.word_index(word);
  if (w < 0) return values;
  for_each_move(program, [&](const GcodeMove& m) {
    if (m.deposition) values.push_back(m.values[static_cast<std::size_t>(w)]);
  });
  return values;
}

WordRange word_range(const GcodeProgram& program, std::string_view word) {
  WordRange r;
  for (double v : word_values(program, word)) {
    if (std::isnan(v)) continue;
    r.min = r.count == 0 ? v : std::min(r.min, v);
    r.max = r.count == 0 ? v : std::max(r.max, v);
    ++r.count;
  }
  return r;
}

}  // namespace vgrade::io

// The job file's pre-scan, before nlohmann builds the document.
#include <set>
#include <utility>

#include "core/error.hpp"
#include "io/job_file_impl.hpp"
#include "io/json_limits.hpp"

namespace vgrade::io::job_file_impl {

std::string line_column_text(std::string_view text, std::size_t offset) {
  return json_line_column(text, offset);
}

PositionMap prescan(std::string_view text, const std::string& source, int max_depth,
                    std::size_t max_object_keys) {
  constexpr std::size_t kMaxPositions = 200000;  // beyond this, errors name no line
  struct Frame {
    bool object = false;
    std::set<std::string> keys;
    std::string key;
    long index = 0;
    bool element_seen = false;  // arrays: the current element's first character was recorded
  };
  PositionMap positions;
  std::vector<Frame> stack;
  auto path_of = [&](std::size_t frames) {
    std::string p;
    for (std::size_t f = 0; f < frames; ++f) {
      if (stack[f].object) {
        if (!p.empty()) p += '.';
        p += stack[f].key;
      } else {
        // Appended piece by piece: "[" + std::to_string(...) makes GCC 12 warn (-Wrestrict).
        p += '[';
        p += std::to_string(stack[f].index);
        p += ']';
      }
    }
    return p;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    if (!stack.empty() && !stack.back().object && !stack.back().element_seen && c != ',' &&
        c != ']') {
      stack.back().element_seen = true;
      if (positions.size() < kMaxPositions) positions.emplace(path_of(stack.size()), i);
    }
    if (c == '"') {
      const std::size_t start = i + 1;
      std::size_t j = start;
      while (j < text.size() && text[j] != '"') j += (text[j] == '\\') ? 2 : 1;
      if (j >= text.size()) return positions;  // unterminated: nlohmann reports it
      std::string s(text.substr(start, j - start));
      std::size_t k = j + 1;
      while (k < text.size() &&
             (text[k] == ' ' || text[k] == '\t' || text[k] == '\n' || text[k] == '\r'))
        ++k;
      if (!stack.empty() && stack.back().object && k < text.size() && text[k] == ':') {
        Frame& top = stack.back();
        if (top.keys.size() >= max_object_keys) {
          top.key.clear();
          const std::string object = path_of(stack.size() - 1);
          throw InputError(source, object,
                           std::string(object.empty() ? "the top-level object" : "this object") +
                               " has more than " + std::to_string(max_object_keys) +
                               " keys; no object of a job has that many (" +
                               line_column_text(text, i) + ")");
        }
        top.key = s;
        if (!top.keys.insert(s).second)
          throw InputError(
              source, path_of(stack.size()),
              "key appears twice in the same object (" + line_column_text(text, i) + ")");
        if (positions.size() < kMaxPositions) positions.emplace(path_of(stack.size()), i);
      }
      i = j;
    } else if (c == '{' || c == '[') {
      if (static_cast<int>(stack.size()) >= max_depth)
        throw InputError(source, line_column_text(text, i),
                         "nesting deeper than " + std::to_string(max_depth) + " levels");
      Frame f;
      f.object = (c == '{');
      stack.push_back(std::move(f));
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      if (!stack.empty() && !stack.back().object) {
        ++stack.back().index;
        stack.back().element_seen = false;
      }
    }
  }
  return positions;
}

}  // namespace vgrade::io::job_file_impl

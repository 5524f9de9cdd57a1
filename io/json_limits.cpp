#include "io/json_limits.hpp"

#include <set>
#include <vector>

#include "core/error.hpp"

namespace vgrade::io {

std::string json_line_column(std::string_view text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

template <typename JsonT>
JsonT parse_json_limited(std::string_view text, const std::string& source,
                         const JsonLimits& limits) {
  // Per open container: an object's keys so far (unescaped, as nlohmann hands them over) and
  // the current one; an array's current element index. Both for the path in messages.
  struct Open {
    bool object = false;
    std::set<std::string> keys;
    std::string last;
    std::size_t index = 0;
  };
  std::vector<Open> open;
  const auto path = [&open] {
    std::string p;
    for (const Open& o : open) {
      if (o.object) {
        if (o.last.empty()) break;
        if (!p.empty()) p += '.';
        p += o.last;
      } else {
        p += '[';
        p += std::to_string(o.index);
        p += ']';
      }
    }
    return p;
  };
  const auto fail = [&](const std::string& message) {
    const std::string p = path();
    throw InputError(source, p, message + (limits.place ? limits.place(p) : std::string()));
  };
  // An element of the enclosing array is complete.
  const auto next_element = [&open] {
    if (!open.empty() && !open.back().object) ++open.back().index;
  };
  typename JsonT::parser_callback_t check = [&](int depth, nlohmann::detail::parse_event_t event,
                                                JsonT& parsed) {
    using E = nlohmann::detail::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        if (depth >= limits.max_depth)
          fail("nesting deeper than " + std::to_string(limits.max_depth) + " levels");
        open.push_back({event == E::object_start, {}, {}, 0});
        break;
      case E::object_end:
      case E::array_end:
        if (!open.empty()) open.pop_back();
        next_element();
        break;
      case E::key: {
        Open& o = open.back();
        std::string key = parsed.template get<std::string>();
        if (o.keys.size() >= limits.max_object_keys) {
          o.last.clear();
          fail("more than " + std::to_string(limits.max_object_keys) +
               " keys in one object (no object of this file needs that many)");
        }
        const bool fresh = o.keys.insert(key).second;
        o.last = std::move(key);
        if (!fresh)
          fail("key given twice in one object (\"" + o.last +
               "\", compared after unescaping: the last value would win)");
        break;
      }
      case E::value:
        next_element();
        break;
    }
    return true;
  };
  JsonT root;
  try {
    root = JsonT::parse(text.begin(), text.end(), check);
  } catch (const typename JsonT::parse_error& e) {
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line L, column C: ...".
    const std::string what = e.what();
    const std::size_t colon = what.find(": ", what.find("column"));
    const std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    const std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
    throw InputError(source, json_line_column(text, offset), "JSON syntax error: " + detail);
  } catch (const typename JsonT::exception& e) {
    // E.g. out_of_range.406 "number overflow parsing '1e999'" (no position is given).
    const std::string what = e.what();
    const std::size_t close = what.find("] ");
    throw InputError(source, "",
                     "JSON error: " + (close == std::string::npos ? what : what.substr(close + 2)));
  }
  // nlohmann's lexer takes a NUL byte for the end of the text, so whatever follows one was
  // never looked at. A NUL before the value's end is a syntax error above; one after it is
  // the only way past nlohmann's check that nothing but whitespace follows the value.
  if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos)
    throw InputError(source, json_line_column(text, nul),
                     "only whitespace may follow the JSON value; found a NUL byte (byte offset " +
                         std::to_string(nul) + ")");
  return root;
}

template nlohmann::json parse_json_limited<nlohmann::json>(std::string_view, const std::string&,
                                                           const JsonLimits&);
template nlohmann::ordered_json parse_json_limited<nlohmann::ordered_json>(std::string_view,
                                                                           const std::string&,
                                                                           const JsonLimits&);

}  // namespace vgrade::io

#include "io/json_limits.hpp"

#include <set>
#include <vector>

#include "core/error.hpp"

namespace vgrade::io {

template <typename JsonT>
JsonT parse_json_limited(std::string_view text, const std::string& source, int max_depth) {
  // Per open object: its keys so far and the last one (for the path in messages).
  struct Open {
    bool object = false;
    std::set<std::string> keys;
    std::string last;
  };
  std::vector<Open> open;
  const auto path = [&open] {
    std::string p;
    for (const Open& o : open)
      if (o.object && !o.last.empty()) p += (p.empty() ? "" : ".") + o.last;
    return p;
  };
  typename JsonT::parser_callback_t check = [&](int depth, nlohmann::detail::parse_event_t event,
                                                JsonT& parsed) {
    using E = nlohmann::detail::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        if (depth >= max_depth)
          throw InputError(source, path(),
                           "nesting deeper than " + std::to_string(max_depth) + " levels");
        open.push_back({event == E::object_start, {}, {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!open.empty()) open.pop_back();
        break;
      case E::key: {
        Open& o = open.back();
        const std::string key = parsed.template get<std::string>();
        if (!o.keys.insert(key).second) {
          o.last = key;
          throw InputError(source, path(), "key given twice in one object");
        }
        o.last = key;
        break;
      }
      case E::value:
        break;
    }
    return true;
  };
  try {
    return JsonT::parse(text.begin(), text.end(), check);
  } catch (const typename JsonT::parse_error& e) {
    throw InputError(source, "", std::string("JSON syntax error: ") + e.what());
  } catch (const typename JsonT::exception& e) {
    std::string what = e.what();
    const std::size_t close = what.find("] ");
    throw InputError(source, "",
                     "JSON error: " + (close == std::string::npos ? what : what.substr(close + 2)));
  }
}

template nlohmann::json parse_json_limited<nlohmann::json>(std::string_view, const std::string&,
                                                           int);
template nlohmann::ordered_json parse_json_limited<nlohmann::ordered_json>(std::string_view,
                                                                           const std::string&,
                                                                           int);

}  // namespace vgrade::io

#include "common/json.hpp"

#include <algorithm>
#include <set>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"

namespace dtmr {
namespace {

using nlohmann::json;

// Follows the parser's events to know, at every key, the path of the object it belongs to and the
// keys that object already has. nlohmann's callback sees each key as it is read, before the value.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& file) : file_(file) {}
  // nlohmann stores the callback in a std::function, which copies it; a copy refers to the same
  // file name, which outlives the one parse it is used for. Never assigned.
  DuplicateKeyCheck(const DuplicateKeyCheck&) = default;
  DuplicateKeyCheck& operator=(const DuplicateKeyCheck&) = delete;

  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        frames_.push_back({true, {}, "", 0});
        break;
      case json::parse_event_t::array_start:
        frames_.push_back({false, {}, "", 0});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) {
          throw InputError(file_, 0, Path(), "duplicate key (each key may occur once per object)");
        }
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        ElementDone();
        break;
      case json::parse_event_t::value:
        ElementDone();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;    // the key being read (objects)
    std::size_t index;  // the element being read (arrays)
  };

  void ElementDone() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }

  std::string Path() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.object) {
        if (!path.empty()) path.push_back('.');
        path.append(f.key);
      } else {  // appended piecewise: GCC 12 warns (-Wrestrict) on "[" + std::to_string(...)
        path.push_back('[');
        path.append(std::to_string(f.index));
        path.push_back(']');
      }
    }
    return path;
  }

  const std::string& file_;
  std::vector<Frame> frames_;
};

}  // namespace

json ParseJsonStrict(const std::string& text, const std::string& file) {
  try {
    return json::parse(text, DuplicateKeyCheck(file));
  } catch (const json::parse_error& e) {
    // Byte offset -> line for the message.
    const std::size_t at = std::min<std::size_t>(e.byte, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
    throw InputError(file, line, "", std::string("not valid JSON: ") + e.what());
  } catch (const json::exception& e) {  // out_of_range (1e400), type errors in the callback, ...
    throw InputError(file, 0, "", std::string("not valid JSON: ") + e.what());
  }
}

json ReadJsonFile(const std::filesystem::path& path) {
  return ParseJsonStrict(ReadFileToString(path), path.string());
}

}  // namespace dtmr

#pragma once
// Strict JSON reading for every JSON file the toolkit reads (tree.json, bounds.json,
// manifest.json, ...). nlohmann-json by default keeps the last of two equal keys and throws
// several exception types (a number like 1e400 is json::out_of_range, not json::parse_error);
// these helpers turn every problem into an InputError naming the file, and refuse a duplicate key
// with its path ("pairs[3].sigma_x").
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace dtmr {

// Parses `text` as one JSON document; `file` is used only in messages. Throws InputError on a
// syntax error (with the line), an out-of-range number, or a key that occurs twice in one object.
nlohmann::json ParseJsonStrict(const std::string& text, const std::string& file);

// Reads and parses a whole file with ParseJsonStrict; InputError if it cannot be read.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

}  // namespace dtmr

#pragma once
// Reading a JSON file, written once (private to the engine's libraries): open, parse, and a
// DataError naming the file on any failure (never a nlohmann exception or a silent default).
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

#include "turbojav/errors.hpp"

namespace turbojav::detail {

/// @brief The parsed content of a JSON file.
/// @param require_object true: anything but a JSON object at the top is a DataError
/// @throws DataError(path): "cannot open file for reading", "invalid JSON: <parser message>"
/// (parse errors, and numbers out of range such as 1e999), "expected a JSON object"
inline nlohmann::json read_json_file(const std::string& path, bool require_object = true) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "cannot open file for reading");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error; out_of_range for 1e999
    throw DataError(path, 0, std::string("invalid JSON: ") + e.what());
  }
  if (require_object && !j.is_object()) throw DataError(path, 0, "expected a JSON object");
  return j;
}

}  // namespace turbojav::detail

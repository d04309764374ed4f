#pragma once
// CSV cell helpers shared by the readers of src/ (private to turbojav_sim): whitespace trim,
// comma split keeping empty cells, strict finite-number parse, the header line.
#include <charconv>
#include <cmath>
#include <istream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "turbojav/errors.hpp"

namespace turbojav::detail {

inline std::string trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

/// Cells of one line, each trimmed; a trailing comma gives a last empty cell.
inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// The whole cell as a finite number (a leading '+' allowed); false otherwise.
inline bool parse_finite_double(const std::string& c, double& v) {
  const char* b = c.data();
  const char* e = c.data() + c.size();
  if (!c.empty() && *b == '+') ++b;
  auto res = std::from_chars(b, e, v);
  return !c.empty() && res.ec == std::errc() && res.ptr == e && std::isfinite(v);
}

/// The cells of the first non-blank line (the header); ln counts the lines read.
/// @throws DataError(path, 0, "empty file, expected a CSV header line") if there is none
inline std::vector<std::string> read_csv_header(std::istream& in, const std::string& path,
                                                long& ln) {
  std::string line;
  while (std::getline(in, line)) {
    ++ln;
    if (!trim(line).empty()) break;
  }
  if (trim(line).empty()) throw DataError(path, 0, "empty file, expected a CSV header line");
  return split_csv_line(trim(line));
}

}  // namespace turbojav::detail

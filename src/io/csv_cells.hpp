#pragma once
// CSV cell helpers shared by the readers of src/ (private to turbojav_sim): whitespace trim,
// comma split keeping empty cells, strict finite-number parse.
#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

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

}  // namespace turbojav::detail

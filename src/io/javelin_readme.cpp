// Table 1 of a campaign README (io.hpp: read_javelin_readme): values read with their units and
// converted to SI, or a DataError naming the file and line. A campaign's javelin.json is the
// preferred source; this reader is the fallback for campaigns that state the javelin only in
// their README (the bundled data/campaign does).
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "io/csv_cells.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {
namespace {

using detail::trim;

enum Quantity { kLength, kMass, kDiameter, kArea, kCom, kInertia, kNumQuantities };

constexpr const char* kQuantityName[kNumQuantities] = {"length",
                                                       "mass",
                                                       "diameter",
                                                       "reference cross-section",
                                                       "centre of mass from the tip",
                                                       "pitch moment of inertia"};
// Dimension of each quantity: exponents of mass and length.
constexpr int kMassExp[kNumQuantities] = {0, 1, 0, 0, 0, 1};
constexpr int kLengthExp[kNumQuantities] = {1, 0, 1, 2, 1, 2};
constexpr const char* kSiUnit[kNumQuantities] = {"m", "kg", "m", "m^2", "m", "kg m^2"};

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }
bool contains(const std::string& s, const char* p) { return s.find(p) != std::string::npos; }

// The quantity a first cell names, or -1. Order matters: "pitch moment of inertia about the
// centre of mass" names the inertia, not the centre of mass.
int quantity_of(const std::string& cell) {
  const std::string k = lower(trim(cell));
  if (contains(k, "inertia")) return kInertia;
  if (contains(k, "cross-section") || contains(k, "cross section") || starts_with(k, "area") ||
      contains(k, "reference area"))
    return kArea;
  if (contains(k, "centre of mass") || contains(k, "center of mass")) return kCom;
  if (starts_with(k, "length")) return kLength;
  if (starts_with(k, "mass")) return kMass;
  if (starts_with(k, "diameter")) return kDiameter;
  return -1;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
}

// SI factor and dimension of a unit such as "kg m^2", "g cm²", "kg·m2", "mm". false if any part
// is not one of kg, g, m, cm, mm with an optional integer exponent.
bool parse_unit(std::string u, double& factor, int& mass_exp, int& length_exp) {
  replace_all(u, "\xC2\xB2", "^2");     // superscript two
  replace_all(u, "\xC2\xB3", "^3");     // superscript three
  replace_all(u, "\xC2\xB7", " ");      // middle dot
  replace_all(u, "\xE2\x8B\x85", " ");  // dot operator
  replace_all(u, "*", " ");
  factor = 1.0;
  mass_exp = length_exp = 0;
  std::istringstream is(u);
  std::string tok;
  bool any = false;
  while (is >> tok) {
    size_t i = 0;
    while (i < tok.size()) {
      struct Symbol {
        const char* name;
        double si;
        bool is_mass;
      };
      static constexpr Symbol kSymbols[] = {{"kg", 1.0, true},
                                            {"mm", 1e-3, false},
                                            {"cm", 1e-2, false},
                                            {"g", 1e-3, true},
                                            {"m", 1.0, false}};
      const Symbol* hit = nullptr;
      for (const auto& s : kSymbols)
        if (tok.compare(i, std::char_traits<char>::length(s.name), s.name) == 0) {
          hit = &s;
          break;
        }
      if (!hit) return false;
      i += std::char_traits<char>::length(hit->name);
      int e = 1;
      if (i < tok.size() &&
          (tok[i] == '^' || std::isdigit(static_cast<unsigned char>(tok[i])) || tok[i] == '-')) {
        if (tok[i] == '^') ++i;
        const char* b = tok.data() + i;
        const auto r = std::from_chars(b, tok.data() + tok.size(), e);
        if (r.ec != std::errc() || e == 0) return false;
        i += static_cast<size_t>(r.ptr - b);
      }
      factor *= std::pow(hit->si, e);
      (hit->is_mass ? mass_exp : length_exp) += e;
      any = true;
    }
  }
  return any;
}

std::vector<std::string> table_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string t = trim(line);
  if (t.empty() || t.front() != '|') return cells;
  t = t.substr(1);
  if (!t.empty() && t.back() == '|') t.pop_back();
  std::string cell;
  std::istringstream is(t);
  while (std::getline(is, cell, '|')) cells.push_back(trim(cell));
  return cells;
}

// "0.307 kg" -> value in SI. @throws DataError
double read_value(const std::string& path, long line, Quantity q, const std::string& cell) {
  const std::string what = std::string(kQuantityName[q]) + " = '" + cell + "'";
  const char* b = cell.data();
  const char* e = cell.data() + cell.size();
  if (b != e && *b == '+') ++b;
  double v = 0.0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || !std::isfinite(v))
    throw DataError(path, line, what + ": need a number followed by its unit, e.g. '0.307 kg'");
  const std::string unit = trim(std::string(r.ptr, e));
  if (unit.empty())
    throw DataError(path, line, what + ": no unit (need e.g. '" + kSiUnit[q] + "')");
  double f = 0.0;
  int me = 0, le = 0;
  if (!parse_unit(unit, f, me, le))
    throw DataError(path, line,
                    what + ": unknown unit '" + unit +
                        "' (known: kg, g, m, cm, mm with powers, e.g. kg m^2, g cm^2)");
  if (me != kMassExp[q] || le != kLengthExp[q])
    throw DataError(path, line,
                    what + ": unit '" + unit + "' is not a " +
                        (kMassExp[q] ? (kLengthExp[q] ? "moment of inertia" : "mass")
                                     : (kLengthExp[q] == 2 ? "area" : "length")) +
                        " (need e.g. '" + kSiUnit[q] + "')");
  return v * f;
}

}  // namespace

std::string JavelinReadme::warning() const {
  return "javelin from " + path + ":" + std::to_string(first_line) + "-" +
         std::to_string(last_line) +
         " (Table 1 of the README, units converted); a javelin.json in the campaign folder is "
         "preferred (keys length_m, mass_kg, diameter_m, area_m2, com_from_tip_m, inertia_kgm2)";
}

std::optional<JavelinReadme> read_javelin_readme(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  double value[kNumQuantities] = {};
  long at[kNumQuantities] = {};
  JavelinReadme out;
  out.path = path;
  std::string line;
  long ln = 0;
  bool in_table = false;  // inside the first table that names a quantity
  bool done = false;
  while (!done && std::getline(in, line)) {
    ++ln;
    const auto cells = table_cells(line);
    if (cells.empty()) {
      done = in_table;  // that table ended
      continue;
    }
    const int q = cells.size() >= 2 ? quantity_of(cells[0]) : -1;
    if (q < 0) continue;
    in_table = true;
    if (at[q] > 0)
      throw DataError(
          path, ln,
          std::string(kQuantityName[q]) + " given twice (also line " + std::to_string(at[q]) + ")");
    value[q] = read_value(path, ln, static_cast<Quantity>(q), cells[1]);
    at[q] = ln;
    if (out.first_line == 0) out.first_line = ln;
    out.last_line = ln;
  }
  if (!in_table) return std::nullopt;
  std::string missing;
  for (int q = 0; q < kNumQuantities; ++q)
    if (at[q] == 0) missing += (missing.empty() ? "" : ", ") + std::string(kQuantityName[q]);
  if (!missing.empty())
    throw DataError(path, out.first_line,
                    "the javelin table lacks " + missing +
                        " (need all six: length, mass, diameter, reference cross-section, centre "
                        "of mass from the tip, pitch moment of inertia; or a javelin.json)");
  JavelinModel& j = out.javelin;
  j.length_m = value[kLength];
  j.mass_kg = value[kMass];
  j.diameter_m = value[kDiameter];
  j.area_m2 = value[kArea];
  j.com_from_tip_m = value[kCom];
  j.inertia_kgm2 = value[kInertia];
  try {
    j.validate();
  } catch (const InvalidInput& e) {
    throw DataError(path, out.first_line, std::string("the javelin table: ") + e.what());
  }
  return out;
}

}  // namespace turbojav

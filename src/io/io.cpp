// CSV, JSON and atomic-output helpers at the edge of the engine.
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

#include "common/json_file.hpp"
#include "csv_cells.hpp"
#include "turbojav/data_dir.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {
using detail::split_csv_line;
using detail::trim;

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  std::string have;
  for (auto& h : header) have += (have.empty() ? "" : ",") + h;
  throw DataError(path, 1, "missing column '" + name + "' (header is: " + have + ")");
}

bool CsvTable::has_column(const std::string& name) const {
  for (auto& h : header)
    if (h == name) return true;
  return false;
}

std::vector<double> CsvTable::col(const std::string& name) const {
  const int c = column(name);
  std::vector<double> v;
  v.reserve(rows.size());
  for (auto& r : rows) v.push_back(r[c]);
  return v;
}

CsvTable read_csv(const std::string& path, const std::vector<std::string>& required) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "cannot open file for reading");
  CsvTable t;
  t.path = path;
  long ln = 0;
  t.header = detail::read_csv_header(in, path, ln);
  std::string line;
  for (size_t i = 0; i < t.header.size(); ++i) {
    if (t.header[i].empty()) throw DataError(path, ln, "empty column name in header");
    for (size_t j = 0; j < i; ++j)
      if (t.header[i] == t.header[j])
        throw DataError(path, ln, "duplicate column '" + t.header[i] + "' in header");
  }
  for (auto& r : required) (void)t.column(r);
  while (std::getline(in, line)) {
    ++ln;
    const std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    auto cells = split_csv_line(tl);
    if (cells.size() != t.header.size())
      throw DataError(path, ln,
                      "expected " + std::to_string(t.header.size()) + " fields, found " +
                          std::to_string(cells.size()));
    std::vector<double> row(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string& c = cells[i];
      double v = 0.0;
      if (!detail::parse_finite_double(c, v))
        throw DataError(path, ln,
                        "field '" + t.header[i] + "' = '" + c + "' is not a finite number");
      row[i] = v;
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(ln);
  }
  if (t.rows.empty()) throw DataError(path, ln, "no data rows after the header");
  return t;
}

AeroTable read_aero_csv(const std::string& path) {
  CsvTable t = read_csv(path, {"alpha_deg", "Cd", "Cl", "Cm"});
  AeroTableData d;
  d.alpha_deg = t.col("alpha_deg");
  d.cd = t.col("Cd");
  d.cl = t.col("Cl");
  d.cm = t.col("Cm");
  for (size_t i = 0; i < d.alpha_deg.size(); ++i) {
    if (d.alpha_deg[i] < 0.0)
      throw DataError(path, t.lines[i],
                      "alpha_deg = " + format_double(d.alpha_deg[i]) +
                          ", need alpha_deg >= 0 (negative angles come from symmetry)");
    if (i > 0 && d.alpha_deg[i] <= d.alpha_deg[i - 1])
      throw DataError(path, t.lines[i],
                      "alpha_deg = " + format_double(d.alpha_deg[i]) +
                          " is not greater than the previous row's (need sorted, no duplicates)");
  }
  const bool re = t.has_column("dCd_dlnRe") || t.has_column("dCl_dlnRe") ||
                  t.has_column("dCm_dlnRe") || t.has_column("Re_ref");
  if (re) {
    d.dcd_dlnre = t.col("dCd_dlnRe");
    d.dcl_dlnre = t.col("dCl_dlnRe");
    d.dcm_dlnre = t.col("dCm_dlnRe");
    auto ref = t.col("Re_ref");
    d.re_ref = ref[0];
    for (size_t i = 0; i < ref.size(); ++i)
      if (ref[i] != d.re_ref || !(ref[i] > 0))
        throw DataError(path, t.lines[i], "Re_ref must be one positive value in every row");
  }
  try {
    return AeroTable(d);
  } catch (const InvalidInput& e) {
    throw DataError(path, 0, e.what());
  }
}

namespace {
nlohmann::json read_json(const std::string& path) { return detail::read_json_file(path); }
double json_number(const nlohmann::json& j, const std::string& path, const char* key, double dflt,
                   bool required) {
  if (!j.contains(key)) {
    if (required) throw DataError(path, 0, std::string("missing key '") + key + "'");
    return dflt;
  }
  if (!j[key].is_number())
    throw DataError(path, 0, std::string("key '") + key + "' must be a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) throw DataError(path, 0, std::string("key '") + key + "' is not finite");
  return v;
}
}  // namespace

JavelinModel read_javelin_json(const std::string& path) {
  const auto j = read_json(path);
  JavelinModel m;
  m.length_m = json_number(j, path, "length_m", m.length_m, false);
  m.mass_kg = json_number(j, path, "mass_kg", m.mass_kg, false);
  m.diameter_m = json_number(j, path, "diameter_m", m.diameter_m, false);
  m.area_m2 = json_number(j, path, "area_m2", m.area_m2, false);
  m.com_from_tip_m = json_number(j, path, "com_from_tip_m", m.com_from_tip_m, false);
  m.inertia_kgm2 = json_number(j, path, "inertia_kgm2", m.inertia_kgm2, false);
  try {
    m.validate();
  } catch (const InvalidInput& e) {
    throw DataError(path, 0, e.what());
  }
  return m;
}

Air read_air_json(const std::string& path) {
  const auto j = read_json(path);
  const double T = json_number(j, path, "temperature_C", 20.0, true);
  const double p = json_number(j, path, "pressure_Pa", 101325.0, true);
  try {
    return make_air(T, p);
  } catch (const InvalidInput& e) {
    throw DataError(path, 0, e.what());
  }
}

std::string default_data_dir() { return data_dir(); }

AeroTable default_aero_table() {
  return read_aero_csv(default_data_dir() + "/aero_coefficients.csv");
}

JavelinModel default_javelin() {
  const std::string p = default_data_dir() + "/javelin.json";
  std::ifstream in(p);
  return in ? read_javelin_json(p) : JavelinModel{};
}

namespace {

// Temporary files being written right now, so that SIGINT/SIGTERM/SIGHUP (default action:
// terminate) do not leave a half-written "<path>.tmp.<pid>.<n>" behind. The handler only uses
// async-signal-safe calls (unlink, sigaction, raise) and lock-free atomics.
constexpr int kTmpSlots = 16;
constexpr size_t kTmpPathMax = 4096;
std::atomic<bool> g_tmp_used[kTmpSlots];
char g_tmp_path[kTmpSlots][kTmpPathMax];
std::atomic<unsigned long> g_tmp_counter{0};

extern "C" void remove_temp_files_and_die(int sig) {
  for (int i = 0; i < kTmpSlots; ++i)
    if (g_tmp_used[i].load()) ::unlink(g_tmp_path[i]);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  raise(sig);
}

// Install the handler for signals whose action is still the default (a program with its own
// handler, e.g. Python's SIGINT, keeps it: it is not killed mid-write, so the rename completes).
// Checked on every write, not once per process: the signal state may change in between (a
// forked child that resets SIGINT to default before writing must get the cleanup too).
void install_temp_cleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
    struct sigaction sa {};
    sa.sa_handler = remove_temp_files_and_die;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, nullptr);
  }
}

/// Registers a temporary path for the signal handler while it exists.
class TempSlot {
 public:
  explicit TempSlot(const std::string& tmp) {
    install_temp_cleanup();
    if (tmp.size() >= kTmpPathMax) return;
    for (int i = 0; i < kTmpSlots; ++i) {
      if (!claimed_[i].exchange(true)) {
        std::memcpy(g_tmp_path[i], tmp.c_str(), tmp.size() + 1);
        g_tmp_used[i].store(true);  // only now: the handler never sees a half-copied path
        slot_ = i;
        return;
      }
    }
  }
  ~TempSlot() {
    if (slot_ < 0) return;
    g_tmp_used[slot_].store(false);
    claimed_[slot_].store(false);
  }
  TempSlot(const TempSlot&) = delete;
  TempSlot& operator=(const TempSlot&) = delete;

 private:
  static inline std::atomic<bool> claimed_[kTmpSlots];
  int slot_ = -1;
};

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(g_tmp_counter.fetch_add(1));
  const TempSlot slot(tmp);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw DataError(path, 0, "cannot open for writing (" + tmp + ")");
    out << content;
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw DataError(path, 0, "write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw DataError(path, 0, "cannot rename temporary file into place");
  }
}

std::string format_double(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[32];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace turbojav

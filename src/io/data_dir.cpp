// The data folder search of data_dir.hpp. The only object with the build's absolute paths
// (the source tree's data/ and the configured install prefix), so that ccache can share every
// other object between checkouts.
#include "turbojav/data_dir.hpp"

#include <unistd.h>

#include <sys/stat.h>
#include <cstdlib>
#include <mutex>

#include "turbojav/errors.hpp"

#ifndef TURBOJAV_SOURCE_DATA_DIR
#define TURBOJAV_SOURCE_DATA_DIR "data"
#endif
#ifndef TURBOJAV_INSTALL_DATA_DIR
#define TURBOJAV_INSTALL_DATA_DIR ""
#endif

namespace turbojav {
namespace {

std::mutex g_mutex;
std::string g_chosen;  // set_data_dir()

bool holds_data(const std::string& dir) {
  struct stat st {};
  return !dir.empty() && stat((dir + "/aero_coefficients.csv").c_str(), &st) == 0 &&
         S_ISREG(st.st_mode);
}

// <dir of the running executable>/../share/turbojav/data, or "" if /proc/self/exe is unreadable.
std::string next_to_program() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return {};
  std::string exe(buf, static_cast<size_t>(n));
  const auto slash = exe.rfind('/');
  if (slash == std::string::npos) return {};
  return exe.substr(0, slash) + "/../share/turbojav/data";
}

}  // namespace

void set_data_dir(const std::string& folder) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_chosen = folder;
}

std::vector<DataDirCandidate> data_dir_candidates() {
  std::vector<DataDirCandidate> c;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    c.push_back({"set_data_dir", g_chosen, !g_chosen.empty()});
  }
  const char* env = std::getenv("TURBOJAV_DATA_DIR");
  const std::string e = env ? env : "";
  c.push_back({"TURBOJAV_DATA_DIR", e, !e.empty()});
  const std::string prog = next_to_program();
  c.push_back({"install (next to the program)", prog, holds_data(prog)});
  const std::string prefix = TURBOJAV_INSTALL_DATA_DIR;
  c.push_back({"install prefix", prefix, holds_data(prefix)});
  const std::string src = TURBOJAV_SOURCE_DATA_DIR;
  c.push_back({"source tree", src, holds_data(src)});
  return c;
}

std::string data_dir() {
  const auto c = data_dir_candidates();
  for (const auto& d : c)
    if (d.usable) return d.path;
  std::string searched;
  for (const auto& d : c)
    if (!d.path.empty()) searched += (searched.empty() ? "" : ", ") + d.path;
  throw DataError("data_dir", 0,
                  "no turbojav data folder (with aero_coefficients.csv) found; searched " +
                      searched +
                      ". Set TURBOJAV_DATA_DIR or call set_data_dir() (Python: "
                      "turbojav_core.set_data_dir)");
}

}  // namespace turbojav

// data_dir.hpp: the data folder's search order (set_data_dir, TURBOJAV_DATA_DIR, installed tree,
// source tree) and its loud failure.
#include <stdlib.h>

#include <optional>
#include <string>

#include "catch.hpp"
#include "temp_dir.hpp"
#include "turbojav/data_dir.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;

namespace {

// Sets TURBOJAV_DATA_DIR (or unsets it for nullopt) and the set_data_dir() choice for one
// scope, and restores both after.
struct DataDirScope {
  std::optional<std::string> saved_env;
  explicit DataDirScope(const std::optional<std::string>& env) {
    if (const char* e = std::getenv("TURBOJAV_DATA_DIR")) saved_env = e;
    if (env)
      ::setenv("TURBOJAV_DATA_DIR", env->c_str(), 1);
    else
      ::unsetenv("TURBOJAV_DATA_DIR");
    set_data_dir("");
  }
  ~DataDirScope() {
    set_data_dir("");
    if (saved_env)
      ::setenv("TURBOJAV_DATA_DIR", saved_env->c_str(), 1);
    else
      ::unsetenv("TURBOJAV_DATA_DIR");
  }
};

}  // namespace

TEST_CASE("data_dir: set_data_dir, then TURBOJAV_DATA_DIR, then the trees", "[unit]") {
  test::TempDir chosen("turbojav_data_chosen");
  DataDirScope scope(std::string("/nonexistent/env/data"));
  // The environment variable is taken as given (an explicit choice, even if it does not exist).
  REQUIRE(data_dir() == "/nonexistent/env/data");
  set_data_dir(chosen.path.string());
  REQUIRE(data_dir() == chosen.path.string());
  REQUIRE(default_data_dir() == chosen.path.string());  // the older name is the same search
  set_data_dir("");
  REQUIRE(data_dir() == "/nonexistent/env/data");

  const auto c = data_dir_candidates();
  REQUIRE(c.size() == 5);
  REQUIRE(c[0].source == "set_data_dir");
  REQUIRE_FALSE(c[0].usable);
  REQUIRE(c[1].source == "TURBOJAV_DATA_DIR");
  REQUIRE(c[1].usable);
  REQUIRE(c[4].source == "source tree");
}

TEST_CASE("data_dir: without a choice the source tree's data/ of this build", "[unit]") {
  DataDirScope scope(std::nullopt);
  const auto c = data_dir_candidates();
  REQUIRE(c[4].path == test::source_data_dir());
  REQUIRE(c[4].usable);  // a build used from its checkout
  // The first usable installed tree or the source tree: either holds the aero table.
  const std::string d = data_dir();
  REQUIRE(d == (c[2].usable ? c[2].path : c[3].usable ? c[3].path : c[4].path));
  REQUIRE_NOTHROW(read_aero_csv(d + "/aero_coefficients.csv"));
}

TEST_CASE("data_dir: a chosen folder without the data fails when read, naming the file", "[unit]") {
  test::TempDir empty("turbojav_data_empty");
  DataDirScope scope(std::nullopt);
  set_data_dir(empty.path.string());
  try {
    (void)default_aero_table();
    FAIL("default_aero_table() read a table from an empty folder");
  } catch (const DataError& e) {
    REQUIRE(std::string(e.what()).find(empty.path.string() + "/aero_coefficients.csv") == 0);
  }
}

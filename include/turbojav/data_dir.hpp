#pragma once
/// @file data_dir.hpp
/// @brief Where the engine finds its bundled data (aero_coefficients.csv, javelin.json,
/// campaign/, footage/): an explicit, documented search, no hidden environment changes.
///
/// data_dir() returns the first of
///   1. the folder given to set_data_dir() (taken as it is, even if it does not exist: an
///      explicit choice is never second-guessed; the read of a missing file then names it);
///   2. the environment variable TURBOJAV_DATA_DIR, if set and not empty (also taken as it is);
///   3. an installed tree's share/turbojav/data: first next to the running program
///      (<dir of the executable>/../share/turbojav/data, so an installed tree may be moved),
///      then under the install prefix configured at build time
///      (CMAKE_INSTALL_PREFIX/share/turbojav/data);
///   4. the source tree's data/ (a build used from its checkout);
/// where 3 and 4 count only if the folder holds aero_coefficients.csv.
/// The Python module calls set_data_dir() with its package's data folder when it was installed
/// by pip and TURBOJAV_DATA_DIR is not set (bindings/module.cpp).
#include <string>
#include <vector>

namespace turbojav {

/// @brief The data folder (search order above).
/// @throws DataError listing the places searched if none of them holds the data
std::string data_dir();

/// @brief Use `folder` as the data folder from now on (step 1 of the search); "" clears the
/// choice (back to steps 2-4). Thread-safe; affects later calls only.
void set_data_dir(const std::string& folder);

/// One place of the search, for diagnostics (`jav_sim --version`-style listings, tests).
struct DataDirCandidate {
  std::string source;   ///< "set_data_dir", "TURBOJAV_DATA_DIR", "install (next to the program)",
                        ///< "install prefix", "source tree"
  std::string path;     ///< the folder ("" when that step has no value)
  bool usable = false;  ///< the step would be chosen if the ones before it had no value
};

/// @brief Every step of the search in order, with its folder and whether it is usable.
std::vector<DataDirCandidate> data_dir_candidates();

}  // namespace turbojav

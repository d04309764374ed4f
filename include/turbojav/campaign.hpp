#pragma once
/// @file campaign.hpp
/// @brief A campaign folder: wind_tunnel.csv, throws.csv, field_conditions.json,
/// tracks/release/throw_NN.csv and tracks/flight/throw_NN.csv (see data/campaign/README.md).
#include <string>
#include <vector>

#include "turbojav/atmosphere.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

struct Throw {
  int id = 0;
  double landing_distance_m = 0.0;  ///< tape
  Track release_track;              ///< high-speed camera, first ~0.1 s
  Track flight_track;               ///< field camera, whole flight
};

struct Campaign {
  std::string dir;
  std::string wind_tunnel_csv;     ///< path
  Air field_air;                   ///< air of the throws
  std::vector<Throw> throws;       ///< sorted by id
  std::vector<std::string> warnings;  ///< skipped throws and why
};

/// @throws DataError naming the file/line (missing files, throw ids without tracks, ...);
/// throws that cannot be used are skipped with a warning only when skip_bad is true
Campaign read_campaign(const std::string& dir, bool skip_bad = false);

}  // namespace turbojav

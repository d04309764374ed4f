#pragma once
/// @file campaign.hpp
/// @brief A campaign folder: wind_tunnel.csv, throws.csv, field_conditions.json,
/// tracks/release/throw_NN.csv and tracks/flight/throw_NN.csv (see data/campaign/README.md).
///
/// Checks, each an error naming the file (or, with skip_bad, a skipped throw and a warning):
///   - throws.csv: integer positive throw_id, unique, landing_distance_m > 0;
///   - a throw id without a release or a flight track; a track file whose id is not in
///     throws.csv; two files with the same id (throw_1.csv and throw_01.csv);
///   - a track that does not parse, has fewer samples than the minimum, non-increasing time,
///     or a gap (a time step larger than max_gap_factor x the track's median step).
/// Smaller holes (a step above report_gap_factor x the median: a dropped frame or two) are
/// kept and listed in Campaign::warnings. Missing wind_tunnel.csv, throws.csv or
/// field_conditions.json is always an error.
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
  std::string wind_tunnel_csv;        ///< path
  Air field_air;                      ///< air of the throws
  std::vector<Throw> throws;          ///< sorted by id
  std::vector<std::string> warnings;  ///< skipped throws and why
};

/// Options of read_campaign (the two-argument form uses the defaults).
struct CampaignReadOptions {
  bool skip_bad = false;            ///< skip unusable throws with a warning instead of throwing
  size_t min_release_samples = 10;  ///< fewer samples in a release track: bad throw
  size_t min_flight_samples = 5;    ///< fewer samples in a flight track: bad throw
  double max_gap_factor = 5.0;      ///< a step > this x median step (>= 4 frames lost): bad throw
  double report_gap_factor = 1.5;   ///< a step > this x median step: kept, listed in warnings
  void validate() const;
};

/// @throws DataError naming the file/line (missing files, throw ids without tracks, ...);
/// throws that cannot be used are skipped with a warning only when skip_bad is true
Campaign read_campaign(const std::string& dir, bool skip_bad = false);

/// The same with every option. @throws DataError, InvalidInput for bad options
Campaign read_campaign(const std::string& dir, const CampaignReadOptions& options);

/// Path of a track file of a throw in the folder's naming, e.g. "<dir>/tracks/release/throw_07.csv".
std::string campaign_track_path(const std::string& dir, const std::string& camera, int id);

}  // namespace turbojav

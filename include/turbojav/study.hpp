#pragma once
/// @file study.hpp
/// @brief A campaign made ready for fitting: its tunnel reduced to the nominal aero table (with
/// the Reynolds dependence the reduction finds), its field air, the javelin, every throw's
/// release-camera estimate and the flight-track noise. Shared by `fit` and `analyze`.
#include <string>
#include <vector>

#include "turbojav/campaign.hpp"
#include "turbojav/fit.hpp"
#include "turbojav/wind_tunnel.hpp"

namespace turbojav {

struct Study {
  Campaign campaign;
  AeroReduction reduction;
  std::string javelin_source;             ///< where the javelin's properties came from
  FlightModel nominal;                    ///< simulation A: tunnel table, no extra term
  Environment env;                        ///< the campaign's field air
  std::vector<ReleaseEstimate> releases;  ///< per throw (campaign.throws order)
  std::vector<FitThrow> fit_throws;       ///< per throw
  TrackNoise noise;                       ///< pooled flight-track noise
  std::vector<std::string> warnings;
};

/// @param javelin_path optional javelin JSON; else DIR/javelin.json, else the campaign README's
///        Table 1 (when all six values are found), else the bundled default
/// @throws DataError on unusable folders
Study load_study(const std::string& dir, const std::string& javelin_path = "", bool verbose = false,
                 int threads = 0);

/// Predictions of every throw from its release-camera estimate under `model`.
std::vector<ThrowErrors> predict_study(const Study& s, const FlightModel& model, int threads = 0,
                                       std::vector<ThrowPrediction>* predictions = nullptr);

}  // namespace turbojav

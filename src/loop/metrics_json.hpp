#pragma once
// The JSON "metrics object" shared by `fit` and `analyze` (private to src/).
#include <nlohmann/json.hpp>

#include "turbojav/residuals.hpp"

namespace turbojav::detail {

inline nlohmann::json metrics_json(const Metrics& m) {
  return nlohmann::json{{"distance_error_pct",
                         {{"median", m.median_abs_distance_error_pct},
                          {"max", m.max_abs_distance_error_pct},
                          {"within_5pct_fraction", m.within_5pct_fraction},
                          {"median_signed", m.median_distance_bias_pct}}},
                        {"trajectory_rmse_m", m.trajectory_rmse_m},
                        {"phi_rmse_deg", m.phi_rmse_deg},
                        {"apex_error_m", m.apex_error_m}};
}

}  // namespace turbojav::detail

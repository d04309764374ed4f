#pragma once
// The JSON "metrics object" shared by `fit` and `analyze` (private to src/).
#include <nlohmann/json.hpp>

#include "turbojav/residuals.hpp"
#include "turbojav/units.hpp"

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

/// One throw's errors before (a: the baseline) and after (b: the final model), the common keys
/// of the "throws" rows of `fit` and `analyze`.
inline nlohmann::json throw_before_after_json(const ThrowErrors& a, const ThrowErrors& b) {
  return nlohmann::json{{"throw_id", a.id},
                        {"tape_m", a.distance_tape_m},
                        {"baseline_distance_m", a.distance_sim_m},
                        {"final_distance_m", b.distance_sim_m},
                        {"baseline_error_pct", a.distance_error_pct},
                        {"final_error_pct", b.distance_error_pct},
                        {"baseline_rmse_m", a.rmse_pos_m},
                        {"final_rmse_m", b.rmse_pos_m},
                        {"baseline_phi_rmse_deg", rad_to_deg(a.rmse_phi_rad)},
                        {"final_phi_rmse_deg", rad_to_deg(b.rmse_phi_rad)}};
}

}  // namespace turbojav::detail

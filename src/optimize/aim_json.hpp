#pragma once
// The JSON keys an optimum (OptimizeResult) and a robust optimum (RobustResult) share: status,
// message, the release speed and height, and the aim (private to turbojav_sim).
#include <nlohmann/json.hpp>

#include "turbojav/status.hpp"

namespace turbojav::detail {

template <class Result>
void aim_json(nlohmann::json& j, const Result& r) {
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["V0_mps"] = r.V0_mps;
  j["y0_m"] = r.y0_m;
  j["theta0_deg"] = r.theta0_deg;
  j["alpha0_deg"] = r.alpha0_deg;
  j["phidot0_rad_s"] = r.phidot0_rad_s;
}

}  // namespace turbojav::detail

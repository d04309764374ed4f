// The optimal-release result as JSON, shared by `jav_sim optimize --json` and Python, and the
// algorithm names both accept.
#include <nlohmann/json.hpp>

#include "optimize/aim_json.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/optimize.hpp"

namespace turbojav {

GlobalAlgorithm global_algorithm_from_name(const std::string& name) {
  if (name == "direct-l") return GlobalAlgorithm::kDirectL;
  if (name == "crs2") return GlobalAlgorithm::kCrs2;
  if (name == "mlsl") return GlobalAlgorithm::kMlsl;
  throw InvalidInput("global algorithm '" + name + "', need direct-l, crs2 or mlsl");
}

LocalAlgorithm local_algorithm_from_name(const std::string& name) {
  if (name == "bobyqa") return LocalAlgorithm::kBobyqa;
  if (name == "sbplx") return LocalAlgorithm::kSbplx;
  throw InvalidInput("local algorithm '" + name + "', need bobyqa or sbplx");
}

std::string optimize_result_json(const OptimizeResult& r, const std::string& model_description) {
  nlohmann::json j;
  detail::aim_json(j, r);
  j["distance_m"] = r.distance_m;
  j["flight_time_s"] = r.flight.flight_time_s;
  j["apex_m"] = r.flight.apex_m;
  j["model"] = model_description;
  const char* var[3] = {"theta0", "alpha0", "phidot0"};
  for (int k = 0; k < 3; ++k) {
    j["fixed"][var[k]] = r.fixed[k];
    j["at_bound"][var[k]] = r.at_lower[k] ? "lower" : (r.at_upper[k] ? "upper" : "none");
  }
  // The coach's table: distance lost per typical release error (two-sided mean).
  const ReleaseCurvature& c = r.curvature;
  j["loss_per_1deg_theta0_m"] = c.loss_m[0];
  j["loss_per_1deg_alpha0_m"] = c.loss_m[1];
  j["loss_per_0.1rad_s_phidot0_m"] = c.loss_m[2];
  auto curve = [&](int k, const char* step_key, const char* d2_key) {
    return nlohmann::json{{step_key, c.step[k]},
                          {"loss_m", c.loss_m[k]},
                          {"loss_minus_m", c.loss_minus_m[k]},
                          {"loss_plus_m", c.loss_plus_m[k]},
                          {d2_key, c.d2_distance[k]}};
  };
  j["curvature"] = {{"theta0", curve(0, "step_deg", "d2_distance_m_per_deg2")},
                    {"alpha0", curve(1, "step_deg", "d2_distance_m_per_deg2")},
                    {"phidot0", curve(2, "step_rad_s", "d2_distance_m_per_rad_s2")}};
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& s : r.starts)
    starts.push_back({{"method", s.method},
                      {"theta0_deg", s.x[0]},
                      {"alpha0_deg", s.x[1]},
                      {"phidot0_rad_s", s.x[2]},
                      {"distance_m", s.distance_m},
                      {"n_evals", s.n_evals}});
  j["starts"] = starts;
  j["starts_agree"] = r.starts_agree;
  j["spread_distance_m"] = r.spread_distance_m;
  j["spread_theta0_deg"] = r.spread_x[0];
  j["spread_alpha0_deg"] = r.spread_x[1];
  j["spread_phidot0_rad_s"] = r.spread_x[2];
  j["n_evals"] = r.n_evals;
  return j.dump(2);
}

}  // namespace turbojav

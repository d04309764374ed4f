// The flight summary as JSON (simulate.hpp: sim_result_json), shared by `jav_sim simulate
// --json` and Python's SimResult.to_dict(): computed in simulate_cvode.cpp, written here.
#include <nlohmann/json.hpp>

#include "turbojav/simulate.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

std::string sim_result_json(const SimResult& r, int indent) {
  nlohmann::json j;
  j["status"] = to_string(r.status);
  j["distance_m"] = r.distance_m;
  j["flight_time_s"] = r.flight_time_s;
  j["apex_m"] = r.apex_m;
  j["alpha_min_deg"] = rad_to_deg(r.alpha_min_rad);
  j["alpha_max_deg"] = rad_to_deg(r.alpha_max_rad);
  j["phidot_min_rad_s"] = r.phidot_min_rad_s;
  j["phidot_max_rad_s"] = r.phidot_max_rad_s;
  j["time_beyond_table_s"] = r.time_beyond_table_s;
  j["n_steps"] = r.n_steps;
  j["n_rhs"] = r.n_rhs;
  return j.dump(indent);
}

}  // namespace turbojav

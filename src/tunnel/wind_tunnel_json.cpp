// The wind-tunnel reduction as JSON, shared by `jav_sim aero --json` and Python.
#include <nlohmann/json.hpp>

#include "turbojav/wind_tunnel.hpp"

namespace turbojav {

std::string reduction_json(const AeroReduction& r) {
  nlohmann::json j;
  j["re_min"] = r.re_min;
  j["re_max"] = r.re_max;
  j["re_ref"] = r.re_ref;
  j["dof"] = r.dof;
  j["noise_scale_drag"] = r.channel_noise_scale[0];
  j["noise_scale_lift"] = r.channel_noise_scale[1];
  j["noise_scale_moment"] = r.channel_noise_scale[2];
  j["slopes_in_table"] = r.slopes_in_table;
  j["slope_rule"] = r.slope_rule;
  const char* names[3] = {"Cd", "Cl", "Cm"};
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& s : r.alphas) {
    nlohmann::json a;
    a["alpha_deg"] = s.alpha_deg;
    a["n"] = s.n;
    a["n_runs"] = s.n_runs;
    a["n_speeds"] = s.n_speeds;
    a["slope_testable"] = s.slope_testable;
    for (int k = 0; k < 3; ++k) {
      const std::string c = names[k];
      a[c] = s.mean[k];
      a[c + "_std"] = s.std[k];
      a[c + "_intercept"] = s.intercept[k];
      if (s.slope_testable) {
        a["d" + c + "_dlnRe"] = s.slope[k];
        a["d" + c + "_dlnRe_se"] = s.slope_se[k];
        a["d" + c + "_dlnRe_lo"] = s.slope_lo[k];
        a["d" + c + "_dlnRe_hi"] = s.slope_hi[k];
        a["d" + c + "_dlnRe_significant"] = s.significant[k];
        a["d" + c + "_dlnRe_relevant"] = s.relevant[k];
      }
    }
    rows.push_back(a);
  }
  j["alphas"] = rows;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& ro : r.runs)
    runs.push_back({{"run", ro.run},
                    {"temperature_C", ro.temperature_C},
                    {"pressure_Pa", ro.pressure_Pa},
                    {"drag_offset_N", ro.offset[0]},
                    {"lift_offset_N", ro.offset[1]},
                    {"moment_offset_Nm", ro.offset[2]}});
  j["runs"] = runs;
  j["checks"] = {{"cd_monotone", r.checks.cd_monotone},
                 {"cl_peak_alpha_deg", r.checks.cl_peak_alpha_deg},
                 {"cm_peak_alpha_deg", r.checks.cm_peak_alpha_deg},
                 {"cl_peak_near_40", r.checks.cl_peak_near_40},
                 {"cm_peak_near_40", r.checks.cm_peak_near_40},
                 {"cm_negative", r.checks.cm_negative}};
  j["warnings"] = r.warnings;
  return j.dump(2);
}

std::vector<double> default_re_alphas(const AeroReduction& r) {
  std::vector<double> out;
  for (double a : {0.0, 10.0, 20.0, 30.0, 40.0})
    for (const auto& s : r.alphas)
      if (s.alpha_deg == a) out.push_back(a);
  return out;
}

}  // namespace turbojav

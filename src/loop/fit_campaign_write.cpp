// jav_sim fit, the writers: JSON (`jav_sim fit --json`), the readable table and the Fig. 3 CSV,
// each from the FitCampaignResult alone.
#include <nlohmann/json.hpp>

#include <iomanip>
#include <sstream>

#include "metrics_json.hpp"
#include "turbojav/fit_campaign.hpp"
#include "turbojav/io.hpp"

namespace turbojav {

std::string fit_campaign_json(const FitCampaignResult& r) {
  using json = nlohmann::json;
  json j;
  j["effect"] = r.effect;
  j[r.param_name] = r.param;
  j[r.param_name + "_std"] = r.param_std;
  j["objective"] =
      "sum over throws of ((x,y) residuals / sigma_pos)^2 + (phi residual / sigma_phi)^2 over the "
      "flight track + ((d_sim - d_tape) / sigma_tape)^2 + release priors; releases refined jointly";
  j["sigma_pos_m"] = r.noise.pos_m;
  j["sigma_phi_deg"] = rad_to_deg(r.noise.phi_rad);
  j["rms_normalised"] = r.rms_normalised;
  j["fit_message"] = r.message;
  j["baseline"] = detail::metrics_json(r.baseline);
  j["final"] = detail::metrics_json(r.final_metrics);
  json t = json::array();
  for (size_t i = 0; i < r.baseline_throws.size(); ++i) {
    const ThrowErrors& a = r.baseline_throws[i];
    const ThrowErrors& b = r.final_throws[i];
    json row = detail::throw_before_after_json(a, b);
    row["baseline_alpha_amp_ratio"] = a.alpha_amp_ratio;
    row["final_alpha_amp_ratio"] = b.alpha_amp_ratio;
    row["distance_track_m"] = a.distance_track_m;
    row["apex_meas_m"] = a.apex_meas_m;
    row["baseline_apex_m"] = a.apex_sim_m;
    row["final_apex_m"] = b.apex_sim_m;
    row["baseline_alpha_rmse_deg"] = rad_to_deg(a.rmse_alpha_rad);
    row["final_alpha_rmse_deg"] = rad_to_deg(b.rmse_alpha_rad);
    t.push_back(row);
  }
  j["throws"] = t;
  if (r.fig3.throw_id > 0)
    j["fig3"] = {{"throw_id", r.fig3.throw_id}, {"k_simulation_B", r.fig3.k_simulation_B}};
  return j.dump(2);
}

std::string fit_campaign_table(const FitCampaignResult& r) {
  const Metrics& ma = r.baseline;
  const Metrics& mb = r.final_metrics;
  std::ostringstream tab;
  tab << std::fixed << std::setprecision(2);
  tab << "throw  tape_m   simA_m  errA_%   simB_m  errB_%  rmseA_m rmseB_m\n";
  for (size_t i = 0; i < r.baseline_throws.size(); ++i) {
    const ThrowErrors& a = r.baseline_throws[i];
    const ThrowErrors& b = r.final_throws[i];
    tab << std::setw(5) << a.id << std::setw(8) << a.distance_tape_m << std::setw(9)
        << a.distance_sim_m << std::setw(8) << a.distance_error_pct << std::setw(9)
        << b.distance_sim_m << std::setw(8) << b.distance_error_pct << std::setw(9) << a.rmse_pos_m
        << std::setw(8) << b.rmse_pos_m << "\n";
  }
  tab << std::setprecision(4) << "\n"
      << r.full_param_name << " = " << r.param << " +- " << r.param_std
      << " (Gauss-Newton, scaled by the reduced chi^2)\n"
      << "median |distance error|: " << ma.median_abs_distance_error_pct << " % (A) -> "
      << mb.median_abs_distance_error_pct << " % (fitted); max " << ma.max_abs_distance_error_pct
      << " % -> " << mb.max_abs_distance_error_pct
      << " %; within 5 %: " << 100 * ma.within_5pct_fraction << " % -> "
      << 100 * mb.within_5pct_fraction << " %\n"
      << "RMS position error: " << ma.trajectory_rmse_m << " m -> " << mb.trajectory_rmse_m
      << " m; RMS phi error: " << ma.phi_rmse_deg << " deg -> " << mb.phi_rmse_deg << " deg\n";
  return tab.str();
}

std::string fit_campaign_fig3_csv(const FitCampaignResult& r) {
  const Fig3Data& g = r.fig3;
  if (g.throw_id <= 0) return "";
  const Track& t = g.measured;
  std::ostringstream c;
  c << "series,t_s,x_m,y_m,phi_deg,alpha_deg\n";
  for (size_t k = 0; k < t.size(); ++k)
    c << "measured," << format_double(t.t_s[k]) << "," << format_double(t.x_m[k]) << ","
      << format_double(t.y_m[k]) << "," << format_double(rad_to_deg(t.phi_rad[k])) << ","
      << format_double(rad_to_deg(g.alpha_meas_rad[k])) << "\n";
  for (auto [name, R] : {std::pair<const char*, const SimResult*>{"simulation_A", &g.simulation_A},
                         {"simulation_B", &g.simulation_B}})
    for (int k = 0; k < R->samples.rows(); ++k)
      c << name << "," << format_double(R->samples(k, kColT)) << ","
        << format_double(R->samples(k, kColX)) << "," << format_double(R->samples(k, kColY)) << ","
        << format_double(rad_to_deg(R->samples(k, kColPhi))) << ","
        << format_double(rad_to_deg(R->samples(k, kColAlpha))) << "\n";
  return c.str();
}

}  // namespace turbojav

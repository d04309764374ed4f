// jav_sim fit: one-parameter least squares over the campaign, before/after per throw.
#include "turbojav/fit_campaign.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "metrics_json.hpp"
#include "turbojav/io.hpp"
#include "turbojav/study.hpp"

namespace turbojav {
namespace {
using json = nlohmann::json;
using detail::metrics_json;
}  // namespace

FitCampaignResult fit_campaign(const std::string& dir, const FitCampaignOptions& o) {
  const Study s = load_study(dir, o.javelin_path, o.verbose, o.threads);
  FitProblem p;
  p.base_model = s.nominal;
  p.env = s.env;
  p.throws = s.fit_throws;
  p.noise = s.noise;
  p.tape_sigma_m = o.tape_sigma_m;
  p.effects = {{o.effect, {}}};
  FitOptions fo;
  fo.threads = o.threads;
  fo.verbose = o.verbose;
  const FitResult f = fit(p, fo);
  const FlightModel fitted = model_with_effects(s.nominal, p.effects, f.params);
  std::vector<ThrowPrediction> pa, pb;
  const auto ea = predict_study(s, s.nominal, o.threads, &pa);
  const auto eb = predict_study(s, fitted, o.threads, &pb);
  const Metrics ma = pool_metrics(ea), mb = pool_metrics(eb);

  FitCampaignResult out;
  json j;
  const std::string pname =
      f.param_names.empty() ? "" : f.param_names[0].substr(o.effect.size() + 1);
  j["effect"] = o.effect;
  j[pname] = f.params[0];
  j[pname + "_std"] = f.params_std[0];
  j["objective"] =
      "sum over throws of ((x,y) residuals / sigma_pos)^2 + (phi residual / sigma_phi)^2 over the "
      "flight track + ((d_sim - d_tape) / sigma_tape)^2 + release priors; releases refined jointly";
  j["sigma_pos_m"] = s.noise.pos_m;
  j["sigma_phi_deg"] = rad_to_deg(s.noise.phi_rad);
  j["rms_normalised"] = f.rms_normalised;
  j["fit_message"] = f.message;
  j["baseline"] = metrics_json(ma);
  j["final"] = metrics_json(mb);
  json t = json::array();
  std::ostringstream tab;
  tab << std::fixed << std::setprecision(2);
  tab << "throw  tape_m   simA_m  errA_%   simB_m  errB_%  rmseA_m rmseB_m\n";
  for (size_t i = 0; i < ea.size(); ++i) {
    t.push_back({{"throw_id", ea[i].id},
                 {"tape_m", ea[i].distance_tape_m},
                 {"baseline_distance_m", ea[i].distance_sim_m},
                 {"final_distance_m", eb[i].distance_sim_m},
                 {"baseline_error_pct", ea[i].distance_error_pct},
                 {"final_error_pct", eb[i].distance_error_pct},
                 {"baseline_rmse_m", ea[i].rmse_pos_m},
                 {"final_rmse_m", eb[i].rmse_pos_m},
                 {"baseline_alpha_amp_ratio", ea[i].alpha_amp_ratio},
                 {"final_alpha_amp_ratio", eb[i].alpha_amp_ratio},
                 {"distance_track_m", ea[i].distance_track_m},
                 {"apex_meas_m", ea[i].apex_meas_m},
                 {"baseline_apex_m", ea[i].apex_sim_m},
                 {"final_apex_m", eb[i].apex_sim_m},
                 {"baseline_phi_rmse_deg", rad_to_deg(ea[i].rmse_phi_rad)},
                 {"final_phi_rmse_deg", rad_to_deg(eb[i].rmse_phi_rad)},
                 {"baseline_alpha_rmse_deg", rad_to_deg(ea[i].rmse_alpha_rad)},
                 {"final_alpha_rmse_deg", rad_to_deg(eb[i].rmse_alpha_rad)}});
    tab << std::setw(5) << ea[i].id << std::setw(8) << ea[i].distance_tape_m << std::setw(9)
        << ea[i].distance_sim_m << std::setw(8) << ea[i].distance_error_pct << std::setw(9)
        << eb[i].distance_sim_m << std::setw(8) << eb[i].distance_error_pct << std::setw(9)
        << ea[i].rmse_pos_m << std::setw(8) << eb[i].rmse_pos_m << "\n";
  }
  j["throws"] = t;
  tab << std::setprecision(4) << "\n"
      << f.param_names[0] << " = " << f.params[0] << " +- " << f.params_std[0]
      << " (Gauss-Newton, scaled by the reduced chi^2)\n"
      << "median |distance error|: " << ma.median_abs_distance_error_pct << " % (A) -> "
      << mb.median_abs_distance_error_pct << " % (fitted); max " << ma.max_abs_distance_error_pct
      << " % -> " << mb.max_abs_distance_error_pct
      << " %; within 5 %: " << 100 * ma.within_5pct_fraction << " % -> "
      << 100 * mb.within_5pct_fraction << " %\n"
      << "RMS position error: " << ma.trajectory_rmse_m << " m -> " << mb.trajectory_rmse_m
      << " m; RMS phi error: " << ma.phi_rmse_deg << " deg -> " << mb.phi_rmse_deg << " deg\n";
  out.table = tab.str();

  if (o.fig3_throw > 0) {
    size_t idx = s.fit_throws.size();
    for (size_t i = 0; i < s.fit_throws.size(); ++i)
      if (s.fit_throws[i].id == o.fig3_throw) idx = i;
    if (idx == s.fit_throws.size())
      throw InvalidInput("fig3 throw id = " + std::to_string(o.fig3_throw) +
                         ", need a throw of the campaign");
    const FitThrow& ft = s.fit_throws[idx];
    FlightModel mB =
        o.fig3_k >= 0 ? model_with_effects(s.nominal, {{o.effect, {}}}, {o.fig3_k}) : fitted;
    Simulator sim;
    SimOptions so;
    so.rate_hz = 100;
    const SimResult A = sim.run(s.nominal, s.env, ft.prior, so),
                    B = sim.run(mB, s.env, ft.prior, so);
    const auto am = track_alpha_rad(ft.flight);
    std::ostringstream c;
    c << "series,t_s,x_m,y_m,phi_deg,alpha_deg\n";
    for (size_t k = 0; k < ft.flight.size(); ++k)
      c << "measured," << format_double(ft.flight.t_s[k]) << "," << format_double(ft.flight.x_m[k])
        << "," << format_double(ft.flight.y_m[k]) << ","
        << format_double(rad_to_deg(ft.flight.phi_rad[k])) << ","
        << format_double(rad_to_deg(am[k])) << "\n";
    for (auto [name, R] :
         {std::pair<const char*, const SimResult*>{"simulation_A", &A}, {"simulation_B", &B}})
      for (int k = 0; k < R->samples.rows(); ++k)
        c << name << "," << format_double(R->samples(k, kColT)) << ","
          << format_double(R->samples(k, kColX)) << "," << format_double(R->samples(k, kColY))
          << "," << format_double(rad_to_deg(R->samples(k, kColPhi))) << ","
          << format_double(rad_to_deg(R->samples(k, kColAlpha))) << "\n";
    out.fig3_csv = c.str();
    j["fig3"] = {{"throw_id", o.fig3_throw},
                 {"k_simulation_B", o.fig3_k >= 0 ? o.fig3_k : f.params[0]}};
  }
  out.json = j.dump(2);
  return out;
}

}  // namespace turbojav

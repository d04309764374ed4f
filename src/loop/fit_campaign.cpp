// jav_sim fit: one-parameter least squares over the campaign, before/after per throw. Computes
// only; the JSON, the table and the Fig. 3 CSV are written by fit_campaign_write.cpp.
#include "turbojav/fit_campaign.hpp"

#include <sstream>

#include "turbojav/io.hpp"
#include "turbojav/study.hpp"

namespace turbojav {

std::string FitCampaignResult::brief_report() const {
  std::ostringstream os;
  os.precision(4);
  os << to_string(status) << ": " << effect << " " << param_name << " = " << param << " +- "
     << param_std << "; median |distance error| " << baseline.median_abs_distance_error_pct
     << " % (A) -> " << final_metrics.median_abs_distance_error_pct << " %";
  return os.str();
}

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

  FitCampaignResult out;
  out.status = f.converged ? Status::kConverged : Status::kNotConverged;
  out.message = f.message;
  out.effect = o.effect;
  out.full_param_name = f.param_names.at(0);
  out.param_name = out.full_param_name.substr(o.effect.size() + 1);
  out.param = f.params.at(0);
  out.param_std = f.params_std.at(0);
  out.noise = s.noise;
  out.rms_normalised = f.rms_normalised;
  std::vector<ThrowPrediction> pa, pb;
  out.baseline_throws = predict_study(s, s.nominal, o.threads, &pa);
  out.final_throws = predict_study(s, fitted, o.threads, &pb);
  out.baseline = pool_metrics(out.baseline_throws);
  out.final_metrics = pool_metrics(out.final_throws);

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
    out.fig3.throw_id = o.fig3_throw;
    out.fig3.k_simulation_B = o.fig3_k >= 0 ? o.fig3_k : f.params[0];
    out.fig3.measured = ft.flight;
    out.fig3.alpha_meas_rad = track_alpha_rad(ft.flight);
    out.fig3.simulation_A = sim.run(s.nominal, s.env, ft.prior, so);
    out.fig3.simulation_B = sim.run(mB, s.env, ft.prior, so);
  }
  return out;
}

}  // namespace turbojav

// Analyze, JSON writer: the whole finding as one JSON object (what `jav_sim analyze --json`
// prints and the report's analysis.json holds), from the AnalysisResult alone.
#include <nlohmann/json.hpp>

#include <algorithm>

#include "analyze_detail.hpp"
#include "metrics_json.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/discrepancy.hpp"

namespace turbojav {

namespace {

using json = nlohmann::json;

json check_json(const DataCheck& c, bool with_basis) {
  json o = {{"name", c.name},
            {"value", c.value},
            {"expected", c.expected},
            {"tolerance", c.tolerance},
            {"verdict", c.verdict}};
  if (with_basis) {
    o["basis"] = c.basis;
    o["points_to"] = c.points_to;
  }
  return o;
}

json candidate_json(const CandidateResult& c) {
  json p = json::object(), ps = json::object();
  for (size_t i = 0; i < c.fit.param_names.size(); ++i) {
    p[c.fit.param_names[i]] = c.fit.params[i];
    ps[c.fit.param_names[i]] = i < c.fit.params_std.size() ? c.fit.params_std[i] : 0.0;
  }
  return {{"effect", detail::join_names(c.effects, "+")},
          {"params", p},
          {"params_std", ps},
          {"bic", c.fit.bic},
          {"delta_bic", c.delta_bic},
          {"rms_normalised", c.fit.rms_normalised},
          {"rms_reduction_pct", 100 * c.rms_reduction},
          {"distance_shift_m", c.distance_shift_m},
          {"cv_rmse_m", c.cv_rmse_m >= 0 ? json(c.cv_rmse_m) : json(nullptr)},
          {"cv_tape_rmse_m", c.cv_tape_rmse_m >= 0 ? json(c.cv_tape_rmse_m) : json(nullptr)},
          {"kind", c.kind()},
          {"plausible", c.plausible},
          {"accepted", c.accepted},
          {"reason", c.reason}};
}

json selected_json(const SelectedTerm& t) {
  json p = json::object(), ps = json::object();
  for (size_t i = 0; i < t.param_names.size(); ++i) {
    p[t.param_names[i]] = t.params[i];
    ps[t.param_names[i]] = t.params_std[i];
  }
  return {{"effect", t.name}, {"kind", t.kind}, {"params", p}, {"params_std", ps}};
}

}  // namespace

std::string analysis_json(const AnalysisResult& r) {
  using detail::metrics_json;
  const AnalysisContext& c = r.context;
  json j;
  j["campaign"] = c.campaign_dir;
  j["n_throws"] = c.n_throws;
  j["javelin_source"] = c.javelin_source;
  j["warnings"] = c.warnings;
  j["nominal_model"] = {
      {"description", "simulation A: reduced tunnel table, field air, no extra term"},
      {"reynolds_dependence", c.reynolds_dependence},
      {"air_temperature_C", c.env.air.temperature_C},
      {"air_pressure_Pa", c.env.air.pressure_Pa},
      {"air_density_kgm3", c.env.air.rho_kgm3}};
  j["noise"] = {{"flight_pos_m", c.noise.pos_m},
                {"flight_phi_deg", rad_to_deg(c.noise.phi_rad)},
                {"tape_m", r.options.tape_sigma_m}};
  j["baseline"] = metrics_json(r.baseline);
  j["final"] = metrics_json(r.final_metrics);
  j["nominal_fit"] = {{"rms_normalised", r.nominal_fit.rms_normalised},
                      {"bic", r.nominal_fit.bic},
                      {"cv_rmse_m", r.nominal_fit.cv_rmse_m},
                      {"chi2", r.nominal_fit.chi2},
                      {"n_residuals", r.nominal_fit.n_residuals},
                      {"cv_tape_rmse_m", r.nominal_fit.cv_tape_rmse_m}};
  json dcj = json::array();
  for (auto& dc : r.data_checks) dcj.push_back(check_json(dc, true));
  j["data_checks"] = dcj;
  j["release_camera_suspect"] = r.release_camera_suspect;
  if (!r.instrument_correction.neutral()) {
    json dca = json::array();
    for (auto& dc : r.data_checks_corrected) dca.push_back(check_json(dc, false));
    j["data_checks_corrected"] = dca;
    j["instrument_correction"] = {{"field_time_scale", r.instrument_correction.time_scale},
                                  {"field_pos_scale", r.instrument_correction.pos_scale},
                                  {"field_time_offset_s", r.instrument_correction.time_offset_s}};
  }
  const PitchSignature& ps = r.signatures;
  j["signatures"] = {{"distance_bias_pct", r.baseline.median_distance_bias_pct},
                     {"apex_error_m", r.baseline.apex_error_m},
                     {"alpha_amplitude_ratio_sim_over_meas", ps.amp_ratio},
                     {"alpha_decay_rate_measured_1_s", ps.decay_meas_1_s},
                     {"alpha_decay_rate_simulated_1_s", ps.decay_sim_1_s},
                     {"pitch_phase_drift_s", ps.phase_drift_s},
                     {"along_track_residual_accel_mps2", ps.along_track_residual_accel_mps2}};
  json evj = json::array();
  for (auto& e : r.evidence)
    evj.push_back({{"effect", e.effect},
                   {"r_moment", e.r_moment},
                   {"r_force", e.r_force},
                   {"r_total", e.r_total},
                   {"implied_param_change", e.implied}});
  j["evidence"] = evj;
  json cj = json::array();
  for (auto& cand : r.candidates) cj.push_back(candidate_json(cand));
  std::stable_sort(cj.begin(), cj.end(), [](const json& a, const json& b) {
    return a["bic"].get<double>() < b["bic"].get<double>();
  });
  j["candidates"] = cj;
  json sj = json::array();
  for (auto& t : r.selected_terms) sj.push_back(selected_json(t));
  j["selected"] = sj;
  j["final_fit"] = {{"rms_normalised", r.final_fit.rms_normalised},
                    {"bic", r.final_fit.bic},
                    {"cv_rmse_m", r.final_fit.cv_rmse_m}};
  if (r.discrepancy_wins) j["discrepancy"] = json::parse(discrepancy_json(r.discrepancy));
  j["status"] = to_string(r.status);
  j["explanation"] = r.explanation;
  json pt = json::array();
  for (size_t i = 0; i < r.baseline_throws.size(); ++i)
    pt.push_back(detail::throw_before_after_json(r.baseline_throws[i], r.final_throws[i]));
  j["throws"] = pt;
  return j.dump(2);
}

}  // namespace turbojav

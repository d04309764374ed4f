// Analyze, the report folder: analysis.json, the CSVs behind the plotting layer's figures and
// report.md, from the AnalysisResult alone.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "analyze_detail.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/discrepancy.hpp"
#include "turbojav/io.hpp"

namespace turbojav {

namespace {

void ensure_report_dir(const std::string& d) {
  if (d.empty()) return;
  ::mkdir(d.c_str(), 0755);
  struct stat st;
  if (::stat(d.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw DataError(d, 0, "cannot create report folder");
}

std::string throws_csv(const AnalysisResult& r) {
  std::ostringstream per;
  per << "throw_id,tape_m,baseline_distance_m,final_distance_m,baseline_error_pct,final_error_"
         "pct,"
         "baseline_rmse_m,final_rmse_m,baseline_phi_rmse_deg,final_phi_rmse_deg\n";
  for (size_t i = 0; i < r.baseline_throws.size(); ++i) {
    const ThrowErrors& b = r.baseline_throws[i];
    const ThrowErrors& f = r.final_throws[i];
    per << b.id << "," << format_double(b.distance_tape_m) << "," << format_double(b.distance_sim_m)
        << "," << format_double(f.distance_sim_m) << "," << format_double(b.distance_error_pct)
        << "," << format_double(f.distance_error_pct) << "," << format_double(b.rmse_pos_m) << ","
        << format_double(f.rmse_pos_m) << "," << format_double(rad_to_deg(b.rmse_phi_rad)) << ","
        << format_double(rad_to_deg(f.rmse_phi_rad)) << "\n";
  }
  return per.str();
}

std::string residuals_csv(const ResidualSeries& series) {
  std::ostringstream rs;
  rs << "throw_id,t_s,dx_m,dy_m,dphi_deg,alpha_deg,phidot_rad_s,V_mps,residual_moment_Nm,"
        "residual_along_track_accel_mps2\n";
  for (size_t k = 0; k < series.t.size(); ++k)
    rs << series.id[k] << "," << format_double(series.t[k]) << "," << format_double(series.dx[k])
       << "," << format_double(series.dy[k]) << "," << format_double(rad_to_deg(series.dphi[k]))
       << "," << format_double(rad_to_deg(series.alpha[k])) << ","
       << format_double(series.phidot[k]) << "," << format_double(series.V[k]) << ","
       << format_double(series.m_res[k]) << "," << format_double(series.a_t[k]) << "\n";
  return rs.str();
}

// Fig. 3 overlay of the representative throw.
std::string overlay_csv(const OverlayThrow& o) {
  std::ostringstream f3;
  f3 << "throw_id,t_s,x_meas_m,y_meas_m,phi_meas_deg,alpha_meas_deg,x_nominal_m,y_nominal_m,"
        "alpha_nominal_deg,"
        "x_final_m,y_final_m,alpha_final_deg\n";
  const Track& t = o.measured;
  const auto& am = o.alpha_meas_rad;
  const auto& A = o.nominal.sim.samples;
  const auto& B = o.final.sim.samples;
  for (size_t k = 0; k < t.size(); ++k)
    f3 << o.throw_id << "," << format_double(t.t_s[k]) << "," << format_double(t.x_m[k]) << ","
       << format_double(t.y_m[k]) << "," << format_double(rad_to_deg(t.phi_rad[k])) << ","
       << format_double(rad_to_deg(am[k])) << "," << format_double(A(k, kColX)) << ","
       << format_double(A(k, kColY)) << "," << format_double(rad_to_deg(A(k, kColAlpha))) << ","
       << format_double(B(k, kColX)) << "," << format_double(B(k, kColY)) << ","
       << format_double(rad_to_deg(B(k, kColAlpha))) << "\n";
  return f3.str();
}

std::string report_md(const AnalysisResult& r, const std::string& dir) {
  const auto& join = detail::join_names;
  const Metrics& b = r.baseline;
  const Metrics& fm = r.final_metrics;
  // The candidate ranking in the JSON's order (by BIC, stable).
  std::vector<const CandidateResult*> ranked;
  for (auto& c : r.candidates) ranked.push_back(&c);
  std::stable_sort(
      ranked.begin(), ranked.end(),
      [](const CandidateResult* a, const CandidateResult* c) { return a->fit.bic < c->fit.bic; });
  std::ostringstream md;
  md.precision(4);
  md << "# Closed-loop analysis of `" << r.context.campaign_dir << "`\n\n## Finding\n\n"
     << r.explanation << "\n\n"
     << "Selected: " << (r.selected.empty() ? std::string("nothing") : join(r.selected, " + "))
     << "\n\n## Data checks (before any modelling)\n\n| check | value | expected | tolerance | "
        "verdict |\n|---|---|---|---|---|\n";
  for (auto& c : r.data_checks)
    md << "| " << c.name << " | " << detail::fmt_g(c.value, 6) << " | "
       << detail::fmt_g(c.expected, 6) << " | " << detail::fmt_g(c.tolerance, 3) << " | "
       << c.verdict << " |\n";
  md << "\n## Before and after (predictions from the release-camera estimates)\n\n"
     << "| metric | baseline (simulation A) | final |\n|---|---|---|\n"
     << "| median distance error [%] | " << b.median_abs_distance_error_pct << " | "
     << fm.median_abs_distance_error_pct << " |\n"
     << "| max distance error [%] | " << b.max_abs_distance_error_pct << " | "
     << fm.max_abs_distance_error_pct << " |\n"
     << "| throws within 5 % | " << b.within_5pct_fraction << " | " << fm.within_5pct_fraction
     << " |\n"
     << "| trajectory RMSE [m] | " << b.trajectory_rmse_m << " | " << fm.trajectory_rmse_m << " |\n"
     << "| phi RMSE [deg] | " << b.phi_rmse_deg << " | " << fm.phi_rmse_deg << " |\n"
     << "| apex error [m] | " << b.apex_error_m << " | " << fm.apex_error_m << " |\n\n"
     << "## Candidate ranking\n\n| model | kind | params | delta BIC | RMS change [%] | distance "
        "shift [cm] | CV RMSE [m] | verdict |\n|---|---|---|---|---|---|---|---|\n";
  for (const CandidateResult* c : ranked) {
    std::map<std::string, double> params;  // by name, as the JSON orders them
    for (size_t i = 0; i < c->fit.param_names.size(); ++i)
      params[c->fit.param_names[i]] = c->fit.params[i];
    std::string p;
    for (auto& [name, v] : params)
      p += (p.empty() ? "" : ", ") + name + " = " + detail::fmt_g(v, 4);
    md << "| " << join(c->effects, "+") << " | " << c->kind() << " | " << p << " | "
       << detail::fmt_g(c->delta_bic, 5) << " | " << detail::fmt_g(-(100 * c->rms_reduction), 3)
       << " | " << detail::fmt_g(100 * c->distance_shift_m, 3) << " | "
       << (c->cv_rmse_m >= 0 ? detail::fmt_g(c->cv_rmse_m, 4) : std::string("-")) << " | "
       << (c->accepted ? std::string("**selected**") : c->reason) << " |\n";
  }
  md << "\nNominal cross-validated RMSE: " << r.nominal_fit.cv_rmse_m << " m. Noise: flight camera "
     << r.context.noise.pos_m * 1000 << " mm, " << rad_to_deg(r.context.noise.phi_rad)
     << " deg (estimated from the tracks).\n\n## Per throw\n\n"
     << "| throw | tape [m] | sim A [m] | final [m] | error A [%] | error final [%] | RMSE A [m] "
        "| RMSE final [m] |\n|---|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < r.baseline_throws.size(); ++i) {
    const ThrowErrors& tb = r.baseline_throws[i];
    const ThrowErrors& tf = r.final_throws[i];
    md << "| " << tb.id << " | " << tb.distance_tape_m << " | " << tb.distance_sim_m << " | "
       << tf.distance_sim_m << " | " << tb.distance_error_pct << " | " << tf.distance_error_pct
       << " | " << tb.rmse_pos_m << " | " << tf.rmse_pos_m << " |\n";
  }
  md << "\n## Figures\n\nDrawn by the Python plotting layer from the CSVs in this folder "
        "(`python -m turbojav.plotting analysis "
     << dir
     << "`):\n\n"
        "![residuals vs time](residuals_vs_time.png)\n\n![residual "
        "moment](residual_moment.png)\n\n"
        "![Fig. 3 overlay](fig3_overlay.png)\n";
  return md.str();
}

}  // namespace

void write_analysis_report(const AnalysisResult& r, const std::string& dir) {
  ensure_report_dir(dir);
  write_file_atomic(dir + "/analysis.json", r.json + "\n");
  if (r.discrepancy_wins)
    write_file_atomic(dir + "/corrected_aero.csv",
                      corrected_aero_csv(r.corrected_aero, r.discrepancy));
  write_file_atomic(dir + "/throws_before_after.csv", throws_csv(r));
  write_file_atomic(dir + "/residuals_nominal.csv", residuals_csv(r.residuals));
  write_file_atomic(dir + "/fig3_overlay.csv", overlay_csv(r.overlay));
  write_file_atomic(dir + "/report.md", report_md(r, dir));
}

}  // namespace turbojav

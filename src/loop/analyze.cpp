// The closed loop, in passes: load and data checks, baseline, nominal fit, evidence, selection
// (analyze_select.cpp), final model, discrepancy, conclusion. The writers (analyze_json.cpp,
// analyze_words.cpp, analyze_report.cpp) are fed from the AnalysisResult filled here.
#include "turbojav/analyze.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "analyze_detail.hpp"
#include "analyze_passes.hpp"
#include "turbojav/discrepancy.hpp"
#include "turbojav/study.hpp"

namespace turbojav {

void AnalyzeOptions::validate() const {
  detail::require(max_effects >= 0 && max_effects <= 4, "AnalyzeOptions::max_effects", max_effects,
                  "0..4");
  detail::require(bic_threshold >= 0, "AnalyzeOptions::bic_threshold", bic_threshold, ">= 0");
  detail::require(min_rms_reduction >= 0 && min_rms_reduction < 1,
                  "AnalyzeOptions::min_rms_reduction", min_rms_reduction, "0 <= x < 1");
  detail::require(min_distance_shift_m >= 0, "AnalyzeOptions::min_distance_shift_m",
                  min_distance_shift_m, ">= 0");
  detail::require(tape_sigma_m > 0, "AnalyzeOptions::tape_sigma_m", tape_sigma_m, "> 0");
  detail::require(cv_folds >= 2, "AnalyzeOptions::cv_folds", cv_folds, ">= 2");
  for (auto& c : candidates)
    if (!is_instrument_name(c)) (void)make_effect(c);
  for (auto [v, name] : {std::pair{stated_field_pos_noise_m, "stated_field_pos_noise_m"},
                         std::pair{stated_field_phi_noise_deg, "stated_field_phi_noise_deg"},
                         std::pair{stated_release_pos_noise_m, "stated_release_pos_noise_m"},
                         std::pair{stated_release_phi_noise_deg, "stated_release_phi_noise_deg"}})
    detail::require(std::isfinite(v) && v > 0, std::string("AnalyzeOptions::") + name, v, "> 0");
}

namespace {

// Static margin of the table, x_sm / l, from Cm ~ -(x_sm / l) Cn with Cn = Cl cos a + Cd sin a
// (least squares over 0 < alpha <= 20 deg at the reference Re): the moment arm of the normal
// force behind the centre of mass. 0 if the table gives no normal force there.
double static_margin_over_length(const AeroTable& t) {
  double cn_cm = 0.0, cn_cn = 0.0;
  for (double a_deg = 1.0; a_deg <= 20.0; a_deg += 1.0) {
    const double a = deg_to_rad(a_deg);
    const AeroCoefficients c = t.eval(a);
    const double cn = c.cl * std::cos(a) + c.cd * std::sin(a);
    cn_cm += cn * c.cm;
    cn_cn += cn * cn;
  }
  return cn_cn > 0.0 ? -cn_cm / cn_cn : 0.0;
}

// ---- Predictions of a model from the release-camera estimates, with their errors ---------
struct Baseline {
  std::vector<ThrowPrediction> pred;
  std::vector<ThrowErrors> err;
  Metrics metrics;
};
Baseline predict_pass(const Study& s, const AnalyzeOptions& o, const FlightModel& model) {
  Baseline b;
  b.err = predict_study(s, model, o.threads, &b.pred);
  b.metrics = pool_metrics(b.err);
  return b;
}

// ---- 1b. Data checks steer the selection ------------------------------------------------------
// A failed check steers the selection: while one fails (and no selected instrument term
// explains it), only instrument terms can be accepted, those it points to tried first.
std::vector<std::string> steered_candidates(const AnalyzeOptions& o,
                                            const std::vector<DataCheck>& checks) {
  std::vector<std::string> cands = o.candidates;
  if (cands.empty()) {
    cands = effect_names();
    for (auto& n : instrument_names()) cands.push_back(n);
  }
  std::vector<std::string> pointed;
  for (auto& c : checks)
    if (c.verdict == "fail")
      for (auto& t : c.points_to)
        if (std::find(cands.begin(), cands.end(), t) != cands.end() &&
            std::find(pointed.begin(), pointed.end(), t) == pointed.end())
          pointed.push_back(t);
  if (!pointed.empty()) {  // tried first
    std::vector<std::string> re = pointed;
    for (auto& c : cands)
      if (std::find(pointed.begin(), pointed.end(), c) == pointed.end()) re.push_back(c);
    cands = re;
  }
  return cands;
}

AnalysisContext campaign_context(const std::string& dir, const Study& s) {
  AnalysisContext c;
  c.campaign_dir = dir;
  c.n_throws = s.fit_throws.size();
  c.javelin_source = s.javelin_source;
  c.warnings = s.warnings;
  c.reynolds_dependence = s.reduction.slopes_in_table;
  c.env = s.env;
  c.noise = s.noise;
  c.javelin_length_m = s.nominal.javelin.length_m;
  std::vector<double> r;
  for (auto& t : s.fit_throws) {
    const double dt = median_time_step(t.flight);
    if (dt > 0) r.push_back(1.0 / dt);
  }
  c.field_rate_hz = detail::median(r);
  r.clear();
  for (auto& t : s.campaign.throws) {
    const double dt = median_time_step(t.release_track);
    if (dt > 0) r.push_back(1.0 / dt);
  }
  c.release_rate_hz = r.empty() ? 0.0 : detail::median(r);
  c.static_margin_over_length = static_margin_over_length(s.nominal.aero);
  return c;
}

// ---- 5. The selected terms with their uncertainties -----------------------------------------
std::vector<SelectedTerm> selected_terms(const detail::SelectionPass& sel) {
  // Uncertainty: the larger of Gauss-Newton and the CV jackknife (model-form errors make GN
  // optimistic).
  const FitResult& f = sel.fit;
  std::vector<double> std_final = f.params_std;
  for (size_t i = 0; i < std_final.size() && i < sel.jackknife_std.size(); ++i)
    std_final[i] = std::max(std_final[i], sel.jackknife_std[i]);
  std::vector<SelectedTerm> terms;
  for (size_t q = 0; q < sel.selected.size(); ++q) {
    const std::string& e = sel.selected[q];
    SelectedTerm st;
    st.name = e;
    st.candidate = q < sel.step_candidate.size() ? sel.step_candidate[q] : -1;
    st.kind = detail::term_kind(e);
    for (size_t i = 0; i < f.param_names.size(); ++i) {
      const std::string& pn = f.param_names[i];
      if (pn.rfind(e + ".", 0) != 0) continue;
      st.param_names.push_back(pn.substr(e.size() + 1));
      st.params.push_back(f.params[i]);
      st.params_std.push_back(i < std_final.size() ? std_final[i] : 0.0);
    }
    terms.push_back(st);
  }
  return terms;
}

// The throw whose baseline |distance error| is closest to the median (the Fig. 3 overlay).
size_t representative_throw(const std::vector<ThrowErrors>& base) {
  size_t rep = 0;
  std::vector<double> e;
  for (auto& b : base) e.push_back(std::fabs(b.distance_error_pct));
  const double med = detail::median(e);
  for (size_t i = 0; i < e.size(); ++i)
    if (std::fabs(e[i] - med) < std::fabs(e[rep] - med)) rep = i;
  return rep;
}

// ---- 6. What is left: the nonparametric dCm(alpha) correction -------------------------------
// What is left: a residual well above the noise after selection points outside the library.
// Then the nonparametric dCm(alpha) correction (discrepancy.hpp) on the data as corrected by
// the selected instrument terms; it is reported only when it predicts held-out throws better.
void discrepancy_pass(const Study& sf, const FlightModel& cur_model, const FitResult& cur_fit,
                      const AnalyzeOptions& o, AnalysisResult& out) {
  constexpr double kUnexplained = detail::kUnexplainedRms;
  bool disc_wins = false;
  DiscrepancyResult disc;
  if (cur_fit.rms_normalised > kUnexplained && o.discrepancy) {
    DiscrepancyOptions dopt;
    dopt.start = cur_fit.releases;
    dopt.threads = o.threads;
    dopt.cv_folds = o.cv_folds;
    dopt.tape_sigma_m = o.tape_sigma_m;
    try {
      disc = fit_discrepancy(sf, cur_model, dopt);
      disc_wins = disc.wins && disc.status != Status::kFailed;
    } catch (const std::exception& e) {
      disc.message = e.what();
    }
  }
  out.discrepancy = disc;
  out.discrepancy_wins = disc_wins;
  if (disc_wins) out.corrected_aero = corrected_table(cur_model.aero, disc);
}

// ---- 2-5. The modelling passes -----------------------------------------------------------------
struct ModellingPasses {
  Study sf;           ///< the study as the selected instrument terms correct it
  FlightModel model;  ///< the nominal model plus the selected physical terms
  FitResult fit;      ///< the selected model's fit
};

// Nominal fit, evidence, selection and the final model's errors, into `out`.
// release_loosened: `s` carries loosened release priors (the release camera is suspect).
ModellingPasses modelling_passes(const Study& s, const AnalyzeOptions& o,
                                 const std::vector<std::string>& cands, const Baseline& base,
                                 bool release_loosened, AnalysisResult& out) {
  // 2. Nominal fit (releases refined, no extra term).
  const detail::NominalFitPass nom = detail::nominal_fit_pass(s, o, release_loosened);

  // 3. Evidence from residual accelerations (physical terms: instrument terms have no force).
  out.evidence.clear();
  out.residuals = {};
  detail::accumulate_evidence(s, s.nominal, nom.fit.releases, detail::physics_of(cands), o.threads,
                              out.evidence, out.residuals);
  out.signatures = detail::pitch_signature(s, base.pred);
  out.signatures.along_track_residual_accel_mps2 = detail::median(out.residuals.a_t);

  // 4. Forward selection by BIC, cross-validation along the path.
  const detail::SelectionPass sel =
      detail::selection_pass(s, o, cands, out.data_checks, nom, release_loosened);
  out.candidates = sel.candidates;
  out.selected = sel.selected;
  out.selected_params = sel.fit.params;
  out.selected_terms = selected_terms(sel);
  out.tape_conflict_candidate = sel.tape_conflict_candidate;
  out.nominal_fit = {nom.fit.rms_normalised, nom.fit.bic,  nom.cv_rmse_m,
                     nom.cv_tape_rmse_m,     nom.fit.chi2, nom.fit.n_residuals};
  out.final_fit = {sel.fit.rms_normalised, sel.fit.bic,  sel.cv_rmse_m,
                   sel.cv_tape_rmse_m,     sel.fit.chi2, sel.fit.n_residuals};

  // 5. Final model and its errors from the release-camera estimates. With an instrument term
  // the data are corrected by it: before/after errors are those of the corrected tracks (the
  // tape is unchanged).
  ModellingPasses m;
  m.model = detail::model_of(s, sel.selected, sel.fit);
  m.fit = sel.fit;
  const FieldInstrument cur_ins = detail::instrument_of(sel.selected, sel.fit);
  out.instrument_correction = cur_ins;
  m.sf = cur_ins.neutral() ? s : detail::corrected_study(s, cur_ins);
  const Study& sf = m.sf;
  // The checks on the data as the selected instrument terms correct them.
  out.data_checks_corrected = cur_ins.neutral() ? out.data_checks : run_data_checks(sf, o);
  const Baseline base_r = cur_ins.neutral() ? base : predict_pass(sf, o, s.nominal);
  const Baseline fin = predict_pass(sf, o, m.model);
  out.baseline_uncorrected = base.metrics;
  out.baseline = base_r.metrics;
  out.final_metrics = fin.metrics;
  out.baseline_throws = base_r.err;
  out.final_throws = fin.err;
  if (!base_r.err.empty()) {
    const size_t rep = representative_throw(base_r.err);
    out.overlay.throw_id = sf.fit_throws[rep].id;
    out.overlay.measured = sf.fit_throws[rep].flight;
    out.overlay.alpha_meas_rad = track_alpha_rad(out.overlay.measured);
    out.overlay.nominal = base_r.pred[rep];
    out.overlay.final = fin.pred[rep];
  }
  return m;
}

// ---- 7. Conclusion ----------------------------------------------------------------------------
void conclude(AnalysisResult& out) {
  constexpr double kUnexplained = detail::kUnexplainedRms;
  const bool failed = !detail::failing_checks(out.data_checks).empty();
  const bool blocking =
      !detail::blocking_checks(out.data_checks_corrected, out.release_camera_suspect).empty();
  const bool none = out.selected.empty();
  out.status = none && out.nominal_fit.rms_normalised <= kUnexplained && !failed
                   ? AnalysisStatus::kNothingMissing
                   : (!none && out.final_fit.rms_normalised <= kUnexplained && !blocking
                          ? AnalysisStatus::kExplained
                          : AnalysisStatus::kUnexplained);
  out.message = std::string(to_string(out.status)) + ": " +
                (none ? std::string("nothing selected")
                      : "selected " + detail::join_names(out.selected, " + "));
}

}  // namespace

std::string AnalysisResult::brief_report() const {
  std::ostringstream os;
  os << message;
  for (auto& t : selected_terms)
    for (size_t i = 0; i < t.params.size(); ++i)
      os << "; " << t.name << " (" << t.kind << ") " << t.param_names[i] << " = "
         << detail::fmt_pm(t.params[i], t.params_std[i]);
  os << "; normalised RMS " << detail::fmt_g(nominal_fit.rms_normalised, 4) << " -> "
     << detail::fmt_g(final_fit.rms_normalised, 4);
  int bad = 0;
  for (auto& c : data_checks) bad += c.verdict == "fail";
  if (bad) os << "; " << bad << " data check(s) failed";
  return os.str();
}

std::string CandidateResult::kind() const {
  return !effects.empty() && is_instrument_name(effects.back()) ? "instrument" : "physics";
}

AnalysisResult analyze_campaign(const std::string& dir, const AnalyzeOptions& o) {
  o.validate();
  auto say = [&](const std::string& m) { detail::analyze_say(o, m); };
  const Study s_read = load_study(dir, o.javelin_path, o.verbose, o.threads);
  AnalysisResult out;
  out.options = o;
  out.context = campaign_context(dir, s_read);

  // 1. Baseline: simulation A from the release-camera estimates.
  const Baseline base = predict_pass(s_read, o, s_read.nominal);
  say("baseline (simulation A): median |distance error| " +
      detail::fmt_g(base.metrics.median_abs_distance_error_pct) + " %, trajectory RMSE " +
      detail::fmt_g(base.metrics.trajectory_rmse_m) + " m");

  // 1b. Data checks (no model, or only its rough size).
  out.data_checks = run_data_checks(s_read, o, &base.pred);
  for (auto& c : out.data_checks)
    if (c.verdict != "ok")
      say("data check " + c.name + " " + c.verdict + ": " + detail::fmt_g(c.value, 6) +
          " (expected " + detail::fmt_g(c.expected, 6) + " +- " + detail::fmt_g(c.tolerance, 3) +
          ")");
  const std::vector<std::string> cands = steered_candidates(o, out.data_checks);
  ModellingPasses m = modelling_passes(s_read, o, cands, base, false, out);
  // 1c. Before any modelling a camera comparison failed while the field track's free fall and
  // the tape agreed with the field camera, and the field-camera terms could not make the data
  // pass: the release camera is the likely culprit. Once more with its rate- and scale-sensitive
  // estimates (V0, phidot0, y0) loosened, so that the field track decides them, and the camera
  // comparisons no longer holding back physical terms (detail::blocking_checks). Runs only where
  // the first pass left a data check failing, so every campaign it explains is unchanged.
  if (detail::release_camera_suspect(out.data_checks) &&
      !detail::blocking_checks(out.data_checks_corrected, false).empty()) {
    say("the release camera is suspect: again with its V0, phidot0 and y0 priors loosened " +
        detail::fmt_g(detail::kReleasedPriorFactor) + " x");
    out.release_camera_suspect = true;
    m = modelling_passes(detail::with_release_priors_loosened(s_read), o, cands, base, true, out);
  }

  // 6. What is left (the nonparametric correction, when asked for).
  discrepancy_pass(m.sf, m.model, m.fit, o, out);

  // 7. Conclusion, then the writers.
  conclude(out);
  out.explanation = analysis_words(out);
  out.json = analysis_json(out);
  if (!o.report_dir.empty()) write_analysis_report(out, o.report_dir);
  return out;
}

}  // namespace turbojav

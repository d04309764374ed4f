// The closed loop on a campaign, analyze half (analyze.hpp, blind search for the missing term):
// analyze() returns the typed AnalysisResult -- data checks, candidates, selected terms, metrics,
// per-throw errors, fit summaries, residual evidence as typed fields, the per-throw, candidate
// and residual tables as numpy columns -- whose to_dict() is json.loads of the JSON text
// `jav_sim analyze --json` prints (analysis_json).
#include <limits>

#include "common.hpp"
#include "turbojav/analyze.hpp"

namespace turbojav::py_bindings {

namespace {

using R = AnalysisResult;

/// A candidate's terms joined by '+', as the JSON's 'effect' names it.
std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? "+" : "") + names[i];
  return s;
}

py::dict analysis_dict(const R& r) { return json_loads(analysis_json(r)); }

/// cv_rmse_m and cv_tape_rmse_m are < 0 when not computed (a candidate that failed an earlier
/// test): None in Python, as null in the JSON.
py::object optional_length(double v) { return v >= 0 ? py::object(py::float_(v)) : py::none(); }

/// Every candidate in the order tried (the JSON lists them sorted by BIC) as columns.
py::dict candidate_table(const R& r) {
  std::vector<std::string> effect, kind, reason;
  std::vector<double> bic, dbic, rms, fall, shift, cv, cv_tape;
  std::vector<bool> plausible, accepted;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const CandidateResult& c : r.candidates) {
    effect.push_back(joined(c.effects));
    kind.push_back(c.kind());
    bic.push_back(c.fit.bic);
    dbic.push_back(c.delta_bic);
    rms.push_back(c.fit.rms_normalised);
    fall.push_back(100 * c.rms_reduction);
    shift.push_back(c.distance_shift_m);
    cv.push_back(c.cv_rmse_m >= 0 ? c.cv_rmse_m : nan);
    cv_tape.push_back(c.cv_tape_rmse_m >= 0 ? c.cv_tape_rmse_m : nan);
    plausible.push_back(c.plausible);
    accepted.push_back(c.accepted);
    reason.push_back(c.reason);
  }
  py::dict d;
  d["effect"] = effect;
  d["kind"] = kind;
  d["bic"] = to_array(bic);
  d["delta_bic"] = to_array(dbic);
  d["rms_normalised"] = to_array(rms);
  d["rms_reduction_pct"] = to_array(fall);
  d["distance_shift_m"] = to_array(shift);
  d["cv_rmse_m"] = to_array(cv);
  d["cv_tape_rmse_m"] = to_array(cv_tape);
  d["plausible"] = py::array(py::cast(plausible)).attr("astype")("bool");
  d["accepted"] = py::array(py::cast(accepted)).attr("astype")("bool");
  d["reason"] = reason;
  return d;
}

/// The pooled residual samples of the nominal fit: the columns of residuals_nominal.csv.
py::dict residual_table(const R& r) {
  const ResidualSeries& s = r.residuals;
  std::vector<double> dphi, alpha;
  for (size_t k = 0; k < s.t.size(); ++k) {
    dphi.push_back(rad_to_deg(s.dphi[k]));
    alpha.push_back(rad_to_deg(s.alpha[k]));
  }
  py::dict d;
  d["throw_id"] = py::array_t<int>(static_cast<py::ssize_t>(s.id.size()), s.id.data());
  d["t_s"] = to_array(s.t);
  d["dx_m"] = to_array(s.dx);
  d["dy_m"] = to_array(s.dy);
  d["dphi_deg"] = to_array(dphi);
  d["alpha_deg"] = to_array(alpha);
  d["phidot_rad_s"] = to_array(s.phidot);
  d["V_mps"] = to_array(s.V);
  d["residual_moment_Nm"] = to_array(s.m_res);
  d["residual_along_track_accel_mps2"] = to_array(s.a_t);
  return d;
}

const char* const kTableNames = "'throws', 'candidates' or 'residuals'";

py::dict named_table(const R& r, const std::string& name) {
  if (name == "throws") return throws_table(r.baseline_throws, r.final_throws);
  if (name == "candidates") return candidate_table(r);
  if (name == "residuals") return residual_table(r);
  throw InvalidInput("table = '" + name + "', need " + kTableNames);
}

py::dict overlay_series(const R& r) {
  py::dict out;
  const OverlayThrow& o = r.overlay;
  if (o.throw_id <= 0) return out;
  out["measured"] = track_series(o.measured, o.alpha_meas_rad);
  out["nominal"] = sim_series(o.nominal.sim);
  out["final"] = sim_series(o.final.sim);
  return out;
}

AnalysisResult run_analyze(const py::object& campaign_dir, const py::object& candidates,
                           int max_effects, double bic_threshold, double min_rms_reduction,
                           double min_distance_shift_m, int cv_folds, const py::object& javelin,
                           int threads, bool verbose, const py::object& report_dir) {
  AnalyzeOptions o;
  if (!candidates.is_none()) o.candidates = candidates.cast<std::vector<std::string>>();
  o.max_effects = max_effects;
  o.bic_threshold = bic_threshold;
  o.min_rms_reduction = min_rms_reduction;
  o.min_distance_shift_m = min_distance_shift_m;
  o.cv_folds = cv_folds;
  o.threads = threads;
  o.verbose = verbose;
  if (!javelin.is_none()) o.javelin_path = path_arg(javelin, "javelin");
  if (!report_dir.is_none()) o.report_dir = path_arg(report_dir, "report_dir");
  const std::string dir = path_arg(campaign_dir, "campaign_dir");
  AnalysisResult r;
  {
    py::gil_scoped_release nogil;
    r = analyze_campaign(dir, o);
  }
  return r;
}

void bind_check_and_term_parts(py::module_& m) {
  py::class_<DataCheck>(m, "DataCheck", "One data check of analyze (before any modelling).")
      .def_readonly("name", &DataCheck::name,
                    "check name, e.g. free_fall_g_mps2 (unit in the name)")
      .def_readonly("value", &DataCheck::value, "measured value, in the unit of the name")
      .def_readonly("expected", &DataCheck::expected, "value a correct instrument gives, same unit")
      .def_readonly("tolerance", &DataCheck::tolerance,
                    "allowed |value - expected| (3 sigma of the data), same unit")
      .def_readonly("verdict", &DataCheck::verdict, "'ok', 'suspect' or 'fail'")
      .def_readonly("basis", &DataCheck::basis, "how the value and its tolerance were obtained")
      .def_readonly("points_to", &DataCheck::points_to, "instrument terms a failure points to")
      .def("__repr__", [](const DataCheck& c) {
        return "DataCheck(" + c.name + " = " + std::to_string(c.value) + ", " + c.verdict + ")";
      });
  py::class_<SelectedTerm>(m, "SelectedTerm", "One term of the selected model.")
      .def_readonly("name", &SelectedTerm::name, "canonical term name (the JSON's 'effect')")
      .def_readonly("kind", &SelectedTerm::kind, "'physics' or 'instrument'")
      .def_readonly("candidate", &SelectedTerm::candidate,
                    "index in AnalysisResult.candidates of the step that added it")
      .def_readonly("param_names", &SelectedTerm::param_names,
                    "parameter names (units in the names)")
      .def_readonly("params", &SelectedTerm::params, "fitted parameter values")
      .def_readonly("params_std", &SelectedTerm::params_std,
                    "larger of Gauss-Newton and the CV jackknife")
      .def("__repr__",
           [](const SelectedTerm& t) { return "SelectedTerm(" + t.name + ", " + t.kind + ")"; });
  using C = CandidateResult;
  py::class_<C>(m, "CandidateResult", "One candidate model (one or more terms) analyze tried.")
      .def_readonly("effects", &C::effects, "its terms (list of names)")
      .def_property_readonly(
          "effect", [](const C& c) { return joined(c.effects); },
          "the terms joined by '+' (the JSON's 'effect')")
      .def_property_readonly("kind", &C::kind, "'physics' or 'instrument' (the term it adds)")
      .def_property_readonly(
          "param_names", [](const C& c) { return c.fit.param_names; },
          "fitted parameter names '<term>.<param>'")
      .def_property_readonly(
          "params", [](const C& c) { return c.fit.params; }, "fitted parameter values")
      .def_property_readonly(
          "params_std", [](const C& c) { return c.fit.params_std; },
          "Gauss-Newton sigmas, scaled by the reduced chi^2")
      .def_property_readonly(
          "bic", [](const C& c) { return c.fit.bic; }, "BIC of its fit")
      .def_property_readonly(
          "rms_normalised", [](const C& c) { return c.fit.rms_normalised; },
          "normalised RMS residual of its fit (1 = camera noise)")
      .def_readonly("delta_bic", &C::delta_bic, "BIC change against the model it would extend")
      .def_readonly("rms_reduction", &C::rms_reduction,
                    "relative fall of the normalised RMS residual [-] (the JSON gives it in %)")
      .def_readonly("distance_shift_m", &C::distance_shift_m,
                    "median |predicted distance change| against that model [m]")
      .def_property_readonly(
          "cv_rmse_m", [](const C& c) { return optional_length(c.cv_rmse_m); },
          "leave-throws-out RMS position error [m]; None if not computed")
      .def_property_readonly(
          "cv_tape_rmse_m", [](const C& c) { return optional_length(c.cv_tape_rmse_m); },
          "held-out RMS landing-distance error against the tape [m]; None if not computed")
      .def_readonly("jackknife_std", &C::jackknife_std, "parameter sigmas from the CV folds")
      .def_readonly("plausible", &C::plausible, "every parameter within its term's plausible range")
      .def_readonly("accepted", &C::accepted, "passed every test of the selection rule")
      .def_readonly("reason", &C::reason, "why accepted or rejected, in words")
      .def("__repr__", [](const C& c) {
        return "CandidateResult(" + joined(c.effects) +
               (c.accepted ? ", accepted)" : ", rejected)");
      });
}

void bind_summary_parts(py::module_& m) {
  using F = ModelFitSummary;
  py::class_<F>(m, "ModelFitSummary", "Fit statistics of a model (nominal or selected).")
      .def_readonly("rms_normalised", &F::rms_normalised, "sqrt(chi2_tracks / n): 1 = camera noise")
      .def_readonly("bic", &F::bic, "BIC of the fit")
      .def_readonly("cv_rmse_m", &F::cv_rmse_m, "leave-throws-out RMS position error [m]")
      .def_readonly("cv_tape_rmse_m", &F::cv_tape_rmse_m,
                    "leave-throws-out RMS landing-distance error against the tape [m]")
      .def_readonly("chi2", &F::chi2, "total chi^2 of the fit")
      .def_readonly("n_residuals", &F::n_residuals, "residuals of the fit");
  using E = EvidenceScore;
  py::class_<E>(m, "EvidenceScore",
                "Residual evidence for one physical candidate (correlations with the change of "
                "the model's accelerations per unit of its first parameter).")
      .def_readonly("effect", &E::effect, "the candidate term")
      .def_readonly("r_moment", &E::r_moment, "correlation with the residual pitch acceleration")
      .def_readonly("r_force", &E::r_force, "same for the translational accelerations")
      .def_readonly("r_total", &E::r_total, "over all three components")
      .def_readonly("implied", &E::implied,
                    "parameter change the projection implies (the JSON's implied_param_change)");
  using P = PitchSignature;
  py::class_<P>(m, "PitchSignature",
                "Pitch-oscillation signatures of the nominal prediction (medians over throws).")
      .def_readonly("amp_ratio", &P::amp_ratio, "simulated / measured alpha amplitude [-]")
      .def_readonly("decay_meas_1_s", &P::decay_meas_1_s, "measured alpha decay rate [1/s]")
      .def_readonly("decay_sim_1_s", &P::decay_sim_1_s, "simulated alpha decay rate [1/s]")
      .def_readonly("phase_drift_s", &P::phase_drift_s,
                    "lag of the simulated alpha oscillation late in flight [s]")
      .def_readonly("along_track_residual_accel_mps2", &P::along_track_residual_accel_mps2,
                    "median along-track residual acceleration [m/s^2]");
  using I = FieldInstrument;
  py::class_<I>(m, "FieldInstrument",
                "Field-camera instrument terms (fit.hpp); neutral = (1, 1, 0).")
      .def_readonly("time_scale", &I::time_scale, "field track times / true times [-]")
      .def_readonly("pos_scale", &I::pos_scale, "field track positions / true positions [-]")
      .def_readonly("time_offset_s", &I::time_offset_s,
                    "field track time at the true release instant [s]")
      .def("neutral", &I::neutral, "True when no correction is applied");
  using X = AnalysisContext;
  py::class_<X>(m, "AnalysisContext", "The campaign as the analysis saw it.")
      .def_readonly("campaign_dir", &X::campaign_dir, "the campaign folder")
      .def_readonly("n_throws", &X::n_throws, "throws analysed")
      .def_readonly("javelin_source", &X::javelin_source, "where the javelin data came from")
      .def_readonly("warnings", &X::warnings, "warnings of the reading")
      .def_readonly("reynolds_dependence", &X::reynolds_dependence,
                    "the reduced table carries Re slopes")
      .def_readonly("noise", &X::noise, "pooled flight-track TrackNoise")
      .def_readonly("javelin_length_m", &X::javelin_length_m, "javelin length [m]")
      .def_readonly("field_rate_hz", &X::field_rate_hz, "median field-track frame rate [Hz]")
      .def_readonly("release_rate_hz", &X::release_rate_hz, "median release-track frame rate [Hz]")
      .def_readonly("static_margin_over_length", &X::static_margin_over_length,
                    "x_sm / l from the tunnel table (0 if none) [-]");
}

void bind_analysis_result(py::module_& m) {
  py::class_<R> c(m, "AnalysisResult",
                  "The finding of analyze() as data; to_dict() == `jav_sim analyze --json`.");
  c.def_property_readonly(
       "status", [](const R& r) { return std::string(to_string(r.status)); },
       "'nothing_missing', 'explained' or 'unexplained'")
      .def_readonly("message", &R::message, "status and the selected terms in one line")
      .def_readonly("explanation", &R::explanation, "the finding in words")
      .def_readonly("data_checks", &R::data_checks, "list of DataCheck on the data as given")
      .def_readonly("data_checks_corrected", &R::data_checks_corrected,
                    "the checks after the selected instrument terms correct the data")
      .def_readonly("instrument_correction", &R::instrument_correction,
                    "FieldInstrument of the selected instrument terms (neutral if none)")
      .def_readonly("release_camera_suspect", &R::release_camera_suspect,
                    "the cameras disagree while the field track's free fall and the tape agree "
                    "with the field camera: the release camera is the likely culprit")
      .def_readonly("candidates", &R::candidates,
                    "list of CandidateResult in the order tried (the JSON sorts them by BIC)")
      .def_readonly("selected_terms", &R::selected_terms, "list of SelectedTerm")
      .def_readonly("selected", &R::selected, "selected term names (empty: nothing selected)")
      .def_readonly("selected_params", &R::selected_params,
                    "every parameter of the selected model, fit order")
      .def_readonly("baseline", &R::baseline,
                    "Metrics of the nominal model from the release-camera estimates")
      .def_readonly("final_metrics", &R::final_metrics,
                    "Metrics of the selected model (the JSON's 'final')")
      .def_readonly("baseline_uncorrected", &R::baseline_uncorrected,
                    "baseline against the uncorrected field tracks")
      .def_readonly("baseline_throws", &R::baseline_throws,
                    "list of ThrowErrors of the nominal model, campaign order")
      .def_readonly("final_throws", &R::final_throws,
                    "list of ThrowErrors of the selected model, campaign order")
      .def_property_readonly(
          "throw_id", [](const R& r) { return throw_ids(r.baseline_throws); },
          "throw ids, campaign order (int array)")
      .def_readonly("nominal_fit", &R::nominal_fit, "ModelFitSummary of the nominal model")
      .def_readonly("final_fit", &R::final_fit, "ModelFitSummary of the selected model")
      .def_property_readonly(
          "nominal_rms_normalised", [](const R& r) { return r.nominal_fit.rms_normalised; },
          "normalised RMS residual of the nominal fit (1 = camera noise)")
      .def_property_readonly(
          "final_rms_normalised", [](const R& r) { return r.final_fit.rms_normalised; },
          "normalised RMS residual of the selected model's fit")
      .def_readonly("context", &R::context, "AnalysisContext: the campaign as analysed")
      .def_readonly("evidence", &R::evidence, "list of EvidenceScore, candidate order")
      .def_readonly("signatures", &R::signatures, "PitchSignature of the nominal model")
      .def_readonly("tape_conflict_candidate", &R::tape_conflict_candidate,
                    "index in candidates of the first step rejected for missing the tape by "
                    "more than the nominal model; -1 if none")
      .def_readonly("discrepancy_wins", &R::discrepancy_wins,
                    "the nonparametric dCm(alpha) correction predicts held-out throws better "
                    "(then to_dict()['discrepancy'] holds it)")
      .def_property_readonly(
          "overlay_throw_id", [](const R& r) { return r.overlay.throw_id; },
          "the representative throw of the overlay (median baseline |distance error|)")
      .def_property_readonly("overlay_series", &overlay_series,
                             "that throw as {'measured', 'nominal', 'final'} -> {t_s [s], x_m, "
                             "y_m [m], phi_deg, alpha_deg [deg]} arrays (fig3_overlay.csv)")
      .def("brief_report", &R::brief_report, "one-paragraph summary (status, terms, residuals)")
      .def("table", &named_table, py::arg("name") = "throws",
           "A table as {column: array}: 'throws' (the JSON's throws rows: throw_id, tape_m,\n"
           "baseline/final distance_m, error_pct, rmse_m, phi_rmse_deg), 'candidates' (every\n"
           "model tried, in order: effect, kind, bic, delta_bic, rms_normalised,\n"
           "rms_reduction_pct, distance_shift_m, cv_rmse_m, cv_tape_rmse_m (NaN: not computed),\n"
           "plausible, accepted, reason) or 'residuals' (the columns of residuals_nominal.csv).")
      .def(
          "to_dataframe",
          [](const R& r, const std::string& name) {
            return to_dataframe(named_table(r, name), "AnalysisResult.to_dataframe()",
                                "table(name)");
          },
          py::arg("name") = "throws",
          "table(name) as a pandas.DataFrame (pandas is optional; ImportError naming it if "
          "missing).")
      .def("__repr__", [](const R& r) { return "AnalysisResult(" + r.message + ")"; });
  def_dict_view(c, &analysis_dict, "The dict of `jav_sim analyze --json` (the same JSON text).");
}

}  // namespace

void bind_analyze(py::module_& m) {
  bind_check_and_term_parts(m);
  bind_summary_parts(m);
  bind_analysis_result(m);
  const AnalyzeOptions d;
  m.def("analyze", &run_analyze, py::arg("campaign_dir"), py::kw_only(),
        py::arg("candidates") = py::none(), py::arg("max_effects") = d.max_effects,
        py::arg("bic_threshold") = d.bic_threshold,
        py::arg("min_rms_reduction") = d.min_rms_reduction,
        py::arg("min_distance_shift_m") = d.min_distance_shift_m, py::arg("cv_folds") = d.cv_folds,
        py::arg("javelin") = py::none(), py::arg("threads") = d.threads, py::arg("verbose") = false,
        py::arg("report_dir") = py::none(),
        "Blind closed loop on a campaign folder: fit candidate extra terms, select by BIC,\n"
        "practical significance (relative RMS fall, or median distance shift [m]) and\n"
        "leave-throws-out cross-validation; explain what the nominal model lacks. Returns an\n"
        "AnalysisResult: status, explanation, data_checks, candidates, selected_terms (kind,\n"
        "params, params_std), baseline / final_metrics, per-throw ThrowErrors, table(name),\n"
        "brief_report(); to_dict() is the dict of `jav_sim analyze --json`. Defaults are the\n"
        "CLI's. candidates: effect names (None = turbojav_core.effect_names()); max_effects:\n"
        "terms added at most; bic_threshold: required BIC fall; min_rms_reduction [-];\n"
        "min_distance_shift_m [m]; cv_folds; javelin: JSON path; threads (0 = all cores);\n"
        "verbose: progress on stderr; report_dir: also write report.md and CSVs there.\n"
        "Releases the GIL.");
  // The name of the typed function before analyze() returned the same type (kept: one line).
  m.attr("analyze_campaign") = m.attr("analyze");
}

}  // namespace turbojav::py_bindings

// The closed loop on a campaign: fit (fit_campaign.hpp, the paper's section 3.1) and analyze
// (analyze.hpp, blind search for the missing term). fit() and analyze() return json.loads of
// the very JSON text the CLI prints, so the dicts equal `jav_sim fit --json` and
// `jav_sim analyze --json`; fit_campaign() and analyze_campaign() return the typed results,
// whose to_dict() is that dict.
#include "common.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/fit_campaign.hpp"

namespace turbojav::py_bindings {

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

namespace {

std::string path_arg(const py::object& o, const char* what) {
  std::string p;
  if (!as_path(o, p))
    throw InvalidInput(std::string(what) + " = " + py::repr(o).cast<std::string>() +
                       ", need a path");
  return p;
}

FitCampaignResult run_fit_result(const py::object& campaign_dir, const std::string& effect,
                                 const py::object& throw_id, const py::object& fig3_k,
                                 const py::object& javelin, double tape_sigma_m, int threads,
                                 bool verbose) {
  FitCampaignOptions o;
  o.effect = effect;
  o.threads = threads;
  o.verbose = verbose;
  o.tape_sigma_m = tape_sigma_m;
  if (!javelin.is_none()) o.javelin_path = path_arg(javelin, "javelin");
  if (!throw_id.is_none()) {
    o.fig3_throw = throw_id.cast<int>();
    detail::require(o.fig3_throw > 0, "throw_id", o.fig3_throw, "> 0 (a throw id of throws.csv)");
  }
  if (!fig3_k.is_none()) {
    o.fig3_k = fig3_k.cast<double>();
    detail::require(std::isfinite(o.fig3_k) && o.fig3_k >= 0.0, "fig3_k", o.fig3_k, ">= 0");
  }
  const std::string dir = path_arg(campaign_dir, "campaign_dir");
  FitCampaignResult r;
  {
    py::gil_scoped_release nogil;
    r = fit_campaign(dir, o);
  }
  return r;
}

py::dict fit_dict(const FitCampaignResult& r) { return json_loads(fit_campaign_json(r)); }

// Fig. 3 as {series: {column: array}} (what --fig3-out writes, from the typed data).
py::dict fig3_series(const FitCampaignResult& r) {
  py::dict out;
  const Fig3Data& g = r.fig3;
  if (g.throw_id <= 0) return out;
  const Track& t = g.measured;
  std::vector<double> phi_deg, alpha_deg;
  for (size_t k = 0; k < t.size(); ++k) {
    phi_deg.push_back(rad_to_deg(t.phi_rad[k]));
    alpha_deg.push_back(rad_to_deg(g.alpha_meas_rad[k]));
  }
  py::dict m;
  m["t_s"] = to_array(t.t_s);
  m["x_m"] = to_array(t.x_m);
  m["y_m"] = to_array(t.y_m);
  m["phi_deg"] = to_array(phi_deg);
  m["alpha_deg"] = to_array(alpha_deg);
  out["measured"] = m;
  for (auto [name, R] : {std::pair<const char*, const SimResult*>{"simulation_A", &g.simulation_A},
                         {"simulation_B", &g.simulation_B}}) {
    std::vector<double> c[5];
    for (int k = 0; k < R->samples.rows(); ++k) {
      c[0].push_back(R->samples(k, kColT));
      c[1].push_back(R->samples(k, kColX));
      c[2].push_back(R->samples(k, kColY));
      c[3].push_back(rad_to_deg(R->samples(k, kColPhi)));
      c[4].push_back(rad_to_deg(R->samples(k, kColAlpha)));
    }
    py::dict s;
    s["t_s"] = to_array(c[0]);
    s["x_m"] = to_array(c[1]);
    s["y_m"] = to_array(c[2]);
    s["phi_deg"] = to_array(c[3]);
    s["alpha_deg"] = to_array(c[4]);
    out[py::str(name)] = s;
  }
  return out;
}

py::object run_fit(const py::object& campaign_dir, const std::string& effect,
                   const py::object& throw_id, const py::object& fig3_k, const py::object& javelin,
                   double tape_sigma_m, int threads, bool verbose) {
  const FitCampaignResult r = run_fit_result(campaign_dir, effect, throw_id, fig3_k, javelin,
                                             tape_sigma_m, threads, verbose);
  py::dict d = fit_dict(r);
  if (r.fig3.throw_id > 0) d["fig3_series"] = fig3_series(r);
  return d;
}

// Per-throw columns (campaign order) as numpy arrays: the "throws" rows of the JSON.
struct FitColumn {
  const char* name;
  bool final;  // from final_throws (simulation B), else baseline_throws (simulation A)
  double ThrowErrors::*field;
  const char* doc;
};
const FitColumn kFitColumns[] = {
    {"tape_m", false, &ThrowErrors::distance_tape_m, "tape distances [m] per throw"},
    {"baseline_distance_m", false, &ThrowErrors::distance_sim_m,
     "simulation A distances [m] per throw"},
    {"final_distance_m", true, &ThrowErrors::distance_sim_m,
     "fitted simulation B distances [m] per throw"},
    {"baseline_error_pct", false, &ThrowErrors::distance_error_pct,
     "simulation A signed distance errors against the tape [%] per throw"},
    {"final_error_pct", true, &ThrowErrors::distance_error_pct,
     "simulation B signed distance errors against the tape [%] per throw"}};

py::array_t<double> fit_column(const FitCampaignResult& r, const FitColumn& col) {
  std::vector<double> v;
  for (auto& e : col.final ? r.final_throws : r.baseline_throws) v.push_back(e.*col.field);
  return to_array(v);
}

py::array_t<int> fit_throw_ids(const FitCampaignResult& r) {
  std::vector<int> v;
  for (auto& e : r.baseline_throws) v.push_back(e.id);
  return py::array_t<int>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::dict fit_throw_table(const FitCampaignResult& r) {
  py::dict d;
  d["throw_id"] = fit_throw_ids(r);
  for (const FitColumn& col : kFitColumns) d[col.name] = fit_column(r, col);
  return d;
}

void bind_fit_campaign_result(py::module_& m) {
  using R = FitCampaignResult;
  py::class_<R> c(m, "FitCampaignResult",
                  "The finding of fit_campaign as data; to_dict() == `jav_sim fit --json`.");
  c.def_property_readonly(
       "status", [](const R& r) { return std::string(to_string(r.status)); },
       "'converged' or 'not_converged' (the least-squares fit)")
      .def_readonly("message", &R::message, "the fit's message")
      .def_readonly("effect", &R::effect, "the fitted term, e.g. 'pitch_damping_quadratic'")
      .def_readonly("param_name", &R::param_name, "its parameter, e.g. 'k' (JSON keys k, k_std)")
      .def_readonly("param", &R::param, "fitted parameter value (unit of the term's parameter)")
      .def_readonly("param_std", &R::param_std,
                    "Gauss-Newton sigma of param, scaled by the reduced chi^2")
      .def_readonly("rms_normalised", &R::rms_normalised,
                    "normalised RMS residual of the fit (1 = camera noise)")
      .def_property_readonly("throw_id", &fit_throw_ids, "throw ids, campaign order (int array)")
      .def_property_readonly("fig3_series", &fig3_series,
                             "Fig. 3 as {'measured', 'simulation_A', 'simulation_B'} -> {t_s [s], "
                             "x_m, y_m [m], phi_deg, alpha_deg [deg]} arrays (empty without "
                             "throw_id)")
      .def("brief_report", &R::brief_report,
           "one line: status, parameter with sigma, median |distance error| A -> B")
      .def("__repr__", [](const R& r) { return "FitCampaignResult(" + r.brief_report() + ")"; });
  for (const FitColumn& col : kFitColumns)
    c.def_property_readonly(
        col.name, [col](const R& r) { return fit_column(r, col); }, col.doc);
  c.def("table", &fit_throw_table,
        "Per-throw columns {throw_id, tape_m, baseline_distance_m, final_distance_m,\n"
        "baseline_error_pct, final_error_pct: arrays}, campaign order (the JSON's throws).")
      .def(
          "to_dataframe",
          [](const R& r) {
            return to_dataframe(fit_throw_table(r), "FitCampaignResult.to_dataframe()", "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).");
  def_dict_view(c, &fit_dict, "The dict of `jav_sim fit --json` (the same JSON text).");
}

AnalysisResult run_analyze_result(const py::object& campaign_dir, const py::object& candidates,
                                  int max_effects, double bic_threshold, double min_rms_reduction,
                                  double min_distance_shift_m, int cv_folds,
                                  const py::object& javelin, int threads, bool verbose,
                                  const py::object& report_dir) {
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

py::object run_analyze(const py::object& campaign_dir, const py::object& candidates,
                       int max_effects, double bic_threshold, double min_rms_reduction,
                       double min_distance_shift_m, int cv_folds, const py::object& javelin,
                       int threads, bool verbose, const py::object& report_dir) {
  return json_loads(run_analyze_result(campaign_dir, candidates, max_effects, bic_threshold,
                                       min_rms_reduction, min_distance_shift_m, cv_folds, javelin,
                                       threads, verbose, report_dir)
                        .json);
}

void bind_analysis_types(py::module_& m) {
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
      .def_readonly("name", &SelectedTerm::name, "canonical term name")
      .def_readonly("kind", &SelectedTerm::kind, "'physics' or 'instrument'")
      .def_readonly("param_names", &SelectedTerm::param_names,
                    "parameter names (units in the names)")
      .def_readonly("params", &SelectedTerm::params, "fitted parameter values")
      .def_readonly("params_std", &SelectedTerm::params_std,
                    "larger of Gauss-Newton and the CV jackknife")
      .def("__repr__",
           [](const SelectedTerm& t) { return "SelectedTerm(" + t.name + ", " + t.kind + ")"; });
  py::class_<AnalysisResult>(
      m, "AnalysisResult",
      "The finding of analyze_campaign as data; to_dict() == `jav_sim analyze --json`.")
      .def_property_readonly(
          "status", [](const AnalysisResult& r) { return std::string(to_string(r.status)); },
          "'nothing_missing', 'explained' or 'unexplained'")
      .def_readonly("message", &AnalysisResult::message,
                    "status and the selected terms in one line")
      .def_readonly("explanation", &AnalysisResult::explanation, "the finding in words")
      .def_readonly("data_checks", &AnalysisResult::data_checks,
                    "list of DataCheck on the data as given")
      .def_readonly("data_checks_corrected", &AnalysisResult::data_checks_corrected,
                    "the checks after the selected instrument terms correct the data")
      .def_readonly("release_camera_suspect", &AnalysisResult::release_camera_suspect,
                    "the cameras disagree while the field track's free fall and the tape agree "
                    "with the field camera: the release camera is the likely culprit")
      .def_readonly("selected_terms", &AnalysisResult::selected_terms, "list of SelectedTerm")
      .def_readonly("selected", &AnalysisResult::selected,
                    "selected term names (empty: nothing selected)")
      .def_property_readonly(
          "nominal_rms_normalised",
          [](const AnalysisResult& r) { return r.nominal_fit.rms_normalised; },
          "normalised RMS residual of the nominal fit (1 = camera noise)")
      .def_property_readonly(
          "final_rms_normalised",
          [](const AnalysisResult& r) { return r.final_fit.rms_normalised; },
          "normalised RMS residual of the selected model's fit")
      .def("brief_report", &AnalysisResult::brief_report,
           "one-paragraph summary (status, terms, residuals)")
      .def(
          "to_dict", [](const AnalysisResult& r) { return json_loads(r.json); },
          "the dict of `jav_sim analyze --json` (the same JSON text)")
      .def("__repr__", [](const AnalysisResult& r) { return "AnalysisResult(" + r.message + ")"; });
}

}  // namespace

void bind_fit(py::module_& m) {
  bind_analysis_types(m);
  bind_fit_campaign_result(m);
  m.def("fit", &run_fit, py::arg("campaign_dir"), py::arg("effect") = "pitch_damping_quadratic",
        py::arg("throw_id") = py::none(), py::arg("fig3_k") = py::none(), py::kw_only(),
        py::arg("javelin") = py::none(), py::arg("tape_sigma_m") = 0.05, py::arg("threads") = 0,
        py::arg("verbose") = false,
        "Least-squares fit of one term's parameter (default the pitch damping k of eq. 6 [-])\n"
        "over all throws of a campaign folder, releases refined jointly; simulation A (k = 0)\n"
        "against the fitted simulation B per throw -- the dict of `jav_sim fit --json`\n"
        "(k, k_std, baseline/final errors in m, %, deg, throws, ...).\n\n"
        "throw_id: also return Fig. 3 data of that throw under 'fig3_series' ({'measured',\n"
        "'simulation_A', 'simulation_B'} -> {t_s [s], x_m, y_m [m], phi_deg, alpha_deg [deg]}:\n"
        "what --fig3-out writes); fig3_k: k of simulation B there (None = fitted); javelin:\n"
        "JSON path (None = the campaign's, else Table 1); tape_sigma_m: tape sigma [m];\n"
        "threads: 0 = all cores; verbose: progress on stderr. Releases the GIL.");
  m.def("fit_campaign", &run_fit_result, py::arg("campaign_dir"),
        py::arg("effect") = "pitch_damping_quadratic", py::arg("throw_id") = py::none(),
        py::arg("fig3_k") = py::none(), py::kw_only(), py::arg("javelin") = py::none(),
        py::arg("tape_sigma_m") = 0.05, py::arg("threads") = 0, py::arg("verbose") = false,
        "fit() returning the typed FitCampaignResult (param, param_std, per-throw arrays [m, %],\n"
        "fig3_series arrays, brief_report(); to_dict() is the dict of `jav_sim fit --json`).\n"
        "Same arguments as fit(). Releases the GIL.");
  m.def(
      "analyze", &run_analyze, py::arg("campaign_dir"), py::kw_only(),
      py::arg("candidates") = py::none(), py::arg("max_effects") = 2,
      py::arg("bic_threshold") = 10.0, py::arg("min_rms_reduction") = 0.03,
      py::arg("min_distance_shift_m") = 0.05, py::arg("cv_folds") = 5,
      py::arg("javelin") = py::none(), py::arg("threads") = 0, py::arg("verbose") = false,
      py::arg("report_dir") = py::none(),
      "Blind closed loop on a campaign folder: fit candidate extra terms, select by BIC,\n"
      "practical significance (relative RMS fall, or median distance shift [m]) and\n"
      "leave-throws-out cross-validation; explain what the nominal model lacks -- the dict of\n"
      "`jav_sim analyze --json`. candidates: effect names (None = turbojav_core.effect_names());\n"
      "max_effects: terms added at most; bic_threshold: required BIC fall; min_rms_reduction\n"
      "[-]; min_distance_shift_m [m]; cv_folds; javelin: JSON path; threads (0 = all cores);\n"
      "verbose: progress on stderr; report_dir: also write report.md and CSVs there.\n"
      "Releases the GIL.");
  m.def(
      "analyze_campaign", &run_analyze_result, py::arg("campaign_dir"), py::kw_only(),
      py::arg("candidates") = py::none(), py::arg("max_effects") = 3,
      py::arg("bic_threshold") = 10.0, py::arg("min_rms_reduction") = 0.02,
      py::arg("min_distance_shift_m") = 0.05, py::arg("cv_folds") = 5,
      py::arg("javelin") = py::none(), py::arg("threads") = 0, py::arg("verbose") = false,
      py::arg("report_dir") = py::none(),
      "analyze() returning the typed AnalysisResult (status, data_checks, selected_terms with "
      "kind,\n"
      "params and params_std, brief_report(); to_dict() is the dict of `jav_sim analyze --json`).\n"
      "Defaults are the CLI's (max_effects 3, min_rms_reduction 0.02). Releases the GIL.");
}

}  // namespace turbojav::py_bindings

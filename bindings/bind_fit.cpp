// The closed loop on a campaign: fit (fit_campaign.hpp, the paper's section 3.1) and analyze
// (analyze.hpp, blind search for the missing term). Both return json.loads of the very JSON
// text the CLI prints, so the dicts equal `jav_sim fit --json` and `jav_sim analyze --json`.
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

py::object run_fit(const py::object& campaign_dir, const std::string& effect,
                   const py::object& throw_id, const py::object& fig3_k, const py::object& javelin,
                   double tape_sigma_m, int threads, bool verbose) {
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
  py::object d = json_loads(r.json);
  if (o.fig3_throw > 0 && !r.fig3_csv.empty()) {
    // series,t_s,x_m,y_m,phi_deg,alpha_deg -> {series: {column: array}} (what --fig3-out writes).
    py::dict all = csv_columns(r.fig3_csv);
    py::list series = all["series"];
    py::dict out;
    std::vector<std::string> names;
    for (auto s : series) {
      const std::string n = s.cast<std::string>();
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
    py::module_ np = py::module_::import("numpy");
    py::object labels = np.attr("asarray")(series);
    for (const auto& n : names) {
      py::object mask = labels.attr("__eq__")(py::str(n));
      py::dict cols;
      for (auto item : all) {
        const std::string c = item.first.cast<std::string>();
        if (c != "series") cols[py::str(c)] = item.second[mask];
      }
      out[py::str(n)] = cols;
    }
    d["fig3_series"] = out;
  }
  return d;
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

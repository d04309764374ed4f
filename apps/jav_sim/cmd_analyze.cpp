// jav_sim analyze: the blind closed loop on a campaign folder.
#include <iostream>

#include "cli.hpp"
#include "turbojav/analyze.hpp"

namespace turbojav::cli {
namespace {

int run_analyze(int argc, char** argv) {
  ArgParser p(
      "jav_sim analyze",
      "Close the loop on a campaign folder without being told what is in it: reduce the wind "
      "tunnel,\n"
      "estimate every release, simulate the nominal model (simulation A), find the residuals "
      "against\n"
      "the flight tracks, trace them to the missing effect(s), fit, and report the error before "
      "and after.\n"
      "Says 'nothing is missing' when the nominal model explains the data to the noise level.");
  p.positional("CAMPAIGN_DIR",
               "campaign folder (wind_tunnel.csv, throws.csv, tracks/, field_conditions.json)")
      .option("report", "OUT_DIR", "write report.md, analysis.json and the CSVs behind its figures")
      .option("candidates", "LIST",
              "comma-separated term names to try (default: the whole library)")
      .option("max-effects", "N", "largest number of terms added", "3")
      .option("bic-threshold", "X", "required BIC decrease", "10")
      .option("min-rms-reduction", "F", "required relative fall of the normalised RMS residual",
              "0.02")
      .option("min-distance-shift", "M", "or required median shift of predicted distances [m]",
              "0.05")
      .option("cv-folds", "K", "leave-throws-out folds", "5")
      .option("javelin", "FILE",
              "javelin JSON (default: the campaign's, else its README's Table 1)")
      .option("threads", "N", "worker threads (0 = all cores)", "0")
      .flag("quiet", "no progress on stderr")
      .flag("no-discrepancy",
            "do not fit the nonparametric dCm(alpha) correction (jav_sim discrepancy) that "
            "analyze otherwise fits when a residual above the noise remains, and reports when "
            "it wins in cross-validation")
      .flag("json", "print the finding as one JSON object on stdout");
  p.epilog(
      "Candidate terms, physics: pitch_damping_quadratic (k), pitch_damping_linear (Cmq), wind "
      "(wind_x_mps),\n"
      "wind_vertical (wind_y_mps), drag_scale, lift_scale, moment_scale, aero_scale (scale), "
      "drag_offset (dCd),\n"
      "lift_offset (dCl), moment_offset (dCm), drag_incidence (dCd2); instrument (the field "
      "camera's\n"
      "measurement model, applied to the comparison with its track, never to the flight):\n"
      "field_time_scale (scale: file times / true times), field_pos_scale (scale: file positions / "
      "true\n"
      "ones), field_time_offset (offset_s: file time of the true release instant).\n"
      "Data checks (free fall, the two cameras over their common time, tape against track, noise)\n"
      "run first; a failed one admits only instrument terms until one explains it.");
  if (!p.parse(argc, argv)) return 0;
  AnalyzeOptions o;
  if (p.given("candidates")) {
    std::string s = p.get("candidates"), item;
    std::stringstream ss(s);
    while (std::getline(ss, item, ',')) o.candidates.push_back(item);
  }
  o.max_effects = static_cast<int>(p.integer("max-effects"));
  o.bic_threshold = p.number("bic-threshold");
  o.min_rms_reduction = p.number("min-rms-reduction");
  o.min_distance_shift_m = p.number("min-distance-shift");
  o.cv_folds = static_cast<int>(p.integer("cv-folds"));
  o.threads = static_cast<int>(p.integer("threads"));
  o.verbose = !p.flag_set("quiet");
  o.discrepancy = !p.flag_set("no-discrepancy");
  o.javelin_path = p.get("javelin");
  o.report_dir = p.get("report");
  const AnalysisResult r = analyze_campaign(p.arg(0), o);
  if (p.flag_set("json")) {
    std::cout << r.json << "\n";
  } else {
    std::cout << r.explanation << "\n";
    std::cout << "selected: " << (r.selected.empty() ? std::string("nothing") : "");
    for (size_t i = 0; i < r.selected.size(); ++i) std::cout << (i ? " + " : "") << r.selected[i];
    std::cout << "\n";
  }
  if (!o.report_dir.empty()) std::cerr << "report written to " << o.report_dir << "/report.md\n";
  return 0;
}

const Register reg_analyze("analyze",
                           "blind closed loop: find, explain and fix what the model lacks",
                           run_analyze);

}  // namespace
}  // namespace turbojav::cli

#pragma once
/// @file analyze.hpp
/// @brief The closed loop on a campaign folder: wind-tunnel reduction -> release conditions ->
/// nominal model (simulation A) -> residuals -> diagnosis -> effect selection and fit ->
/// errors before and after. Told nothing about which effect is in the data.
///
/// Selection rule (in this order): a candidate (or a pair) is accepted only if
///  1. it is strongly supported: BIC falls by more than bic_threshold against the current model;
///  2. it is practically significant: the noise-normalised RMS residual falls by more than
///     min_rms_reduction, or the predicted distances move by more than min_distance_shift_m
///     (median over throws);
///  3. it predicts held-out throws better: leave-throws-out cross-validated RMS position error
///     (held-out throws simulated from their release-camera estimates) below the current model's.
/// Among accepted candidates the lowest BIC wins; a second term is added the same way.
#include <string>
#include <vector>

#include "turbojav/fit.hpp"
#include "turbojav/residuals.hpp"

namespace turbojav {

struct AnalyzeOptions {
  std::vector<std::string> candidates;  ///< effect names to try; empty = every effect_names()
  int max_effects = 3;                  ///< largest number of terms added (forward selection)
  double bic_threshold = 10.0;          ///< required BIC decrease ("very strong" evidence)
  double min_rms_reduction = 0.02;      ///< required relative fall of the normalised RMS residual
  double min_distance_shift_m = 0.05;   ///< or: median shift of predicted distances (tape sigma)
  double tape_sigma_m = 0.05;           ///< tape uncertainty (campaign README: about 5 cm)
  int cv_folds = 5;                     ///< leave-throws-out folds (>= 2)
  int threads = 0;                      ///< 0 = all cores
  double rtol = 1e-8;                   ///< simulation tolerance inside the fits
  bool verbose = true;                  ///< progress on stderr
  std::string javelin_path;             ///< override: javelin JSON; else campaign's, else Table 1
  std::string report_dir;               ///< non-empty: write CSVs + report.md there
  void validate() const;
};

/// Outcome of one candidate model (one or more terms).
struct CandidateResult {
  std::vector<std::string> effects;
  FitResult fit;
  double delta_bic = 0.0;          ///< against the model it would extend
  double rms_reduction = 0.0;      ///< relative fall of the normalised RMS residual
  double distance_shift_m = 0.0;   ///< median |predicted distance change| against that model
  double cv_rmse_m = -1.0;         ///< < 0: not computed (failed an earlier test)
  std::vector<double> jackknife_std;  ///< from the CV folds
  bool accepted = false;
  std::string reason;
};

struct AnalysisResult {
  std::string json;            ///< the whole finding as one JSON object (what --json prints)
  std::string explanation;     ///< a few sentences in words
  std::vector<std::string> selected;  ///< selected effect names, empty = nothing missing
  std::vector<double> selected_params;
};

/// Run the loop on a campaign folder. @throws DataError / InvalidInput / SolverError
AnalysisResult analyze_campaign(const std::string& dir, const AnalyzeOptions& options = {});

}  // namespace turbojav

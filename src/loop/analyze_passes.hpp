#pragma once
// The passes of analyze_campaign (private to src/loop). Each pass computes; none formats a
// report or writes a file (the writers are analyze_json.cpp, analyze_words.cpp,
// analyze_report.cpp, fed from the AnalysisResult the passes fill).
//   analyze.cpp           options, baseline, data-check steering, final model, discrepancy,
//                         conclusion, analyze_campaign (the order of the passes)
//   analyze_evidence.cpp  residual evidence and pitch signatures of the nominal model
//   analyze_select.cpp    terms, plausibility, candidate fits, cross-validation, selection
#include <iostream>
#include <string>
#include <vector>

#include "turbojav/analyze.hpp"

namespace turbojav::detail {

/// Normalised RMS above which the analysis says a residual remains (1 = camera noise).
constexpr double kUnexplainedRms = 1.10;

/// Progress on stderr when options.verbose.
inline void analyze_say(const AnalyzeOptions& o, const std::string& m) {
  if (o.verbose) std::cerr << "analyze: " << m << "\n";
}

// ---- Terms (analyze_select.cpp) -------------------------------------------------------------
std::vector<std::string> physics_of(const std::vector<std::string>& names);
std::vector<std::string> instruments_of(const std::vector<std::string>& names);
/// "physics" or "instrument".
std::string term_kind(const std::string& name);
/// The flight model of a fit of `names` (its physical terms; fit.params lists them first).
FlightModel model_of(const Study& s, const std::vector<std::string>& names, const FitResult& f);
/// The field camera's measurement model of a fit of `names` (neutral without instrument terms).
FieldInstrument instrument_of(const std::vector<std::string>& names, const FitResult& f);
/// The study with its field tracks as the true instrument would have recorded them.
Study corrected_study(const Study& s, const FieldInstrument& ins);
/// Names of the checks whose verdict is "fail".
std::vector<std::string> failing_checks(const std::vector<DataCheck>& cs);
/// The release camera is the likely culprit: a check comparing the two cameras fails (on the
/// data as the selected field-camera terms correct them) while the field track's own free fall
/// and the tape both agree with the field camera (verdict "ok").
bool release_camera_suspect(const std::vector<DataCheck>& cs);
/// The failing checks that hold back physical terms: failing_checks(), less the camera
/// comparisons when the release camera's estimates are loosened (with_release_priors_loosened).
std::vector<std::string> blocking_checks(const std::vector<DataCheck>& cs, bool release_loosened);
/// The study with the release priors a release-camera rate or scale error moves (V0, phidot0,
/// y0) kReleasedPriorFactor times less certain, so that the field track decides them.
constexpr double kReleasedPriorFactor = 100.0;
Study with_release_priors_loosened(const Study& s);

// ---- Evidence (analyze_evidence.cpp) --------------------------------------------------------
/// Residual accelerations of `model` (releases `rel`) against each candidate's signature, and
/// the pooled residual samples.
void accumulate_evidence(const Study& s, const FlightModel& model, const std::vector<Release>& rel,
                         const std::vector<std::string>& cands, int threads,
                         std::vector<EvidenceScore>& ev, ResidualSeries& series);
/// Pitch-oscillation signatures of `preds` (the nominal predictions) against the tracks; the
/// along-track acceleration is left 0 (it comes from the residual series).
PitchSignature pitch_signature(const Study& s, const std::vector<ThrowPrediction>& preds);

// ---- Selection (analyze_select.cpp) ---------------------------------------------------------
/// The nominal fit (releases refined, no extra term) and its cross-validation.
struct NominalFitPass {
  FitResult fit;
  double cv_rmse_m = 0.0, cv_tape_rmse_m = 0.0;
};
/// @param releases_from_field the release camera is suspect: held-out throws are predicted from
///        releases fitted to their own field tracks (Runner::held_out_release)
NominalFitPass nominal_fit_pass(const Study& s, const AnalyzeOptions& o,
                                bool releases_from_field = false);

/// Forward selection by BIC, then cross-validation along the nested path.
struct SelectionPass {
  std::vector<CandidateResult> candidates;  ///< every model tried, in the order tried
  std::vector<std::string> selected;        ///< the chosen model's terms
  FitResult fit;                            ///< the chosen model's fit
  double cv_rmse_m = 0.0, cv_tape_rmse_m = 0.0;
  std::vector<double> jackknife_std;
  std::vector<int> step_candidate;   ///< per selected term: its index in candidates
  int tape_conflict_candidate = -1;  ///< first path step rejected by the tape, -1 if none
};
/// @param cands  the candidate terms, in the order to try them
/// @param checks the data checks before any modelling (a failure admits instrument terms only)
/// @param release_loosened the study's release priors are loosened (the release camera is
///        suspect): camera comparisons do not hold back physical terms, and held-out throws are
///        predicted from releases fitted to their own field tracks
SelectionPass selection_pass(const Study& s, const AnalyzeOptions& o,
                             const std::vector<std::string>& cands,
                             const std::vector<DataCheck>& checks, const NominalFitPass& nominal,
                             bool release_loosened = false);

}  // namespace turbojav::detail

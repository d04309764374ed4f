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

#include "turbojav/discrepancy.hpp"
#include "turbojav/fit.hpp"
#include "turbojav/residuals.hpp"
#include "turbojav/status.hpp"
#include "turbojav/study.hpp"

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
  /// When the selected model leaves a normalised RMS above 1.10: fit the nonparametric
  /// dCm(alpha) correction (discrepancy.hpp) on the knots the flights inform (its support rule)
  /// and report it when it wins in cross-validation. It runs only then, so a campaign the
  /// library explains costs nothing more.
  bool discrepancy = true;
  /// Noise the campaign README states (data/campaign/README.md: field camera "about 2 cm and
  /// 1 deg", release camera "about 2 mm ... and 0.3 deg"); the data checks compare the noise
  /// estimated from the tracks with these.
  double stated_field_pos_noise_m = 0.02;
  double stated_field_phi_noise_deg = 1.0;
  double stated_release_pos_noise_m = 0.002;
  double stated_release_phi_noise_deg = 0.3;
  void validate() const;
};

/// @brief One check of the data that needs no aerodynamic model, or only its rough size.
/// Verdict: "ok" if |value - expected| <= tolerance, "suspect" up to 2 x tolerance, "fail"
/// beyond (the noise and free-fall checks are never worse than "suspect": a noisier camera is
/// not a fault of the measurement model, and free fall leans on the rough nominal model). Tolerances come from the data's own scatter (see `basis`).
struct DataCheck {
  std::string name;  ///< e.g. "free_fall_g_mps2" (unit in the name)
  double value = 0.0, expected = 0.0, tolerance = 0.0;
  std::string verdict;  ///< "ok", "suspect" or "fail"
  std::string basis;    ///< what was compared and where the tolerance comes from
  std::vector<std::string>
      points_to;  ///< instrument terms a failure points to (instrument_names())
};

/// @brief The data checks of analyze, in this order:
///  - free_fall_g_mps2: g x median over throws of a_meas / a_nominal, the mean vertical
///    accelerations of the field track and of the nominal model at the same frames (quadratic
///    fits over the whole track): the model corrects the aerodynamic part. A field time scale s
///    gives g / s^2, a position scale s gives s g. Tolerance: 3 sigma of the median (robust
///    scatter over throws) + half the nominal model's aerodynamic share of the vertical
///    acceleration (the rough model may be that far off); never worse than "suspect" (a missing
///    damping term moves it by a few percent of g: it informs, the model-free checks steer);
///  - cameras_position_ratio: field / release camera positions (x, y about the ground point
///    below the release) over their common time (the release track's span, first 0.1 s),
///    least squares over all throws; tolerance 3 sigma from the field noise;
///  - cameras_velocity_ratio: field / release camera velocity (line fits over the same window);
///    a time scale s gives 1 / s, a position scale s gives s;
///  - cameras_time_shift_s: shift along the path of the field track against the release
///    track over the common time (a synchronisation offset);
///  - tape_vs_track_ratio: landing point extrapolated from the field track's last 8 frames
///    (quadratic in time to y = 0) over the tape, median over throws (a position scale s gives
///    s; times do not change the path);
///  - field/release_pos_noise_m, field/release_phi_noise_deg: noise estimated from the tracks
///    (third differences) against the stated noise (AnalyzeOptions), tolerance 100 % (the
///    README says "about").
/// @param s       the study; its fit_throws' flight tracks are the ones checked
/// @param nominal predictions of s.nominal at the flight frames (nullptr: computed here)
std::vector<DataCheck> run_data_checks(const Study& s, const AnalyzeOptions& options,
                                       const std::vector<ThrowPrediction>* nominal = nullptr);

/// Outcome of one candidate model (one or more terms).
struct CandidateResult {
  std::vector<std::string> effects;
  FitResult fit;
  double delta_bic = 0.0;             ///< against the model it would extend
  double rms_reduction = 0.0;         ///< relative fall of the normalised RMS residual
  double distance_shift_m = 0.0;      ///< median |predicted distance change| against that model
  double cv_rmse_m = -1.0;            ///< < 0: not computed (failed an earlier test)
  double cv_tape_rmse_m = -1.0;       ///< held-out RMS landing-distance error against the tape
  std::vector<double> jackknife_std;  ///< from the CV folds
  bool plausible = true;              ///< every parameter within its term's plausible range
  bool accepted = false;
  std::string reason;
  /// "physics" or "instrument": the kind of the term this candidate adds (effects.back())
  std::string kind() const;
};

/// One term of the selected model.
struct SelectedTerm {
  std::string name;    ///< effect (effects.hpp) or instrument term (fit.hpp)
  int candidate = -1;  ///< index in AnalysisResult::candidates of the step that added it
  std::string kind;    ///< "physics" or "instrument"
  std::vector<std::string> param_names;  ///< e.g. {"k"}
  std::vector<double> params;
  std::vector<double> params_std;  ///< the larger of Gauss-Newton and the CV jackknife
};

/// Fit statistics of a model (the nominal one or the selected one).
struct ModelFitSummary {
  double rms_normalised = 0.0;  ///< sqrt(chi2_tracks / n): 1 = camera noise
  double bic = 0.0;
  double cv_rmse_m = 0.0;       ///< leave-throws-out RMS position error
  double cv_tape_rmse_m = 0.0;  ///< leave-throws-out RMS landing-distance error against the tape
  double chi2 = 0.0;            ///< total chi^2 of the fit (FitResult::chi2)
  long n_residuals = 0;         ///< residuals of the fit (FitResult::n_residuals)
};

/// @brief Residual evidence for one physical candidate: correlations of the nominal model's
/// residual accelerations (smoothed second differences of track - prediction, noise-normalised)
/// with the change of the model's accelerations per unit of the candidate's first parameter.
struct EvidenceScore {
  std::string effect;
  double r_moment = 0.0;  ///< correlation with the residual pitch acceleration
  double r_force = 0.0;   ///< same for the translational accelerations (x and y pooled)
  double r_total = 0.0;   ///< over all three components
  double implied = 0.0;   ///< parameter change the projection implies
};

/// Pitch-oscillation signatures of the nominal prediction against the tracks (medians over
/// throws) and the median along-track residual acceleration.
struct PitchSignature {
  double amp_ratio = 0.0;       ///< simulated / measured alpha amplitude
  double decay_meas_1_s = 0.0;  ///< envelope decay rate of the measured alpha, 1/s
  double decay_sim_1_s = 0.0;   ///< same for the simulated alpha
  double phase_drift_s = 0.0;   ///< lag of the simulated alpha oscillation late in flight
  double along_track_residual_accel_mps2 = 0.0;  ///< median over the residual samples
};

/// Pooled residual samples of the nominal fit (track - prediction, above ground), campaign
/// order: what residuals_nominal.csv holds. All vectors have the same length.
struct ResidualSeries {
  std::vector<int> id;                   ///< throw id
  std::vector<double> t, dx, dy, dphi;   ///< t_s, dx_m, dy_m, dphi_rad
  std::vector<double> alpha, phidot, V;  ///< alpha_rad, phidot_rad_s, V_mps
  std::vector<double> m_res;             ///< residual moment I * d2(dphi)/dt2, N m
  std::vector<double> a_t;               ///< residual along-track acceleration, m/s^2
};

/// The campaign as the analysis saw it (what the JSON and the words quote).
struct AnalysisContext {
  std::string campaign_dir;
  size_t n_throws = 0;
  std::string javelin_source;
  std::vector<std::string> warnings;
  bool reynolds_dependence = false;  ///< the reduced table carries Re slopes
  Environment env;                   ///< the field air and g
  TrackNoise noise;                  ///< pooled flight-track noise
  double javelin_length_m = 0.0;
  double field_rate_hz = 0.0;    ///< median frame rate of the field tracks' files
  double release_rate_hz = 0.0;  ///< median frame rate of the release tracks' files
  /// x_sm / l from Cm ~ -(x_sm / l) Cn of the tunnel table (0 < alpha <= 20 deg), 0 if none.
  double static_margin_over_length = 0.0;
};

/// One throw's measured path with the nominal and final predictions (fig3_overlay.csv): the
/// throw whose baseline |distance error| is closest to the median.
struct OverlayThrow {
  int throw_id = 0;
  Track measured;                      ///< as corrected by the selected instrument terms
  std::vector<double> alpha_meas_rad;  ///< track_alpha_rad(measured)
  ThrowPrediction nominal, final;      ///< at the measured frames
};

/// What the analysis concluded, in the one status family (status.hpp):
///  - kNothingMissing: nothing selected and the nominal model is at the noise level;
///  - kExplained: terms selected; the final residual is at the noise level, the data pass;
///  - kUnexplained: a residual above the noise remains, or a data check still fails.
using AnalysisStatus = Status;

/// The finding of analyze_campaign as data (the JSON, the words and the report are written
/// from the same computation; `json` is what `jav_sim analyze --json` prints).
struct AnalysisResult {
  AnalysisStatus status = AnalysisStatus::kNothingMissing;
  std::string message;                 ///< one line: status and the selected terms
  std::vector<DataCheck> data_checks;  ///< before any modelling
  std::vector<DataCheck>
      data_checks_corrected;  ///< on the data as the selected instrument terms correct them
  FieldInstrument instrument_correction;  ///< neutral unless an instrument term is selected
  /// A camera comparison failed while the field track's free fall and the tape agree with the
  /// field camera: the release camera is the likely culprit, and its V0, phidot0 and y0 were
  /// given 100 x their stated uncertainty in every fit (the field track decides them)
  bool release_camera_suspect = false;
  std::vector<CandidateResult> candidates;  ///< every model tried, in the order tried
  std::vector<SelectedTerm> selected_terms;
  Metrics baseline, final_metrics;  ///< predictions from the release-camera estimates
  std::vector<ThrowErrors> baseline_throws, final_throws;  ///< per throw, campaign order
  ModelFitSummary nominal_fit, final_fit;
  Metrics baseline_uncorrected;  ///< = baseline, but against the uncorrected field tracks
  AnalysisContext context;
  AnalyzeOptions options;               ///< as run
  std::vector<EvidenceScore> evidence;  ///< per physical candidate, candidate order
  PitchSignature signatures;
  ResidualSeries residuals;  ///< of the nominal fit
  OverlayThrow overlay;
  /// Index in candidates of the first step on the selection path rejected because its held-out
  /// landing distances miss the tape by more than the nominal model's; -1 if none.
  int tape_conflict_candidate = -1;
  /// The nonparametric dCm(alpha) correction (AnalyzeOptions::discrepancy), when it was fitted.
  DiscrepancyResult discrepancy;
  bool discrepancy_wins = false;      ///< it predicts held-out throws better than the library
  AeroTable corrected_aero;           ///< the final model's table corrected by it (if it wins)
  std::string json;                   ///< the whole finding as one JSON object (what --json prints)
  std::string explanation;            ///< a few sentences in words
  std::vector<std::string> selected;  ///< selected term names, empty = nothing selected
  std::vector<double> selected_params;  ///< every parameter of the selected model, fit order
  /// Status, selected terms with their parameters, normalised residual nominal -> final.
  std::string brief_report() const;
};

/// Run the loop on a campaign folder; fills `explanation` (analysis_words) and `json`
/// (analysis_json) and, with options.report_dir, writes the report folder
/// (write_analysis_report). @throws DataError / InvalidInput / SolverError
AnalysisResult analyze_campaign(const std::string& dir, const AnalyzeOptions& options = {});

/// The finding in a few sentences (analyze_words.cpp).
std::string analysis_words(const AnalysisResult& r);
/// The whole finding as one JSON object, indented by 2 (analyze_json.cpp): what --json prints.
std::string analysis_json(const AnalysisResult& r);
/// The report folder (analyze_report.cpp): analysis.json (r.json), throws_before_after.csv,
/// residuals_nominal.csv, fig3_overlay.csv, report.md and, when the discrepancy wins,
/// corrected_aero.csv. Creates `dir`. @throws DataError if it cannot be created or written
void write_analysis_report(const AnalysisResult& r, const std::string& dir);

}  // namespace turbojav

#pragma once
/// @file discrepancy.hpp
/// @brief What the library leaves unexplained: a smooth, nonparametric correction dC(alpha) of
/// one aerodynamic coefficient, fitted by the same trajectory matching as every other term
/// (fit()), its smoothness chosen by leave-throws-out cross-validation, with a +-1 sigma band.
///
/// Model: the study's table plus a CoefficientCorrection (effects.hpp) whose parameters are dC
/// at the table's own alpha rows (mirrored like the table: Cd even, Cl and Cm odd), placed
/// before the library's terms, which are refitted jointly (FitProblem order: correction first,
/// then the library terms at their fitted values). The library's scale of the same coefficient
/// (moment_scale for Cm, lift_scale for Cl, drag_scale for Cd) is exactly a correction on the
/// same knots, (s - 1) C_i: it is absorbed into the correction's start and not refitted, so the
/// correction is the whole in-flight deviation from the tunnel's value.
///
/// Roughness penalty (FitPenalty): lambda sum_j (h^2 D2_j dC)^2 over the interior knots of the
/// mirrored knot sequence, D2_j the divided second difference (plain second differences on
/// uniform knots, h their mean spacing). Its null space is the parametric limit: dC = c alpha
/// (odd), dC = const (even). lambda = rho * tr(S_cc) / P_c, with S_cc the correction block of the
/// Schur-reduced Gauss-Newton information (releases eliminated) at the start, so rho is
/// dimensionless and the grid means the same for any campaign size or noise.
///
/// Cross-validation (the same folds and error as analyze: throw i in fold i % K; held-out throws
/// simulated from their release-camera estimates; RMS position error over all held-out frames),
/// linearised so that a whole rho grid costs one Jacobian pass: at a point (g*, n*) each throw's
/// Schur-reduced normal equations (S_i, b_i) come from one variational run (throw_jacobian());
/// the fold fit at lambda is the Gauss-Newton step from there,
///   g_f = g* - (sum_{i in train} S_i + lambda Q)^-1 (sum_{i in train} b_i + lambda Q g*),
/// and the held-out throws are simulated (CVODE) at g_f. Rounds: the first linearisation point
/// is the library fit with the correction at its start; the chosen rho (the largest within
/// cv_tie of the lowest CV RMSE) is fitted in full by fit(), the CV is linearised again at that
/// fit, and a different choice is fitted again (max_rounds full fits at most); the reported
/// curve is the one linearised at the last full fit. The library model's CV is computed the
/// same way at its own fit, so that the two are compared alike; the correction wins when its CV
/// RMSE is below the library's by more than cv_margin.
///
/// Band (+-1 sigma, an RMS error): the penalised Gauss-Newton covariance of the final fit
/// (FitResult::covariance, scaled by max(1, reduced chi^2) like every fit's) plus the square of
/// the penalty's plug-in smoothing bias b = -(S + lambda Q)^-1 lambda Q g (S the reduced
/// information at the fit): the covariance alone is the noise's share and misses how much the
/// penalty flattens a peak or a kink (measured: 3.5 sigma short at a kink without b). Both are
/// propagated through the spline (it is linear in the knot values) to any alpha.
///
/// Outliers (DiscrepancyOptions::exclude_outliers): throws whose residual the corrected model
/// still leaves far above the others' (a tumble past the tunnel's range, a tracking failure) are
/// left out and the whole fit and CV repeated once without them; a least-squares correction
/// would otherwise be pulled toward what it cannot explain (measured on blind row mf-cmband:
/// peak +0.091 with its 3 worst throws in, +0.143 without, for a truth of +0.15).
#include <string>
#include <vector>

#include "turbojav/fit.hpp"
#include "turbojav/status.hpp"
#include "turbojav/study.hpp"

namespace turbojav {

/// Coefficient index (0 Cd, 1 Cl, 2 Cm) of "Cd", "Cl", "Cm". @throws InvalidInput otherwise
int coefficient_index(const std::string& name);
/// "Cd", "Cl", "Cm".
std::string coefficient_name(int index);

struct DiscrepancyOptions {
  std::string coefficient = "Cm";  ///< "Cm", "Cl" or "Cd"
  /// Relative penalty weights rho (lambda = rho tr(S_cc) / P_c), increasing, > 0: a log grid
  /// from nearly free knots to nearly the parametric limit.
  /// Half-decade steps: the CV curve is flat near its minimum, and the smoothest weight within
  /// cv_tie should not be a whole decade heavier than the minimum.
  std::vector<double> rho = {1e-4, 3.16e-4, 1e-3, 3.16e-3, 1e-2, 3.16e-2, 0.1, 0.316,
                             1.0,  3.16,    10.0, 31.6,    100., 316.,    1e3};
  int max_rounds = 2;          ///< full fits at most (each a new linearisation point)
  int cv_folds = 5;            ///< leave-throws-out folds (>= 2), as analyze
  double cv_tie = 0.002;       ///< the smoothest rho within this fraction of the lowest CV RMSE
  double cv_margin = 0.002;    ///< the correction wins if its CV RMSE < library's (1 - margin)
  double tape_sigma_m = 0.05;  ///< tape uncertainty, as the fit's
  double rtol = 1e-8;          ///< simulation tolerance of the fits and predictions
  /// Band's bias term: its pilot fit has a penalty this many times lighter (1 = the estimate
  /// itself, 0 = no bias term: the Gauss-Newton covariance alone).
  double bias_pilot = 100.0;
  /// Support: a knot (a table row) carries a free parameter only if at least
  /// max(support_min_throws, ceil(support_fraction x throws)) throws have 3 or more frames
  /// between its neighbouring rows (where its spline weight is largest), and the rows below it do
  /// too, and it lies at or below alpha_max_deg (the issue's [0, 50] deg); above, dC is held at
  /// 0 (the tunnel is kept): one tumbling throw cannot carry a finding at the table's edge.
  double alpha_max_deg = 50.0;
  int support_min_throws = 3;
  double support_fraction = 0.1;
  /// Refit once without the throws the corrected model leaves far above the others: mean
  /// squared normalised residual > 4 x the median throw's, together > 50 % of the total
  /// (src/loop/residual_concentration.hpp), when at least max(10, 2 cv_folds) throws remain.
  /// Their ids are in DiscrepancyResult::excluded_throws.
  bool exclude_outliers = true;
  int threads = 0;             ///< 0 = all cores
  bool verbose = false;        ///< progress on stderr
  std::vector<Release> start;  ///< warm-start releases (e.g. the library fit's); empty = priors
  void validate() const;
};

/// One rho of the cross-validation curve.
struct DiscrepancyCvPoint {
  double rho = 0.0, lambda = 0.0;
  double cv_rmse_m = 0.0;  ///< +inf if a held-out simulation failed
  double edf = 0.0;        ///< effective number of correction parameters, tr((S + lambda Q)^-1 S)
};

struct DiscrepancyResult {
  /// How it ended (status.hpp): converged / not_converged (the final penalised fit), failed
  Status status = Status::kFailed;
  std::string message;
  /// The correction predicts held-out throws better: CV RMSE < library's (1 - cv_margin)
  bool wins = false;
  std::string coefficient;         ///< "Cm", "Cl" or "Cd"
  std::vector<double> alpha_deg;   ///< the knots (the table's alpha rows)
  std::vector<double> delta;       ///< dC at the knots (0 at 0 for Cl, Cm)
  std::vector<double> delta_std;   ///< its +-1 sigma band (variance and smoothing bias)
  std::vector<double> delta_bias;  ///< the plug-in smoothing bias in it (see the file comment)
  std::vector<double> tunnel;      ///< the table's value at the knots (at its reference Re)
  double alpha_visited_deg = 0.0;  ///< 99 % of the flights' frames have |alpha| below this
  /// The last knot with a free parameter (DiscrepancyOptions' support rule); dC = 0 above the
  /// next knot, and delta_std = 0 at the held knots
  double alpha_supported_deg = 0.0;
  /// |alpha| of the largest |dC|, on a 0.1 deg grid from the first knot to the lower of
  /// alpha_supported_deg and alpha_visited_deg (beyond, the correction is not a finding)
  double peak_alpha_deg = 0.0;
  double peak_delta = 0.0, peak_delta_std = 0.0;
  double peak_tunnel = 0.0;                   ///< the table's value there
  double cv_rmse_m = -1.0;                    ///< correction model, at the chosen rho
  double library_cv_rmse_m = -1.0;            ///< library model, same folds and linearisation
  double rho = 0.0, lambda = 0.0, edf = 0.0;  ///< chosen weight and effective parameters
  std::vector<DiscrepancyCvPoint> cv_curve;   ///< of the last round
  FitResult fit;                    ///< the final penalised fit (correction first, then library)
  std::vector<EffectSpec> library;  ///< the library terms at their refitted values
  FlightModel corrected_model;      ///< corrected table + the library terms (refitted)
  /// Ids of throws left out of the fit and its cross-validation (analyze leaves out throws the
  /// correction cannot explain either: residual_concentration.hpp); empty = every throw
  std::vector<int> excluded_throws;
  double seconds = 0.0;  ///< wall time
  std::string brief_report() const;
};

/// @brief Fit the correction of options.coefficient to the study's throws on top of the best
/// library model (its table and javelin are the base; its effects are the library terms).
/// Instrument terms of the field camera are not flight-model terms: when analyze selected one,
/// pass a study whose flight tracks are already corrected by it (they are held fixed here).
/// @param library_model e.g. the study's nominal model plus analyze's selected terms
/// @throws InvalidInput on bad options; a failing fit is reported in the result (Status::kFailed)
DiscrepancyResult fit_discrepancy(const Study& study, const FlightModel& library_model,
                                  const DiscrepancyOptions& options = {});

/// The correction as a term (its knots and fitted values), e.g. to simulate with it.
EffectPtr discrepancy_effect(const DiscrepancyResult& r);

/// @brief The table with the correction added at its rows (exact: the same natural spline and
/// continuation as table + correction); Reynolds slopes and the alpha = 0 balance offsets kept.
/// @throws InvalidInput if the result's knots are not the table's rows
AeroTable corrected_table(const AeroTable& table, const DiscrepancyResult& r);

/// Aero CSV `alpha_deg,Cd,Cl,Cm[,dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref],d<C>_correction,
/// d<C>_correction_std` as read_aero_csv() reads it (the last two columns are ignored there).
std::string corrected_aero_csv(const AeroTable& corrected, const DiscrepancyResult& r);

/// The JSON object {coefficient, alpha_deg[], delta[], delta_std[], peak_alpha_deg,
/// peak_delta, cv_rmse_m} plus status, wins, tunnel[], peak_delta_std, library_cv_rmse_m, rho, lambda,
/// edf and cv_curve[] ({rho, lambda, cv_rmse_m, edf}).
std::string discrepancy_json(const DiscrepancyResult& r);

/// @brief In words, relative to the tunnel's value: "the in-flight Cm is 0.12 less negative than
/// the tunnel's between 6 and 17 deg (peak +0.12 +- 0.01 at 11.2 deg, 14 % of the tunnel's
/// -0.86)". The range is where |dC| >= half its peak, around the peak.
std::string discrepancy_words(const DiscrepancyResult& r);

}  // namespace turbojav

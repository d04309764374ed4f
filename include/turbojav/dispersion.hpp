#pragma once
/// @file dispersion.hpp
/// @brief Release scatter: the distance distribution of an athlete's throws around an aim, the
/// Sobol sensitivity of the distance to each release variable, and the robust optimal aim.
///
/// Scatter model: the release r = (V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s],
/// y0 [m]) is Gaussian, r = aim + L z with L L^T = the covariance (diagonal sd^2 unless a full
/// covariance is given) and z standard normal; an unknown steady wind w = wind + wind_sd z_w
/// (tail wind positive, the `wind` effect) is independent of the release. z comes from a
/// digitally shifted Sobol sequence (sobol.hpp) through the inverse normal CDF.
///
/// Sobol indices (Saltelli et al. 2010, Comput. Phys. Commun. 181, 259, table 2): two
/// independent N x d blocks A, B of the d inputs with scatter, AB_i = A with column i of B;
/// with f the distance and V = var(f(A) u f(B)) (1/n normalisation),
///   first order S_i  = mean(f(B) (f(AB_i) - f(A))) / V           (Saltelli 2010, eq. (b))
///   total order ST_i = mean((f(A) - f(AB_i))^2) / (2 V)          (Jansen 1999, eq. (f))
/// the estimators SALib's `sobol.analyze` uses, on f centred by its mean over all N (d + 2)
/// flights (SALib standardises), so the same samples give the same indices.
/// Confidence intervals: half-width z_{(1+c)/2} x the standard deviation of the estimates over
/// bootstrap resamples of the N rows (as SALib). Cost: N (d + 2) flights. With a full
/// covariance the inputs are the independent components z_i of L z: input i then means the part
/// of variable i not explained by the variables before it (V0, theta0, alpha0, phidot0, y0).
///
/// Robust aim: maximise a statistic (mean, p10, p50) of the distance over the aim (theta0,
/// alpha0, phidot0) for a fixed set of scatter draws (common random numbers: every candidate
/// aim sees the same z, so the objective is a smooth function of the aim); the search is the
/// local polish of optimize.hpp started from the nominal optimum. The searched aim is kept only
/// if its gain exceeds RobustOptions::gain_sigmas standard errors (paired bootstrap over the
/// draws); else the nominal optimum is the robust aim. Checked on an independent pseudo-random
/// sample (new seed) for both aims.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "turbojav/optimize.hpp"
#include "turbojav/release.hpp"
#include "turbojav/status.hpp"

namespace turbojav {

/// Inputs of the scatter in their fixed order (JSON keys: scatter_input_names()).
enum ScatterInput : int { kInV0 = 0, kInTheta0, kInAlpha0, kInPhidot0, kInY0, kInWind };
constexpr int kNumScatterInputs = 6;
/// "V0", "theta0", "alpha0", "phidot0", "y0", "wind".
const std::array<const char*, kNumScatterInputs>& scatter_input_names();

/// The release an athlete aims at (user units).
struct ReleaseAim {
  double V0_mps = 16.0, theta0_deg = 42.45, alpha0_deg = -0.48, phidot0_rad_s = -0.458,
         y0_m = 2.0;  ///< default: the nominal optimum at 16 m/s, 2 m (README)
  std::array<double, 5> as_array() const {
    return {V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m};
  }
  void validate() const;  ///< @throws InvalidInput (release domain of optimize.hpp, V0, y0 > 0)
};

/// Gaussian release scatter and unknown steady wind.
struct ReleaseScatter {
  /// One-sigma of V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m] (>= 0).
  std::array<double, 5> sd{0.0, 0.0, 0.0, 0.0, 0.0};
  /// Full covariance in the same units (replaces sd when set; symmetric positive semidefinite).
  std::optional<Eigen::Matrix<double, 5, 5>> covariance;
  double wind_mps = 0.0;     ///< mean steady horizontal wind, + = tail wind [m/s]
  double wind_sd_mps = 0.0;  ///< its one-sigma [m/s]
  /// Covariance of the five release variables (from sd or covariance).
  Eigen::Matrix<double, 5, 5> release_covariance() const;
  /// @throws InvalidInput naming the field: negative/non-finite sd, asymmetric or indefinite
  /// covariance, or a scatter whose 7-sigma draw reaches V0 <= 0 or y0 <= 0 at this aim
  void validate(const ReleaseAim& aim) const;
};

/// Covariance CSV of `--cov`: a header `V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m` and
/// five rows in that order ('#' lines are comments). @throws DataError naming file, line, field
Eigen::Matrix<double, 5, 5> read_covariance_csv(const std::string& path);

/// Lower factor L of a symmetric positive semidefinite matrix (L L^T = C): Cholesky in which a
/// pivot below 1e-12 x the largest diagonal gives a zero column (a variable fully explained by
/// the previous ones, or without scatter). @throws InvalidInput if C is indefinite beyond that.
Eigen::Matrix<double, 5, 5> semidefinite_cholesky(const Eigen::Matrix<double, 5, 5>& C);

/// Standard normal quantile Phi^-1(p) for 0 < p < 1 (Acklam's rational approximation refined
/// by one Halley step on erfc: relative error below 1e-13). @throws InvalidInput outside (0, 1)
double normal_quantile(double p);

/// Sample quantile, linear interpolation between order statistics (Hyndman-Fan type 7, numpy's
/// default): x sorted ascending, 0 <= q <= 1.
double sorted_quantile(const std::vector<double>& sorted, double q);

/// Options of dispersion().
struct DispersionOptions {
  int n_samples = 4096;         ///< N: draws of the distance distribution (rows of A), >= 16
  bool sobol = true;            ///< also the Sobol indices: N (d + 1) further flights
  int n_bootstrap = 100;        ///< bootstrap resamples of the confidence intervals (>= 10)
  double conf_level = 0.95;     ///< confidence level of the intervals, in (0, 1)
  std::uint64_t seed = 1;       ///< digital shift of the Sobol points and the bootstrap stream
  std::vector<double> marks_m;  ///< distances whose probability of being beaten is reported [m]
  int n_threads = 2;            ///< worker threads (results do not depend on it), >= 1
  SimOptions sim = sweep_sim_defaults();  ///< integration options of every flight
  void validate() const;                  ///< @throws InvalidInput naming the field
};

/// Distance distribution of a sample (1/(n-1) standard deviation, type-7 percentiles).
struct DistanceStats {
  double mean_m = 0, std_m = 0, p05_m = 0, p10_m = 0, p50_m = 0, p90_m = 0, p95_m = 0;
  static DistanceStats of(std::vector<double> distance_m);
};

/// Sobol indices per input (scatter_input_names() order); inputs without scatter have 0 +- 0.
struct SobolIndices {
  std::array<double, kNumScatterInputs> first{}, first_conf{}, total{}, total_conf{};
  std::array<bool, kNumScatterInputs> active{};  ///< inputs with scatter (columns of A, B)
  double variance_m2 = 0;                        ///< V of the estimators [m^2]
  double conf_level = 0.95;                      ///< level of the intervals
  int n_bootstrap = 0;                           ///< resamples behind them
};

/// Result of dispersion(): the statistics and the samples (for CSV, plots, external checks).
struct DispersionResult {
  Status status = Status::kOk;  ///< kOk (a flight that fails to land throws)
  std::string message;
  ReleaseAim aim;
  ReleaseScatter scatter;
  int n_samples = 0;
  std::uint64_t seed = 0;
  DistanceStats distance;
  std::vector<double> marks_m, mark_probability;  ///< P(distance > mark)
  double fraction_beyond_alpha_range =
      0;  ///< share of the N flights that leave the table's alpha range
  std::optional<SobolIndices> sobol;
  /// The N draws (rows of A): V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m],
  /// wind [m/s] per row, and their flights.
  std::vector<std::array<double, kNumScatterInputs>> inputs;
  std::vector<double> distance_m, time_beyond_table_s;
  /// Saltelli blocks: f(B) (N) and f(AB_i) (N per active input, scatter_input_names() order).
  std::vector<double> f_B;
  std::vector<std::vector<double>> f_AB;
  long n_flights = 0;
  std::string brief_report() const;
};

/// @brief The distance distribution and (options.sobol) the Sobol indices of the scatter.
/// @throws InvalidInput for a bad aim, scatter or options; SolverError if a flight fails to land
DispersionResult dispersion(const FlightModel& model, const Environment& env, const ReleaseAim& aim,
                            const ReleaseScatter& scatter, const DispersionOptions& options = {});

/// `jav_sim dispersion --json` (Python's to_dict()): aim, scatter, distance_m {mean, std, p05,
/// p10, p50, p90, p95}, marks [{mark_m, probability}], fraction_beyond_alpha_range, sobol {first,
/// total, first_conf, total_conf} keyed by input, n_samples, n_flights, seed, model.
std::string dispersion_result_json(const DispersionResult& r, const std::string& model_description);
/// The N samples: V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m,wind_mps,distance_m,time_beyond_table_s.
std::string dispersion_samples_csv(const DispersionResult& r);

/// The statistic a robust aim maximises.
enum class RobustStat { kMean, kP10, kP50 };
/// "mean", "p10", "p50". @throws InvalidInput naming the accepted names
RobustStat robust_stat_from_name(const std::string& name);
const char* robust_stat_name(RobustStat s);
/// The statistic of a sample of distances [m].
double robust_statistic(std::vector<double> distance_m, RobustStat s);

/// Options of optimize_robust_release().
struct RobustOptions {
  RobustStat stat = RobustStat::kP10;
  int n_samples = 256;     ///< common random numbers: scatter draws per candidate aim (>= 16)
  int n_check = 4096;      ///< independent pseudo-random draws of the check (>= 16)
  std::uint64_t seed = 1;  ///< Sobol shift of the common draws; the check uses another stream
  int n_threads = 2;       ///< worker threads (results do not depend on it)
  /// A move below this (deg, deg, rad/s) is reported as "unchanged".
  std::array<double, 3> move_tol{0.05, 0.05, 0.005};
  /// The searched aim replaces the nominal optimum only if its gain on the common draws exceeds
  /// this many standard errors of the gain (paired bootstrap over the draws): below, the gain is
  /// indistinguishable from the sampling noise the search has fitted.
  double gain_sigmas = 2.0;
  int n_bootstrap = 200;     ///< resamples of that standard error (>= 10)
  OptimizeOptions optimize;  ///< nominal search, local polish settings and integrator
  void validate() const;     ///< @throws InvalidInput naming the field
};

/// Result of optimize_robust_release().
struct RobustResult {
  /// kOk; kCheckFailed ("check_failed") if the independent check puts the nominal aim ahead
  Status status = Status::kOk;
  std::string message;
  RobustStat stat = RobustStat::kP10;
  double V0_mps = 0, y0_m = 0;
  double theta0_deg = 0, alpha0_deg = 0, phidot0_rad_s = 0;  ///< the robust aim
  double stat_distance_m = 0;                                ///< its statistic on the common draws
  OptimizeResult nominal;              ///< the nominal optimum (optimize_release)
  double nominal_stat_distance_m = 0;  ///< the nominal optimum's statistic on the same draws
  double gain_m = 0;                   ///< stat_distance_m - nominal_stat_distance_m
  /// The search's best aim and its statistic (the robust aim if significant, else the nominal).
  std::array<double, 3> searched{};
  double searched_stat_distance_m = 0;
  double searched_gain_m = 0, searched_gain_se_m = 0;  ///< its gain and the gain's standard error
  bool significant = false;        ///< searched_gain_m > gain_sigmas x searched_gain_se_m
  std::array<double, 3> move{};    ///< robust - nominal (deg, deg, rad/s)
  std::array<std::string, 3> why;  ///< each move in words
  int n_samples = 0, n_check = 0;
  std::uint64_t seed = 0, check_seed = 0;
  double check_stat_distance_m = 0, check_nominal_stat_distance_m = 0;
  bool check_holds = true;  ///< robust >= nominal on the independent sample
  /// The search's best aim on the independent sample (whether or not it was kept): tells whether
  /// a move the gate rejected would have paid.
  double check_searched_stat_distance_m = 0;
  int n_evals = 0;     ///< candidate aims of the robust search
  long n_flights = 0;  ///< flights in total (nominal search included)
  std::string brief_report() const;
};

/// @brief The aim maximising options.stat of the distance under the scatter (V0, y0 are
/// scattered about V0_mps, y0_m; the free aim variables are searched within bounds).
/// @throws InvalidInput for bad bounds, scatter or options; SolverError if a flight fails
RobustResult optimize_robust_release(const FlightModel& model, const Environment& env,
                                     double V0_mps, double y0_m, const ReleaseScatter& scatter,
                                     const ReleaseBounds& bounds = {},
                                     const FixedRelease& fixed = {},
                                     const RobustOptions& options = {});

/// `jav_sim optimize --robust STAT --json`: theta0_deg, alpha0_deg, phidot0_rad_s, stat,
/// stat_distance_m, gain_m, nominal {theta0_deg, alpha0_deg, phidot0_rad_s, distance_m,
/// stat_distance_m}, moves {theta0_deg, alpha0_deg, phidot0_rad_s, why {...}}, check {...}.
std::string robust_result_json(const RobustResult& r, const std::string& model_description);

/// Scatter of an athlete from their campaign's release estimates.
struct CampaignScatter {
  ReleaseAim median;       ///< per-variable median of the estimated releases
  ReleaseScatter scatter;  ///< covariance = sample covariance - mean estimation covariance
  Eigen::Matrix<double, 5, 5> sample_covariance, estimation_covariance;
  int n_throws = 0;
  std::vector<std::string> notes;  ///< e.g. directions the estimation noise fully explains
};

/// @brief Spread of the estimated releases (V0, theta0, alpha0 = phi0 - theta0, phidot0, y0
/// in user units) minus the mean of each throw's estimation covariance (release.hpp, mapped to
/// those units), projected onto the positive semidefinite matrices (negative eigenvalues -> 0).
/// @throws InvalidInput with fewer than 3 estimates
CampaignScatter scatter_from_estimates(const std::vector<ReleaseEstimate>& estimates);

}  // namespace turbojav

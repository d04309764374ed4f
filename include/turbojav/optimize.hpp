#pragma once
/// @file optimize.hpp
/// @brief Optimal release (paper section 3.2, Fig. 4): the theta0, alpha0, phidot0 that
/// maximise the flight distance at given release speed V0 and height y0, and the distance map
/// over (alpha0, phidot0) at fixed theta0. NLopt stays in src/optimize/optimize.cpp.
///
/// Objective: D(theta0, alpha0, phidot0) = x at ground contact of simulate() (SimOptions::ground,
/// default centre of mass at y = 0). Search: a global NLopt stage over the box (DIRECT-L by
/// default; CRS2 or MLSL on request) followed by a local polish (BOBYQA or SBPLX) in variables
/// scaled to [0, 1]; then `n_starts` further stochastic global searches (CRS2, seeds seed..)
/// each polished the same way, so the report can say whether the optimum depends on the start.
/// Curvature: loss(h) = D* - (D(x* + h e) + D(x* - h e)) / 2 ~ -1/2 D'' h^2 for h = 1 deg of
/// theta0, 1 deg of alpha0 and 0.1 rad/s of phidot0.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "turbojav/dynamics.hpp"
#include "turbojav/effects.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav {

/// Index of the release variables.
enum ReleaseVariable : int { kVarTheta0 = 0, kVarAlpha0 = 1, kVarPhidot0 = 2 };

/// Search box (issue defaults). Degrees and rad/s: these are the user's units.
struct ReleaseBounds {
  double theta0_min_deg = 10.0, theta0_max_deg = 70.0;         ///< flight-path angle [deg]
  double alpha0_min_deg = -20.0, alpha0_max_deg = 20.0;        ///< angle of attack [deg]
  double phidot0_min_rad_s = -10.0, phidot0_max_rad_s = 10.0;  ///< pitch rate [rad/s]

  double lower(int v) const;
  double upper(int v) const;
  /// @throws InvalidInput for non-finite, inverted (min >= max) or out-of-domain bounds
  /// (|theta0| < 89.9 deg, |alpha0| <= 180 deg, |phidot0| <= 100 rad/s)
  void validate() const;
};

/// Release variables held fixed (unset = optimised). A fixed value need not lie inside the
/// bounds (they apply to free variables) but must lie in the release domain.
struct FixedRelease {
  std::optional<double> theta0_deg, alpha0_deg, phidot0_rad_s;
  std::optional<double> get(int v) const;
  void validate() const;  ///< @throws InvalidInput naming the variable
};

enum class GlobalAlgorithm { kDirectL, kCrs2, kMlsl };
enum class LocalAlgorithm { kBobyqa, kSbplx };
/// "direct-l", "crs2", "mlsl" / "bobyqa", "sbplx" (CLI and Python spelling).
/// @throws InvalidInput naming the accepted names
GlobalAlgorithm global_algorithm_from_name(const std::string& name);
LocalAlgorithm local_algorithm_from_name(const std::string& name);

/// Options of optimize_release().
struct OptimizeOptions {
  GlobalAlgorithm global = GlobalAlgorithm::kDirectL;  ///< first global stage
  LocalAlgorithm local = LocalAlgorithm::kBobyqa;      ///< polish after every global stage
  int global_max_evals = 600;  ///< flights per global stage (per free variable count 3)
  int local_max_evals = 400;   ///< flights per local polish
  double xtol_scaled = 1e-7;   ///< local stop: step below this fraction of each bound width
  int n_starts = 3;            ///< extra CRS2 searches (seeds seed, seed+1, ...) for agreement
  unsigned seed = 1;           ///< first seed of the extra searches
  double agree_tol_m =
      0.01;  ///< starts agree if every final distance is within this of the best [m]
  SimOptions sim = sweep_sim_defaults();  ///< integration options of every flight
  void validate() const;                  ///< @throws InvalidInput naming the field
};

/// One global + local search.
struct OptimizeStart {
  std::string method;         ///< e.g. "DIRECT-L+BOBYQA", "CRS2(seed 2)+BOBYQA"
  std::array<double, 3> x{};  ///< theta0 [deg], alpha0 [deg], phidot0 [rad/s]
  double distance_m = 0.0;
  int n_evals = 0;
};

/// Distance lost around the optimum (positive = worse), two-sided mean and each side.
struct ReleaseCurvature {
  std::array<double, 3> step{1.0, 1.0, 0.1};            ///< 1 deg, 1 deg, 0.1 rad/s
  std::array<double, 3> loss_m{};                       ///< D* - (D(+h) + D(-h)) / 2
  std::array<double, 3> loss_minus_m{}, loss_plus_m{};  ///< D* - D(x -+ h)
  /// Second derivative d2D/dx2 from the same points [m/deg^2, m/deg^2, m/(rad/s)^2].
  std::array<double, 3> d2_distance{};
};

/// Result of optimize_release().
struct OptimizeResult {
  Status status = Status::kOk;  ///< kOk; kStartsDisagree if the extra starts found other optima
  std::string message;
  double V0_mps = 0.0, y0_m = 0.0;
  double theta0_deg = 0.0, alpha0_deg = 0.0, phidot0_rad_s = 0.0;
  double distance_m = 0.0;
  std::array<bool, 3> fixed{}, at_lower{}, at_upper{};  ///< per variable
  ReleaseCurvature curvature;
  std::vector<OptimizeStart> starts;  ///< first: the main search
  /// Spread (max - min) over the starts of the distance and of each variable.
  double spread_distance_m = 0.0;
  std::array<double, 3> spread_x{};
  bool starts_agree = true;
  int n_evals = 0;   ///< flights simulated in total
  SimResult flight;  ///< the optimal flight (no samples)

  std::string brief_report() const;
};

/// @brief Maximise the flight distance over the free release variables.
/// @param V0_mps release speed (0, 60]; @param y0_m release height of the CoM (0, 100]
/// @throws InvalidInput for bad bounds, fixed values or options; SolverError if a flight fails
OptimizeResult optimize_release(const FlightModel& model, const Environment& env, double V0_mps,
                                double y0_m, const ReleaseBounds& bounds = {},
                                const FixedRelease& fixed = {},
                                const OptimizeOptions& options = {});

/// The result as the JSON object `jav_sim optimize --json` prints (Python's
/// OptimizeResult.to_dict()); model_description names the flight model in the "model" field.
std::string optimize_result_json(const OptimizeResult& r, const std::string& model_description);

/// One flight of a release (degrees, rad/s) with a reusable workspace, which must land.
/// @throws SolverError if it does not land (time limit) or its distance is not finite
SimResult release_flight(Simulator& sim, const FlightModel& model, const Environment& env,
                         double V0_mps, double y0_m, double theta0_deg, double alpha0_deg,
                         double phidot0_rad_s, const SimOptions& options = {});

/// Flight distance of one release (degrees, rad/s), with a reusable workspace.
double release_distance(Simulator& sim, const FlightModel& model, const Environment& env,
                        double V0_mps, double y0_m, double theta0_deg, double alpha0_deg,
                        double phidot0_rad_s, const SimOptions& options = {});

/// Grid of the distance map (issue defaults: alpha0 -20..20 deg x phidot0 -10..10 rad/s, 81^2).
struct MapOptions {
  double alpha0_min_deg = -20.0, alpha0_max_deg = 20.0;
  double phidot0_min_rad_s = -10.0, phidot0_max_rad_s = 10.0;
  int grid = 81;                          ///< points per axis, >= 2
  int n_threads = 2;                      ///< worker threads, each with its own Simulator (>= 1)
  SimOptions sim = sweep_sim_defaults();  ///< integration options of every flight
  void validate() const;
};

/// Distances on theta0 x alpha0 x phidot0; distance_m[(t * n_alpha + i) * n_phidot + j].
struct DistanceMap {
  Status status = Status::kOk;  ///< kOk (a flight that fails to land throws)
  std::string message;          ///< empty
  double V0_mps = 0.0, y0_m = 0.0;
  std::vector<double> theta0_deg, alpha0_deg, phidot0_rad_s;
  std::vector<double> distance_m;
  int n_threads = 0;
  double at(size_t t, size_t i, size_t j) const {
    return distance_m[(t * alpha0_deg.size() + i) * phidot0_rad_s.size() + j];
  }
  /// One line per theta0: its longest flight and where on the grid.
  std::string brief_report() const;
};

/// @brief Evaluate the map on options.n_threads threads.
/// @throws InvalidInput for bad options or theta0 values; SolverError if a flight fails
DistanceMap distance_map(const FlightModel& model, const Environment& env, double V0_mps,
                         double y0_m, const std::vector<double>& theta0_deg,
                         const MapOptions& options = {});

// read_model_effects_json() (the `--model` file of analyze's JSON): effects.hpp.

/// Long-form CSV `theta0_deg,alpha0_deg,phidot0_rad_s,distance_m`, theta0 slowest, phidot0
/// fastest (a grid x grid block per theta0).
std::string distance_map_csv(const DistanceMap& map);

}  // namespace turbojav

#pragma once
/// @file simulate.hpp
/// @brief Release conditions, integration options and results; simulate() integrates the
/// equations of dynamics.hpp with SUNDIALS CVODE (hidden in src/integrate/simulate_cvode.cpp) until the
/// centre of mass (or the tip) reaches y = 0.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "turbojav/dynamics.hpp"
#include "turbojav/status.hpp"

namespace turbojav {

/// Release conditions at t = 0 (SI, radians). Angles relative to the ground.
struct Release {
  double V0_mps = 14.4;
  double theta0_rad = deg_to_rad(37.2);
  double phi0_rad = deg_to_rad(37.2 + 13.8);
  double phidot0_rad_s = -5.35;
  double y0_m = 2.21;
  double x0_m = 0.0;

  /// Build from the CLI's units: angles in degrees, alpha0 = phi0 - theta0.
  static Release from_degrees(double V0_mps, double theta0_deg, double alpha0_deg,
                              double phidot0_rad_s, double y0_m) {
    Release r;
    r.V0_mps = V0_mps;
    r.theta0_rad = deg_to_rad(theta0_deg);
    r.phi0_rad = deg_to_rad(theta0_deg + alpha0_deg);
    r.phidot0_rad_s = phidot0_rad_s;
    r.y0_m = y0_m;
    return r;
  }
  double alpha0_rad() const { return phi0_rad - theta0_rad; }

  State initial_state() const {
    State s;
    s << x0_m, y0_m, V0_mps * std::cos(theta0_rad), V0_mps * std::sin(theta0_rad), phi0_rad,
        phidot0_rad_s;
    return s;
  }

  /// The documented domain of a release. @throws InvalidInput naming the field.
  void validate() const {
    detail::require(std::isfinite(V0_mps) && V0_mps > 0.0 && V0_mps <= 60.0, "Release::V0_mps",
                    V0_mps, "0 < V0 <= 60");
    detail::require(std::isfinite(theta0_rad) && std::fabs(theta0_rad) < deg_to_rad(89.9),
                    "Release::theta0_deg", rad_to_deg(theta0_rad), "|theta0| < 89.9");
    detail::require(std::isfinite(phi0_rad) && std::fabs(phi0_rad - theta0_rad) <= kPi,
                    "Release::alpha0_deg", rad_to_deg(phi0_rad - theta0_rad), "|alpha0| <= 180");
    detail::require(std::isfinite(phidot0_rad_s) && std::fabs(phidot0_rad_s) <= 100.0,
                    "Release::phidot0_rad_s", phidot0_rad_s, "|phidot0| <= 100");
    detail::require(std::isfinite(y0_m) && y0_m > 0.0 && y0_m <= 100.0, "Release::y0_m", y0_m,
                    "0 < y0 <= 100");
    detail::require(std::isfinite(x0_m), "Release::x0_m", x0_m, "a finite number");
  }
};

/// Integrator: CVODE Adams (default) or BDF, or an explicit Dormand-Prince 5(4) with dense
/// output and event location on its interpolant (no SUNDIALS; for sweeps, see the README's
/// Performance section for its cost and accuracy per rtol).
enum class Method { kAdams, kBDF, kDopri5 };

/// The method as the CLI and Python spell it: "adams", "bdf", "dopri5".
inline std::string method_name(Method m) {
  return m == Method::kDopri5 ? "dopri5" : (m == Method::kBDF ? "bdf" : "adams");
}
/// @throws InvalidInput naming the accepted spellings
inline Method method_from_name(const std::string& s) {
  if (s == "adams") return Method::kAdams;
  if (s == "bdf") return Method::kBDF;
  if (s == "dopri5") return Method::kDopri5;
  throw InvalidInput("method = '" + s + "', need 'adams', 'bdf' or 'dopri5'");
}
enum class GroundContact { kCentreOfMass, kTip };

/// Integration and output options.
struct SimOptions {
  double rtol = 1e-9;  ///< CVODE relative tolerance (1e-9: distance within 1e-5 m of a 1e-12 run)
  double atol = 1e-9;  ///< CVODE absolute tolerance on every state component (SI)
  Method method =
      Method::kAdams;       ///< CVODE Adams + fixed-point iteration suits this non-stiff system
  long max_steps = 200000;  ///< CVODE step budget for the whole flight
  double t_max_s = 60.0;    ///< give up (status kTimeLimit) if still airborne then [s]
  double rate_hz = 0.0;     ///< > 0: samples every 1/rate_hz from t = 0 [Hz]
  std::vector<double>
      sample_times_s;  ///< explicit sample times (increasing, >= 0); wins over rate_hz
  bool continue_past_ground = false;  ///< keep integrating below ground to reach every sample time
  GroundContact ground = GroundContact::kCentreOfMass;  ///< what touching y = 0 ends the flight
  bool include_landing_sample = true;  ///< append the landing state as the last sample

  void validate() const {
    detail::require(std::isfinite(rtol) && rtol > 0.0 && rtol < 1e-2, "SimOptions::rtol", rtol,
                    "0 < rtol < 1e-2");
    detail::require(std::isfinite(atol) && atol > 0.0, "SimOptions::atol", atol, "atol > 0");
    detail::require(max_steps > 0, "SimOptions::max_steps", static_cast<double>(max_steps), "> 0");
    detail::require(std::isfinite(t_max_s) && t_max_s > 0.0, "SimOptions::t_max_s", t_max_s, "> 0");
    detail::require(std::isfinite(rate_hz) && rate_hz >= 0.0 && rate_hz <= 1e6,
                    "SimOptions::rate_hz", rate_hz, "0 <= rate_hz <= 1e6");
    for (size_t i = 0; i < sample_times_s.size(); ++i) {
      detail::require(std::isfinite(sample_times_s[i]) && sample_times_s[i] >= 0.0,
                      "SimOptions::sample_times_s[" + std::to_string(i) + "]", sample_times_s[i],
                      ">= 0");
      if (i > 0)
        detail::require(sample_times_s[i] > sample_times_s[i - 1],
                        "SimOptions::sample_times_s[" + std::to_string(i) + "]", sample_times_s[i],
                        "> previous sample time (strictly increasing)");
    }
  }
};

/// Integration options of sweeps (distance maps, the optimal-release search): Dopri5 at
/// rtol = atol = 1e-9. Chosen by measurement over the Fig. 4 maps at V0 12/16/20 m/s (README,
/// Performance): 1.7x faster than CVODE Adams at 1e-7 with a smaller worst-case distance error
/// (2.2e-5 m against 5.1e-5 m) and a 20x smaller mean error (1.1e-7 m).
inline SimOptions sweep_sim_defaults() {
  SimOptions s;
  s.method = Method::kDopri5;
  s.rtol = s.atol = 1e-9;
  return s;
}

/// Status of a flight: Status::kLanded or Status::kTimeLimit (status.hpp).
using SimStatus = Status;

/// Column order of SimResult::samples.
enum SampleColumn : int {
  kColT = 0,
  kColX,
  kColY,
  kColVx,
  kColVy,
  kColPhi,
  kColPhidot,
  kColAlpha,
  kNumCols
};
/// Column names with units, for CSV headers and Python.
inline std::vector<std::string> sample_column_names() {
  return {"t_s", "x_m", "y_m", "vx_mps", "vy_mps", "phi_deg", "phidot_rad_s", "alpha_deg"};
}

/// Result of one flight. Angles in the samples matrix are in radians (CSV/Python convert).
struct SimResult {
  SimStatus status = SimStatus::kLanded;
  std::string message;
  Eigen::Matrix<double, Eigen::Dynamic, kNumCols, Eigen::RowMajor> samples;  ///< N x 8, SI + rad
  double distance_m = 0.0;                          ///< x at ground contact minus x0
  double flight_time_s = 0.0;                       ///< time of ground contact
  double apex_m = 0.0;                              ///< highest CoM height
  double alpha_min_rad = 0.0, alpha_max_rad = 0.0;  ///< over integrator steps
  double phidot_min_rad_s = 0.0, phidot_max_rad_s = 0.0;
  double time_beyond_table_s = 0.0;  ///< time with |alpha| beyond the measured table range
  State landing_state = State::Zero();
  long n_steps = 0, n_rhs = 0;

  /// One-paragraph readable summary.
  std::string brief_report() const;
};

/// Reusable CVODE workspace (memory kept between runs via CVodeReInit). Not thread-safe:
/// use one per thread.
class Simulator {
 public:
  Simulator();
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// @throws InvalidInput for bad release/options, SolverError if CVODE fails
  SimResult run(const FlightModel& model, const Environment& env, const Release& release,
                const SimOptions& options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// @brief The flight's summary as JSON text (what `jav_sim simulate --json` prints, and
/// Python's SimResult.to_dict()): status ("landed" | "time_limit"), distance_m, flight_time_s,
/// apex_m, alpha_min_deg, alpha_max_deg, phidot_min_rad_s, phidot_max_rad_s,
/// time_beyond_table_s, n_steps, n_rhs. @param indent as nlohmann::json::dump (-1 = one line)
std::string sim_result_json(const SimResult& result, int indent = -1);

/// One flight with a temporary workspace.
SimResult simulate(const FlightModel& model, const Environment& env, const Release& release,
                   const SimOptions& options = {});

}  // namespace turbojav

#pragma once
/// @file wind_tunnel.hpp
/// @brief Wind-tunnel reduction: raw balance readings to the aerodynamic table (paper eq. 1,
/// Fig. 2), with a per-alpha test of the Reynolds dependence.
///
/// Per sample, with rho and mu from the run's temperature and pressure (atmosphere.hpp):
///   q = 1/2 rho U^2,  Re = rho U l / mu,
///   Cd = D / (q S),  Cl = L / (q S),  Cm = M / (q S l)                      (eq. 1)
/// Per alpha: plain mean, standard deviation (n - 1) and count of the per-sample coefficients.
/// Samples at alpha < 0 are folded onto |alpha| by symmetry (Cd even, Cl and Cm odd).
///
/// Reynolds test. For each channel (drag, lift, moment) one weighted least-squares model over
/// all samples,
///   c_i = c_a + s_a ln(Re_i / Re_ref) + b_r / (q_i S [l])                    (i in alpha a, run r)
/// with c_a, s_a per alpha and b_r a balance offset per run (in N or N m, shared by every alpha
/// and speed of the run: the "small offset that may remain within a run", a run fixed effect in
/// force units; it would otherwise masquerade as a 1/U^2 trend of the coefficient). Weights are
/// 1/sigma_i^2 from the nominal balance uncertainty sigma_F = max(rel |F|, floor) divided by
/// q S [l]; the overall noise level is estimated (residual chi^2 / dof) and the confidence
/// interval of s_a uses Student's t with that dof. Re_ref = exp(mean ln Re) over all samples.
#include <array>
#include <string>
#include <vector>

#include "turbojav/aero_table.hpp"
#include "turbojav/atmosphere.hpp"
#include "turbojav/javelin.hpp"
#include "turbojav/status.hpp"

namespace turbojav {

/// One balance reading.
struct WindTunnelSample {
  int run = 0;                 ///< tunnel run id (>= 0)
  double temperature_C = 0.0;  ///< tunnel air temperature of the run [C]
  double pressure_Pa = 0.0;    ///< tunnel air pressure of the run [Pa]
  double U_mps = 0.0;          ///< free-stream speed [m/s], > 0
  double alpha_deg = 0.0;      ///< body axis to free stream [deg], |alpha| < 89
  double drag_N = 0.0;         ///< along the free stream, positive downstream [N]
  double lift_N = 0.0;         ///< normal to the stream, positive toward the nose side [N]
  double moment_Nm = 0.0;      ///< about the centre of mass, positive nose-up [N m]
  long line = 0;               ///< 1-based line in the source file (0 if synthetic)
};

/// A whole tunnel campaign.
struct WindTunnelData {
  std::string path;  ///< source file (for messages); empty if built in memory
  std::vector<WindTunnelSample> samples;
};

/// @brief Read `run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm`
/// (extra columns ignored; blank temperature/pressure cells take the run's value from its
/// other rows).
/// @throws DataError naming file and line: missing column, text in a number field, U <= 0,
/// |alpha| >= 89, non-integer run, a run with no temperature or pressure in any row,
/// temperature/pressure differing within a run, a duplicated (run, U, alpha) row, no rows
WindTunnelData read_wind_tunnel_csv(const std::string& path);

/// The same checks as read_wind_tunnel_csv for data built in memory. @throws DataError
void validate_wind_tunnel(const WindTunnelData& data);

/// Data back to the CSV format read_wind_tunnel_csv reads (full precision).
std::string wind_tunnel_csv(const WindTunnelData& data);

/// Balance loads of eq. (1) read forwards.
struct TunnelLoads {
  double drag_N = 0.0, lift_N = 0.0, moment_Nm = 0.0;
};

/// @brief Loads on the model at speed U: D = q S Cd, L = q S Cl, M = q S l Cm, q = rho U^2 / 2.
/// Used by the synthetic-data generator and the tests. @throws InvalidInput if U <= 0
TunnelLoads tunnel_loads(const AeroCoefficients& c, const Air& air, double U_mps,
                         const JavelinModel& jav);

/// @brief Eq. (1) inverted: coefficients of one reading. @throws InvalidInput if U <= 0
AeroCoefficients tunnel_coefficients(const TunnelLoads& loads, const Air& air, double U_mps,
                                     const JavelinModel& jav);

/// Options of the reduction (defaults: the campaign README's nominal balance uncertainty).
struct ReductionOptions {
  double confidence = 0.95;        ///< two-sided level of the slope intervals, in (0, 1)
  bool run_offsets = true;         ///< estimate a balance offset per run and channel
  double rel_uncertainty = 0.005;  ///< balance uncertainty, fraction of reading (weights only)
  double force_floor_N = 1e-3;     ///< force uncertainty floor [N] (weights only)
  double moment_floor_Nm = 1e-4;   ///< moment uncertainty floor [N m] (weights only)
  /// A slope is practically relevant if its change over the tunnel's Re range,
  /// |s| ln(Re_max/Re_min), is at least this fraction of max(|mean c(a)|, 0.1 max_a |mean c|).
  double relevance_fraction = 0.01;
  /// Slopes whose interval contains 0 are written as 0 (true) or as estimated (false).
  bool zero_insignificant_slopes = true;
  double peak_window_deg = 5.0;  ///< |peak alpha - 40| within this counts as "near 40 deg"
  void validate() const;
};

/// Per-alpha statistics; arrays indexed 0 Cd, 1 Cl, 2 Cm.
struct AlphaStats {
  double alpha_deg = 0.0;
  int n = 0;         ///< samples at this alpha
  int n_runs = 0;    ///< distinct runs
  int n_speeds = 0;  ///< distinct speeds
  double re_min = 0.0, re_max = 0.0;
  std::array<double, 3> mean{}, std{};  ///< plain mean and sample std (n - 1; 0 if n = 1)
  bool slope_testable = false;          ///< >= 2 distinct Re and enough degrees of freedom
  std::array<double, 3> intercept{}, intercept_se{};  ///< c_a at Re_ref, offsets removed
  std::array<double, 3> slope{}, slope_se{}, slope_lo{}, slope_hi{};  ///< dc/dlnRe and CI
  std::array<bool, 3> significant{};                                  ///< CI excludes 0
  std::array<bool, 3> relevant{};  ///< significant and practically relevant
};

/// Balance offset of one run, per channel (0 if run_offsets is off).
struct RunOffset {
  int run = 0;
  double temperature_C = 0.0, pressure_Pa = 0.0;
  std::array<double, 3> offset{};  ///< drag [N], lift [N], moment [N m]
  std::array<double, 3> offset_se{};
};

/// The data-quality checks of the issue (reported, never fatal).
struct ReductionChecks {
  bool cd_monotone = false;        ///< mean Cd strictly rising over the measured alphas
  double cl_peak_alpha_deg = 0.0;  ///< alpha of max |mean Cl|
  double cm_peak_alpha_deg = 0.0;  ///< alpha of max |mean Cm|
  bool cl_peak_near_40 = false, cm_peak_near_40 = false;
  bool cm_negative = false;  ///< mean Cm < 0 at every alpha > 0
};

/// Result of reduce_wind_tunnel().
struct AeroReduction {
  /// Status::kOk, or Status::kWarnings when a data-quality check failed (ReductionChecks; the
  /// table is still written: the checks are reported, never fatal).
  Status status = Status::kOk;
  std::string message;                ///< "" or "N check(s) failed: ..." (the failed checks)
  std::vector<AlphaStats> alphas;     ///< sorted by alpha
  std::vector<RunOffset> runs;        ///< sorted by run id
  double re_min = 0.0, re_max = 0.0;  ///< over all samples
  double re_ref = 0.0;                ///< exp(mean ln Re): the slopes' reference
  double noise_scale = 0.0;           ///< sqrt(chi^2/dof) per channel, averaged (1 = nominal)
  std::array<double, 3> channel_noise_scale{};  ///< sqrt(chi^2/dof) of drag, lift, moment
  double dof = 0.0;              ///< residual degrees of freedom of each channel's fit
  double t_quantile = 0.0;       ///< Student t used for the intervals
  bool slopes_in_table = false;  ///< table carries dCd_dlnRe,... and Re_ref
  std::string slope_rule;        ///< the rule applied, in words
  ReductionChecks checks;
  std::vector<std::string> warnings;  ///< failed checks, untestable slopes, ...
  AeroTableData table;                ///< plain means (+ slopes when slopes_in_table)

  /// Readable summary: Re range, per-alpha table, Re dependence, checks.
  std::string brief_report() const;
};

/// @brief Reduce the tunnel data to per-alpha coefficients and the Re test.
/// @throws DataError (via validate_wind_tunnel) for invalid data; InvalidInput for bad options
/// or fewer than 2 distinct alphas
AeroReduction reduce_wind_tunnel(const WindTunnelData& data, const JavelinModel& jav = {},
                                 const ReductionOptions& options = {});

/// Table CSV `alpha_deg,Cd,Cl,Cm,Cd_std,Cl_std,Cm_std,n[,dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref]`
/// (read back by read_aero_csv).
std::string reduction_csv(const AeroReduction& r);

/// The reduction as the JSON object `jav_sim aero --json` prints (Python returns the same dict).
std::string reduction_json(const AeroReduction& r);

/// Angles of the coefficients-vs-Re panel of Fig. 2 by default: those of 0, 10, 20, 30, 40 deg
/// that were measured.
std::vector<double> default_re_alphas(const AeroReduction& r);

/// Per-alpha Re test: `alpha_deg,n,coefficient,mean,std,intercept,intercept_se,slope_per_lnRe,
/// slope_se,slope_lo,slope_hi,significant,relevant` (one row per alpha and coefficient).
std::string re_slopes_csv(const AeroReduction& r);

/// One point of Fig. 2's left panel: the samples at one |alpha| and one speed.
struct SpeedGroupStats {
  double alpha_deg = 0.0;               ///< |alpha| [deg]
  double U_mps = 0.0;                   ///< tunnel speed [m/s]
  double re = 0.0;                      ///< Reynolds number, mean over the runs [-]
  int n_runs = 0;                       ///< samples in the group
  std::array<double, 3> mean{}, std{};  ///< Cd, Cl, Cm [-]; std over runs (NaN with one run)
};

/// @brief Fig. 2 left panel: at each |alpha| of alphas_deg (in that order) and each speed
/// (ascending), the mean and std over runs (folded samples included).
/// @throws InvalidInput naming an alpha with no samples
std::vector<SpeedGroupStats> coefficients_vs_re(const WindTunnelData& data, const JavelinModel& jav,
                                                const std::vector<double>& alphas_deg);

/// coefficients_vs_re() as CSV `alpha_deg,U_mps,Re,n_runs,Cd,Cd_std,Cl,Cl_std,Cm,Cm_std` (a std
/// cell is empty with one run). @throws InvalidInput naming an alpha with no samples
std::string coefficients_vs_re_csv(const WindTunnelData& data, const JavelinModel& jav,
                                   const std::vector<double>& alphas_deg);

/// Fig. 2 right panel, measured points: `alpha_deg,Cd,Cd_std,Cl,Cl_std,Cm,Cm_std,n`, mirrored
/// to negative alpha (Cd even, Cl and Cm odd; the alpha = 0 row once).
std::string coefficients_vs_alpha_points_csv(const AeroReduction& r);

/// Fig. 2 right panel, the mirrored natural-spline curves of the table at Re_ref, from
/// -alpha_edge to +alpha_edge every step_deg: `alpha_deg,Cd,Cl,Cm`.
std::string coefficients_vs_alpha_spline_csv(const AeroReduction& r, double step_deg = 0.5);

namespace detail {
/// Quantile of Student's t distribution with dof > 0 degrees of freedom, 0 < p < 1.
double student_t_quantile(double p, double dof);
}  // namespace detail

}  // namespace turbojav

#pragma once
/// @file synth.hpp
/// @brief Synthetic campaigns in the campaign folder format (campaign.hpp): wind-tunnel data
/// from a coefficient table with balance noise and run offsets, release conditions drawn from
/// ranges, flights simulated with any in-flight effects, camera noise, tape noise. The truth
/// goes to truth.json (or a path of one's choice), which no analysis reads.
///
/// What is generated (all noise Gaussian, independent):
///   wind_tunnel.csv  runs 1..R; run r has air T_r = T + U(-dT, dT), p_r = p + U(-dp, dp) and
///                    a balance offset per channel b ~ N(0, offset sd); each (U, alpha) row
///                    D = q S Cd + b_D + e, L = q S Cl + b_L + e, M = q S l Cm + b_M + e with
///                    q = rho_r U^2 / 2, coefficients of the truth (TruthAero: by default the
///                    table) at (alpha, Re_r) and
///                    e ~ N(0, max(rel |reading|, floor)). No in-flight effect enters here.
///   tracks/release   t = t0 + k / rate (<= duration), CoM x, y with N(0, s_pos), phi with
///                    N(0, s_phi), from simulate() with the effects;
///   tracks/flight    the same at the field camera's rate, every frame before landing, then the
///                    field-camera faults (time scale, position scale, time offset) if any;
///   throws.csv       simulated landing distance (CoM at y = 0) + N(0, tape sd);
///   field_conditions.json  the field air used by every flight.
/// Determinism: std::mt19937_64 with uniform and normal variates implemented here (not the
/// implementation-defined std:: distributions); independent streams per purpose (releases,
/// tunnel, each throw's noise) derived from the seed with splitmix64, so a given seed and options
/// give byte-identical files, and throw i is the same whatever the number of throws.
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "turbojav/aero_table.hpp"
#include "turbojav/effects.hpp"
#include "turbojav/javelin.hpp"
#include "turbojav/simulate.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

/// Reproducible random numbers (mt19937_64 + explicit transforms).
class SynthRng {
 public:
  explicit SynthRng(std::uint64_t seed) : g_(seed) {}
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(g_() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Marsaglia polar method).
  double normal();
  std::uint64_t next() { return g_(); }

 private:
  std::mt19937_64 g_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// Seed of an independent stream `stream` of a master seed (splitmix64 of both).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

/// Release draws: each quantity uniform in [min, max] (min == max fixes it). Defaults span the
/// release-camera estimates of the bundled campaign (V0 12.0-18.0 m/s, theta0 25-44 deg,
/// alpha0 -9.4..19 deg, phidot0 -5.9..2.8 rad/s, y0 1.83-2.28 m; `jav_sim release data/campaign`).
struct ReleaseRanges {
  double V0_mps_min = 12.0, V0_mps_max = 18.0;
  double theta0_deg_min = 25.0, theta0_deg_max = 45.0;
  double alpha0_deg_min = -10.0, alpha0_deg_max = 20.0;
  double phidot0_rad_s_min = -6.0, phidot0_rad_s_max = 3.0;
  double y0_m_min = 1.8, y0_m_max = 2.3;
  void validate() const;
  /// One draw (V0, theta0, alpha0, phidot0, y0 in that order).
  Release draw(SynthRng& rng) const;
};

/// @brief Analytic slender-body aerodynamics: a truth of another functional form than the
/// analysis' natural spline through tunnel readings (model-form mismatch in blind trials),
/// evaluated exactly at every alpha (no table, no spline, no edge continuation):
///   CN = cn_linear sin(a) |cos(a)| + cn_crossflow sin(a) |sin(a)|  (potential + cross flow;
///        sin a |cos a| = sin(2a)/2 for |a| <= 90 deg)
///   CA = (ca0 + ca2 sin^2 a) cos a                                 (axial force, 0 at 90 deg)
///   Cm = -(x_linear cn_linear sin(a) |cos(a)| + x_crossflow cn_crossflow sin(a) |sin(a)|)
///   Cd = CA cos a + CN sin a (> 0 at every alpha),  Cl = CN cos a - CA sin a
/// x_* are the two parts' centres of pressure behind the CoM in body lengths; with the default
/// x_crossflow = 0 the cross flow acts at the CoM, so the centre of pressure moves toward the
/// CoM as the cross flow grows and Cm stays restoring (toward alpha = 0) at every incidence.
/// Defaults: least squares on the bundled table over 0..50 deg (x_crossflow held at 0; CN
/// within 0.10, CA within 0.09, Cm within 0.5 of it: near in size, another form, e.g. no Cm
/// extremum at 40 deg). Odd Cl, Cm and even Cd by construction.
struct AnalyticAero {
  double cn_linear = 10.2;     ///< normal-force slope at alpha = 0 [1/rad]
  double cn_crossflow = 6.57;  ///< cross-flow normal force at 90 deg
  double ca0 = 0.815;          ///< axial force at alpha = 0
  double ca2 = 2.38;           ///< growth of the axial force with sin^2 alpha
  double x_linear = 0.538;     ///< centre of pressure of the linear part [body lengths behind CoM]
  double x_crossflow = 0.0;    ///< centre of pressure of the cross-flow part [body lengths]
  void validate() const;       ///< finite, cn_linear > 0, cn_crossflow >= 0, ca0 > 0
  AeroCoefficients eval(double alpha_rad) const;
};

/// @brief Reynolds behaviour of the truth, in place of the table's c + dc/dlnRe ln(Re/Re_ref):
///   kTable  the table's own slopes (an analytic truth then has none);
///   kNone   no Reynolds dependence;
///   kPower  every coefficient x (Re / re_ref)^exponent;
///   kCrisis Cd x (1 - drop / (1 + exp(-ln(Re / re_crit) / width))) (a logistic drag crisis
///           centred at re_crit, width in ln Re), Cl and Cm unchanged.
/// Spelt "table", "none", "power:N[,RE_REF]" (RE_REF default 8e5, near the bundled table's),
/// "crisis:RE_CRIT,DROP,WIDTH" (parse_truth_reynolds()).
struct TruthReynolds {
  enum class Kind { kTable, kNone, kPower, kCrisis };
  Kind kind = Kind::kTable;
  double exponent = 0.0;  ///< kPower
  double re_ref = 8.0e5;  ///< kPower reference Reynolds number
  double re_crit = 0.0;   ///< kCrisis centre
  double drop = 0.0;      ///< kCrisis fractional drag drop, in [0, 1)
  double width = 0.0;     ///< kCrisis width in ln(Re), > 0
  void validate() const;
  /// Factors on (Cd, Cl, Cm) at Reynolds number re (> 0); kTable and kNone give 1.
  AeroCoefficients factors(double re) const;
  std::string to_string() const;  ///< the spelling parse_truth_reynolds() reads
};

/// @throws InvalidInput naming the text and the accepted spellings
TruthReynolds parse_truth_reynolds(const std::string& text);

/// @brief The truth's aerodynamic coefficients, used alike for the tunnel readings and the
/// flights: the table (SynthOptions::aero; spline with its Reynolds slopes) unless `analytic`
/// is set, then `reynolds`' factors (kTable on the table: its slopes; otherwise the table is
/// evaluated without its slopes).
struct TruthAero {
  std::optional<AnalyticAero> analytic;  ///< set: the analytic model instead of the table
  TruthReynolds reynolds;
  /// True when the truth is the table as the analysis would spline it (the default).
  bool is_table() const { return !analytic && reynolds.kind == TruthReynolds::Kind::kTable; }
  AeroCoefficients eval(const AeroTable& table, double alpha_rad, double re) const;
};

// In-flight terms are given as EffectSpec (effects.hpp): canonical name (effects.hpp) and, in
// `initial`, the parameter values of the truth (empty = the term's neutral parameters).

struct SynthOptions {
  int n_throws = 35;       ///< throws to generate (1..999); ignored if releases given
  std::uint64_t seed = 1;  ///< master seed
  std::vector<EffectSpec>
      effects;                    ///< in-flight terms of the truth: {name, params} (none = sim. A)
  ReleaseRanges ranges;           ///< release draws
  std::vector<Release> releases;  ///< explicit releases instead of draws (x0 must be 0)
  // Cameras and tape.
  double release_pos_noise_m = 0.002;  ///< release camera position noise sd [m]
  double release_phi_noise_deg = 0.3;  ///< release camera attitude noise sd [deg]
  double field_pos_noise_m = 0.02;     ///< field camera position noise sd [m]
  double field_phi_noise_deg = 1.0;    ///< field camera attitude noise sd [deg]
  double release_rate_hz = 1000.0;     ///< release camera frame rate [Hz]
  double release_duration_s = 0.1;     ///< release track covers t0 .. this [s]
  double release_t0_s = 0.0;           ///< time of the first release frame, in [0, 1/rate) [s]
  double field_rate_hz = 60.0;         ///< field camera frame rate [Hz]
  double field_t0_s = 0.0;             ///< time of the first field frame, in [0, 1/rate) [s]
  double tape_noise_m = 0.05;          ///< tape sd [m]
  // Air and model.
  double temperature_C = 19.5;    ///< field air temperature [C]
  double pressure_Pa = 101150.0;  ///< field air pressure [Pa]
  double g_mps2 = kStandardGravity_mps2;
  std::optional<AeroTable> aero;  ///< coefficient table; unset: default_aero_table()
  std::string aero_source;        ///< where the table came from (recorded in the truth)
  // Model form of the truth (blind trials that are not the model against itself).
  TruthAero truth_aero;                  ///< coefficients of tunnel and flights (default: `aero`)
  Method truth_method = Method::kAdams;  ///< integrator of the truth flights (SimOptions::method)
  double truth_rtol = 1e-9;              ///< its rtol = atol (the analysis simulates at 1e-9)
  // Field-camera faults (the tape and the release camera are unaffected).
  double field_time_scale = 1.0;     ///< written t = scale x true t (a frame rate off: 0.5 .. 2)
  double field_pos_scale = 1.0;      ///< written x, y = scale x measured, about (0, 0) (0.5 .. 2)
  double field_time_offset_s = 0.0;  ///< written t += offset: synchronisation error (|.| < 1 s)
  std::optional<JavelinModel> javelin;  ///< unset: default_javelin()
  // Wind tunnel.
  int tunnel_runs = 4;
  std::vector<double> tunnel_speeds_mps = {12, 14, 16, 18, 20, 22, 24};
  std::vector<double> tunnel_alphas_deg = {0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  double tunnel_rel_noise = 0.005;           ///< balance noise, fraction of reading
  double tunnel_force_floor_N = 1e-3;        ///< balance noise floor, forces [N]
  double tunnel_moment_floor_Nm = 1e-4;      ///< balance noise floor, moment [N m]
  double tunnel_offset_force_N = 1e-3;       ///< sd of a run's balance offset, forces [N]
  double tunnel_offset_moment_Nm = 1e-4;     ///< sd of a run's balance offset, moment [N m]
  double tunnel_temperature_spread_C = 4.0;  ///< run air T = field T + U(-spread, spread) [C]
  double tunnel_pressure_spread_Pa = 500.0;  ///< run air p = field p + U(-spread, spread) [Pa]
  // Output.
  std::string truth_path;  ///< empty: OUT_DIR/truth.json
  int max_redraws = 100;   ///< redraws per throw of a release that does not land
  void validate() const;
};

struct SynthThrowTruth {
  int id = 0;
  Release release;
  double distance_m = 0.0;  ///< simulated (CoM at y = 0)
  double tape_m = 0.0;      ///< written to throws.csv
  double flight_time_s = 0.0, apex_m = 0.0;
  int n_release_samples = 0, n_flight_samples = 0;
  int redraws = 0;
};

struct SynthTunnelRun {
  int run = 0;
  double temperature_C = 0.0, pressure_Pa = 0.0;
  double offset_drag_N = 0.0, offset_lift_N = 0.0, offset_moment_Nm = 0.0;
};

/// A generated campaign in memory.
struct SynthCampaign {
  std::map<std::string, std::string> files;  ///< path relative to the folder -> content
  std::vector<SynthThrowTruth> throws;
  std::vector<SynthTunnelRun> tunnel_runs;
  std::string truth_json;  ///< the truth file's content
};

/// @brief Generate everything in memory. @throws InvalidInput for bad options or effects,
/// SolverError if a flight cannot be integrated, DataError if a release never lands
SynthCampaign generate_synthetic_campaign(const SynthOptions& options);

/// @brief Generate and write the folder out_dir (and the truth file). The folder is built
/// under a temporary name and renamed into place, so it is never half-written.
/// @param overwrite replace an existing non-empty out_dir (else DataError)
/// @return the generated campaign (files, truth)
SynthCampaign make_synthetic_campaign(const SynthOptions& options, const std::string& out_dir,
                                      bool overwrite = false);

/// @brief One camera's track of a flight: simulate() at times t0 + k / rate_hz up to t_end_s
/// (or landing), x, y + N(0, pos_sd), phi + N(0, phi_sd). Used by generate_synthetic_campaign
/// and the tests. @param result optional: the simulation (landing distance, ...)
/// @param sim integration options (sample times, t_max_s and the landing sample are set here)
Track synthetic_track(const FlightModel& model, const Environment& env, const Release& release,
                      double rate_hz, double t0_s, double t_end_s, double pos_sd_m,
                      double phi_sd_rad, SynthRng& rng, SimResult* result = nullptr,
                      const SimOptions& sim = SimOptions());

/// @brief The field-camera faults of the options applied to a track as written:
/// t' = time_scale t + time_offset_s, x' = pos_scale x, y' = pos_scale y, phi unchanged.
void apply_field_faults(const SynthOptions& options, Track& track);

/// @brief The flight model of the truth: javelin, table and the in-flight effects of the
/// options; a non-table TruthAero enters as a first term that replaces the coefficients.
FlightModel synth_truth_model(const SynthOptions& options);

// make_effects(), parse_effect_spec(): effects.hpp.

}  // namespace turbojav

#pragma once
/// @file residuals.hpp
/// @brief Comparing simulated flights with measured tracks: noise levels, per-throw errors,
/// pooled metrics, residual signatures and the residual-force evidence behind a diagnosis.
#include <string>
#include <vector>

#include "turbojav/simulate.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

/// Measurement noise (one sigma) of a track, estimated from the data.
struct TrackNoise {
  double pos_m = 0.0;
  double phi_rad = 0.0;
};

/// @brief White-noise level of a smooth track from its third differences:
/// var(D^3 z) = 20 sigma^2 for white noise, robustly (median absolute deviation), using only
/// runs of equally spaced samples. Floors: 1e-4 m and 1e-3 deg (noise-free synthetic data).
TrackNoise estimate_track_noise(const Track& track);

/// @brief Indices of isolated outliers (tracking glitches) in a smooth track: each sample is
/// predicted by a local quadratic through its neighbours (+-4 samples, itself left out); a
/// sample whose x, y or phi misses its prediction by more than `threshold` robust sigmas
/// (MAD of all such misses) is an outlier.
std::vector<size_t> track_outliers(const Track& track, double threshold = 6.0);

/// The track without the given samples.
Track remove_samples(const Track& track, const std::vector<size_t>& indices);

/// Pooled noise of several tracks (median of the per-track estimates).
TrackNoise pooled_track_noise(const std::vector<const Track*>& tracks);

/// Apex height of a measured track: vertex of a parabola fitted to the samples near the
/// highest one (less biased by noise than the maximum sample).
double track_apex_m(const Track& track);

/// Simulation of one throw sampled at the flight track's time stamps.
struct ThrowPrediction {
  SimResult sim;  ///< samples at the track times (continued below ground if needed)
  double distance_m = 0.0, apex_m = 0.0;
};

ThrowPrediction predict_throw(Simulator& simulator, const FlightModel& model,
                              const Environment& env, const Release& release, const Track& flight,
                              double rtol = 1e-9);

/// Errors of one throw.
struct ThrowErrors {
  int id = 0;
  double distance_sim_m = 0, distance_tape_m = 0, distance_track_m = 0;
  double distance_error_pct = 0;  ///< 100 (sim - tape) / tape, signed
  double apex_sim_m = 0, apex_meas_m = 0;
  double rmse_pos_m = 0;  ///< sqrt(mean(dx^2 + dy^2)) over the flight track
  double rmse_phi_rad = 0;
  double rmse_alpha_rad = 0;   ///< alpha of the track from its smoothed velocity
  double alpha_amp_ratio = 0;  ///< simulated / measured RMS alpha oscillation amplitude
};

/// Errors of a simulated flight against one throw's measurements.
ThrowErrors throw_errors(int id, const ThrowPrediction& p, const Track& flight, double tape_m);

/// Pooled metrics, the JSON "metrics object" of analyze and fit.
struct Metrics {
  double median_abs_distance_error_pct = 0, max_abs_distance_error_pct = 0;
  double within_5pct_fraction = 0;
  double trajectory_rmse_m = 0, phi_rmse_deg = 0;
  double apex_error_m = 0;              ///< median |apex_sim - apex_meas|
  double median_distance_bias_pct = 0;  ///< median signed distance error
};

Metrics pool_metrics(const std::vector<ThrowErrors>& errors);

/// Measured alpha of a flight track: phi minus the flight-path angle of the velocity from a
/// local quadratic (Savitzky-Golay) derivative over `half_window` samples each side.
std::vector<double> track_alpha_rad(const Track& flight, int half_window = 4);

/// Smoothed second derivative of a uniformly indexed series (local quadratic fit over
/// 2 half_window + 1 samples, t need not be exactly uniform).
std::vector<double> smoothed_second_derivative(const std::vector<double>& t,
                                               const std::vector<double>& z, int half_window);

}  // namespace turbojav

#pragma once
/// @file track.hpp
/// @brief A measured track: per-frame time, centre-of-mass position and attitude.
/// (The video tracker's options and results live in tracker.hpp.)
#include <string>
#include <vector>

namespace turbojav {

/// Samples t_s, x_m, y_m, phi (radians, continuous) of one camera for one throw.
/// Invariant: equal sizes, t strictly increasing.
struct Track {
  std::string source;  ///< file it came from (for messages)
  std::vector<double> t_s, x_m, y_m, phi_rad;
  std::vector<double> sigma_along_m, sigma_cross_m,
      sigma_phi_rad;  ///< optional 1-sigma per sample (empty = not given)
  size_t size() const { return t_s.size(); }
};

/// Read `t_s,x_m,y_m,phi_deg` and, when the columns are present, `sigma_along_m`,
/// `sigma_cross_m`, `sigma_phi_deg` (each on its own; other columns ignored).
/// @throws DataError on bad rows (a sigma <= 0 names its line and column), too few samples
/// (< min_samples) or non-increasing time
Track read_track_csv(const std::string& path, size_t min_samples = 5);

/// A track back to `t_s,x_m,y_m,phi_deg[,sigma_along_m][,sigma_cross_m][,sigma_phi_deg]` CSV
/// text (full precision, read back exactly by read_track_csv; the sigma columns only when given).
std::string track_csv(const Track& track);

/// @brief Check the invariant of Track (equal sizes, finite values, t strictly increasing,
/// at least min_samples, sigmas empty or one finite positive value per sample).
/// @throws DataError naming track.source and the 1-based sample
void validate_track(const Track& track, size_t min_samples = 5);

/// A hole in the time stamps: the step from t_before_s to t_after_s is `ratio` times the
/// median step (about ratio - 1 frames missing).
struct TrackGap {
  size_t index = 0;  ///< sample after the gap (0-based)
  double t_before_s = 0.0, t_after_s = 0.0;
  double ratio = 0.0;
};

/// @brief Steps larger than factor x the median time step (factor > 1; tracks with fewer
/// than 3 samples have no median and give no gaps).
std::vector<TrackGap> find_track_gaps(const Track& track, double factor);

/// Median time step of a track [s] (0 for fewer than 2 samples).
double median_time_step(const Track& track);

}  // namespace turbojav

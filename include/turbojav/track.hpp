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
  size_t size() const { return t_s.size(); }
};

/// Read `t_s,x_m,y_m,phi_deg` (other columns ignored). @throws DataError on bad rows, too
/// few samples (< min_samples) or non-increasing time
Track read_track_csv(const std::string& path, size_t min_samples = 5);

}  // namespace turbojav

#pragma once
// The run check of placement.cpp (no OpenCV types: the tests call it on synthetic tracks).
// Private to src/tracker/.
#include <limits>
#include <string>
#include <vector>

#include "turbojav/tracker.hpp"

namespace turbojav::track_detail {

/// Frames of a faulty run (see flag_runs): residuals about the quadratic through the frames 3 to
/// 12 away, in attitude [rad] and across the axis [m], the clip's robust sds and the flags.
struct RunCheck {
  std::vector<double> phi_resid, cross_resid_m;
  std::vector<char> flagged;
  double sd_phi = std::numeric_limits<double>::quiet_NaN();
  double sd_cross_m = std::numeric_limits<double>::quiet_NaN();
  long n_flagged = 0;  ///< frames newly flagged inconsistent
};
/// Flag inconsistent (quality x 0.3) the found, complete frames more than 4 robust sds off, in
/// attitude or across the axis, a least-squares quadratic in time through the frames 3 to 12
/// away (so a run of up to 5 frames that share a fault cannot support itself; two passes, the
/// second from the frames within 4 sds in the first; floors 0.05 deg and 0.1 mm). notes (may be
/// null) get one line per flagged frame.
RunCheck flag_runs(TrackResult& res, std::vector<std::string>* notes);

}  // namespace turbojav::track_detail

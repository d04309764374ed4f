// Measured tracks: CSV reading and writing, invariant checks, gap detection.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/track.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

Track read_track_csv(const std::string& path, size_t min_samples) {
  const CsvTable t = read_csv(path, {"t_s", "x_m", "y_m", "phi_deg"});
  const int ct = t.column("t_s"), cx = t.column("x_m"), cy = t.column("y_m"),
            cp = t.column("phi_deg");
  Track tr;
  tr.source = path;
  const size_t n = t.rows.size();
  tr.t_s.reserve(n);
  tr.x_m.reserve(n);
  tr.y_m.reserve(n);
  tr.phi_rad.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& r = t.rows[i];
    if (i > 0 && !(r[ct] > tr.t_s.back()))
      throw DataError(path, t.lines[i],
                      "t_s = " + format_double(r[ct]) + " is not greater than the previous row's " +
                          format_double(tr.t_s.back()) + " (time must be strictly increasing)");
    tr.t_s.push_back(r[ct]);
    tr.x_m.push_back(r[cx]);
    tr.y_m.push_back(r[cy]);
    tr.phi_rad.push_back(deg_to_rad(r[cp]));
  }
  // Optional per-sample 1-sigma columns, each read when present.
  struct SigmaColumn {
    const char* name;
    std::vector<double>* out;
    double scale;
  };
  for (const SigmaColumn& sc : {SigmaColumn{"sigma_along_m", &tr.sigma_along_m, 1.0},
                                SigmaColumn{"sigma_cross_m", &tr.sigma_cross_m, 1.0},
                                SigmaColumn{"sigma_phi_deg", &tr.sigma_phi_rad, deg_to_rad(1.0)}}) {
    if (!t.has_column(sc.name)) continue;
    const int c = t.column(sc.name);
    sc.out->reserve(n);
    for (size_t i = 0; i < n; ++i) {
      const double v = t.rows[i][c];
      if (!(std::isfinite(v) && v > 0.0))
        throw DataError(
            path, t.lines[i],
            std::string(sc.name) + " = " + format_double(v) + ", need a finite value > 0");
      sc.out->push_back(sc.scale * v);
    }
  }
  if (n < min_samples)
    throw DataError(
        path, 0,
        "only " + std::to_string(n) + " samples, need at least " + std::to_string(min_samples));
  return tr;
}

std::string track_csv(const Track& track) {
  const size_t n = track.size();
  const bool sa = !track.sigma_along_m.empty(), sc = !track.sigma_cross_m.empty(),
             sp = !track.sigma_phi_rad.empty();
  if ((sa && track.sigma_along_m.size() != n) || (sc && track.sigma_cross_m.size() != n) ||
      (sp && track.sigma_phi_rad.size() != n))
    throw InvalidInput("track_csv: a sigma column of " + track.source +
                       " has a size other than the " + std::to_string(n) + " samples");
  std::ostringstream os;
  os << "t_s,x_m,y_m,phi_deg" << (sa ? ",sigma_along_m" : "") << (sc ? ",sigma_cross_m" : "")
     << (sp ? ",sigma_phi_deg" : "") << '\n';
  for (size_t i = 0; i < n; ++i) {
    os << format_double(track.t_s[i]) << ',' << format_double(track.x_m[i]) << ','
       << format_double(track.y_m[i]) << ',' << format_double(rad_to_deg(track.phi_rad[i]));
    if (sa) os << ',' << format_double(track.sigma_along_m[i]);
    if (sc) os << ',' << format_double(track.sigma_cross_m[i]);
    if (sp) os << ',' << format_double(rad_to_deg(track.sigma_phi_rad[i]));
    os << '\n';
  }
  return os.str();
}

void validate_track(const Track& track, size_t min_samples) {
  const std::string src = track.source.empty() ? std::string("<track>") : track.source;
  const size_t n = track.t_s.size();
  if (track.x_m.size() != n || track.y_m.size() != n || track.phi_rad.size() != n)
    throw DataError(src, 0,
                    "columns of different length (t_s " + std::to_string(n) + ", x_m " +
                        std::to_string(track.x_m.size()) + ", y_m " +
                        std::to_string(track.y_m.size()) + ", phi " +
                        std::to_string(track.phi_rad.size()) + ")");
  for (const auto& [name, sg] :
       {std::pair<const char*, const std::vector<double>*>{"sigma_along_m", &track.sigma_along_m},
        {"sigma_cross_m", &track.sigma_cross_m},
        {"sigma_phi_rad", &track.sigma_phi_rad}})
    if (!sg->empty() && sg->size() != n)
      throw DataError(src, 0,
                      std::string(name) + " has " + std::to_string(sg->size()) + " values for " +
                          std::to_string(n) + " samples (need one per sample or none)");
  if (n < min_samples)
    throw DataError(
        src, 0,
        "only " + std::to_string(n) + " samples, need at least " + std::to_string(min_samples));
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(track.t_s[i]) || !std::isfinite(track.x_m[i]) ||
        !std::isfinite(track.y_m[i]) || !std::isfinite(track.phi_rad[i]))
      throw DataError(src, 0, "sample " + std::to_string(i + 1) + " is not finite");
    for (const auto* sg : {&track.sigma_along_m, &track.sigma_cross_m, &track.sigma_phi_rad})
      if (!sg->empty() && !(std::isfinite((*sg)[i]) && (*sg)[i] > 0.0))
        throw DataError(src, 0,
                        "sample " + std::to_string(i + 1) + ": a sigma is not finite and > 0");
    if (i > 0 && !(track.t_s[i] > track.t_s[i - 1]))
      throw DataError(src, 0,
                      "sample " + std::to_string(i + 1) + ": t_s = " + format_double(track.t_s[i]) +
                          " is not greater than the previous sample's (need strictly "
                          "increasing time)");
  }
}

double median_time_step(const Track& track) {
  if (track.size() < 2) return 0.0;
  std::vector<double> d(track.size() - 1);
  for (size_t i = 1; i < track.size(); ++i) d[i - 1] = track.t_s[i] - track.t_s[i - 1];
  const size_t m = d.size() / 2;
  std::nth_element(d.begin(), d.begin() + m, d.end());
  double med = d[m];
  if (d.size() % 2 == 0) med = 0.5 * (med + *std::max_element(d.begin(), d.begin() + m));
  return med;
}

std::vector<TrackGap> find_track_gaps(const Track& track, double factor) {
  detail::require(std::isfinite(factor) && factor > 1.0, "find_track_gaps factor", factor, "> 1");
  std::vector<TrackGap> gaps;
  if (track.size() < 3) return gaps;
  const double med = median_time_step(track);
  if (!(med > 0.0)) return gaps;
  for (size_t i = 1; i < track.size(); ++i) {
    const double step = track.t_s[i] - track.t_s[i - 1];
    if (step > factor * med) gaps.push_back({i, track.t_s[i - 1], track.t_s[i], step / med});
  }
  return gaps;
}

}  // namespace turbojav

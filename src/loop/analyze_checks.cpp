// Data checks before any modelling (analyze.hpp, run_data_checks): free fall on the field
// track, the two cameras over their common time, the tape against the field track, the noise.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "analyze_detail.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/units.hpp"

namespace turbojav {
namespace {

using detail::fmt_g;
using detail::median;
using detail::robust_std;

constexpr double kSigmas = 3.0;          // tolerance = 3 sigma of the statistic
constexpr double kAeroShareSlack = 0.5;  // the rough nominal model's aero part may be 50 % off
constexpr size_t kLandingFrames = 8;     // last frames extrapolated to the ground
constexpr double kMaxExtrapolation_s = 0.2;

// Least-squares polynomial of degree `deg` in (t - t_ref) over samples [a, b); coefficients low
// to high. Returns false if too few samples.
bool polyfit(const std::vector<double>& t, const std::vector<double>& z, size_t a, size_t b,
             int deg, double t_ref, Eigen::VectorXd& c) {
  if (b <= a || b - a < static_cast<size_t>(deg + 2)) return false;
  Eigen::MatrixXd X(b - a, deg + 1);
  Eigen::VectorXd y(b - a);
  for (size_t i = a; i < b; ++i) {
    double p = 1.0;
    for (int j = 0; j <= deg; ++j) {
      X(i - a, j) = p;
      p *= t[i] - t_ref;
    }
    y[i - a] = z[i];
  }
  c = X.colPivHouseholderQr().solve(y);
  return c.allFinite();
}

// Release track position at time t (linear interpolation; t within its span).
void interp(const Track& r, double t, double& x, double& y) {
  size_t j = 1;
  while (j + 1 < r.size() && r.t_s[j] < t) ++j;
  const double w = (t - r.t_s[j - 1]) / (r.t_s[j] - r.t_s[j - 1]);
  x = r.x_m[j - 1] + w * (r.x_m[j] - r.x_m[j - 1]);
  y = r.y_m[j - 1] + w * (r.y_m[j] - r.y_m[j - 1]);
}

DataCheck make_check(const std::string& name, double value, double expected, double tol,
                     const std::string& basis, std::vector<std::string> points_to,
                     bool can_fail = true) {
  DataCheck c;
  c.name = name;
  c.value = value;
  c.expected = expected;
  c.tolerance = tol;
  c.basis = basis;
  c.points_to = std::move(points_to);
  const double d = std::fabs(value - expected);
  c.verdict = d <= tol ? "ok" : (d <= 2 * tol || !can_fail ? "suspect" : "fail");
  return c;
}

// Free fall: mean vertical acceleration of the track against the model's at the same frames.
DataCheck free_fall_check(const Study& s, const std::vector<ThrowPrediction>& nominal) {
  const double g = s.env.g_mps2;
  std::vector<double> ratio, share;
  for (size_t i = 0; i < s.fit_throws.size(); ++i) {
    const Track& f = s.fit_throws[i].flight;
    const auto& S = nominal[i].sim.samples;
    if (f.size() < 10 || static_cast<size_t>(S.rows()) != f.size()) continue;
    std::vector<double> ys(f.size());
    for (size_t k = 0; k < f.size(); ++k) ys[k] = S(k, kColY);
    const double tm = 0.5 * (f.t_s.front() + f.t_s.back());
    Eigen::VectorXd cm, cs;
    if (!polyfit(f.t_s, f.y_m, 0, f.size(), 2, tm, cm) ||
        !polyfit(f.t_s, ys, 0, f.size(), 2, tm, cs))
      continue;
    if (!(std::fabs(cs[2]) > 0)) continue;
    ratio.push_back(cm[2] / cs[2]);
    share.push_back(std::fabs(2 * cs[2] + g) / g);
  }
  const double sd = ratio.size() > 1
                        ? 1.2533 * robust_std(ratio) / std::sqrt(static_cast<double>(ratio.size()))
                        : 1.0;
  const double slack = kAeroShareSlack * median(share);
  std::ostringstream b;
  b << "g x median over " << ratio.size()
    << " throws of the field track's mean vertical acceleration over the "
    << "nominal model's at the same frames (quadratic fits); tolerance 3 sigma of the median ("
    << fmt_g(g * sd, 3) << " m/s^2 each) + " << 100 * kAeroShareSlack
    << " % of the model's aerodynamic share (" << fmt_g(100 * median(share), 3) << " % of g)";
  // Never "fail": it leans on the nominal model's aerodynamics, which may be off by more than
  // the check resolves (an undeclared Cmq = -15 moves it by 2.3 %); the camera and tape checks
  // need no model and are the ones that steer.
  return make_check("free_fall_g_mps2", g * median(ratio), g, g * (kSigmas * sd + slack), b.str(),
                    {"field_time_scale", "field_pos_scale"}, false);
}

// Sums over the field frames within each release track's span, for the camera comparisons.
struct CameraSums {
  double pfr = 0, prr = 0;            // position ratio sums
  double vfr = 0, vrr = 0, vvar = 0;  // velocity ratio sums
  double sh = 0, shw = 0;             // along-path shift: sum of shift * |v|^2, sum of |v|^2
  long nf = 0;
  int nthrows = 0;
};

// One throw's frames f.t_s[ks] within its release track's span: positions, the local release
// velocity (line through the release samples within +-10 ms of each frame) and the shift.
void add_camera_frames(const Track& r, const Track& f, const std::vector<size_t>& ks,
                       CameraSums& c) {
  for (size_t k : ks) {
    double xr, yr;
    interp(r, f.t_s[k], xr, yr);
    c.pfr += f.x_m[k] * xr + f.y_m[k] * yr;
    c.prr += xr * xr + yr * yr;
    size_t a = 0, e = r.size();
    while (a < r.size() && r.t_s[a] < f.t_s[k] - 0.01) ++a;
    while (e > a && r.t_s[e - 1] > f.t_s[k] + 0.01) --e;
    Eigen::VectorXd cx, cy;
    if (!polyfit(r.t_s, r.x_m, a, e, 1, f.t_s[k], cx) ||
        !polyfit(r.t_s, r.y_m, a, e, 1, f.t_s[k], cy))
      continue;
    const double vv = cx[1] * cx[1] + cy[1] * cy[1];
    // p_f = p_r(t - dt) ~ p_r(t) - v dt  =>  dt = (p_r - p_f) . v / |v|^2 (weighted by |v|^2)
    c.sh += (xr - f.x_m[k]) * cx[1] + (yr - f.y_m[k]) * cy[1];
    c.shw += vv;
    ++c.nf;
  }
}

// One throw's velocity ratio: line fits of both tracks over the common window.
void add_camera_velocity(const Track& r, const Track& f, const std::vector<size_t>& ks, double sf,
                         CameraSums& c) {
  if (ks.size() < 3) return;
  const size_t a = ks.front(), e = ks.back() + 1;
  const double tm = 0.5 * (f.t_s[a] + f.t_s[e - 1]);
  Eigen::VectorXd fx, fy, rx, ry;
  size_t ra = 0, re = r.size();
  while (ra < r.size() && r.t_s[ra] < f.t_s[a]) ++ra;
  while (re > ra && r.t_s[re - 1] > f.t_s[e - 1]) --re;
  if (polyfit(f.t_s, f.x_m, a, e, 1, tm, fx) && polyfit(f.t_s, f.y_m, a, e, 1, tm, fy) &&
      polyfit(r.t_s, r.x_m, ra, re, 1, tm, rx) && polyfit(r.t_s, r.y_m, ra, re, 1, tm, ry)) {
    double stt = 0;
    for (size_t k = a; k < e; ++k) stt += (f.t_s[k] - tm) * (f.t_s[k] - tm);
    const double vr2 = rx[1] * rx[1] + ry[1] * ry[1];
    c.vfr += fx[1] * rx[1] + fy[1] * ry[1];
    c.vrr += vr2;
    c.vvar += sf * sf / stt * vr2;
  }
}

CameraSums camera_sums(const Study& s) {
  CameraSums c;
  const double sf = s.noise.pos_m;
  for (size_t i = 0; i < s.fit_throws.size() && i < s.campaign.throws.size(); ++i) {
    const Track& r = s.campaign.throws[i].release_track;
    const Track& f = s.fit_throws[i].flight;
    if (r.size() < 3) continue;
    std::vector<size_t> ks;
    for (size_t k = 0; k < f.size(); ++k)
      if (f.t_s[k] >= r.t_s.front() && f.t_s[k] <= r.t_s.back()) ks.push_back(k);
    if (ks.empty()) continue;
    ++c.nthrows;
    add_camera_frames(r, f, ks, c);
    add_camera_velocity(r, f, ks, sf, c);
  }
  return c;
}

// The two cameras over their common time: position ratio, velocity ratio, time shift.
void camera_checks(const Study& s, std::vector<DataCheck>& out) {
  const CameraSums c = camera_sums(s);
  const double sf = s.noise.pos_m;
  const std::vector<std::string> both = {"field_time_scale", "field_pos_scale"};
  if (c.prr > 0) {
    const double sd = sf / std::sqrt(c.prr);
    std::ostringstream b;
    b << "least squares of field over release camera positions (about the ground point below the "
         "release) at the "
      << c.nf << " field frames of " << c.nthrows
      << " throws within the release track's span; tolerance 3 sigma from "
      << "the field noise (" << fmt_g(sd, 3) << ")";
    out.push_back(make_check("cameras_position_ratio", c.pfr / c.prr, 1.0, kSigmas * sd, b.str(),
                             {"field_pos_scale", "field_time_offset"}));
  }
  if (c.vrr > 0) {
    const double sd = std::sqrt(c.vvar) / c.vrr;
    std::ostringstream b;
    b << "field over release camera velocity, line fits over the same common window of each "
         "throw; tolerance 3 "
      << "sigma from the field noise (" << fmt_g(sd, 3) << ")";
    out.push_back(
        make_check("cameras_velocity_ratio", c.vfr / c.vrr, 1.0, kSigmas * sd, b.str(), both));
  }
  if (c.shw > 0) {
    const double sd = sf / std::sqrt(c.shw);  // var of sum(dp . v) / sum|v|^2 = sf^2 / sum|v|^2
    std::ostringstream b;
    b << "shift of the field track along the release track's path over their common time "
         "(positive: the field "
      << "track's times are late); tolerance 3 sigma from the field noise (" << fmt_g(sd, 3)
      << " s)";
    out.push_back(make_check("cameras_time_shift_s", c.sh / c.shw, 0.0, kSigmas * sd, b.str(),
                             {"field_time_offset"}));
  }
}

// First root tau >= 0 (within half a frame before) of y(tau) = c0 + c1 tau + c2 tau^2, tau = t -
// t_last; -1 if none. dt_last: the last frame interval.
double landing_tau(const Eigen::VectorXd& cy, double dt_last) {
  double tau = -1;
  if (std::fabs(cy[2]) < 1e-12) {
    if (cy[1] < 0) tau = -cy[0] / cy[1];
  } else {
    const double disc = cy[1] * cy[1] - 4 * cy[2] * cy[0];
    if (disc >= 0) {
      const double r1 = (-cy[1] - std::sqrt(disc)) / (2 * cy[2]),
                   r2 = (-cy[1] + std::sqrt(disc)) / (2 * cy[2]);
      const double lo = std::min(r1, r2), hi = std::max(r1, r2);
      tau = lo >= -0.5 * dt_last ? lo : hi;
    }
  }
  return tau;
}

// Tape against the landing point extrapolated from the field track's last frames.
DataCheck tape_check(const Study& s) {
  std::vector<double> ratio;
  for (size_t i = 0; i < s.fit_throws.size(); ++i) {
    const Track& f = s.fit_throws[i].flight;
    if (f.size() < kLandingFrames || !(s.fit_throws[i].tape_m > 0)) continue;
    const size_t a = f.size() - kLandingFrames, e = f.size();
    const double tl = f.t_s[e - 1];
    Eigen::VectorXd cx, cy;
    if (!polyfit(f.t_s, f.x_m, a, e, 2, tl, cx) || !polyfit(f.t_s, f.y_m, a, e, 2, tl, cy))
      continue;
    const double tau = landing_tau(cy, f.t_s[e - 1] - f.t_s[e - 2]);
    if (!(tau >= -0.05 && tau <= kMaxExtrapolation_s)) continue;
    ratio.push_back((cx[0] + cx[1] * tau + cx[2] * tau * tau) / s.fit_throws[i].tape_m);
  }
  const double sd = ratio.size() > 1
                        ? 1.2533 * robust_std(ratio) / std::sqrt(static_cast<double>(ratio.size()))
                        : 1.0;
  std::ostringstream b;
  b << "median over " << ratio.size()
    << " throws of the landing point extrapolated from the field track's last " << kLandingFrames
    << " frames (quadratic in time to y = 0) over the tape; tolerance 3 sigma of the median ("
    << fmt_g(sd, 3) << ")";
  return make_check("tape_vs_track_ratio", median(ratio), 1.0, kSigmas * sd, b.str(),
                    {"field_pos_scale"});
}

// Noise estimated from the tracks against the stated noise.
void noise_checks(const Study& s, const AnalyzeOptions& o, std::vector<DataCheck>& out) {
  std::vector<const Track*> rel;
  for (auto& t : s.campaign.throws) rel.push_back(&t.release_track);
  const TrackNoise nr = pooled_track_noise(rel);
  const std::string b =
      "estimated from the tracks (third differences, median over throws) against the stated "
      "noise; tolerance 100 % (the stated value is approximate)";
  out.push_back(make_check("field_pos_noise_m", s.noise.pos_m, o.stated_field_pos_noise_m,
                           o.stated_field_pos_noise_m, b, {}, false));
  out.push_back(make_check("field_phi_noise_deg", rad_to_deg(s.noise.phi_rad),
                           o.stated_field_phi_noise_deg, o.stated_field_phi_noise_deg, b, {},
                           false));
  out.push_back(make_check("release_pos_noise_m", nr.pos_m, o.stated_release_pos_noise_m,
                           o.stated_release_pos_noise_m, b, {}, false));
  out.push_back(make_check("release_phi_noise_deg", rad_to_deg(nr.phi_rad),
                           o.stated_release_phi_noise_deg, o.stated_release_phi_noise_deg, b, {},
                           false));
}

}  // namespace

std::vector<DataCheck> run_data_checks(const Study& s, const AnalyzeOptions& o,
                                       const std::vector<ThrowPrediction>* nominal) {
  std::vector<ThrowPrediction> own;
  if (!nominal) {
    (void)predict_study(s, s.nominal, o.threads, &own);
    nominal = &own;
  }
  std::vector<DataCheck> out;
  out.push_back(free_fall_check(s, *nominal));
  camera_checks(s, out);
  out.push_back(tape_check(s));
  noise_checks(s, o, out);
  return out;
}

}  // namespace turbojav

// Residuals of simulated flights against measured tracks.
#include "turbojav/residuals.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/stats.hpp"

namespace turbojav {
namespace {

using detail::median;  // common/stats.hpp

// Robust sigma of white noise from third differences over equally spaced runs.
double third_difference_sigma(const std::vector<double>& t, const std::vector<double>& z) {
  std::vector<double> d3;
  for (size_t i = 3; i < z.size(); ++i) {
    const double h0 = t[i - 2] - t[i - 3], h1 = t[i - 1] - t[i - 2], h2 = t[i] - t[i - 1];
    if (std::fabs(h1 - h0) > 0.05 * h0 || std::fabs(h2 - h0) > 0.05 * h0) continue;
    d3.push_back(z[i] - 3 * z[i - 1] + 3 * z[i - 2] - z[i - 3]);
  }
  if (d3.size() < 3) return 0.0;
  const double med = median(d3);
  for (double& v : d3) v = std::fabs(v - med);
  return 1.4826 * median(d3) / std::sqrt(20.0);
}

// Window [a, b] of 2h + 1 samples around i, shifted inwards at the ends so that its size is
// kept (as long as there are 2h + 1 samples).
void centred_window(int i, int n, int h, int& a, int& b) {
  a = std::max(0, i - h);
  b = std::min(n - 1, i + h);
  if (b - a < 2 * h) {
    if (a == 0)
      b = std::min(n - 1, 2 * h);
    else
      a = std::max(0, n - 1 - 2 * h);
  }
}

// Local polynomial of degree deg over [i-h, i+h]: derivative `order` at t_i.
std::vector<double> local_poly_derivative(const std::vector<double>& t,
                                          const std::vector<double>& z, int h, int deg, int order) {
  const int n = static_cast<int>(z.size());
  std::vector<double> out(n, 0.0);
  for (int i = 0; i < n; ++i) {
    int a, b;
    centred_window(i, n, h, a, b);
    const int m = b - a + 1;
    const int p = std::min(deg, m - 1);
    Eigen::MatrixXd A(m, p + 1);
    Eigen::VectorXd y(m);
    for (int r = 0; r < m; ++r) {
      const double dt = t[a + r] - t[i];
      double pw = 1.0;
      for (int c = 0; c <= p; ++c) {
        A(r, c) = pw;
        pw *= dt;
      }
      y[r] = z[a + r];
    }
    const Eigen::VectorXd c = A.colPivHouseholderQr().solve(y);
    const double fact = order == 0 ? 1.0 : (order == 1 ? 1.0 : 2.0);
    out[i] = order <= p ? fact * c[order] : 0.0;
  }
  return out;
}

}  // namespace

TrackNoise estimate_track_noise(const Track& tr) {
  TrackNoise n;
  const double sx = third_difference_sigma(tr.t_s, tr.x_m),
               sy = third_difference_sigma(tr.t_s, tr.y_m);
  n.pos_m = std::max(1e-4, std::sqrt(0.5 * (sx * sx + sy * sy)));
  n.phi_rad = std::max(deg_to_rad(1e-3), third_difference_sigma(tr.t_s, tr.phi_rad));
  return n;
}

namespace {
// Leave-one-out misses of a local quadratic (+-4 samples) for one component, in robust sigmas.
std::vector<double> loo_misses(const std::vector<double>& t, const std::vector<double>& z) {
  const int n = static_cast<int>(z.size());
  constexpr int h = 4;
  std::vector<double> miss(n, 0.0);
  for (int i = 0; i < n; ++i) {
    int a, b;
    centred_window(i, n, h, a, b);
    Eigen::MatrixXd A(b - a, 3);
    Eigen::VectorXd y(b - a);
    int r = 0;
    for (int j = a; j <= b; ++j) {
      if (j == i) continue;
      const double dt = t[j] - t[i];
      A(r, 0) = 1;
      A(r, 1) = dt;
      A(r, 2) = dt * dt;
      y[r++] = z[j];
    }
    miss[i] = z[i] - A.topRows(r).colPivHouseholderQr().solve(y.head(r))[0];
  }
  std::vector<double> am(miss);
  for (double& v : am) v = std::fabs(v);
  const double scale = 1.4826 * median(am);
  for (double& v : miss) v = scale > 0 ? std::fabs(v) / scale : 0.0;
  return miss;
}
}  // namespace

std::vector<size_t> track_outliers(const Track& tr, double threshold) {
  // Remove the worst sample while it exceeds the threshold, then look again: a glitch also
  // spoils its neighbours' predictions, so one pass would flag them too.
  std::vector<size_t> orig(tr.size());
  for (size_t i = 0; i < orig.size(); ++i) orig[i] = i;
  Track cur = tr;
  std::vector<size_t> out;
  while (cur.size() >= 9 && out.size() <= tr.size() / 10) {
    double worst = 0;
    size_t wi = 0;
    for (const auto* z : {&cur.x_m, &cur.y_m, &cur.phi_rad}) {
      const auto m = loo_misses(cur.t_s, *z);
      for (size_t i = 0; i < m.size(); ++i)
        if (m[i] > worst) {
          worst = m[i];
          wi = i;
        }
    }
    if (worst <= threshold) break;
    out.push_back(orig[wi]);
    orig.erase(orig.begin() + static_cast<long>(wi));
    cur = remove_samples(cur, {wi});
  }
  std::sort(out.begin(), out.end());
  return out;
}

Track remove_samples(const Track& tr, const std::vector<size_t>& idx) {
  Track o;
  o.source = tr.source;
  size_t k = 0;
  for (size_t i = 0; i < tr.size(); ++i) {
    if (k < idx.size() && idx[k] == i) {
      ++k;
      continue;
    }
    o.t_s.push_back(tr.t_s[i]);
    o.x_m.push_back(tr.x_m[i]);
    o.y_m.push_back(tr.y_m[i]);
    o.phi_rad.push_back(tr.phi_rad[i]);
    // The optional per-sample sigmas (track.hpp) follow their samples.
    if (!tr.sigma_along_m.empty()) o.sigma_along_m.push_back(tr.sigma_along_m[i]);
    if (!tr.sigma_cross_m.empty()) o.sigma_cross_m.push_back(tr.sigma_cross_m[i]);
    if (!tr.sigma_phi_rad.empty()) o.sigma_phi_rad.push_back(tr.sigma_phi_rad[i]);
  }
  return o;
}

TrackNoise pooled_track_noise(const std::vector<const Track*>& tracks) {
  std::vector<double> p, f;
  for (auto* t : tracks) {
    const TrackNoise n = estimate_track_noise(*t);
    p.push_back(n.pos_m);
    f.push_back(n.phi_rad);
  }
  return {median(p), median(f)};
}

double track_apex_m(const Track& tr) {
  const auto it = std::max_element(tr.y_m.begin(), tr.y_m.end());
  const int i = static_cast<int>(it - tr.y_m.begin()), n = static_cast<int>(tr.size());
  // Samples within +-0.2 s of the highest one: the parabola's vertex.
  std::vector<int> idx;
  for (int j = 0; j < n; ++j)
    if (std::fabs(tr.t_s[j] - tr.t_s[i]) <= 0.2) idx.push_back(j);
  if (idx.size() < 5) return *it;
  Eigen::MatrixXd A(idx.size(), 3);
  Eigen::VectorXd y(idx.size());
  for (size_t r = 0; r < idx.size(); ++r) {
    const double dt = tr.t_s[idx[r]] - tr.t_s[i];
    A(r, 0) = 1;
    A(r, 1) = dt;
    A(r, 2) = dt * dt;
    y[r] = tr.y_m[idx[r]];
  }
  const Eigen::Vector3d c = A.colPivHouseholderQr().solve(y);
  if (!(c[2] < 0)) return *it;
  const double tv = -c[1] / (2 * c[2]);
  if (std::fabs(tv) > 0.2) return *it;
  return c[0] + c[1] * tv + c[2] * tv * tv;
}

ThrowPrediction predict_throw(Simulator& simulator, const FlightModel& model,
                              const Environment& env, const Release& release, const Track& flight,
                              double rtol) {
  SimOptions o;
  o.rtol = rtol;
  o.atol = rtol;
  o.sample_times_s = flight.t_s;
  o.continue_past_ground = true;
  o.include_landing_sample = false;
  ThrowPrediction p;
  p.sim = simulator.run(model, env, release, o);
  p.distance_m = p.sim.distance_m;
  p.apex_m = p.sim.apex_m;
  return p;
}

std::vector<double> track_alpha_rad(const Track& f, int hw) {
  const auto vx = local_poly_derivative(f.t_s, f.x_m, hw, 2, 1);
  const auto vy = local_poly_derivative(f.t_s, f.y_m, hw, 2, 1);
  std::vector<double> a(f.size());
  for (size_t i = 0; i < f.size(); ++i) a[i] = wrap_pi(f.phi_rad[i] - std::atan2(vy[i], vx[i]));
  return a;
}

std::vector<double> smoothed_second_derivative(const std::vector<double>& t,
                                               const std::vector<double>& z, int hw) {
  return local_poly_derivative(t, z, hw, 3, 2);
}

ThrowErrors throw_errors(int id, const ThrowPrediction& p, const Track& f, double tape_m) {
  ThrowErrors e;
  e.id = id;
  e.distance_sim_m = p.distance_m;
  e.distance_tape_m = tape_m;
  e.distance_track_m = f.x_m.back();  // last frame before landing (a lower bound)
  e.distance_error_pct = 100.0 * (p.distance_m - tape_m) / tape_m;
  e.apex_sim_m = p.apex_m;
  e.apex_meas_m = track_apex_m(f);
  const auto& s = p.sim.samples;
  const int n = static_cast<int>(std::min<size_t>(f.size(), static_cast<size_t>(s.rows())));
  double sp = 0, sf = 0, sa = 0;
  const auto am = track_alpha_rad(f);
  std::vector<double> as(n), amv(n);
  for (int i = 0; i < n; ++i) {
    const double dx = s(i, kColX) - f.x_m[i], dy = s(i, kColY) - f.y_m[i];
    sp += dx * dx + dy * dy;
    const double dp = s(i, kColPhi) - f.phi_rad[i];
    sf += dp * dp;
    const double da = wrap_pi(s(i, kColAlpha) - am[i]);
    sa += da * da;
    as[i] = s(i, kColAlpha);
    amv[i] = am[i];
  }
  e.rmse_pos_m = std::sqrt(sp / n);
  e.rmse_phi_rad = std::sqrt(sf / n);
  e.rmse_alpha_rad = std::sqrt(sa / n);
  auto var = [](const std::vector<double>& v) {
    const double m = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    double s2 = 0;
    for (double x : v) s2 += (x - m) * (x - m);
    return s2 / v.size();
  };
  // Measured amplitude with the white-noise variance removed.
  const double sig = third_difference_sigma(f.t_s, amv);
  const double vm = std::max(1e-12, var(amv) - sig * sig);
  e.alpha_amp_ratio = std::sqrt(var(as) / vm);
  return e;
}

Metrics pool_metrics(const std::vector<ThrowErrors>& errs) {
  Metrics m;
  if (errs.empty()) return m;
  std::vector<double> ad, sd, ap;
  double sp = 0, sf = 0;
  int within = 0;
  for (auto& e : errs) {
    ad.push_back(std::fabs(e.distance_error_pct));
    sd.push_back(e.distance_error_pct);
    ap.push_back(std::fabs(e.apex_sim_m - e.apex_meas_m));
    sp += e.rmse_pos_m * e.rmse_pos_m;
    sf += e.rmse_phi_rad * e.rmse_phi_rad;
    within += std::fabs(e.distance_error_pct) <= 5.0;
  }
  m.median_abs_distance_error_pct = median(ad);
  m.max_abs_distance_error_pct = *std::max_element(ad.begin(), ad.end());
  m.within_5pct_fraction = static_cast<double>(within) / errs.size();
  m.trajectory_rmse_m = std::sqrt(sp / errs.size());
  m.phi_rmse_deg = rad_to_deg(std::sqrt(sf / errs.size()));
  m.apex_error_m = median(ap);
  m.median_distance_bias_pct = median(sd);
  return m;
}

}  // namespace turbojav

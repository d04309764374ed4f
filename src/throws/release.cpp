// Release conditions from a release-camera track: the engine's simulation fitted by
// Levenberg-Marquardt (default), or BIC-ordered polynomials (model-free comparison, start).
#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/stats.hpp"
#include "common/track_sigmas.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"

namespace turbojav {

void ReleaseOptions::validate() const {
  detail::require(std::isfinite(sigma_pos_m) && sigma_pos_m >= 0.0, "ReleaseOptions::sigma_pos_m",
                  sigma_pos_m, ">= 0 (0 = estimate)");
  detail::require(std::isfinite(sigma_phi_rad) && sigma_phi_rad >= 0.0,
                  "ReleaseOptions::sigma_phi_rad", sigma_phi_rad, ">= 0 (0 = estimate)");
  detail::require(std::isfinite(g_mps2) && g_mps2 > 0.0 && g_mps2 < 100.0, "ReleaseOptions::g_mps2",
                  g_mps2, "0 < g < 100");
  detail::require(std::isfinite(outlier_threshold) && outlier_threshold >= 0.0 &&
                      (outlier_threshold == 0.0 || outlier_threshold >= 3.0),
                  "ReleaseOptions::outlier_threshold", outlier_threshold, "0 (off) or >= 3");
  detail::require(max_iterations >= 1, "ReleaseOptions::max_iterations", max_iterations, ">= 1");
  detail::require(min_pitch_terms >= 0 && min_pitch_terms <= 2, "ReleaseOptions::min_pitch_terms",
                  min_pitch_terms, "0, 1 or 2");
}

std::string ReleaseEstimate::brief_report() const {
  std::ostringstream os;
  os.precision(4);
  os << std::fixed;
  os << "V0 " << release.V0_mps << " +- " << V0_mps_std << " m/s, theta0 "
     << rad_to_deg(release.theta0_rad) << " +- " << rad_to_deg(theta0_rad_std) << " deg, phi0 "
     << rad_to_deg(release.phi0_rad) << " +- " << rad_to_deg(phi0_rad_std) << " deg, alpha0 "
     << rad_to_deg(release.alpha0_rad()) << " +- " << rad_to_deg(alpha0_rad_std) << " deg, phidot0 "
     << release.phidot0_rad_s << " +- " << phidot0_rad_s_std << " rad/s, y0 " << release.y0_m
     << " +- " << y0_m_std << " m";
  os.precision(2);
  os << " [" << method << " fit (" << terms << "), " << n_samples << " samples, rms "
     << rms_pos_m * 1e3 << " mm / " << rad_to_deg(rms_phi_rad) << " deg, chi2/dof " << chi2_reduced
     << "]";
  if (!message.empty()) os << "; " << message;
  return os.str();
}

std::string release_estimate_json(const ReleaseEstimate& e, int indent) {
  nlohmann::json j;
  const Release& r = e.release;
  j["V0_mps"] = r.V0_mps;
  j["V0_mps_std"] = e.V0_mps_std;
  j["theta0_deg"] = rad_to_deg(r.theta0_rad);
  j["theta0_deg_std"] = rad_to_deg(e.theta0_rad_std);
  j["phi0_deg"] = rad_to_deg(r.phi0_rad);
  j["phi0_deg_std"] = rad_to_deg(e.phi0_rad_std);
  j["alpha0_deg"] = rad_to_deg(r.alpha0_rad());
  j["alpha0_deg_std"] = rad_to_deg(e.alpha0_rad_std);
  j["phidot0_rad_s"] = r.phidot0_rad_s;
  j["phidot0_rad_s_std"] = e.phidot0_rad_s_std;
  j["y0_m"] = r.y0_m;
  j["y0_m_std"] = e.y0_m_std;
  j["x0_m"] = 0.0;
  j["method"] = e.method;
  j["terms"] = e.terms;
  j["n_samples"] = e.n_samples;
  j["n_outliers"] = e.n_outliers;
  j["rms_pos_m"] = e.rms_pos_m;
  j["rms_phi_deg"] = rad_to_deg(e.rms_phi_rad);
  j["sigma_pos_m"] = e.sigma_pos_m;
  j["sigma_phi_deg"] = rad_to_deg(e.sigma_phi_rad);
  j["noise_estimated"] = e.noise_estimated;
  j["chi2_reduced"] = e.chi2_reduced;
  j["x_offset_m"] = e.x_offset_m;
  j["x_offset_m_std"] = e.x_offset_m_std;
  j["pitch_accel_correction_rad_s2"] = e.pitch_accel_correction_rad_s2;
  j["pitch_accel_correction_rad_s2_std"] = e.pitch_accel_correction_rad_s2_std;
  j["accel_correction_x_mps2"] = e.accel_correction_x_mps2;
  j["accel_correction_y_mps2"] = e.accel_correction_y_mps2;
  nlohmann::json c = nlohmann::json::array();
  for (int a = 0; a < 5; ++a) {
    nlohmann::json row = nlohmann::json::array();
    for (int b = 0; b < 5; ++b) row.push_back(e.covariance(a, b));
    c.push_back(row);
  }
  j["covariance_V0_theta0_phi0_phidot0_y0_SI"] = c;
  j["message"] = e.message;
  return j.dump(indent);
}

namespace {

constexpr double kSigmaFloor = 1e-8;  // m or rad: keeps weights finite on noise-free tracks

struct Samples {
  std::vector<double> t, x, y, phi;
  // Relative weights (1 / sigma over the track's median sigma; 1 where the track has no sigmas):
  // a sample's residual is multiplied by its weight, the overall noise level still estimated.
  std::vector<double> wx, wy, wphi;
  double T = 0.0;  // last time, the time scale of the polynomials
  size_t n() const { return t.size(); }
  void push_back(double t_s, double x_m, double y_m, double phi_rad, double w_x = 1.0,
                 double w_y = 1.0, double w_phi = 1.0) {
    t.push_back(t_s);
    x.push_back(x_m);
    y.push_back(y_m);
    phi.push_back(phi_rad);
    wx.push_back(w_x);
    wy.push_back(w_y);
    wphi.push_back(w_phi);
  }
};

/// Least squares of v(t) = sum_{j=first}^{order} c_j t^j, each row weighted by w[i].
struct PolyFit {
  Eigen::VectorXd c;         // coefficients of t^first .. t^order (physical units)
  Eigen::MatrixXd cov_unit;  // (A^T A)^-1 in physical units: multiply by sigma^2
  double rss = 0.0;
  int k = 0;  // number of coefficients
};

PolyFit polyfit(const Samples& s, const std::vector<double>& v, const std::vector<double>& w,
                int first, int order) {
  const int n = static_cast<int>(s.n()), k = order - first + 1;
  Eigen::MatrixXd A(n, k);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double tau = s.t[i] / s.T;
    for (int j = 0; j < k; ++j) A(i, j) = w[i] * std::pow(tau, first + j);
    b[i] = w[i] * v[i];
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::VectorXd cs = qr.solve(b);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(k, k));
  const Eigen::MatrixXd cs_cov = Rinv * Rinv.transpose();
  PolyFit f;
  f.k = k;
  f.rss = (A * cs - b).squaredNorm();
  Eigen::VectorXd scale(k);
  for (int j = 0; j < k; ++j) scale[j] = 1.0 / std::pow(s.T, first + j);
  f.c = cs.cwiseProduct(scale);
  f.cov_unit = scale.asDiagonal() * cs_cov * scale.asDiagonal();
  return f;
}

/// Covariance of (V0, theta0, phi0, phidot0, y0) from that of (vx, vy, y0, phi0, phidot0).
Eigen::Matrix<double, 5, 5> propagate(double vx, double vy, const Eigen::Matrix<double, 5, 5>& c) {
  const double V2 = vx * vx + vy * vy, V = std::sqrt(V2);
  Eigen::Matrix<double, 5, 5> G = Eigen::Matrix<double, 5, 5>::Zero();
  G(0, 0) = vx / V;
  G(0, 1) = vy / V;
  G(1, 0) = -vy / V2;
  G(1, 1) = vx / V2;
  G(2, 3) = 1.0;  // phi0
  G(3, 4) = 1.0;  // phidot0
  G(4, 2) = 1.0;  // y0
  return G * c * G.transpose();
}

/// The model-free estimate (also the engine fit's start).
struct PolyEstimate {
  Release rel;
  Eigen::Matrix<double, 5, 5> cov;
  double sigma_pos = 0, sigma_phi = 0, rss_pos = 0, rss_phi = 0, x_offset = 0, x_offset_var = 0;
  double pitch_acc = 0, pitch_acc_var = 0;
  int order_pos = 2, order_phi = 2, n_par = 0;
  double chi2 = 0;
};

PolyEstimate polynomial_estimate(const Samples& s, const ReleaseOptions& o) {
  const int n = static_cast<int>(s.n());
  const int xfirst = o.fit_x_offset ? 0 : 1;
  PolyEstimate e;
  // Position order by BIC with the variance estimated (n ln(RSS/n) + k ln n).
  double best = std::numeric_limits<double>::infinity();
  PolyFit fx, fy, fphi;
  for (int m = 2; m <= 3; ++m) {
    if (n < m + 3) break;
    PolyFit ax = polyfit(s, s.x, s.wx, xfirst, m), ay = polyfit(s, s.y, s.wy, 0, m);
    const double rss = std::max(ax.rss + ay.rss, 1e-300), np = 2.0 * n, k = ax.k + ay.k;
    const double bic = np * std::log(rss / np) + k * std::log(np);
    if (bic < best) {
      best = bic;
      fx = ax;
      fy = ay;
      e.order_pos = m;
    }
  }
  best = std::numeric_limits<double>::infinity();
  for (int m = 2 + o.min_pitch_terms; m <= 4; ++m) {
    if (n < m + 3) break;
    PolyFit ap = polyfit(s, s.phi, s.wphi, 0, m);
    const double rss = std::max(ap.rss, 1e-300);
    const double bic = n * std::log(rss / n) + ap.k * std::log(static_cast<double>(n));
    if (bic < best) {
      best = bic;
      fphi = ap;
      e.order_phi = m;
    }
  }
  e.rss_pos = fx.rss + fy.rss;
  e.rss_phi = fphi.rss;
  const int kpos = fx.k + fy.k, kphi = fphi.k;
  const double sp_hat = std::sqrt(e.rss_pos / std::max(1, 2 * n - kpos));
  const double sphi_hat = std::sqrt(e.rss_phi / std::max(1, n - kphi));
  e.sigma_pos = std::max(o.sigma_pos_m > 0 ? o.sigma_pos_m : sp_hat, kSigmaFloor);
  e.sigma_phi = std::max(o.sigma_phi_rad > 0 ? o.sigma_phi_rad : sphi_hat, kSigmaFloor);
  e.n_par = kpos + kphi;
  e.chi2 = e.rss_pos / (e.sigma_pos * e.sigma_pos) + e.rss_phi / (e.sigma_phi * e.sigma_phi);
  const double scale = std::max(1.0, e.chi2 / std::max(1, 3 * n - e.n_par));
  const double vp = e.sigma_pos * e.sigma_pos * scale, vphi = e.sigma_phi * e.sigma_phi * scale;
  const int ix1 = 1 - xfirst;  // index of the t^1 coefficient of x
  const double vx = fx.c[ix1], vy = fy.c[1];
  Eigen::Matrix<double, 5, 5> c = Eigen::Matrix<double, 5, 5>::Zero();  // vx, vy, y0, phi0, phidot0
  c(0, 0) = vp * fx.cov_unit(ix1, ix1);
  c(1, 1) = vp * fy.cov_unit(1, 1);
  c(1, 2) = c(2, 1) = vp * fy.cov_unit(0, 1);
  c(2, 2) = vp * fy.cov_unit(0, 0);
  c.block<2, 2>(3, 3) = vphi * fphi.cov_unit.topLeftCorner(2, 2);
  e.cov = propagate(vx, vy, c);
  e.rel.V0_mps = std::hypot(vx, vy);
  e.rel.theta0_rad = std::atan2(vy, vx);
  e.rel.phi0_rad = fphi.c[0];
  e.rel.phidot0_rad_s = fphi.c[1];
  e.rel.y0_m = fy.c[0];
  e.rel.x0_m = 0.0;
  if (o.fit_x_offset) {
    e.x_offset = fx.c[0];
    e.x_offset_var = vp * fx.cov_unit(0, 0);
  }
  e.pitch_acc = 2.0 * fphi.c[2];
  e.pitch_acc_var = 4.0 * vphi * fphi.cov_unit(2, 2);
  return e;
}

/// Engine model of the release window with optional nuisance and correction terms.
class EngineFit {
 public:
  struct Layout {
    bool dx = true, axy = false;
    int n_phi = 0;  // 0, 1 (c2) or 2 (c2, c3)
    int size() const { return 5 + (dx ? 1 : 0) + (axy ? 2 : 0) + n_phi; }
    std::string describe() const {
      std::string s = "engine";
      if (dx) s += " + dx";
      if (axy) s += " + ax, ay";
      if (n_phi >= 1) s += " + c2";
      if (n_phi >= 2) s += " + c3";
      return s;
    }
  };

  EngineFit(const FlightModel& model, const Environment& env, const Samples& s)
      : model_(model), env_(env), s_(s) {
    so_.rtol = 1e-10;
    so_.atol = 1e-10;
    so_.sample_times_s = s.t;
    so_.continue_past_ground = true;  // a low release still gives every sample
    so_.include_landing_sample = false;
    so_.t_max_s = s.t.back() * (1.0 + 1e-9) + 1e-6;  // stop at the last sample
  }

  double sp = 1.0, sphi = 1.0;  // weights 1/sigma
  int last_iterations = 0;

  /// Residuals (model - data) / sigma, stacked x, y, phi. False if the trial is not a valid
  /// release or cannot be integrated.
  bool residuals(const Layout& L, const Eigen::VectorXd& p, Eigen::VectorXd& r) {
    Eigen::MatrixXd sim;
    if (!simulate_window(p, sim)) return false;
    const int n = static_cast<int>(s_.n());
    r.resize(3 * n);
    int k = 5;
    const double dx = L.dx ? p[k++] : 0.0;
    const double ax = L.axy ? p[k++] : 0.0, ay = L.axy ? p[k++] : 0.0;
    const double c2 = L.n_phi >= 1 ? p[k++] : 0.0, c3 = L.n_phi >= 2 ? p[k++] : 0.0;
    for (int i = 0; i < n; ++i) {
      const double t = s_.t[i], t2 = t * t;
      r[i] = (sim(i, 0) + dx + 0.5 * ax * t2 - s_.x[i]) * s_.wx[i] / sp;
      r[n + i] = (sim(i, 1) + 0.5 * ay * t2 - s_.y[i]) * s_.wy[i] / sp;
      r[2 * n + i] = (sim(i, 2) + c2 * t2 + c3 * t2 * t - s_.phi[i]) * s_.wphi[i] / sphi;
    }
    return true;
  }

  /// Jacobian of residuals(): central differences for the release, exact for the linear terms.
  bool jacobian(const Layout& L, const Eigen::VectorXd& p, Eigen::MatrixXd& J) {
    const int n = static_cast<int>(s_.n());
    J.setZero(3 * n, L.size());
    const double h[5] = {1e-5 * std::max(1.0, std::fabs(p[0])), 1e-6, 1e-6, 1e-5, 1e-6};
    Eigen::MatrixXd sp_, sm_;
    for (int j = 0; j < 5; ++j) {
      Eigen::VectorXd a = p, b = p;
      a[j] += h[j];
      b[j] -= h[j];
      if (!simulate_window(a, sp_) || !simulate_window(b, sm_)) return false;
      for (int i = 0; i < n; ++i) {
        J(i, j) = (sp_(i, 0) - sm_(i, 0)) / (2 * h[j]) * s_.wx[i] / sp;
        J(n + i, j) = (sp_(i, 1) - sm_(i, 1)) / (2 * h[j]) * s_.wy[i] / sp;
        J(2 * n + i, j) = (sp_(i, 2) - sm_(i, 2)) / (2 * h[j]) * s_.wphi[i] / sphi;
      }
    }
    int k = 5;
    for (int i = 0; i < n; ++i) {
      const double t = s_.t[i], t2 = t * t;
      int c = k;
      if (L.dx) J(i, c++) = s_.wx[i] / sp;
      if (L.axy) {
        J(i, c++) = 0.5 * t2 * s_.wx[i] / sp;
        J(n + i, c++) = 0.5 * t2 * s_.wy[i] / sp;
      }
      if (L.n_phi >= 1) J(2 * n + i, c++) = t2 * s_.wphi[i] / sphi;
      if (L.n_phi >= 2) J(2 * n + i, c++) = t2 * t * s_.wphi[i] / sphi;
    }
    return true;
  }

  /// Levenberg-Marquardt from p (updated in place). Returns chi^2 at the solution, J there.
  double solve(const Layout& L, Eigen::VectorXd& p, int max_it, Eigen::MatrixXd& J) {
    Eigen::VectorXd r, rn;
    if (!residuals(L, p, r))
      throw SolverError("release fit: the starting release cannot be integrated", 0, 0.0);
    double chi2 = r.squaredNorm();
    double lambda = 1e-4;
    last_iterations = 0;
    for (int it = 0; it < max_it; ++it) {
      if (!jacobian(L, p, J))
        throw SolverError("release fit: a release near the current estimate cannot be integrated",
                          0, 0.0);
      const Eigen::MatrixXd A = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * r;
      bool accepted = false;
      double chi2n = chi2;
      while (lambda < 1e12) {
        Eigen::MatrixXd M = A;
        M.diagonal() += lambda * A.diagonal().cwiseMax(1e-300);
        const Eigen::VectorXd d = M.ldlt().solve(-g);
        Eigen::VectorXd pn = p + d;
        if (d.allFinite() && residuals(L, pn, rn) && (chi2n = rn.squaredNorm()) < chi2) {
          p = pn;
          r = rn;
          lambda = std::max(lambda * 0.1, 1e-12);
          accepted = true;
          break;
        }
        lambda *= 10.0;
      }
      last_iterations = it + 1;
      if (!accepted) break;  // no decrease possible: at the minimum to machine precision
      const double drop = chi2 - chi2n;
      chi2 = chi2n;
      if (drop <= 1e-10 * chi2 + 1e-14) break;
    }
    if (!jacobian(L, p, J))
      throw SolverError("release fit: cannot integrate around the solution", 0, 0.0);
    return chi2;
  }

  /// Raw (unweighted) residual sums at p.
  void rss(const Layout& L, const Eigen::VectorXd& p, double& pos, double& phi) {
    Eigen::VectorXd r;
    residuals(L, p, r);
    const int n = static_cast<int>(s_.n());
    pos = r.head(2 * n).squaredNorm() * sp * sp;
    phi = r.tail(n).squaredNorm() * sphi * sphi;
  }

 private:
  bool simulate_window(const Eigen::VectorXd& p, Eigen::MatrixXd& out) {
    const Release rel = release_from_vector(p);
    if (!p.head(5).allFinite()) return false;
    try {
      rel.validate();
      const SimResult res = sim_.run(model_, env_, rel, so_);
      const int n = static_cast<int>(s_.n());
      if (res.samples.rows() != n) return false;
      out.resize(n, 3);
      for (int i = 0; i < n; ++i) {
        out(i, 0) = res.samples(i, kColX);
        out(i, 1) = res.samples(i, kColY);
        out(i, 2) = res.samples(i, kColPhi);
      }
      return out.allFinite();
    } catch (const InvalidInput&) {
      return false;
    } catch (const SolverError&) {
      return false;
    }
  }

  const FlightModel& model_;
  Environment env_;
  const Samples& s_;
  Simulator sim_;
  SimOptions so_;
};

// The track's per-sample sigmas (jav_track writes them; optional in a campaign's CSV) as relative
// weights: sigma_x, sigma_y from sigma_along_m and sigma_cross_m at the sample's attitude, over
// their median; sigma_phi_rad over its median. Found on alt_render release evening seed 97: its
// unflagged frames 6, 11 and 13, 70-214 mm off with sigmas of 41-195 mm, weighed like the rest
// and gave V0 12.38 +- 0.50 m/s for the 15.44 of the seed's other scenes. kept[i]: the track's
// index of sample i.
void set_relative_weights(const Track& track, const std::vector<size_t>& kept, Samples& s) {
  if (!track.sigma_along_m.empty() && !track.sigma_cross_m.empty()) {
    std::vector<double> sx, sy;
    for (size_t k : kept) {
      sx.push_back(detail::sigma_x_m(track, k));
      sy.push_back(detail::sigma_y_m(track, k));
    }
    std::vector<double> both = sx;
    both.insert(both.end(), sy.begin(), sy.end());
    const double med = detail::median(both);
    for (size_t i = 0; i < kept.size(); ++i) {
      s.wx[i] = med / sx[i];
      s.wy[i] = med / sy[i];
    }
  }
  if (!track.sigma_phi_rad.empty()) {
    std::vector<double> sp;
    for (size_t k : kept) sp.push_back(track.sigma_phi_rad[k]);
    const double med = detail::median(sp);
    for (size_t i = 0; i < kept.size(); ++i) s.wphi[i] = med / sp[i];
  }
}

Samples prepare(const Track& track, std::string& note) {
  validate_track(track, 2);
  Samples s;
  std::vector<size_t> kept;
  size_t dropped = 0;
  for (size_t i = 0; i < track.size(); ++i) {
    if (track.t_s[i] < 0.0) {
      ++dropped;
      continue;
    }
    s.push_back(track.t_s[i], track.x_m[i], track.y_m[i], track.phi_rad[i]);
    kept.push_back(i);
  }
  set_relative_weights(track, kept, s);
  if (dropped) note += std::to_string(dropped) + " sample(s) before t = 0 ignored; ";
  const std::string src = track.source.empty() ? std::string("<release track>") : track.source;
  if (s.n() < 8)
    throw DataError(src, 0,
                    "only " + std::to_string(s.n()) +
                        " samples at t >= 0, need at least 8 for a release estimate");
  s.T = s.t.back();
  if (!(s.T > 0.0)) throw DataError(src, 0, "the track has no duration after t = 0");
  const double med = median_time_step(track);
  if (med > 0.0 && s.t.front() > 3.0 * med) {
    std::ostringstream os;
    os << "first sample at t = " << s.t.front() << " s (" << s.t.front() / med
       << " frames after release): values at t = 0 are extrapolated; ";
    note += os.str();
  }
  return s;
}

/// Samples whose residual from a flexible polynomial (order 3 in x, y, 4 in phi) exceeds
/// threshold x the channel's robust sd (1.4826 MAD): isolated tracking glitches.
std::vector<size_t> glitches(const Samples& s, double threshold) {
  std::vector<size_t> out;
  const int n = static_cast<int>(s.n());
  if (threshold <= 0.0 || n < 12) return out;
  std::vector<bool> bad(n, false);
  const std::vector<double>* chans[3] = {&s.x, &s.y, &s.phi};
  const std::vector<double>* weights[3] = {&s.wx, &s.wy, &s.wphi};
  for (int c = 0; c < 3; ++c) {
    const int order = c == 2 ? 4 : 3;
    const PolyFit f = polyfit(s, *chans[c], *weights[c], 0, order);
    std::vector<double> r(n), a(n);
    for (int i = 0; i < n; ++i) {
      double v = 0.0;
      for (int j = order; j >= 0; --j) v = v * s.t[i] + f.c[j];
      r[i] = (*chans[c])[i] - v;
      a[i] = std::fabs(r[i]) * (*weights[c])[i];  // in units of the sample's own sigma
    }
    std::vector<double> m = a;
    std::nth_element(m.begin(), m.begin() + n / 2, m.end());
    const double sd = 1.4826 * m[n / 2];
    if (!(sd > 0.0)) continue;
    for (int i = 0; i < n; ++i)
      if (a[i] > threshold * sd) bad[i] = true;
  }
  for (int i = 0; i < n; ++i)
    if (bad[i]) out.push_back(static_cast<size_t>(i));
  return out;
}

void fill_from_cov(ReleaseEstimate& e, const Eigen::Matrix<double, 5, 5>& c) {
  e.covariance = c;
  auto sd = [](double v) { return std::sqrt(std::max(0.0, v)); };
  e.V0_mps_std = sd(c(0, 0));
  e.theta0_rad_std = sd(c(1, 1));
  e.phi0_rad_std = sd(c(2, 2));
  e.phidot0_rad_s_std = sd(c(3, 3));
  e.y0_m_std = sd(c(4, 4));
  e.alpha0_rad_std = sd(c(2, 2) + c(1, 1) - 2.0 * c(1, 2));
}

// The passes of estimate_release(), in order.

// Isolated glitches would dominate least squares: drop them if they are at most 5 % + 1 of the
// samples (noted); more are reported and kept.
Samples drop_glitches(Samples s, double threshold, std::string& note, int& n_outliers) {
  const std::vector<size_t> bad = glitches(s, threshold);
  n_outliers = 0;
  if (!bad.empty() && bad.size() <= s.n() / 20 + 1) {
    std::ostringstream os;
    os << bad.size() << " outlier sample(s) ignored (t_s =";
    for (size_t i : bad) os << ' ' << s.t[i];
    os << "); ";
    note += os.str();
    Samples k;
    size_t j = 0;
    for (size_t i = 0; i < s.n(); ++i) {
      if (j < bad.size() && bad[j] == i) {
        ++j;
        continue;
      }
      k.push_back(s.t[i], s.x[i], s.y[i], s.phi[i], s.wx[i], s.wy[i], s.wphi[i]);
    }
    k.T = k.t.back();
    n_outliers = static_cast<int>(bad.size());
    return k;
  }
  if (!bad.empty())
    note += std::to_string(bad.size()) +
            " samples far from a smooth track (more than 5 %: kept, not treated as glitches); ";
  return s;
}

// The model-free estimate as the result (ReleaseMethod::kPolynomial).
ReleaseEstimate polynomial_result(const PolyEstimate& pe, const ReleaseOptions& o, int n) {
  ReleaseEstimate e;
  e.n_samples = n;
  e.release = pe.rel;
  fill_from_cov(e, pe.cov);
  e.method = "polynomial";
  e.terms =
      "x, y order " + std::to_string(pe.order_pos) + ", phi order " + std::to_string(pe.order_phi);
  e.rms_pos_m = std::sqrt(pe.rss_pos / (2.0 * n));
  e.rms_phi_rad = std::sqrt(pe.rss_phi / n);
  e.sigma_pos_m = pe.sigma_pos;
  e.sigma_phi_rad = pe.sigma_phi;
  e.noise_estimated = !(o.sigma_pos_m > 0 && o.sigma_phi_rad > 0);
  e.chi2_reduced = pe.chi2 / std::max(1, 3 * n - pe.n_par);
  e.x_offset_m = pe.x_offset;
  e.x_offset_m_std = std::sqrt(pe.x_offset_var);
  e.pitch_accel_correction_rad_s2 = 0.0;  // a polynomial has no model to correct
  return e;
}

// The candidate models {none, ax+ay} x {none, c2, c2+c3} that the options allow and the samples
// can support (at least 3 residuals more than parameters); the richest last.
std::vector<EngineFit::Layout> candidate_layouts(const ReleaseOptions& o, int n) {
  using Layout = EngineFit::Layout;
  std::vector<Layout> cands;
  const int axy_lo = o.always_fit_accel ? 1 : 0,
            axy_hi = std::max(axy_lo, o.select_corrections ? 1 : 0);
  for (int axy = axy_lo; axy <= axy_hi; ++axy)
    for (int nphi = o.min_pitch_terms;
         nphi <= std::max(o.min_pitch_terms, o.select_corrections ? 2 : 0); ++nphi) {
      Layout L;
      L.dx = o.fit_x_offset;
      L.axy = axy == 1;
      L.n_phi = nphi;
      if (3 * n - L.size() >= 3) cands.push_back(L);
    }
  return cands;
}

// Start of a candidate's fit: the polynomial release (and x offset), corrections 0.
Eigen::VectorXd start_vector(const EngineFit::Layout& L, const PolyEstimate& pe) {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(L.size());
  p.head<5>() = release_vector(pe.rel);
  if (L.dx) p[5] = pe.x_offset;
  return p;
}

// The richest model fitted first: the noise level of the weights from its residuals (unless
// given). @return its parameters (the start of every candidate's release)
Eigen::VectorXd noise_from_richest(EngineFit& fit, const EngineFit::Layout& rich,
                                   const PolyEstimate& pe, const ReleaseOptions& o, int n) {
  Eigen::VectorXd p_rich = start_vector(rich, pe);
  Eigen::MatrixXd J;
  fit.solve(rich, p_rich, o.max_iterations, J);
  double rss_pos = 0, rss_phi = 0;
  fit.rss(rich, p_rich, rss_pos, rss_phi);
  const int npos = 3 + (rich.dx ? 1 : 0) + (rich.axy ? 2 : 0), nphi = 2 + rich.n_phi;
  const double sp_hat = std::sqrt(rss_pos / std::max(1, 2 * n - npos));
  const double sphi_hat = std::sqrt(rss_phi / std::max(1, n - nphi));
  fit.sp = std::max(o.sigma_pos_m > 0 ? o.sigma_pos_m : sp_hat, kSigmaFloor);
  fit.sphi = std::max(o.sigma_phi_rad > 0 ? o.sigma_phi_rad : sphi_hat, kSigmaFloor);
  return p_rich;
}

// The chosen candidate: its layout, parameters, Jacobian, chi^2 and iterations.
struct EngineChoice {
  EngineFit::Layout L;
  Eigen::VectorXd p;
  Eigen::MatrixXd J;
  double chi2 = 0;
  int iterations = 0;
};

// Every candidate with the noise of noise_from_richest(); BIC (chi^2 + n_par ln n_res) picks.
EngineChoice select_by_bic(EngineFit& fit, const std::vector<EngineFit::Layout>& cands,
                           const Eigen::VectorXd& p_rich, const PolyEstimate& pe,
                           const ReleaseOptions& o, int n) {
  double best_bic = std::numeric_limits<double>::infinity();
  EngineChoice best;
  for (const EngineFit::Layout& L : cands) {
    Eigen::VectorXd p = start_vector(L, pe);
    p.head(5) = p_rich.head(5);
    Eigen::MatrixXd JL;
    const double chi2 = fit.solve(L, p, o.max_iterations, JL);
    const double bic = chi2 + L.size() * std::log(3.0 * n);
    if (bic < best_bic) {
      best_bic = bic;
      best.L = L;
      best.p = p;
      best.J = JL;
      best.chi2 = chi2;
      best.iterations = fit.last_iterations;
    }
  }
  return best;
}

// Gauss-Newton covariance (J^T J)^-1 of the weighted residuals, scaled by max(1, chi^2/dof).
// @throws DataError if the fit is degenerate
Eigen::MatrixXd engine_covariance(const EngineChoice& c, int n, const std::string& source,
                                  double& chi2_red) {
  const int dof = 3 * n - c.L.size();
  chi2_red = c.chi2 / std::max(1, dof);
  const Eigen::MatrixXd A = c.J.transpose() * c.J;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible())
    throw DataError(source, 0,
                    "release fit is degenerate (the track does not determine every parameter)");
  return lu.inverse() * std::max(1.0, chi2_red);
}

// The chosen engine fit as the result's fields.
void fill_engine_result(ReleaseEstimate& e, EngineFit& fit, const EngineChoice& c,
                        const Eigen::MatrixXd& cov, double chi2_red, const ReleaseOptions& o,
                        int n) {
  e.release = release_from_vector(c.p);
  fill_from_cov(e, cov.topLeftCorner(5, 5));
  e.method = "engine";
  e.terms = c.L.describe();
  double rss_pos = 0, rss_phi = 0;
  fit.rss(c.L, c.p, rss_pos, rss_phi);
  e.rms_pos_m = std::sqrt(rss_pos / (2.0 * n));
  e.rms_phi_rad = std::sqrt(rss_phi / n);
  e.sigma_pos_m = fit.sp;
  e.sigma_phi_rad = fit.sphi;
  e.noise_estimated = !(o.sigma_pos_m > 0 && o.sigma_phi_rad > 0);
  e.chi2_reduced = chi2_red;
  e.iterations = c.iterations;
  int k = 5;
  if (c.L.dx) {
    e.x_offset_m = c.p[k];
    e.x_offset_m_std = std::sqrt(std::max(0.0, cov(k, k)));
    ++k;
  }
  if (c.L.axy) {
    e.accel_correction_x_mps2 = c.p[k++];
    e.accel_correction_y_mps2 = c.p[k++];
  }
  if (c.L.n_phi >= 1) {
    e.pitch_accel_correction_rad_s2 = 2.0 * c.p[k];
    e.pitch_accel_correction_rad_s2_std = 2.0 * std::sqrt(std::max(0.0, cov(k, k)));
  }
}

}  // namespace

ReleaseEstimate estimate_release(const Track& release_track, const ReleaseOptions& options) {
  FlightModel model;
  model.javelin = default_javelin();
  model.aero = default_aero_table();
  return estimate_release(release_track, model, Environment{}, options);
}

ReleaseEstimate estimate_release(const Track& track, const FlightModel& model,
                                 const Environment& env_in, const ReleaseOptions& o) {
  o.validate();
  std::string note;
  int n_outliers = 0;
  const Samples s = drop_glitches(prepare(track, note), o.outlier_threshold, note, n_outliers);
  const int n = static_cast<int>(s.n());
  const PolyEstimate pe = polynomial_estimate(s, o);
  // Notes end with "; " (the last one's is cut).
  auto notes = [&] { return note.empty() ? note : note.substr(0, note.size() - 2); };

  if (o.method == ReleaseMethod::kPolynomial) {
    ReleaseEstimate e = polynomial_result(pe, o, n);
    e.n_outliers = n_outliers;
    e.message = notes();
    return e;
  }

  Environment env = env_in;
  env.g_mps2 = o.g_mps2;
  EngineFit fit(model, env, s);
  fit.sp = pe.sigma_pos;
  fit.sphi = pe.sigma_phi;
  const std::vector<EngineFit::Layout> cands = candidate_layouts(o, n);
  if (cands.empty())
    throw DataError(track.source, 0,
                    "too few samples (" + std::to_string(n) + ") for the engine fit");
  const Eigen::VectorXd p_rich = noise_from_richest(fit, cands.back(), pe, o, n);
  const EngineChoice best = select_by_bic(fit, cands, p_rich, pe, o, n);
  double chi2_red = 0.0;
  const Eigen::MatrixXd cov = engine_covariance(best, n, track.source, chi2_red);

  ReleaseEstimate e;
  e.n_samples = n;
  e.n_outliers = n_outliers;
  fill_engine_result(e, fit, best, cov, chi2_red, o, n);
  if (!cov.allFinite())
    throw DataError(track.source, 0, "release fit gave a non-finite covariance");
  e.message = notes();
  try {
    e.release.validate();
  } catch (const InvalidInput& err) {
    throw DataError(track.source, 0,
                    std::string("release fit left the valid domain: ") + err.what());
  }
  return e;
}

}  // namespace turbojav

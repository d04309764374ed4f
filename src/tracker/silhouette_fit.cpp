// The joint silhouette fit (see silhouette_fit.hpp): the known outline convolved with the motion
// blur, both ends and the blur fitted together with the length as a prior.
#include "silhouette_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace turbojav::track_detail {
namespace {

// Samples at half-pixel steps of a bilinearly interpolated image are correlated: about two per
// independent pixel, so the sum of squares over-counts the information by this factor.
constexpr double kKappa = 2.0;
constexpr double kTukey = 4.685;
constexpr int kMaxIterations = 40;
constexpr double kMinBlur_px = 0.05;  // the box formula needs a non-zero width

// Second antiderivative of one outline piece's width (zero before the piece, linear after it).
double w2(const JavelinOutline::Piece& p, double a) {
  const double x = a - p.a0;
  if (x <= 0) return 0.0;
  auto q1 = [&](double u) { return u * (p.c[0] + u * (p.c[1] / 2 + u * p.c[2] / 3)); };
  auto q2 = [&](double u) { return u * u * (p.c[0] / 2 + u * (p.c[1] / 6 + u * p.c[2] / 12)); };
  if (x < p.h) return q2(x);
  return q2(p.h) + q1(p.h) * (x - p.h);
}

// The piece's width convolved with box(beta) and box(gamma) (widths in metres along the axis).
double blurred(const JavelinOutline::Piece& p, double a, double beta, double gamma) {
  const double hb = 0.5 * beta, hg = 0.5 * gamma;
  return (w2(p, a + hb + hg) - w2(p, a + hb - hg) - w2(p, a - hb + hg) + w2(p, a - hb - hg)) /
         (beta * gamma);
}

struct Params {
  double s_tip, len, blur;
};

// The profile's linear parameters: the offset C and the contrasts of the tip, of the tube at its
// front and back ends (linear in between) and of the fins' flare. Each part has its own
// contrast: another javelin's tip, fins and tube have their own colours (alt_render's fins the
// body's, dark or white), and with one contrast for tube and fins the fit explained fins
// fainter than the outline's by a blur of 15-22 px (field tree line seed 71, true blur < 0.3 px).
constexpr int kNb = 5;
using VecB = Eigen::Matrix<double, kNb, 1>;
using MatB = Eigen::Matrix<double, kNb, kNb>;
using MatSub = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kNb, kNb>;
using VecSub = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNb, 1>;

struct Eval {
  bool ok = false;
  VecB amp = VecB::Zero();    // C, A_tip, A_front, A_back, A_fin
  std::vector<double> model;  // over the window samples
};

class Problem {
 public:
  Problem(const SilhouetteFitInput& in, const JavelinOutline& ol, long i0, long i1)
      : in_(in), ol_(ol), i0_(i0), i1_(i1) {
    // The outline's pieces as tip, tube (to the trailing edge, under the fins) and flare.
    const auto p = ol.pieces();
    pieces_[0] = p[0];
    pieces_[1] = JavelinOutline::Piece{p[1].a0, p[1].h + p[2].h, {p[1].c[0], 0.0, 0.0}};
    pieces_[2] = JavelinOutline::Piece{p[2].a0, p[2].h, {p[2].c[0] - p[1].c[0], p[2].c[1], p[2].c[2]}};
  }

  // The kNb basis functions at sample i.
  void basis(const Params& q, long i, double out[kNb]) const {
    const double s = in_.s0_px + in_.step_px * static_cast<double>(i);
    const double k = q.len / ol_.length_m;  // px per metre along the axis
    const double sg = in_.tip_at_high_s ? 1.0 : -1.0;
    const double a = (q.s_tip - s) * sg / k;
    const double beta = std::max(q.blur, kMinBlur_px) / k, gamma = in_.psf_px / k;
    const double bt = blurred(pieces_[0], a, beta, gamma);
    const double flare = blurred(pieces_[2], a, beta, gamma);
    const double bb = blurred(pieces_[1], a, beta, gamma) + (in_.free_fin_contrast ? 0.0 : flare);
    out[0] = 1.0;
    out[1] = bt;
    const double u = std::clamp(a / ol_.length_m, 0.0, 1.0);
    out[2] = bb * (1.0 - u);  // the tube's contrast at the tip end ...
    out[3] = bb * u;          // ... and at the tail end, linear in between
    out[4] = in_.free_fin_contrast ? flare : 0.0;  // (a zero column: the ridge keeps it at 0)
  }

  // Contrasts by weighted linear least squares; the model over the window.
  Eval evaluate(const Params& q, const std::vector<double>& w) const {
    Eval e;
    MatB N = MatB::Zero();
    VecB rhs = VecB::Zero();
    std::vector<std::array<double, kNb>>& B = basis_buf_;  // reused: no allocation per call
    B.resize(static_cast<size_t>(i1_ - i0_ + 1));
    for (long i = i0_; i <= i1_; ++i) {
      double b[kNb];
      basis(q, i, b);
      auto& row = B[static_cast<size_t>(i - i0_)];
      for (int r = 0; r < kNb; ++r) row[static_cast<size_t>(r)] = b[r];
      const double wi = w[static_cast<size_t>(i - i0_)];
      if (!(wi > 0)) continue;
      const double p = in_.profile[static_cast<size_t>(i)];
      for (int r = 0; r < kNb; ++r) {
        const double wb = wi * b[r];
        rhs(r) += wb * p;
        for (int c = r; c < kNb; ++c) N(r, c) += wb * b[c];  // upper triangle, mirrored below
      }
    }
    for (int r = 1; r < kNb; ++r)
      for (int c = 0; c < r; ++c) N(r, c) = N(c, r);
    // A tiny ridge keeps the contrasts determined (the tip's, when the tip is out of the
    // window) without biasing a well-posed fit.
    const double ridge = 1e-10 * std::max(1e-300, N.diagonal().maxCoeff());
    for (int r = 0; r < kNb; ++r) N(r, r) += ridge;
    // The profile is a sum of |differences|: every part's contrast is >= 0 (a negative one is
    // clutter fitted by the outline). Non-negative least squares on the four contrasts by
    // enumerating which of them sit at 0 (16 cases; the unconstrained solution first).
    double best = std::numeric_limits<double>::infinity();
    {
      // The unconstrained solution first (fixed size, no allocation): usually feasible.
      const Eigen::LDLT<MatB> ldlt(N);
      if (ldlt.info() == Eigen::Success) {
        const VecB x = ldlt.solve(rhs);
        if (x.allFinite() && (x.tail<kNb - 1>().array() >= 0).all()) {
          best = -x.dot(rhs);
          e.amp = x;
        }
      }
    }
    const bool unconstrained_ok = std::isfinite(best);
    for (int mask = 1; mask < (1 << (kNb - 1)) && !unconstrained_ok; ++mask) {
      int idx[kNb], nf = 0;
      idx[nf++] = 0;
      for (int k = 1; k < kNb; ++k)
        if (!(mask & (1 << (k - 1)))) idx[nf++] = k;
      // At most kNb x kNb: fixed storage, no allocation per subset.
      MatSub Ns(nf, nf);
      VecSub rs(nf);
      for (int r = 0; r < nf; ++r) {
        rs(r) = rhs(idx[r]);
        for (int c = 0; c < nf; ++c) Ns(r, c) = N(idx[r], idx[c]);
      }
      const Eigen::LDLT<MatSub> ldlt(Ns);
      if (ldlt.info() != Eigen::Success) continue;
      const VecSub x = ldlt.solve(rs);
      if (!x.allFinite()) continue;
      bool feasible = true;
      for (int r = 1; r < nf; ++r) feasible = feasible && x(r) >= 0;
      if (!feasible) continue;
      // Weighted sum of squares minus the part that does not depend on the contrasts.
      const double c = -x.dot(rs);
      if (c < best) {
        best = c;
        e.amp.setZero();
        for (int r = 0; r < nf; ++r) e.amp(idx[r]) = x(r);
      }
    }
    if (!std::isfinite(best) || !e.amp.allFinite()) return e;
    e.model.resize(B.size());
    for (size_t j = 0; j < B.size(); ++j) {
      double m = 0;
      for (int r = 0; r < kNb; ++r) m += e.amp(r) * B[j][static_cast<size_t>(r)];
      e.model[j] = m;
    }
    e.ok = true;
    return e;
  }

  // Normalised residual vector: the weighted samples, then the length prior.
  bool residuals(const Params& q, const std::vector<double>& w, double sigma_p, Eigen::VectorXd& r,
                 Eval* ev = nullptr) const {
    const Eval e = evaluate(q, w);
    if (!e.ok) return false;
    const long n = i1_ - i0_ + 1;
    const bool blur_prior = in_.sigma_blur_px > 0;
    r.resize(n + 1 + (blur_prior ? 1 : 0));
    for (long i = i0_; i <= i1_; ++i) {
      const size_t j = static_cast<size_t>(i - i0_);
      r(static_cast<long>(j)) =
          std::sqrt(w[j] / kKappa) * (in_.profile[static_cast<size_t>(i)] - e.model[j]) / sigma_p;
    }
    r(n) = (q.len - in_.length_prior_px) / in_.sigma_length_px;
    if (blur_prior) r(n + 1) = (q.blur - in_.blur_prior_px) / in_.sigma_blur_px;
    if (ev) *ev = e;
    return r.allFinite();
  }

 private:
  const SilhouetteFitInput& in_;
  const JavelinOutline& ol_;
  std::array<JavelinOutline::Piece, 3> pieces_;
  long i0_, i1_;
  mutable std::vector<std::array<double, kNb>> basis_buf_;
};

Eigen::Vector3d as_vec(const Params& q) { return {q.s_tip, q.len, q.blur}; }
Params as_params(const Eigen::Vector3d& v) { return {v(0), v(1), std::max(v(2), kMinBlur_px)}; }

// Levenberg-Marquardt on (s_tip, len, blur); forward-difference Jacobian of the projected
// residuals. Returns the iterations used, or -1.
int levenberg_marquardt(const Problem& pb, const std::vector<double>& w, double sigma_p, Params& q,
                        Eigen::Matrix3d& JtJ) {
  constexpr double kH = 1e-3;  // px
  double lambda = 1e-3;
  Eigen::VectorXd r, rp;
  if (!pb.residuals(q, w, sigma_p, r)) return -1;
  double cost = r.squaredNorm();
  int it = 0;
  for (; it < kMaxIterations; ++it) {
    Eigen::MatrixXd J(r.size(), 3);
    const Eigen::Vector3d v = as_vec(q);
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d vp = v;
      vp(c) += kH;
      if (!pb.residuals(as_params(vp), w, sigma_p, rp)) return -1;
      J.col(c) = (rp - r) / kH;
    }
    JtJ = J.transpose() * J;
    const Eigen::Vector3d g = J.transpose() * r;
    bool improved = false;
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    for (int tries = 0; tries < 12; ++tries) {
      Eigen::Matrix3d A = JtJ;
      for (int d = 0; d < 3; ++d) A(d, d) += lambda * std::max(JtJ(d, d), 1e-12);
      step = A.ldlt().solve(-g);
      if (!step.allFinite()) return -1;
      Eigen::Vector3d vn = v + step;
      vn(2) = std::max(vn(2), kMinBlur_px);
      const Params qn = as_params(vn);
      Eigen::VectorXd rn;
      if (pb.residuals(qn, w, sigma_p, rn) && rn.squaredNorm() < cost) {
        q = qn;
        r = rn;
        cost = rn.squaredNorm();
        lambda = std::max(lambda / 4, 1e-9);
        improved = true;
        break;
      }
      lambda *= 8;
    }
    if (!improved || step.cwiseAbs().maxCoeff() < 1e-4) break;
  }
  // The curvature at the solution.
  Eigen::MatrixXd J(r.size(), 3);
  const Eigen::Vector3d v = as_vec(q);
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d vp = v, vm = v;
    vp(c) += kH;
    vm(c) -= kH;
    if (c == 2) vm(c) = std::max(vm(c), kMinBlur_px);
    Eigen::VectorXd rm;
    if (!pb.residuals(as_params(vp), w, sigma_p, rp) ||
        !pb.residuals(as_params(vm), w, sigma_p, rm))
      return -1;
    J.col(c) = (rp - rm) / (vp(c) - vm(c));
  }
  JtJ = J.transpose() * J;
  return it + 1;
}

}  // namespace

std::vector<double> silhouette_model(const SilhouetteFitInput& in, const JavelinOutline& outline,
                                     const SilhouetteFitResult& p) {
  const long n = static_cast<long>(in.profile.size());
  Problem pb(in, outline, 0, n - 1);
  std::vector<double> m(static_cast<size_t>(n));
  const Params q{p.s_tip_px, p.length_px, p.blur_px};
  for (long i = 0; i < n; ++i) {
    double b[kNb];
    pb.basis(q, i, b);
    // amp_body + amp_trend (u - 1/2) = A_front (1 - u) + A_back u
    const double front = p.amp_body - 0.5 * p.amp_trend, back = p.amp_body + 0.5 * p.amp_trend;
    m[static_cast<size_t>(i)] =
        p.offset + p.amp_tip * b[1] + front * b[2] + back * b[3] + p.amp_fin * b[4];
  }
  return m;
}

SilhouetteFitResult fit_silhouette(const SilhouetteFitInput& in, const JavelinOutline& outline,
                                   double com_from_tip_m) {
  SilhouetteFitResult res;
  const long n = static_cast<long>(in.profile.size());
  if (n < 8 || in.valid.size() != in.profile.size() || !(in.step_px > 0) ||
      !(in.length_prior_px > 2) || !(in.sigma_length_px > 0) || !(in.psf_px > 0))
    return res;
  const double sg = in.tip_at_high_s ? 1.0 : -1.0;
  // The window: the javelin's extent at the start, +- the margin, within the profile.
  const double s_tail0 = in.s_tip0_px - sg * in.length_prior_px;
  const double lo = std::min(in.s_tip0_px, s_tail0) - in.window_margin_px,
               hi = std::max(in.s_tip0_px, s_tail0) + in.window_margin_px;
  const long i0 = std::max(0L, static_cast<long>(std::ceil((lo - in.s0_px) / in.step_px))),
             i1 = std::min(n - 1, static_cast<long>(std::floor((hi - in.s0_px) / in.step_px)));
  if (i1 - i0 < 8) return res;
  Problem pb(in, outline, i0, i1);
  std::vector<double> w(static_cast<size_t>(i1 - i0 + 1), 1.0);
  long n_valid = 0;
  for (long i = i0; i <= i1; ++i)
    if (!in.valid[static_cast<size_t>(i)])
      w[static_cast<size_t>(i - i0)] = 0.0;
    else
      ++n_valid;
  if (n_valid < 8) return res;
  Params q{in.s_tip0_px, in.length_prior_px, std::max(in.blur0_px, kMinBlur_px)};
  // Sample noise from the residuals of the current fit (model mismatch included), so that the
  // length prior weighs against what the profile really resolves.
  auto sigma_from = [&](const Params& qq, double* rms_out) {
    const Eval e = pb.evaluate(qq, w);
    if (!e.ok) return -1.0;
    double ss = 0, sw = 0;
    for (long i = i0; i <= i1; ++i) {
      const size_t j = static_cast<size_t>(i - i0);
      const double d = in.profile[static_cast<size_t>(i)] - e.model[j];
      ss += w[j] * d * d;
      sw += w[j];
    }
    const double s = std::sqrt(ss / std::max(1.0, sw - 7.0));
    if (rms_out) *rms_out = std::sqrt(ss / std::max(1.0, sw));
    return s > 0 ? s : 1e-9;
  };
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Identity();
  int iters = 0;
  double sigma_p = sigma_from(q, nullptr);
  if (!(sigma_p > 0)) return res;
  for (int round = 0; round <= in.robust_rounds; ++round) {
    const int it = levenberg_marquardt(pb, w, sigma_p, q, JtJ);
    if (it < 0) return res;
    iters += it;
    const Eval e = pb.evaluate(q, w);
    if (!e.ok) return res;
    // Robust weights from the residuals of this fit (valid samples only).
    std::vector<double> ar;
    for (long i = i0; i <= i1; ++i)
      if (in.valid[static_cast<size_t>(i)])
        ar.push_back(
            std::fabs(in.profile[static_cast<size_t>(i)] - e.model[static_cast<size_t>(i - i0)]));
    std::nth_element(ar.begin(), ar.begin() + static_cast<long>(ar.size() / 2), ar.end());
    const double sd = std::max(1.4826 * ar[ar.size() / 2], 1e-12);
    const double old_sigma = sigma_p;
    if (round < in.robust_rounds) {
      for (long i = i0; i <= i1; ++i) {
        const size_t j = static_cast<size_t>(i - i0);
        if (!in.valid[static_cast<size_t>(i)]) continue;
        const double u = (in.profile[static_cast<size_t>(i)] - e.model[j]) / (kTukey * sd);
        w[j] = std::fabs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
      }
      sigma_p = sigma_from(q, nullptr);
      if (!(sigma_p > 0)) sigma_p = old_sigma;
    }
  }
  // Final evaluation, with the noise estimated at the solution for the covariance.
  double rms = 0;
  const double sigma_final = sigma_from(q, &rms);
  const Eval e = pb.evaluate(q, w);
  if (!e.ok || !(sigma_final > 0)) return res;
  // JtJ was computed with sigma_p; rescale the data part to sigma_final (the prior's share is
  // small for a well-resolved profile; this keeps the covariance honest when sigma changed).
  Eigen::Matrix3d cov = JtJ.inverse();
  cov *= (sigma_final * sigma_final) / (sigma_p * sigma_p);
  res.s_tip_px = q.s_tip;
  res.length_px = q.len;
  res.blur_px = q.blur;
  res.offset = e.amp(0);
  res.amp_tip = e.amp(1);
  res.amp_body = 0.5 * (e.amp(2) + e.amp(3));
  res.amp_trend = e.amp(3) - e.amp(2);
  res.amp_fin = e.amp(4);
  res.sd_tip_px = std::sqrt(std::max(0.0, cov(0, 0)));
  res.sd_length_px = std::sqrt(std::max(0.0, cov(1, 1)));
  res.sd_blur_px = std::sqrt(std::max(0.0, cov(2, 2)));
  // s_com = s_tip - sg (com_from_tip / l) len: gradient (1, -sg com/l, 0).
  const Eigen::Vector3d g(1.0, -sg * com_from_tip_m / outline.length_m, 0.0);
  res.sd_com_px = std::sqrt(std::max(0.0, g.dot(cov * g)));
  res.rms = rms;
  {
    double peak = 0, ss = 0;
    long nv = 0;
    for (long i = i0; i <= i1; ++i) {
      if (!in.valid[static_cast<size_t>(i)]) continue;
      const double m = e.model[static_cast<size_t>(i - i0)];
      peak = std::max(peak, m - e.amp(0));
      const double d = in.profile[static_cast<size_t>(i)] - m;
      ss += d * d;
      ++nv;
    }
    res.misfit = peak > 0 && nv > 0 ? std::sqrt(ss / static_cast<double>(nv)) / peak
                                    : std::numeric_limits<double>::infinity();
  }
  res.iterations = iters;
  res.n_samples = n_valid;
  res.ok = std::isfinite(q.s_tip) && std::isfinite(q.len) && std::isfinite(q.blur) &&
           res.amp_body > 0 && std::fabs(q.len - in.length_prior_px) <= 0.3 * in.length_prior_px &&
           q.blur < 0.8 * q.len && std::isfinite(res.sd_com_px);
  return res;
}

}  // namespace turbojav::track_detail

// Analyze, evidence pass: the nominal model's residual accelerations against each candidate's
// signature, and the pitch-oscillation signatures of its predictions.
#include <algorithm>
#include <array>
#include <cmath>

#include "analyze_detail.hpp"
#include "analyze_passes.hpp"
#include "turbojav/parallel.hpp"

namespace turbojav::detail {

void accumulate_evidence(const Study& s, const FlightModel& model, const std::vector<Release>& rel,
                         const std::vector<std::string>& cands, int threads,
                         std::vector<EvidenceScore>& ev, ResidualSeries& series) {
  const int n = static_cast<int>(s.fit_throws.size());
  const int nc = static_cast<int>(cands.size());
  const int nw = std::min(resolve_threads(threads), n);
  std::vector<Simulator> sims(nw);
  // Per throw: sums for the correlation of residual accel a with signature g (per component).
  struct Sums {
    double ag = 0, gg = 0, aa = 0;
  };
  std::vector<std::vector<std::array<Sums, 3>>> sums(n, std::vector<std::array<Sums, 3>>(nc));
  std::vector<ResidualSeries> per(n);
  const double sp = s.noise.pos_m, sf = s.noise.phi_rad;
  parallel_for(n, nw, [&](int w, int i) {
    const FitThrow& t = s.fit_throws[i];
    const ThrowPrediction p = predict_throw(sims[w], model, s.env, rel[i], t.flight);
    const auto& S = p.sim.samples;
    const int ns = static_cast<int>(t.flight.size());
    std::vector<double> ex(ns), ey(ns), ef(ns);
    for (int k = 0; k < ns; ++k) {
      ex[k] = t.flight.x_m[k] - S(k, kColX);
      ey[k] = t.flight.y_m[k] - S(k, kColY);
      ef[k] = t.flight.phi_rad[k] - S(k, kColPhi);
    }
    const int hw = 6;  // 13 samples: ~0.2 s at 60 fps, shorter than a pitch period
    const auto ax = smoothed_second_derivative(t.flight.t_s, ex, hw);
    const auto ay = smoothed_second_derivative(t.flight.t_s, ey, hw);
    const auto af = smoothed_second_derivative(t.flight.t_s, ef, hw);
    ResidualSeries& rs = per[i];
    for (int k = 0; k < ns; ++k) {
      if (S(k, kColY) < 0.0) continue;  // below ground: extrapolation only
      State st;
      for (int c = 0; c < 6; ++c) st[c] = S(k, c + 1);
      const double tk = t.flight.t_s[k];
      const State d0 = state_derivative(model, s.env, tk, st);
      const double V = std::hypot(st[kVx], st[kVy]);
      rs.id.push_back(t.id);
      rs.t.push_back(tk);
      rs.dx.push_back(ex[k]);
      rs.dy.push_back(ey[k]);
      rs.dphi.push_back(ef[k]);
      rs.alpha.push_back(S(k, kColAlpha));
      rs.phidot.push_back(st[kPhidot]);
      rs.V.push_back(V);
      rs.m_res.push_back(model.javelin.inertia_kgm2 * af[k]);
      rs.a_t.push_back(V > 0 ? (ax[k] * st[kVx] + ay[k] * st[kVy]) / V : 0.0);
      // Skip the smoothing windows' edges, where the local fit extrapolates.
      if (k < hw || k >= ns - hw) continue;
      for (int c = 0; c < nc; ++c) {
        const EffectPtr e0 = make_effect(cands[c]);
        std::vector<double> pp = e0->params();
        const double h = 1e-3 * std::max(1.0, std::fabs(pp[0]));
        pp[0] += h;
        FlightModel mm = model;
        mm.effects.push_back(e0->with_params(pp));
        const State d1 = state_derivative(mm, s.env, tk, st);
        const double g[3] = {(d1[kVx] - d0[kVx]) / h / sp, (d1[kVy] - d0[kVy]) / h / sp,
                             (d1[kPhidot] - d0[kPhidot]) / h / sf};
        const double a[3] = {ax[k] / sp, ay[k] / sp, af[k] / sf};
        for (int q = 0; q < 3; ++q) {
          sums[i][c][q].ag += a[q] * g[q];
          sums[i][c][q].gg += g[q] * g[q];
          sums[i][c][q].aa += a[q] * a[q];
        }
      }
    }
  });
  ev.assign(nc, {});
  for (int c = 0; c < nc; ++c) {
    std::array<Sums, 3> tot{};
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < 3; ++q) {
        tot[q].ag += sums[i][c][q].ag;
        tot[q].gg += sums[i][c][q].gg;
        tot[q].aa += sums[i][c][q].aa;
      }
    auto corr = [](double ag, double gg, double aa) {
      return gg > 0 && aa > 0 ? ag / std::sqrt(gg * aa) : 0.0;
    };
    ev[c].effect = cands[c];
    ev[c].r_moment = corr(tot[2].ag, tot[2].gg, tot[2].aa);
    ev[c].r_force = corr(tot[0].ag + tot[1].ag, tot[0].gg + tot[1].gg, tot[0].aa + tot[1].aa);
    const double ag = tot[0].ag + tot[1].ag + tot[2].ag, gg = tot[0].gg + tot[1].gg + tot[2].gg;
    ev[c].r_total = corr(ag, gg, tot[0].aa + tot[1].aa + tot[2].aa);
    ev[c].implied = gg > 0 ? ag / gg : 0.0;
  }
  for (auto& r : per) {
    series.id.insert(series.id.end(), r.id.begin(), r.id.end());
    series.t.insert(series.t.end(), r.t.begin(), r.t.end());
    series.dx.insert(series.dx.end(), r.dx.begin(), r.dx.end());
    series.dy.insert(series.dy.end(), r.dy.begin(), r.dy.end());
    series.dphi.insert(series.dphi.end(), r.dphi.begin(), r.dphi.end());
    series.alpha.insert(series.alpha.end(), r.alpha.begin(), r.alpha.end());
    series.phidot.insert(series.phidot.end(), r.phidot.begin(), r.phidot.end());
    series.V.insert(series.V.end(), r.V.begin(), r.V.end());
    series.m_res.insert(series.m_res.end(), r.m_res.begin(), r.m_res.end());
    series.a_t.insert(series.a_t.end(), r.a_t.begin(), r.a_t.end());
  }
}

namespace {
double rms_about_mean(const std::vector<double>& v, size_t a, size_t b) {
  if (b <= a + 1) return 0.0;
  double m = 0;
  for (size_t i = a; i < b; ++i) m += v[i];
  m /= (b - a);
  double s = 0;
  for (size_t i = a; i < b; ++i) s += (v[i] - m) * (v[i] - m);
  return std::sqrt(s / (b - a));
}

}  // namespace

PitchSignature pitch_signature(const Study& s, const std::vector<ThrowPrediction>& preds) {
  std::vector<double> ratio, dm, ds, lag;
  for (size_t i = 0; i < s.fit_throws.size(); ++i) {
    const Track& f = s.fit_throws[i].flight;
    const auto am = track_alpha_rad(f);
    const auto& S = preds[i].sim.samples;
    const size_t n = std::min<size_t>(f.size(), S.rows());
    if (n < 20) continue;
    std::vector<double> as(n);
    for (size_t k = 0; k < n; ++k) as[k] = S(k, kColAlpha);
    const size_t h = n / 2;
    const double m1 = rms_about_mean(am, 0, h), m2 = rms_about_mean(am, h, n);
    const double s1 = rms_about_mean(as, 0, h), s2 = rms_about_mean(as, h, n);
    const double dt = f.t_s[n - 1] / 2.0;
    if (m1 > 0 && m2 > 0) dm.push_back(std::log(m1 / m2) / dt);
    if (s1 > 0 && s2 > 0) ds.push_back(std::log(s1 / s2) / dt);
    const double mall = rms_about_mean(am, 0, n);
    if (mall > 0) ratio.push_back(rms_about_mean(as, 0, n) / mall);
    // Lag (in samples) maximising the cross-correlation over the second half.
    double best = -1e300;
    int best_l = 0;
    for (int l = -8; l <= 8; ++l) {
      double c = 0;
      for (size_t k = h; k < n; ++k) {
        const long j = static_cast<long>(k) + l;
        if (j < 0 || j >= static_cast<long>(n)) continue;
        c += as[j] * am[k];
      }
      if (c > best) {
        best = c;
        best_l = l;
      }
    }
    const double step = (f.t_s[n - 1] - f.t_s[0]) / (n - 1);
    lag.push_back(best_l * step);
  }
  return {median(ratio), median(dm), median(ds), median(lag)};
}

}  // namespace turbojav::detail

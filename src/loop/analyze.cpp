// The closed loop: nominal fit, residual evidence, candidate fits, selection, report.
#include "turbojav/analyze.hpp"

#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>

#include "analyze_detail.hpp"
#include "metrics_json.hpp"
#include "turbojav/discrepancy.hpp"
#include "turbojav/io.hpp"
#include "turbojav/parallel.hpp"
#include "turbojav/study.hpp"

namespace turbojav {

void AnalyzeOptions::validate() const {
  detail::require(max_effects >= 0 && max_effects <= 4, "AnalyzeOptions::max_effects", max_effects,
                  "0..4");
  detail::require(bic_threshold >= 0, "AnalyzeOptions::bic_threshold", bic_threshold, ">= 0");
  detail::require(min_rms_reduction >= 0 && min_rms_reduction < 1,
                  "AnalyzeOptions::min_rms_reduction", min_rms_reduction, "0 <= x < 1");
  detail::require(min_distance_shift_m >= 0, "AnalyzeOptions::min_distance_shift_m",
                  min_distance_shift_m, ">= 0");
  detail::require(tape_sigma_m > 0, "AnalyzeOptions::tape_sigma_m", tape_sigma_m, "> 0");
  detail::require(cv_folds >= 2, "AnalyzeOptions::cv_folds", cv_folds, ">= 2");
  for (auto& c : candidates)
    if (!is_instrument_name(c)) (void)make_effect(c);
  for (auto [v, name] : {std::pair{stated_field_pos_noise_m, "stated_field_pos_noise_m"},
                         std::pair{stated_field_phi_noise_deg, "stated_field_phi_noise_deg"},
                         std::pair{stated_release_pos_noise_m, "stated_release_pos_noise_m"},
                         std::pair{stated_release_phi_noise_deg, "stated_release_phi_noise_deg"}})
    detail::require(std::isfinite(v) && v > 0, std::string("AnalyzeOptions::") + name, v, "> 0");
}

namespace {

using json = nlohmann::json;

// One implementation each (common/stats.hpp, analyze_detail.hpp), shared with the data checks.
using detail::median;
std::string join(const std::vector<std::string>& v, const std::string& sep) {
  return detail::join_names(v, sep);
}

std::vector<EffectSpec> specs(const std::vector<std::string>& names) {
  std::vector<EffectSpec> s;
  for (auto& n : names) s.push_back({n, {}});
  return s;
}

using detail::metrics_json;

// Parameters of a fit grouped by effect: {"k": 0.9}.
json params_json(const FitResult& f, const std::string& effect, bool std_dev,
                 const std::vector<double>* override_std = nullptr) {
  json o = json::object();
  for (size_t i = 0; i < f.param_names.size(); ++i) {
    const std::string& pn = f.param_names[i];
    if (pn.rfind(effect + ".", 0) != 0) continue;
    const std::string key = pn.substr(effect.size() + 1);
    double v = f.params[i];
    if (std_dev)
      v = override_std && i < override_std->size()
              ? (*override_std)[i]
              : (i < f.params_std.size() ? f.params_std[i] : 0.0);
    o[key] = v;
  }
  return o;
}

// Static margin of the table, x_sm / l, from Cm ~ -(x_sm / l) Cn with Cn = Cl cos a + Cd sin a
// (least squares over 0 < alpha <= 20 deg at the reference Re): the moment arm of the normal
// force behind the centre of mass. 0 if the table gives no normal force there.
double static_margin_over_length(const AeroTable& t) {
  double cn_cm = 0.0, cn_cn = 0.0;
  for (double a_deg = 1.0; a_deg <= 20.0; a_deg += 1.0) {
    const double a = deg_to_rad(a_deg);
    const AeroCoefficients c = t.eval(a);
    const double cn = c.cl * std::cos(a) + c.cd * std::sin(a);
    cn_cm += cn * c.cm;
    cn_cn += cn * cn;
  }
  return cn_cn > 0.0 ? -cn_cm / cn_cn : 0.0;
}

// Words for a term's physical signature, used in the explanation.
std::string signature_words(const std::string& e) {
  if (e == "pitch_damping_quadratic") return "proportional to -phidot|phidot|";
  if (e == "pitch_damping_linear") return "proportional to -phidot V";
  if (e == "wind")
    return "that of a steady horizontal wind (forces follow the air-relative velocity)";
  if (e == "wind_vertical") return "that of a steady vertical air motion";
  if (e == "drag_scale") return "proportional to the drag itself";
  if (e == "lift_scale") return "proportional to the lift itself";
  if (e == "moment_scale") return "proportional to the aerodynamic moment itself";
  if (e == "drag_offset") return "a constant drag coefficient increment";
  if (e == "lift_offset") return "a constant lift coefficient increment";
  if (e == "moment_offset") return "a constant moment coefficient increment (a trim offset)";
  if (e == "aero_scale")
    return "proportional to all aerodynamic loads alike (air density or airspeed off by a factor)";
  if (e == "drag_incidence") return "a drag increment growing as sin^2(alpha)";
  return "matching the term";
}

// ---- Residual evidence: residual accelerations vs each candidate's signature ----------------
struct Evidence {
  std::string effect;
  double r_moment = 0.0;  ///< correlation of residual pitch acceleration with the signature
  double r_force = 0.0;   ///< same for the translational accelerations (x and y pooled)
  double r_total = 0.0;   ///< weighted over all three components
  double implied = 0.0;   ///< parameter change the projection implies
};

struct ResidualSeries {  // pooled samples for plots and evidence
  std::vector<int> id;
  std::vector<double> t, dx, dy, dphi, alpha, phidot, V, m_res, a_t;
};

void accumulate_evidence(const Study& s, const FlightModel& model, const std::vector<Release>& rel,
                         const std::vector<std::string>& cands, int threads,
                         std::vector<Evidence>& ev, ResidualSeries& series) {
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

// ---- Pitch-oscillation signatures of the nominal prediction against the tracks --------------
struct PitchSignature {
  double amp_ratio = 0;                          ///< simulated / measured alpha amplitude (median)
  double decay_meas_1_s = 0, decay_sim_1_s = 0;  ///< envelope decay rates (median)
  double phase_drift_s = 0;  ///< lag of the simulated alpha oscillation late in flight (median)
};

double rms_about_mean(const std::vector<double>& v, size_t a, size_t b) {
  if (b <= a + 1) return 0.0;
  double m = 0;
  for (size_t i = a; i < b; ++i) m += v[i];
  m /= (b - a);
  double s = 0;
  for (size_t i = a; i < b; ++i) s += (v[i] - m) * (v[i] - m);
  return std::sqrt(s / (b - a));
}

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

// ---- Terms: physical effects and instrument (measurement-model) terms -------------------------
std::vector<std::string> physics_of(const std::vector<std::string>& names) {
  std::vector<std::string> v;
  for (auto& n : names)
    if (!is_instrument_name(n)) v.push_back(n);
  return v;
}
std::vector<std::string> instruments_of(const std::vector<std::string>& names) {
  std::vector<std::string> v;
  for (auto& n : names)
    if (is_instrument_name(n)) v.push_back(n);
  return v;
}
std::string kind_of(const std::string& name) {
  return is_instrument_name(name) ? "instrument" : "physics";
}
std::vector<std::string> term_param_names(const std::string& name) {
  if (is_instrument_name(name)) return {instrument_param_name(name)};
  return make_effect(name)->param_names();
}
// Value of parameter "<term>.<param>" of a fit; false if the fit has no such parameter.
bool param_value(const FitResult& f, const std::string& full, double& v) {
  for (size_t i = 0; i < f.param_names.size() && i < f.params.size(); ++i)
    if (f.param_names[i] == full) {
      v = f.params[i];
      return true;
    }
  return false;
}
// The flight model of a fit of `names` (its physical terms; fit.params lists them first).
FlightModel model_of(const Study& s, const std::vector<std::string>& names, const FitResult& f) {
  return model_with_effects(s.nominal, specs(physics_of(names)), f.params);
}
FieldInstrument instrument_of(const std::vector<std::string>& names, const FitResult& f) {
  const auto ins = instruments_of(names);
  std::vector<double> v;
  for (auto& n : ins) {
    double x = instrument_neutral(n);
    (void)param_value(f, n + "." + instrument_param_name(n), x);
    v.push_back(x);
  }
  return field_instrument(ins, v);
}
// The study with its field tracks as the true instrument would have recorded them.
Study corrected_study(const Study& s, const FieldInstrument& ins) {
  Study c = s;
  for (auto& t : c.fit_throws) t.flight = corrected_track(t.flight, ins);
  return c;
}

// ---- Plausibility: the range each term's parameters may take as the physics (or instrument) it
// names, relative to what the campaign measured (the tunnel table) and the paper's sizes.
struct Range {
  double lo, hi;
  std::string why;
};
constexpr double kPaperK = 0.9;         // the paper's quadratic pitch damping k
constexpr double kPaperCmq = -15.0;     // order of the linear pitch damping of a finned javelin
constexpr double kFewTimes = 4.0;       // "a few times the size the paper found"
constexpr double kOffsetOfTable = 0.2;  // |offset| up to 20 % of the table's max |coefficient|
bool plausible_range(const Study& s, const std::string& term, const std::string& param, Range& r) {
  double max_cd = 0, max_cl = 0, max_cm = 0;
  for (double a_deg = -50.0; a_deg <= 50.0; a_deg += 1.0) {
    const AeroCoefficients c = s.nominal.aero.eval(deg_to_rad(a_deg));
    max_cd = std::max(max_cd, std::fabs(c.cd));
    max_cl = std::max(max_cl, std::fabs(c.cl));
    max_cm = std::max(max_cm, std::fabs(c.cm));
  }
  const std::string scale_why = "a factor between 0.7 and 1.4";
  if (param == "scale")
    r = {0.7, 1.4, scale_why};
  else if (term == "pitch_damping_quadratic")
    r = {0.0, kFewTimes * kPaperK,
         "damping (k >= 0) up to " + detail::fmt_g(kFewTimes) + " x the paper's 0.9"};
  else if (term == "pitch_damping_linear")
    r = {kFewTimes * kPaperCmq, 0.0,
         "damping (Cmq <= 0) up to " + detail::fmt_g(kFewTimes) + " x 15"};
  else if (term == "wind")
    r = {-8.0, 8.0, "|wind| <= 8 m/s"};
  else if (term == "wind_vertical")
    r = {-8.0, 8.0, "|vertical air motion| <= 8 m/s"};
  else if (term == "drag_offset")
    r = {-kOffsetOfTable * max_cd, kOffsetOfTable * max_cd,
         "20 % of the table's max |Cd| (" + detail::fmt_g(max_cd) + ")"};
  else if (term == "lift_offset")
    r = {-kOffsetOfTable * max_cl, kOffsetOfTable * max_cl,
         "20 % of the table's max |Cl| (" + detail::fmt_g(max_cl) + ")"};
  else if (term == "moment_offset")
    r = {-kOffsetOfTable * max_cm, kOffsetOfTable * max_cm,
         "20 % of the table's max |Cm| (" + detail::fmt_g(max_cm) + ")"};
  else if (term == "drag_incidence")
    r = {-kFewTimes * max_cd, kFewTimes * max_cd,
         detail::fmt_g(kFewTimes) + " x the table's max |Cd| (" + detail::fmt_g(max_cd) + ")"};
  else if (term == "field_time_offset")
    r = {-0.2, 0.2, "|offset| <= 0.2 s (12 frames at 60 frames/s)"};
  else
    return false;
  return true;
}
// Empty if every parameter of every term of the fit is plausible; else why not.
std::string implausibility(const Study& s, const std::vector<std::string>& terms,
                           const FitResult& f) {
  for (auto& t : terms)
    for (auto& pn : term_param_names(t)) {
      double v = 0;
      Range r;
      if (!param_value(f, t + "." + pn, v) || !plausible_range(s, t, pn, r)) continue;
      if (v < r.lo || v > r.hi)
        return "implausible as " + t + ": " + pn + " = " + detail::fmt_g(v, 4) + " outside [" +
               detail::fmt_g(r.lo, 3) + ", " + detail::fmt_g(r.hi, 3) + "] (" + r.why +
               "): probably an instrument fault or an effect outside the library";
    }
  return "";
}

// ---- Candidate fitting and cross-validation ----------------------------------------------------
struct Runner {
  const Study& s;
  const AnalyzeOptions& o;
  FitOptions fo;

  std::vector<Release> warm;  // releases of the latest accepted fit: warm start for the next

  // Terms with their starting values from `from` (the model being extended), neutral otherwise.
  FitProblem problem(const std::vector<std::string>& effects, const std::vector<int>& idx,
                     const FitResult* from = nullptr) const {
    FitProblem p;
    if (warm.size() == s.fit_throws.size())
      for (int i : idx) p.start.push_back(warm[i]);
    p.base_model = s.nominal;
    p.env = s.env;
    p.noise = s.noise;
    p.tape_sigma_m = o.tape_sigma_m;
    for (int i : idx) p.throws.push_back(s.fit_throws[i]);
    for (auto& e : effects) {
      EffectSpec sp{e, {}};
      if (from) {
        for (auto& pn : term_param_names(e)) {
          double v = 0;
          if (!param_value(*from, e + "." + pn, v)) {
            sp.initial.clear();
            break;
          }
          sp.initial.push_back(v);
        }
      }
      (is_instrument_name(e) ? p.instruments : p.effects).push_back(sp);
    }
    return p;
  }
  std::vector<int> all() const {
    std::vector<int> v(s.fit_throws.size());
    std::iota(v.begin(), v.end(), 0);
    return v;
  }
  FitResult run(const std::vector<std::string>& effects, const FitResult* from = nullptr) const {
    return fit(problem(effects, all(), from), fo);
  }
  // Leave-throws-out CV: fit on K-1 folds, predict the held-out throws from their release
  // estimates; pooled RMS position error over all held-out samples (through the fold's
  // measurement model, in the track's units). Also the jackknife std and the held-out RMS
  // error of the landing distance against the tape.
  double cv(const std::vector<std::string>& effects, const FitResult* from,
            std::vector<double>* jack, double* tape_rmse_m = nullptr) const {
    const int n = static_cast<int>(s.fit_throws.size());
    const int K = std::min(o.cv_folds, n);
    double se = 0, se_tape = 0;
    long cnt = 0, cnt_tape = 0;
    std::vector<std::vector<double>> fold_params;
    Simulator sim;
    for (int f = 0; f < K; ++f) {
      std::vector<int> train, test;
      for (int i = 0; i < n; ++i) (i % K == f ? test : train).push_back(i);
      FitResult fr;
      if (from) fr = *from;
      if (!effects.empty() && !train.empty()) {
        FitOptions fo2 = fo;
        fo2.verbose = false;
        fr = fit(problem(effects, train, from), fo2);
        fold_params.push_back(fr.params);
      }
      const FlightModel m = effects.empty() ? s.nominal : model_of(s, effects, fr);
      const FieldInstrument ins = effects.empty() ? FieldInstrument{} : instrument_of(effects, fr);
      for (int i : test) {
        const FitThrow& t = s.fit_throws[i];
        if (ins.neutral()) {
          const ThrowPrediction pr = predict_throw(sim, m, s.env, t.prior, t.flight, fo.rtol);
          for (size_t k = 0; k < t.flight.size(); ++k) {
            const double dx = pr.sim.samples(k, kColX) - t.flight.x_m[k];
            const double dy = pr.sim.samples(k, kColY) - t.flight.y_m[k];
            se += dx * dx + dy * dy;
            ++cnt;
          }
          se_tape += (pr.distance_m - t.tape_m) * (pr.distance_m - t.tape_m);
        } else {
          Track at;
          std::vector<size_t> ks;
          for (size_t k = 0; k < t.flight.size(); ++k) {
            const double tk = ins.true_time_s(t.flight.t_s[k]);
            if (tk < 0.0) continue;
            at.t_s.push_back(tk);
            ks.push_back(k);
          }
          if (at.t_s.empty()) continue;
          const ThrowPrediction pr = predict_throw(sim, m, s.env, t.prior, at, fo.rtol);
          for (size_t q = 0; q < ks.size(); ++q) {
            const double dx = ins.pos_scale * pr.sim.samples(q, kColX) - t.flight.x_m[ks[q]];
            const double dy = ins.pos_scale * pr.sim.samples(q, kColY) - t.flight.y_m[ks[q]];
            se += dx * dx + dy * dy;
            ++cnt;
          }
          se_tape += (pr.distance_m - t.tape_m) * (pr.distance_m - t.tape_m);
        }
        ++cnt_tape;
      }
    }
    if (jack && !fold_params.empty()) {
      const size_t P = fold_params[0].size();
      jack->assign(P, 0.0);
      for (size_t j = 0; j < P; ++j) {
        double m = 0;
        for (auto& fp : fold_params) m += fp[j];
        m /= fold_params.size();
        double v = 0;
        for (auto& fp : fold_params) v += (fp[j] - m) * (fp[j] - m);
        const double Kf = static_cast<double>(fold_params.size());
        (*jack)[j] = std::sqrt((Kf - 1) / Kf * v);  // delete-group jackknife
      }
    }
    if (tape_rmse_m) *tape_rmse_m = std::sqrt(se_tape / std::max(1L, cnt_tape));
    return std::sqrt(se / std::max(1L, cnt));
  }
};

double median_distance_shift(const Study& s, const FlightModel& a, const FlightModel& b,
                             int threads) {
  const auto ea = predict_study(s, a, threads), eb = predict_study(s, b, threads);
  std::vector<double> d;
  for (size_t i = 0; i < ea.size(); ++i)
    d.push_back(std::fabs(ea[i].distance_sim_m - eb[i].distance_sim_m));
  return median(d);
}

void ensure_dir(const std::string& d) {
  if (d.empty()) return;
  ::mkdir(d.c_str(), 0755);
  struct stat st;
  if (::stat(d.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw DataError(d, 0, "cannot create report folder");
}

}  // namespace

std::string AnalysisResult::brief_report() const {
  std::ostringstream os;
  os << message;
  for (auto& t : selected_terms)
    for (size_t i = 0; i < t.params.size(); ++i)
      os << "; " << t.name << " (" << t.kind << ") " << t.param_names[i] << " = "
         << detail::fmt_pm(t.params[i], t.params_std[i]);
  os << "; normalised RMS " << detail::fmt_g(nominal_fit.rms_normalised, 4) << " -> "
     << detail::fmt_g(final_fit.rms_normalised, 4);
  int bad = 0;
  for (auto& c : data_checks) bad += c.verdict == "fail";
  if (bad) os << "; " << bad << " data check(s) failed";
  return os.str();
}

std::string CandidateResult::kind() const {
  return !effects.empty() && is_instrument_name(effects.back()) ? "instrument" : "physics";
}

AnalysisResult analyze_campaign(const std::string& dir, const AnalyzeOptions& o) {
  o.validate();
  auto say = [&](const std::string& m) {
    if (o.verbose) std::cerr << "analyze: " << m << "\n";
  };
  const Study s = load_study(dir, o.javelin_path, o.verbose, o.threads);
  std::vector<std::string> cands = o.candidates;
  if (cands.empty()) {
    cands = effect_names();
    for (auto& n : instrument_names()) cands.push_back(n);
  }
  Runner run{s, o, {}, {}};
  run.fo.rtol = o.rtol;
  run.fo.ftol = 1e-5;  // chi^2 to ~1e-5 relative: BIC differences that matter are >> 1
  run.fo.threads = o.threads;
  run.fo.verbose = false;

  // 1. Baseline: simulation A from the release-camera estimates.
  std::vector<ThrowPrediction> base_pred;
  const std::vector<ThrowErrors> base_err = predict_study(s, s.nominal, o.threads, &base_pred);
  const Metrics base_m = pool_metrics(base_err);
  say("baseline (simulation A): median |distance error| " +
      detail::fmt_g(base_m.median_abs_distance_error_pct) + " %, trajectory RMSE " +
      detail::fmt_g(base_m.trajectory_rmse_m) + " m");

  // 1b. Data checks (no model, or only its rough size).
  const std::vector<DataCheck> checks = run_data_checks(s, o, &base_pred);
  for (auto& c : checks)
    if (c.verdict != "ok")
      say("data check " + c.name + " " + c.verdict + ": " + detail::fmt_g(c.value, 6) +
          " (expected " + detail::fmt_g(c.expected, 6) + " +- " + detail::fmt_g(c.tolerance, 3) +
          ")");
  // A failed check steers the selection: while one fails (and no selected instrument term
  // explains it), only instrument terms can be accepted, those it points to tried first.
  auto failing = [](const std::vector<DataCheck>& cs) {
    std::vector<std::string> f;
    for (auto& c : cs)
      if (c.verdict == "fail") f.push_back(c.name);
    return f;
  };
  std::vector<std::string> blocking = failing(checks);
  std::vector<std::string> pointed;
  for (auto& c : checks)
    if (c.verdict == "fail")
      for (auto& t : c.points_to)
        if (std::find(cands.begin(), cands.end(), t) != cands.end() &&
            std::find(pointed.begin(), pointed.end(), t) == pointed.end())
          pointed.push_back(t);
  if (!pointed.empty()) {  // tried first
    std::vector<std::string> re = pointed;
    for (auto& c : cands)
      if (std::find(pointed.begin(), pointed.end(), c) == pointed.end()) re.push_back(c);
    cands = re;
  }

  // 2. Nominal fit (releases refined, no extra term).
  const FitResult nom = run.run({});
  run.warm = nom.releases;
  say("nominal fit: normalised RMS residual " + detail::fmt_g(nom.rms_normalised) +
      " (1 = camera noise " + detail::fmt_g(s.noise.pos_m * 1000, 3) + " mm, " +
      detail::fmt_g(rad_to_deg(s.noise.phi_rad), 3) + " deg)");
  double cv_tape_nom = 0;
  const double cv_nom = run.cv({}, nullptr, nullptr, &cv_tape_nom);

  // 3. Evidence from residual accelerations (physical terms: instrument terms have no force).
  std::vector<Evidence> ev;
  ResidualSeries series;
  accumulate_evidence(s, s.nominal, nom.releases, physics_of(cands), o.threads, ev, series);
  const PitchSignature ps = pitch_signature(s, base_pred);

  // 4. Forward selection by BIC: each step adds the strongly supported, practically
  // significant, plausible term with the lowest BIC. Cross-validation then chooses along that
  // nested path (not per step: interacting effects, e.g. a head wind together with missing
  // damping, can make the first correct term alone predict worse until its partner is added).
  struct Step {
    std::vector<std::string> effects;
    FitResult fit;
    double cv = 0, cv_tape = 0;
    std::vector<double> jack;
    size_t cand = 0;  // index in `all`
  };
  std::vector<CandidateResult> all;
  std::vector<Step> path{{{}, nom, cv_nom, cv_tape_nom, {}, 0}};
  std::vector<std::string> pool = cands;
  for (int round = 0; round < o.max_effects && !pool.empty(); ++round) {
    const Step& cur = path.back();
    const FlightModel cur_model = model_of(s, cur.effects, cur.fit);
    run.warm = cur.fit.releases;
    std::vector<CandidateResult> tried;
    for (size_t c = 0; c < pool.size(); ++c) {
      CandidateResult r;
      r.effects = cur.effects;
      r.effects.push_back(pool[c]);
      say("fitting " + join(r.effects, " + ") + " (" + std::to_string(c + 1) + "/" +
          std::to_string(pool.size()) + ")");
      const auto t_start = std::chrono::steady_clock::now();
      try {
        r.fit = run.run(r.effects, &cur.fit);
      } catch (const std::exception& e) {
        r.reason = std::string("fit failed: ") + e.what();
        r.delta_bic = std::numeric_limits<double>::infinity();
        r.fit.bic = std::numeric_limits<double>::infinity();
        tried.push_back(r);
        continue;
      }
      r.delta_bic = r.fit.bic - cur.fit.bic;
      r.rms_reduction = (cur.fit.rms_normalised - r.fit.rms_normalised) / cur.fit.rms_normalised;
      r.distance_shift_m =
          median_distance_shift(s, cur_model, model_of(s, r.effects, r.fit), o.threads);
      const bool strong = r.delta_bic < -o.bic_threshold;
      const bool practical =
          r.rms_reduction > o.min_rms_reduction || r.distance_shift_m > o.min_distance_shift_m;
      const std::string implausible = implausibility(s, r.effects, r.fit);
      r.plausible = implausible.empty();
      if (!strong)
        r.reason = "not supported: delta BIC " + detail::fmt_g(r.delta_bic, 4) + " (need < -" +
                   detail::fmt_g(o.bic_threshold) + ")";
      else if (!practical)
        r.reason = "too small to matter: RMS residual -" + detail::fmt_g(100 * r.rms_reduction, 2) +
                   " % (need > " + detail::fmt_g(100 * o.min_rms_reduction, 2) +
                   " %), distances move " + detail::fmt_g(100 * r.distance_shift_m, 2) +
                   " cm (need > " + detail::fmt_g(100 * o.min_distance_shift_m, 2) + " cm)";
      else if (!r.plausible)
        r.reason = implausible;
      else if (!blocking.empty() && r.kind() == "physics") {
        // A physical term is accepted only with instrument terms that make the data pass.
        const std::vector<std::string> still =
            failing(run_data_checks(corrected_study(s, instrument_of(r.effects, r.fit)), o));
        if (still.empty())
          r.accepted = true;
        else
          r.reason = "not accepted while the data check" +
                     std::string(still.size() > 1 ? "s " : " ") + join(still, ", ") +
                     (still.size() > 1 ? " fail" : " fails") +
                     " (an instrument fault explains the same residual first)";
      } else {
        r.accepted = true;  // eligible for this step
      }
      if (o.verbose)
        std::cerr << "    delta BIC " << detail::fmt_g(r.delta_bic, 5) << ", RMS "
                  << detail::fmt_g(r.fit.rms_normalised, 4) << ", " << r.fit.iterations
                  << " iterations, " << r.fit.n_simulations << " simulations, "
                  << detail::fmt_g(
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start)
                             .count(),
                         3)
                  << " s\n";
      tried.push_back(r);
    }
    int best = -1;
    for (size_t i = 0; i < tried.size(); ++i)
      if (tried[i].accepted && (best < 0 || tried[i].fit.bic < tried[best].fit.bic))
        best = static_cast<int>(i);
    std::vector<std::string> keep;
    for (size_t i = 0; i < tried.size(); ++i) {
      if (tried[i].accepted && static_cast<int>(i) != best) {
        tried[i].accepted = false;
        tried[i].reason = "supported, but " + join(tried[best].effects, " + ") +
                          " explains the data better (BIC " +
                          detail::fmt_g(tried[best].fit.bic, 7) + " vs " +
                          detail::fmt_g(tried[i].fit.bic, 7) + ")";
      }
      // Only terms strongly supported at this step are worth trying at the next.
      if (static_cast<int>(i) != best && tried[i].delta_bic < -o.bic_threshold)
        keep.push_back(tried[i].effects.back());
    }
    for (auto& t : tried) all.push_back(t);
    if (best < 0) break;
    path.push_back(
        {tried[best].effects, tried[best].fit, 0, 0, {}, all.size() - tried.size() + best});
    if (!blocking.empty())  // re-check the data as the step's instrument terms correct it
      blocking = failing(run_data_checks(
          corrected_study(s, instrument_of(tried[best].effects, tried[best].fit)), o));
    pool = keep;
  }
  // Cross-validate the nested path; the simplest model within 0.2 % of the best CV RMSE wins,
  // among the models whose held-out landing distances agree with the tape no worse than the
  // nominal model's (the tape is a separate instrument: a model the tracks like and the tape
  // does not is not accepted silently).
  constexpr double kCvTie = 0.002;
  constexpr double kTapeWorse = 0.10;  // held-out tape RMS error more than 10 % above the nominal's
  std::vector<char> tape_conflict(path.size(), 0);
  for (size_t k = 1; k < path.size(); ++k) {
    say("cross-validating " + join(path[k].effects, " + ") + " (" + std::to_string(o.cv_folds) +
        " folds)");
    run.warm = path[k].fit.releases;
    path[k].cv = run.cv(path[k].effects, &path[k].fit, &path[k].jack, &path[k].cv_tape);
    all[path[k].cand].cv_rmse_m = path[k].cv;
    all[path[k].cand].cv_tape_rmse_m = path[k].cv_tape;
    all[path[k].cand].jackknife_std = path[k].jack;
    tape_conflict[k] = path[k].cv_tape > cv_tape_nom * (1 + kTapeWorse);
  }
  double cv_min = path[0].cv;
  for (size_t k = 0; k < path.size(); ++k)
    if (!tape_conflict[k]) cv_min = std::min(cv_min, path[k].cv);
  size_t chosen = 0;
  while (chosen < path.size() && (tape_conflict[chosen] || path[chosen].cv > cv_min * (1 + kCvTie)))
    ++chosen;
  std::string tape_conflict_words;
  for (size_t k = 1; k < path.size(); ++k) {
    CandidateResult& c = all[path[k].cand];
    if (k <= chosen) {
      c.accepted = true;
      c.reason = "selected";
    } else {
      c.accepted = false;
      if (tape_conflict[k]) {
        c.reason =
            "the tracks and the tape disagree: held-out landing distances miss the tape by " +
            detail::fmt_g(path[k].cv_tape, 4) + " m RMS against the nominal model's " +
            detail::fmt_g(cv_tape_nom, 4) + " m";
        if (tape_conflict_words.empty())
          tape_conflict_words =
              join(path[k].effects, " + ") + " matches the field tracks better (CV RMSE " +
              detail::fmt_g(path[k].cv, 4) + " m vs " + detail::fmt_g(path[0].cv, 4) +
              " m) but predicts the tape " + "worse (held-out landing-distance RMS error " +
              detail::fmt_g(path[k].cv_tape, 4) + " m vs " + detail::fmt_g(cv_tape_nom, 4) +
              " m for the nominal model)";
      } else {
        c.reason = "on the selection path, but held-out throws are not predicted better: CV RMSE " +
                   detail::fmt_g(path[k].cv, 4) + " m vs " + detail::fmt_g(path[chosen].cv, 4) +
                   " m";
      }
    }
  }
  const std::vector<std::string> current = path[chosen].effects;
  const FitResult cur_fit = path[chosen].fit;
  const double cur_cv = path[chosen].cv;
  const std::vector<double> cur_jack = path[chosen].jack;
  const FlightModel cur_model = model_of(s, current, cur_fit);
  const FieldInstrument cur_ins = instrument_of(current, cur_fit);
  // With an instrument term the data are corrected by it: before/after errors are those of
  // the corrected tracks (the tape is unchanged).
  const Study s_corr = cur_ins.neutral() ? Study{} : corrected_study(s, cur_ins);
  const Study& sf = cur_ins.neutral() ? s : s_corr;
  // The checks on the data as the selected instrument terms correct them; what still fails.
  const std::vector<DataCheck> checks_after = cur_ins.neutral() ? checks : run_data_checks(sf, o);
  blocking = failing(checks_after);

  // 5. Final model and its errors from the release-camera estimates.
  std::vector<ThrowPrediction> base_pred_r = base_pred;
  const std::vector<ThrowErrors> base_err_r =
      cur_ins.neutral() ? base_err : predict_study(sf, s.nominal, o.threads, &base_pred_r);
  const Metrics base_m_r = cur_ins.neutral() ? base_m : pool_metrics(base_err_r);
  std::vector<ThrowPrediction> fin_pred;
  const std::vector<ThrowErrors> fin_err = predict_study(sf, cur_model, o.threads, &fin_pred);
  const Metrics fin_m = pool_metrics(fin_err);

  // 6. JSON.
  json j;
  j["campaign"] = dir;
  j["n_throws"] = s.fit_throws.size();
  j["javelin_source"] = s.javelin_source;
  j["warnings"] = s.warnings;
  j["nominal_model"] = {
      {"description", "simulation A: reduced tunnel table, field air, no extra term"},
      {"reynolds_dependence", s.reduction.slopes_in_table},
      {"air_temperature_C", s.env.air.temperature_C},
      {"air_pressure_Pa", s.env.air.pressure_Pa},
      {"air_density_kgm3", s.env.air.rho_kgm3}};
  j["noise"] = {{"flight_pos_m", s.noise.pos_m},
                {"flight_phi_deg", rad_to_deg(s.noise.phi_rad)},
                {"tape_m", o.tape_sigma_m}};
  j["baseline"] = metrics_json(base_m_r);
  j["final"] = metrics_json(fin_m);
  j["nominal_fit"] = {{"rms_normalised", nom.rms_normalised},
                      {"bic", nom.bic},
                      {"cv_rmse_m", cv_nom},
                      {"chi2", nom.chi2},
                      {"n_residuals", nom.n_residuals},
                      {"cv_tape_rmse_m", cv_tape_nom}};
  json dcj = json::array();
  for (auto& c : checks)
    dcj.push_back({{"name", c.name},
                   {"value", c.value},
                   {"expected", c.expected},
                   {"tolerance", c.tolerance},
                   {"verdict", c.verdict},
                   {"basis", c.basis},
                   {"points_to", c.points_to}});
  j["data_checks"] = dcj;
  if (!cur_ins.neutral()) {
    json dca = json::array();
    for (auto& c : checks_after)
      dca.push_back({{"name", c.name},
                     {"value", c.value},
                     {"expected", c.expected},
                     {"tolerance", c.tolerance},
                     {"verdict", c.verdict}});
    j["data_checks_corrected"] = dca;
    j["instrument_correction"] = {{"field_time_scale", cur_ins.time_scale},
                                  {"field_pos_scale", cur_ins.pos_scale},
                                  {"field_time_offset_s", cur_ins.time_offset_s}};
  }
  j["signatures"] = {{"distance_bias_pct", base_m_r.median_distance_bias_pct},
                     {"apex_error_m", base_m_r.apex_error_m},
                     {"alpha_amplitude_ratio_sim_over_meas", ps.amp_ratio},
                     {"alpha_decay_rate_measured_1_s", ps.decay_meas_1_s},
                     {"alpha_decay_rate_simulated_1_s", ps.decay_sim_1_s},
                     {"pitch_phase_drift_s", ps.phase_drift_s},
                     {"along_track_residual_accel_mps2", median(series.a_t)}};
  json evj = json::array();
  for (auto& e : ev)
    evj.push_back({{"effect", e.effect},
                   {"r_moment", e.r_moment},
                   {"r_force", e.r_force},
                   {"r_total", e.r_total},
                   {"implied_param_change", e.implied}});
  j["evidence"] = evj;
  json cj = json::array();
  for (auto& c : all) {
    json p = json::object(), ps2 = json::object();
    for (size_t i = 0; i < c.fit.param_names.size(); ++i) {
      p[c.fit.param_names[i]] = c.fit.params[i];
      ps2[c.fit.param_names[i]] = i < c.fit.params_std.size() ? c.fit.params_std[i] : 0.0;
    }
    cj.push_back(
        {{"effect", join(c.effects, "+")},
         {"params", p},
         {"params_std", ps2},
         {"bic", c.fit.bic},
         {"delta_bic", c.delta_bic},
         {"rms_normalised", c.fit.rms_normalised},
         {"rms_reduction_pct", 100 * c.rms_reduction},
         {"distance_shift_m", c.distance_shift_m},
         {"cv_rmse_m", c.cv_rmse_m >= 0 ? json(c.cv_rmse_m) : json(nullptr)},
         {"cv_tape_rmse_m", c.cv_tape_rmse_m >= 0 ? json(c.cv_tape_rmse_m) : json(nullptr)},
         {"kind", c.kind()},
         {"plausible", c.plausible},
         {"accepted", c.accepted},
         {"reason", c.reason}});
  }
  std::stable_sort(cj.begin(), cj.end(), [](const json& a, const json& b) {
    return a["bic"].get<double>() < b["bic"].get<double>();
  });
  j["candidates"] = cj;
  json sj = json::array();
  AnalysisResult out;
  // Uncertainty: the larger of Gauss-Newton and the CV jackknife (model-form errors make GN optimistic).
  std::vector<double> std_final = cur_fit.params_std;
  for (size_t i = 0; i < std_final.size() && i < cur_jack.size(); ++i)
    std_final[i] = std::max(std_final[i], cur_jack[i]);
  for (auto& e : current) {
    sj.push_back({{"effect", e},
                  {"kind", kind_of(e)},
                  {"params", params_json(cur_fit, e, false)},
                  {"params_std", params_json(cur_fit, e, true, &std_final)}});
    out.selected.push_back(e);
    SelectedTerm st;
    st.name = e;
    st.kind = kind_of(e);
    for (size_t i = 0; i < cur_fit.param_names.size(); ++i) {
      const std::string& pn = cur_fit.param_names[i];
      if (pn.rfind(e + ".", 0) != 0) continue;
      st.param_names.push_back(pn.substr(e.size() + 1));
      st.params.push_back(cur_fit.params[i]);
      st.params_std.push_back(i < std_final.size() ? std_final[i] : 0.0);
    }
    out.selected_terms.push_back(st);
  }
  out.selected_params = cur_fit.params;
  out.data_checks = checks;
  out.data_checks_corrected = checks_after;
  out.instrument_correction = cur_ins;
  out.candidates = all;
  out.baseline = base_m_r;
  out.final_metrics = fin_m;
  out.baseline_throws = base_err_r;
  out.final_throws = fin_err;
  out.nominal_fit = {nom.rms_normalised, nom.bic, cv_nom, cv_tape_nom};
  out.final_fit = {cur_fit.rms_normalised, cur_fit.bic, cur_cv, path[chosen].cv_tape};
  j["selected"] = sj;
  j["final_fit"] = {
      {"rms_normalised", cur_fit.rms_normalised}, {"bic", cur_fit.bic}, {"cv_rmse_m", cur_cv}};

  // 7. Explanation.
  std::ostringstream ex;
  ex.precision(3);
  const double bias = base_m_r.median_distance_bias_pct;
  ex << "With the release conditions measured by the release camera, the nominal model (simulation "
        "A) "
     << (bias < 0 ? "under" : "over") << "-predicts the flight distance by " << std::fabs(bias)
     << " % (median signed error; median |error| " << base_m_r.median_abs_distance_error_pct
     << " %, " << 100 * base_m_r.within_5pct_fraction
     << " % of throws within 5 %), with an RMS position error of " << base_m_r.trajectory_rmse_m
     << " m";
  if (ps.decay_sim_1_s > 0 && ps.decay_meas_1_s > 0) {
    const double ratio = ps.decay_meas_1_s / ps.decay_sim_1_s;
    if (ratio > 1.5)
      ex << "; its pitch oscillation decays " << ratio << " times slower than measured";
    else if (ratio < 1.0 / 1.5)
      ex << "; its pitch oscillation decays " << 1.0 / ratio << " times faster than measured";
  } else if (ps.decay_meas_1_s > 0 && ps.decay_sim_1_s <= 0) {
    ex << "; the measured pitch oscillation decays (" << ps.decay_meas_1_s
       << " 1/s) while the simulated one does not";
  }
  ex << ". Refining each throw's release within its camera uncertainty leaves a normalised RMS "
        "residual of "
     << nom.rms_normalised << " (1 = camera noise). ";
  // Data checks that failed before any modelling.
  std::vector<const DataCheck*> failed;
  for (auto& c : checks)
    if (c.verdict == "fail") failed.push_back(&c);
  if (!failed.empty()) {
    ex << "Before any modelling, the data check" << (failed.size() > 1 ? "s " : " ");
    for (size_t q = 0; q < failed.size(); ++q)
      ex << (q ? ", " : "") << failed[q]->name << " (" << detail::fmt_g(failed[q]->value, 5)
         << ", expected " << detail::fmt_g(failed[q]->expected, 5) << " within "
         << detail::fmt_g(failed[q]->tolerance, 2) << ")";
    ex << (failed.size() > 1 ? " fail" : " fails") << ": an instrument fault is suspected first. ";
  }
  constexpr double kUnexplained = 1.10;  // normalised RMS above which we say something remains
  const std::string tests_words =
      "(strong BIC support, a practically significant improvement, a plausible size, better "
      "prediction of held-out "
      "throws)";
  const double field_rate_hz = [&] {
    std::vector<double> r;
    for (auto& t : s.fit_throws) {
      const double dt = median_time_step(t.flight);
      if (dt > 0) r.push_back(1.0 / dt);
    }
    return median(r);
  }();
  auto value_pm = [&](const std::string& e, const std::string& pn, double& v, double& sd) {
    const auto pj = params_json(cur_fit, e, false), sdj = params_json(cur_fit, e, true, &std_final);
    v = pj.contains(pn) ? pj[pn].get<double>() : 0.0;
    sd = sdj.contains(pn) ? sdj[pn].get<double>() : 0.0;
    return detail::fmt_pm(v, sd);
  };
  if (current.empty()) {
    const bool at_noise = nom.rms_normalised <= kUnexplained && failed.empty();
    if (at_noise)
      ex << "That is within what the measurement noise and the tunnel table's own uncertainty "
            "explain: no candidate "
            "term passed the tests "
         << tests_words;
    else
      ex << "No candidate term passed the tests " << tests_words;
    if (!all.empty()) {
      const auto bestc = std::min_element(all.begin(), all.end(),
                                          [](auto& a, auto& b) { return a.fit.bic < b.fit.bic; });
      ex << "; the best, " << join(bestc->effects, " + ") << ", was rejected as " << bestc->reason;
    }
    if (at_noise)
      ex << ". Nothing is missing from the model.";
    else
      ex << ". Something is missing that the library does not hold: the residual is above the noise"
         << (failed.empty() ? "" : " and a data check fails") << ".";
  } else {
    for (size_t q = 0; q < current.size(); ++q) {
      const std::string& e = current[q];
      const CandidateResult& cr = all[path[q + 1].cand];
      double v = 0, sd = 0;
      if (is_instrument_name(e)) {
        const std::string pn = instrument_param_name(e);
        const std::string vs = value_pm(e, pn, v, sd);
        ex << (q == 0 ? "The field " : "In addition, the field ");
        if (e == "field_time_scale") {
          ex << "track's times run " << detail::fmt_g(100 * std::fabs(v - 1), 3) << " % "
             << (v > 1 ? "long" : "short")
             << " against the release camera and the tape (field_time_scale scale = " << vs
             << "): the field camera ran at " << detail::fmt_g(field_rate_hz * v, 4)
             << " frames/s, not the " << detail::fmt_g(field_rate_hz, 4)
             << " its file assumes; apparent g on its track is "
             << detail::fmt_g(s.env.g_mps2 / (v * v), 4)
             << " m/s^2. Check the field camera's capture rate against its file rate. ";
        } else if (e == "field_pos_scale") {
          ex << "camera's scale is " << detail::fmt_g(100 * std::fabs(v - 1), 3) << " % "
             << (v > 1 ? "large" : "small")
             << " against the release camera's and the tape's (field_pos_scale scale = " << vs
             << "; apparent g on its track " << detail::fmt_g(s.env.g_mps2 * v, 4)
             << " m/s^2): re-measure the field camera's markers. ";
        } else {
          ex << "camera's time stamps are " << detail::fmt_g(std::fabs(v), 3) << " s ("
             << detail::fmt_g(std::fabs(v) * field_rate_hz, 3) << " frames) "
             << (v > 0 ? "late" : "early")
             << " against the release instant (field_time_offset offset_s = " << vs
             << "): re-synchronise the field camera. ";
        }
        ex << "This is an instrument term: it corrects the comparison with the field track, not "
              "the flight; the "
              "errors below are against the corrected track. ";
        continue;
      }
      const Evidence* evi = nullptr;
      for (auto& x : ev)
        if (x.effect == e) evi = &x;
      ex << (q == 0 ? "The residual " : "In addition, the residual ");
      constexpr double kEvidenceR = 0.1;  // below this the pooled correlation is too weak to quote
      const bool moment = evi && std::fabs(evi->r_moment) >= std::fabs(evi->r_force);
      const double r_best = evi ? (moment ? evi->r_moment : evi->r_force) : 0.0;
      const bool decisive = cr.rms_reduction > o.min_rms_reduction;  // the trajectories show it
      if (evi && std::fabs(r_best) >= kEvidenceR)
        ex << (moment ? "moment" : "force") << " is " << signature_words(e) << " (r = " << r_best
           << ")";
      else if (decisive)
        ex << "trajectories carry the signature of " << e << " (" << signature_words(e)
           << "; too weak in the differentiated residual force to quote, r = " << r_best
           << ", but decisive in trajectory matching: RMS residual -"
           << detail::fmt_g(100 * cr.rms_reduction, 3) << " %)";
      else
        ex << "trajectories support " << e << " (" << signature_words(e) << "; r = " << r_best
           << " in the differentiated residual force; delta BIC " << detail::fmt_g(cr.delta_bic, 4)
           << ", RMS residual -" << detail::fmt_g(100 * cr.rms_reduction, 3)
           << " %, landing distances move " << detail::fmt_g(100 * cr.distance_shift_m, 3)
           << " cm)";
      ex << "; adding " << e << " with ";
      const auto pj = params_json(cur_fit, e, false);
      bool first = true;
      for (auto it = pj.begin(); it != pj.end(); ++it) {
        ex << (first ? "" : ", ") << it.key() << " = " << value_pm(e, it.key(), v, sd);
        first = false;
      }
      if (e == MomentScale::kName && pj.contains("scale")) {
        // Cm ~ -m Cn: a scale s on Cm is, for the moment, a centre of mass (1 - s) m l further aft.
        const double m = static_margin_over_length(s.nominal.aero);
        if (m > 0.05) {
          const double dx_m = (1.0 - pj["scale"].get<double>()) * m * s.nominal.javelin.length_m;
          ex << " (the table's Cm is " << -m << " Cn, a static margin of "
             << m * s.nominal.javelin.length_m
             << " m: for the moment, as if the centre of mass sat " << std::fabs(dx_m) * 100.0
             << " cm " << (dx_m < 0 ? "further forward" : "further aft") << " than declared)";
        }
      }
      if (e == AeroScale::kName && pj.contains("scale"))  // the same loads as a different air
        ex << " (the loads of air at " << pj["scale"].get<double>() * s.env.air.rho_kgm3
           << " kg/m^3 instead of the field conditions' " << s.env.air.rho_kgm3
           << " kg/m^3, or of airspeeds off by a factor " << std::sqrt(pj["scale"].get<double>())
           << ")";
      ex << ". ";
    }
    if (physics_of(current).empty())
      ex << "With the track corrected, the nominal model's predictions from the release camera "
            "miss it by "
         << fin_m.trajectory_rmse_m << " m RMS (" << base_m.trajectory_rmse_m
         << " m against the uncorrected track); the median distance error against the tape stays "
         << fin_m.median_abs_distance_error_pct
         << " % (the tape and the release camera are separate instruments)";
    else
      ex << "The " << (current.size() > 1 ? "terms cut" : "term cuts")
         << " the median distance error from " << base_m_r.median_abs_distance_error_pct << " % to "
         << fin_m.median_abs_distance_error_pct << " % and the RMS position error from "
         << base_m_r.trajectory_rmse_m << " m to " << fin_m.trajectory_rmse_m << " m"
         << (cur_ins.neutral() ? "" : " against the corrected track");
    ex << " (normalised residual " << nom.rms_normalised << " -> " << cur_fit.rms_normalised
       << ", delta BIC " << cur_fit.bic - nom.bic << ", cross-validated RMS " << cv_nom << " m -> "
       << cur_cv << " m).";
  }
  // Fits that were better than what was selected but implausible as the physics they name.
  {
    const CandidateResult* imp = nullptr;
    for (auto& c : all)
      if (!c.plausible && c.delta_bic < -o.bic_threshold && c.fit.bic < cur_fit.bic &&
          (!imp || c.fit.bic < imp->fit.bic))
        imp = &c;
    if (imp) ex << " The best fit, " << join(imp->effects, " + ") << ", is " << imp->reason << ".";
  }
  if (!tape_conflict_words.empty())
    ex << " The tracks and the tape disagree: " << tape_conflict_words
       << "; the tape is a separate instrument, so that model is not accepted.";
  if (!blocking.empty())
    ex << " The data check" << (blocking.size() > 1 ? "s " : " ") << join(blocking, ", ")
       << (blocking.size() > 1 ? " still fail" : " still fails")
       << " and no instrument term of the library explains "
       << (blocking.size() > 1 ? "them" : "it")
       << ": check the field camera (frame rate, calibration, synchronisation) before reading any "
          "physics into the "
          "residual.";
  // What is left: a residual well above the noise after selection points outside the library.
  // Then the nonparametric dCm(alpha) correction (discrepancy.hpp) on the data as corrected by
  // the selected instrument terms; it is reported only when it predicts held-out throws better.
  bool disc_wins = false;
  DiscrepancyResult disc;
  if (cur_fit.rms_normalised > kUnexplained && o.discrepancy) {
    DiscrepancyOptions dopt;
    dopt.start = cur_fit.releases;
    dopt.threads = o.threads;
    dopt.cv_folds = o.cv_folds;
    dopt.tape_sigma_m = o.tape_sigma_m;
    try {
      disc = fit_discrepancy(sf, cur_model, dopt);
      disc_wins = disc.wins && disc.status != Status::kFailed;
    } catch (const std::exception& e) {
      disc.message = e.what();
    }
    if (disc_wins) j["discrepancy"] = json::parse(discrepancy_json(disc));
  }
  if (cur_fit.rms_normalised > kUnexplained) {
    ex << " A residual remains (normalised RMS " << cur_fit.rms_normalised << " > " << kUnexplained
       << "): an effect outside the candidate library may be present.";
    if (disc_wins)
      ex << " A smooth correction of the moment coefficient over alpha, fitted by the same "
            "trajectory matching, "
            "predicts held-out throws better (cross-validated RMS "
         << detail::fmt_g(disc.library_cv_rmse_m, 4) << " m -> " << detail::fmt_g(disc.cv_rmse_m, 4)
         << " m): " << discrepancy_words(disc)
         << (o.report_dir.empty() ? "." : "; the corrected table is corrected_aero.csv.");
    else
      ex << (o.discrepancy ? " The nonparametric dCm(alpha) correction does not predict held-out "
                             "throws better."
                           : "")
         << " See the residual figures and the evidence table (correlation of the residual force "
            "and moment with "
            "each term's signature).";
  }
  out.explanation = ex.str();
  out.status = current.empty() && nom.rms_normalised <= kUnexplained && failed.empty()
                   ? AnalysisStatus::kNothingMissing
                   : (!current.empty() && cur_fit.rms_normalised <= kUnexplained && blocking.empty()
                          ? AnalysisStatus::kExplained
                          : AnalysisStatus::kUnexplained);
  out.message =
      std::string(to_string(out.status)) + ": " +
      (current.empty() ? std::string("nothing selected") : "selected " + join(current, " + "));
  j["status"] = to_string(out.status);
  j["explanation"] = out.explanation;

  // Per-throw before/after.
  json pt = json::array();
  for (size_t i = 0; i < base_err_r.size(); ++i)
    pt.push_back({{"throw_id", base_err_r[i].id},
                  {"tape_m", base_err_r[i].distance_tape_m},
                  {"baseline_distance_m", base_err_r[i].distance_sim_m},
                  {"final_distance_m", fin_err[i].distance_sim_m},
                  {"baseline_error_pct", base_err_r[i].distance_error_pct},
                  {"final_error_pct", fin_err[i].distance_error_pct},
                  {"baseline_rmse_m", base_err_r[i].rmse_pos_m},
                  {"final_rmse_m", fin_err[i].rmse_pos_m},
                  {"baseline_phi_rmse_deg", rad_to_deg(base_err_r[i].rmse_phi_rad)},
                  {"final_phi_rmse_deg", rad_to_deg(fin_err[i].rmse_phi_rad)}});
  j["throws"] = pt;
  out.json = j.dump(2);

  // 8. Report folder: JSON, CSVs for the plotting layer, Markdown.
  if (!o.report_dir.empty()) {
    ensure_dir(o.report_dir);
    write_file_atomic(o.report_dir + "/analysis.json", out.json + "\n");
    if (disc_wins)
      write_file_atomic(o.report_dir + "/corrected_aero.csv",
                        corrected_aero_csv(corrected_table(cur_model.aero, disc), disc));
    std::ostringstream per;
    per << "throw_id,tape_m,baseline_distance_m,final_distance_m,baseline_error_pct,final_error_"
           "pct,"
           "baseline_rmse_m,final_rmse_m,baseline_phi_rmse_deg,final_phi_rmse_deg\n";
    for (auto& r : pt)
      per << r["throw_id"].get<int>() << "," << format_double(r["tape_m"]) << ","
          << format_double(r["baseline_distance_m"]) << "," << format_double(r["final_distance_m"])
          << "," << format_double(r["baseline_error_pct"]) << ","
          << format_double(r["final_error_pct"]) << "," << format_double(r["baseline_rmse_m"])
          << "," << format_double(r["final_rmse_m"]) << ","
          << format_double(r["baseline_phi_rmse_deg"]) << ","
          << format_double(r["final_phi_rmse_deg"]) << "\n";
    write_file_atomic(o.report_dir + "/throws_before_after.csv", per.str());
    std::ostringstream rs;
    rs << "throw_id,t_s,dx_m,dy_m,dphi_deg,alpha_deg,phidot_rad_s,V_mps,residual_moment_Nm,"
          "residual_along_track_accel_mps2\n";
    for (size_t k = 0; k < series.t.size(); ++k)
      rs << series.id[k] << "," << format_double(series.t[k]) << "," << format_double(series.dx[k])
         << "," << format_double(series.dy[k]) << "," << format_double(rad_to_deg(series.dphi[k]))
         << "," << format_double(rad_to_deg(series.alpha[k])) << ","
         << format_double(series.phidot[k]) << "," << format_double(series.V[k]) << ","
         << format_double(series.m_res[k]) << "," << format_double(series.a_t[k]) << "\n";
    write_file_atomic(o.report_dir + "/residuals_nominal.csv", rs.str());
    // Fig. 3 overlay of the throw closest to the median baseline error.
    size_t rep = 0;
    {
      std::vector<double> e;
      for (auto& b : base_err_r) e.push_back(std::fabs(b.distance_error_pct));
      const double med = median(e);
      for (size_t i = 0; i < e.size(); ++i)
        if (std::fabs(e[i] - med) < std::fabs(e[rep] - med)) rep = i;
    }
    const FitThrow& t = sf.fit_throws[rep];
    const auto am = track_alpha_rad(t.flight);
    std::ostringstream f3;
    f3 << "throw_id,t_s,x_meas_m,y_meas_m,phi_meas_deg,alpha_meas_deg,x_nominal_m,y_nominal_m,"
          "alpha_nominal_deg,"
          "x_final_m,y_final_m,alpha_final_deg\n";
    for (size_t k = 0; k < t.flight.size(); ++k) {
      const auto& A = base_pred_r[rep].sim.samples;
      const auto& B = fin_pred[rep].sim.samples;
      f3 << t.id << "," << format_double(t.flight.t_s[k]) << "," << format_double(t.flight.x_m[k])
         << "," << format_double(t.flight.y_m[k]) << ","
         << format_double(rad_to_deg(t.flight.phi_rad[k])) << ","
         << format_double(rad_to_deg(am[k])) << "," << format_double(A(k, kColX)) << ","
         << format_double(A(k, kColY)) << "," << format_double(rad_to_deg(A(k, kColAlpha))) << ","
         << format_double(B(k, kColX)) << "," << format_double(B(k, kColY)) << ","
         << format_double(rad_to_deg(B(k, kColAlpha))) << "\n";
    }
    write_file_atomic(o.report_dir + "/fig3_overlay.csv", f3.str());
    std::ostringstream md;
    md.precision(4);
    md << "# Closed-loop analysis of `" << dir << "`\n\n## Finding\n\n"
       << out.explanation << "\n\n"
       << "Selected: " << (current.empty() ? std::string("nothing") : join(current, " + "))
       << "\n\n## Data checks (before any modelling)\n\n| check | value | expected | tolerance | "
          "verdict |\n|---|---|---|---|---|\n";
    for (auto& c : checks)
      md << "| " << c.name << " | " << detail::fmt_g(c.value, 6) << " | "
         << detail::fmt_g(c.expected, 6) << " | " << detail::fmt_g(c.tolerance, 3) << " | "
         << c.verdict << " |\n";
    md << "\n## Before and after (predictions from the release-camera estimates)\n\n"
       << "| metric | baseline (simulation A) | final |\n|---|---|---|\n"
       << "| median distance error [%] | " << base_m_r.median_abs_distance_error_pct << " | "
       << fin_m.median_abs_distance_error_pct << " |\n"
       << "| max distance error [%] | " << base_m_r.max_abs_distance_error_pct << " | "
       << fin_m.max_abs_distance_error_pct << " |\n"
       << "| throws within 5 % | " << base_m_r.within_5pct_fraction << " | "
       << fin_m.within_5pct_fraction << " |\n"
       << "| trajectory RMSE [m] | " << base_m_r.trajectory_rmse_m << " | "
       << fin_m.trajectory_rmse_m << " |\n"
       << "| phi RMSE [deg] | " << base_m_r.phi_rmse_deg << " | " << fin_m.phi_rmse_deg << " |\n"
       << "| apex error [m] | " << base_m_r.apex_error_m << " | " << fin_m.apex_error_m << " |\n\n"
       << "## Candidate ranking\n\n| model | kind | params | delta BIC | RMS change [%] | distance "
          "shift [cm] | CV RMSE [m] | verdict |\n|---|---|---|---|---|---|---|---|\n";
    for (auto& c : cj) {
      std::string p;
      for (auto it = c["params"].begin(); it != c["params"].end(); ++it)
        p +=
            (p.empty() ? "" : ", ") + it.key() + " = " + detail::fmt_g(it.value().get<double>(), 4);
      md << "| " << c["effect"].get<std::string>() << " | " << c["kind"].get<std::string>() << " | "
         << p << " | " << detail::fmt_g(c["delta_bic"].get<double>(), 5) << " | "
         << detail::fmt_g(-c["rms_reduction_pct"].get<double>(), 3) << " | "
         << detail::fmt_g(100 * c["distance_shift_m"].get<double>(), 3) << " | "
         << (c["cv_rmse_m"].is_null() ? std::string("-")
                                      : detail::fmt_g(c["cv_rmse_m"].get<double>(), 4))
         << " | "
         << (c["accepted"].get<bool>() ? std::string("**selected**")
                                       : c["reason"].get<std::string>())
         << " |\n";
    }
    md << "\nNominal cross-validated RMSE: " << cv_nom << " m. Noise: flight camera "
       << s.noise.pos_m * 1000 << " mm, " << rad_to_deg(s.noise.phi_rad)
       << " deg (estimated from the tracks).\n\n## Per throw\n\n"
       << "| throw | tape [m] | sim A [m] | final [m] | error A [%] | error final [%] | RMSE A [m] "
          "| RMSE final [m] |\n|---|---|---|---|---|---|---|---|\n";
    for (auto& r : pt)
      md << "| " << r["throw_id"].get<int>() << " | " << r["tape_m"].get<double>() << " | "
         << r["baseline_distance_m"].get<double>() << " | " << r["final_distance_m"].get<double>()
         << " | " << r["baseline_error_pct"].get<double>() << " | "
         << r["final_error_pct"].get<double>() << " | " << r["baseline_rmse_m"].get<double>()
         << " | " << r["final_rmse_m"].get<double>() << " |\n";
    md << "\n## Figures\n\nDrawn by the Python plotting layer from the CSVs in this folder "
          "(`python -m turbojav.plotting analysis "
       << o.report_dir
       << "`):\n\n"
          "![residuals vs time](residuals_vs_time.png)\n\n![residual "
          "moment](residual_moment.png)\n\n"
          "![Fig. 3 overlay](fig3_overlay.png)\n";
    write_file_atomic(o.report_dir + "/report.md", md.str());
  }
  return out;
}

}  // namespace turbojav

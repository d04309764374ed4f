// Analyze, selection pass: the candidate terms (physical effects and instrument terms), their
// plausible ranges, the candidate fits with leave-throws-out cross-validation, forward
// selection by BIC and the choice along the nested path.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "analyze_detail.hpp"
#include "analyze_passes.hpp"

namespace turbojav::detail {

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
std::string term_kind(const std::string& name) {
  return is_instrument_name(name) ? "instrument" : "physics";
}

namespace {

std::vector<EffectSpec> specs(const std::vector<std::string>& names) {
  std::vector<EffectSpec> s;
  for (auto& n : names) s.push_back({n, {}});
  return s;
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

}  // namespace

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

std::vector<std::string> failing_checks(const std::vector<DataCheck>& cs) {
  std::vector<std::string> f;
  for (auto& c : cs)
    if (c.verdict == "fail") f.push_back(c.name);
  return f;
}

namespace {
bool is_camera_comparison(const std::string& name) { return name.rfind("cameras_", 0) == 0; }
}  // namespace

bool release_camera_suspect(const std::vector<DataCheck>& cs) {
  bool cameras_fail = false, free_fall_ok = false, tape_ok = false;
  for (auto& c : cs) {
    if (is_camera_comparison(c.name) && c.verdict == "fail") cameras_fail = true;
    if (c.name == "free_fall_g_mps2") free_fall_ok = c.verdict == "ok";
    if (c.name == "tape_vs_track_ratio") tape_ok = c.verdict == "ok";
  }
  return cameras_fail && free_fall_ok && tape_ok;
}

std::vector<std::string> blocking_checks(const std::vector<DataCheck>& cs, bool release_loosened) {
  std::vector<std::string> f;
  for (auto& n : failing_checks(cs))
    if (!(release_loosened && is_camera_comparison(n))) f.push_back(n);
  return f;
}

Study with_release_priors_loosened(const Study& s) {
  Study k = s;
  for (auto& t : k.fit_throws)
    for (int c : {0, 3, 4})  // V0, phidot0, y0 (theta0 and phi0 are angles: no rate or scale)
      t.prior_std[c] *= kReleasedPriorFactor;
  return k;
}

namespace {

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
  // The release camera is suspect (release_camera_suspect()): a held-out throw is predicted from
  // a release fitted to its own field track under the fold's model (the tape left out of that
  // fit), not from the release camera's estimate. The CV then still scores the global terms,
  // with each throw's release as a nuisance refitted on held-out data.
  bool releases_from_field = false;

  Release held_out_release(const FlightModel& m, const FieldInstrument& ins,
                           const FitThrow& t) const {
    if (!releases_from_field) return t.prior;
    FitProblem p;
    p.base_model = m;
    p.env = s.env;
    p.noise = s.noise;
    p.tape_sigma_m = kTapeLeftOut_m;
    p.throws = {t};
    if (!ins.neutral()) p.throws[0].flight = corrected_track(t.flight, ins);
    p.start = {t.prior};
    FitOptions fo2 = fo;
    fo2.verbose = false;
    fo2.threads = 1;
    try {
      return fit(p, fo2).releases.at(0);
    } catch (const std::exception&) {
      return t.prior;  // a failed refit: the camera's estimate, as without the suspicion
    }
  }
  static constexpr double kTapeLeftOut_m = 1e3;  // a tape sigma that gives the tape no weight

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
          const ThrowPrediction pr =
              predict_throw(sim, m, s.env, held_out_release(m, ins, t), t.flight, fo.rtol);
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
          const ThrowPrediction pr =
              predict_throw(sim, m, s.env, held_out_release(m, ins, t), at, fo.rtol);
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

FitOptions candidate_fit_options(const AnalyzeOptions& o) {
  FitOptions fo;
  fo.rtol = o.rtol;
  fo.ftol = 1e-5;  // chi^2 to ~1e-5 relative: BIC differences that matter are >> 1
  fo.threads = o.threads;
  fo.verbose = false;
  return fo;
}

// Fit one candidate (r.effects: the current model's terms + the new one) and apply the
// acceptance tests against the current model; r.reason says why a candidate is not eligible.
void evaluate_candidate(const Runner& run, const Study& s, const AnalyzeOptions& o,
                        const FitResult& cur_fit, const FlightModel& cur_model,
                        const std::vector<std::string>& blocking, CandidateResult& r) {
  const auto& join = join_names;
  const auto t_start = std::chrono::steady_clock::now();
  try {
    r.fit = run.run(r.effects, &cur_fit);
  } catch (const std::exception& e) {
    r.reason = std::string("fit failed: ") + e.what();
    r.delta_bic = std::numeric_limits<double>::infinity();
    r.fit.bic = std::numeric_limits<double>::infinity();
    return;
  }
  r.delta_bic = r.fit.bic - cur_fit.bic;
  r.rms_reduction = (cur_fit.rms_normalised - r.fit.rms_normalised) / cur_fit.rms_normalised;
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
    // A negative reduction is a rise: "+0.06 %", not "--0.06 %".
    r.reason = "too small to matter: RMS residual " + std::string(r.rms_reduction < 0 ? "+" : "-") +
               detail::fmt_g(100 * std::abs(r.rms_reduction), 2) + " % (need > " +
               detail::fmt_g(100 * o.min_rms_reduction, 2) + " %), distances move " +
               detail::fmt_g(100 * r.distance_shift_m, 2) + " cm (need > " +
               detail::fmt_g(100 * o.min_distance_shift_m, 2) + " cm)";
  else if (!r.plausible)
    r.reason = implausible;
  else if (!blocking.empty() && r.kind() == "physics") {
    // A physical term is accepted only with instrument terms that make the data pass.
    const std::vector<std::string> still =
        blocking_checks(run_data_checks(corrected_study(s, instrument_of(r.effects, r.fit)), o),
                        run.releases_from_field);
    if (still.empty())
      r.accepted = true;
    else
      r.reason = "not accepted while the data check" + std::string(still.size() > 1 ? "s " : " ") +
                 join(still, ", ") + (still.size() > 1 ? " fail" : " fails") +
                 " (an instrument fault explains the same residual first)";
  } else {
    r.accepted = true;  // eligible for this step
  }
  if (o.verbose)
    std::cerr
        << "    delta BIC " << detail::fmt_g(r.delta_bic, 5) << ", RMS "
        << detail::fmt_g(r.fit.rms_normalised, 4) << ", " << r.fit.iterations << " iterations, "
        << r.fit.n_simulations << " simulations, "
        << detail::fmt_g(
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(), 3)
        << " s\n";
}

// One model on the forward-selection path (path[0]: the nominal model).
struct PathStep {
  std::vector<std::string> effects;
  FitResult fit;
  double cv = 0, cv_tape = 0;
  std::vector<double> jack;
  size_t cand = 0;  // index in the list of every candidate tried
};

// The winner of one round: the accepted candidate with the lowest BIC (-1 if none); the other
// accepted ones are rejected in its favour. `keep`: the terms strongly supported this round,
// the ones worth trying at the next.
int pick_round_winner(std::vector<CandidateResult>& tried, const AnalyzeOptions& o,
                      std::vector<std::string>& keep) {
  const auto& join = join_names;
  int best = -1;
  for (size_t i = 0; i < tried.size(); ++i)
    if (tried[i].accepted && (best < 0 || tried[i].fit.bic < tried[best].fit.bic))
      best = static_cast<int>(i);
  for (size_t i = 0; i < tried.size(); ++i) {
    if (tried[i].accepted && static_cast<int>(i) != best) {
      tried[i].accepted = false;
      tried[i].reason = "supported, but " + join(tried[best].effects, " + ") +
                        " explains the data better (BIC " + detail::fmt_g(tried[best].fit.bic, 7) +
                        " vs " + detail::fmt_g(tried[i].fit.bic, 7) + ")";
    }
    // Only terms strongly supported at this step are worth trying at the next.
    if (static_cast<int>(i) != best && tried[i].delta_bic < -o.bic_threshold)
      keep.push_back(tried[i].effects.back());
  }
  return best;
}

// 4. Forward selection by BIC: each step adds the strongly supported, practically significant,
// plausible term with the lowest BIC. Cross-validation then chooses along that nested path
// (not per step: interacting effects, e.g. a head wind together with missing damping, can make
// the first correct term alone predict worse until its partner is added).
void forward_selection(Runner& run, const Study& s, const AnalyzeOptions& o,
                       const std::vector<std::string>& cands, std::vector<std::string> blocking,
                       bool release_loosened, std::vector<CandidateResult>& all,
                       std::vector<PathStep>& path) {
  const auto& join = join_names;
  std::vector<std::string> pool = cands;
  for (int round = 0; round < o.max_effects && !pool.empty(); ++round) {
    const PathStep& cur = path.back();
    const FlightModel cur_model = model_of(s, cur.effects, cur.fit);
    run.warm = cur.fit.releases;
    std::vector<CandidateResult> tried;
    for (size_t c = 0; c < pool.size(); ++c) {
      CandidateResult r;
      r.effects = cur.effects;
      r.effects.push_back(pool[c]);
      analyze_say(o, "fitting " + join(r.effects, " + ") + " (" + std::to_string(c + 1) + "/" +
                         std::to_string(pool.size()) + ")");
      evaluate_candidate(run, s, o, cur.fit, cur_model, blocking, r);
      tried.push_back(r);
    }
    std::vector<std::string> keep;
    const int best = pick_round_winner(tried, o, keep);
    for (auto& t : tried) all.push_back(t);
    if (best < 0) break;
    path.push_back(
        {tried[best].effects, tried[best].fit, 0, 0, {}, all.size() - tried.size() + best});
    if (!blocking.empty())  // re-check the data as the step's instrument terms correct it
      blocking = blocking_checks(
          run_data_checks(corrected_study(s, instrument_of(tried[best].effects, tried[best].fit)),
                          o),
          release_loosened);
    pool = keep;
  }
}

constexpr double kCvTie = 0.002;
constexpr double kTapeWorse = 0.10;  // held-out tape RMS error more than 10 % above the nominal's

// Cross-validate the nested path (path[0] carries the nominal CV); per step whether its held-out
// landing distances conflict with the tape.
std::vector<char> cross_validate_path(Runner& run, const AnalyzeOptions& o, double cv_tape_nom,
                                      std::vector<PathStep>& path,
                                      std::vector<CandidateResult>& all) {
  std::vector<char> tape_conflict(path.size(), 0);
  for (size_t k = 1; k < path.size(); ++k) {
    analyze_say(o, "cross-validating " + join_names(path[k].effects, " + ") + " (" +
                       std::to_string(o.cv_folds) + " folds)");
    run.warm = path[k].fit.releases;
    path[k].cv = run.cv(path[k].effects, &path[k].fit, &path[k].jack, &path[k].cv_tape);
    all[path[k].cand].cv_rmse_m = path[k].cv;
    all[path[k].cand].cv_tape_rmse_m = path[k].cv_tape;
    all[path[k].cand].jackknife_std = path[k].jack;
    tape_conflict[k] = path[k].cv_tape > cv_tape_nom * (1 + kTapeWorse);
  }
  return tape_conflict;
}

// The simplest model within 0.2 % of the best CV RMSE, among the models whose held-out landing
// distances agree with the tape no worse than the nominal model's (the tape is a separate
// instrument: a model the tracks like and the tape does not is not accepted silently).
size_t choose_on_path(const std::vector<PathStep>& path, const std::vector<char>& tape_conflict) {
  double cv_min = path[0].cv;
  for (size_t k = 0; k < path.size(); ++k)
    if (!tape_conflict[k]) cv_min = std::min(cv_min, path[k].cv);
  size_t chosen = 0;
  while (chosen < path.size() && (tape_conflict[chosen] || path[chosen].cv > cv_min * (1 + kCvTie)))
    ++chosen;
  return chosen;
}

// The verdict on each step of the path against the chosen one; returns the index in `all` of
// the first step rejected for the tape (-1 if none: the words quote it).
int label_path(const std::vector<PathStep>& path, size_t chosen,
               const std::vector<char>& tape_conflict, double cv_tape_nom,
               std::vector<CandidateResult>& all) {
  int tape_conflict_first = -1;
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
        if (tape_conflict_first < 0) tape_conflict_first = static_cast<int>(path[k].cand);
      } else {
        c.reason = "on the selection path, but held-out throws are not predicted better: CV RMSE " +
                   detail::fmt_g(path[k].cv, 4) + " m vs " + detail::fmt_g(path[chosen].cv, 4) +
                   " m";
      }
    }
  }
  return tape_conflict_first;
}

}  // namespace

NominalFitPass nominal_fit_pass(const Study& s, const AnalyzeOptions& o, bool releases_from_field) {
  Runner run{s, o, candidate_fit_options(o), {}};
  run.releases_from_field = releases_from_field;
  NominalFitPass nom;
  nom.fit = run.run({});
  run.warm = nom.fit.releases;
  analyze_say(o, "nominal fit: normalised RMS residual " + fmt_g(nom.fit.rms_normalised) +
                     " (1 = camera noise " + fmt_g(s.noise.pos_m * 1000, 3) + " mm, " +
                     fmt_g(rad_to_deg(s.noise.phi_rad), 3) + " deg)");
  nom.cv_rmse_m = run.cv({}, nullptr, nullptr, &nom.cv_tape_rmse_m);
  return nom;
}

SelectionPass selection_pass(const Study& s, const AnalyzeOptions& o,
                             const std::vector<std::string>& cands,
                             const std::vector<DataCheck>& checks, const NominalFitPass& nominal,
                             bool release_loosened) {
  Runner run{s, o, candidate_fit_options(o), nominal.fit.releases};
  run.releases_from_field = release_loosened;
  const double cv_tape_nom = nominal.cv_tape_rmse_m;
  std::vector<CandidateResult> all;
  std::vector<PathStep> path{{{}, nominal.fit, nominal.cv_rmse_m, cv_tape_nom, {}, 0}};
  forward_selection(run, s, o, cands, blocking_checks(checks, release_loosened), release_loosened,
                    all, path);
  const std::vector<char> tape_conflict = cross_validate_path(run, o, cv_tape_nom, path, all);
  const size_t chosen = choose_on_path(path, tape_conflict);
  const int tape_conflict_first = label_path(path, chosen, tape_conflict, cv_tape_nom, all);
  SelectionPass out;
  out.candidates = all;
  out.selected = path[chosen].effects;
  out.fit = path[chosen].fit;
  out.cv_rmse_m = path[chosen].cv;
  out.cv_tape_rmse_m = path[chosen].cv_tape;
  out.jackknife_std = path[chosen].jack;
  for (size_t k = 1; k <= chosen; ++k) out.step_candidate.push_back(static_cast<int>(path[k].cand));
  out.tape_conflict_candidate = tape_conflict_first;
  return out;
}

}  // namespace turbojav::detail

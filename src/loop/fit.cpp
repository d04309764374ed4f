// Levenberg-Marquardt trajectory matching with per-throw nuisance releases (block-arrow
// normal equations, Schur complement on the shared effect parameters).
#include "turbojav/fit.hpp"

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <iostream>
#include <numeric>
#include <sstream>

#include "integrate/variational_dopri5.hpp"
#include "loop/sample_weights.hpp"
#include "turbojav/parallel.hpp"
#include "turbojav/release.hpp"

namespace turbojav {
namespace {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Nuis = ReleaseVector;  // release.hpp: one packing of the release

// Forward-difference steps: small against every prior sigma, large against CVODE noise.
const Nuis kNuisStep = (Nuis() << 1e-4, 1e-5, 1e-5, 1e-4, 1e-5).finished();

struct Workspace {
  Simulator sim;
  detail::VariationalDopri5 var;
};

// Unweighted outputs (x, y, phi per sample, then the distance) and their Jacobian from a
// variational run; false if it did not land or stopped before the last sample.
bool outputs_of(const detail::VariationalResult& v, int ns, Vec* out, Mat& J) {
  if (!v.landed || v.states.rows() != ns || !std::isfinite(v.distance_m)) return false;
  const Eigen::Index np = v.sens.cols();
  J.resize(3 * ns + 1, np);
  if (out) out->resize(3 * ns + 1);
  for (int k = 0; k < ns; ++k) {
    J.row(3 * k) = v.sens.row(6 * k + kX);
    J.row(3 * k + 1) = v.sens.row(6 * k + kY);
    J.row(3 * k + 2) = v.sens.row(6 * k + kPhi);
    if (out) {
      (*out)[3 * k] = v.states(k, kX);
      (*out)[3 * k + 1] = v.states(k, kY);
      (*out)[3 * k + 2] = v.states(k, kPhi);
    }
  }
  J.row(3 * ns) = v.ddistance_dp;
  if (out) (*out)[3 * ns] = v.distance_m;
  return true;
}

}  // namespace

FitThrow make_fit_throw(int id, const ReleaseEstimate& e, const Track& flight, double tape_m) {
  FitThrow t;
  t.id = id;
  t.prior = e.release;
  // Floors keep the prior proper when an estimate reports a (near) zero sigma.
  t.prior_std = {std::max(e.V0_mps_std, 1e-3), std::max(e.theta0_rad_std, 1e-5),
                 std::max(e.phi0_rad_std, 1e-5), std::max(e.phidot0_rad_s_std, 1e-3),
                 std::max(e.y0_m_std, 1e-4)};
  t.flight = flight;
  t.tape_m = tape_m;
  return t;
}

std::string instrument_param_name(const std::string& name) {
  if (name == "field_time_scale" || name == "field_pos_scale") return "scale";
  if (name == "field_time_offset") return "offset_s";
  throw InvalidInput("instrument term '" + name +
                     "' is unknown, need field_time_scale, field_pos_scale or field_time_offset");
}

double instrument_neutral(const std::string& name) {
  return instrument_param_name(name) == "scale" ? 1.0 : 0.0;
}

FieldInstrument field_instrument(const std::vector<std::string>& names,
                                 const std::vector<double>& params) {
  detail::require(names.size() == params.size(), "field_instrument parameter count",
                  static_cast<double>(params.size()), "== " + std::to_string(names.size()));
  FieldInstrument f;
  for (size_t i = 0; i < names.size(); ++i) {
    (void)instrument_param_name(names[i]);
    if (names[i] == "field_time_scale")
      f.time_scale = params[i];
    else if (names[i] == "field_pos_scale")
      f.pos_scale = params[i];
    else
      f.time_offset_s = params[i];
  }
  detail::require(std::isfinite(f.time_scale) && f.time_scale > 0, "field_time_scale.scale",
                  f.time_scale, "> 0");
  detail::require(std::isfinite(f.pos_scale) && f.pos_scale > 0, "field_pos_scale.scale",
                  f.pos_scale, "> 0");
  detail::require(std::isfinite(f.time_offset_s), "field_time_offset.offset_s", f.time_offset_s,
                  "finite");
  return f;
}

Track corrected_track(const Track& in, const FieldInstrument& ins) {
  Track out;
  out.source = in.source;
  for (size_t k = 0; k < in.size(); ++k) {
    const double t = ins.true_time_s(in.t_s[k]);
    if (t < 0.0) continue;
    out.t_s.push_back(t);
    out.x_m.push_back(in.x_m[k] / ins.pos_scale);
    out.y_m.push_back(in.y_m[k] / ins.pos_scale);
    out.phi_rad.push_back(in.phi_rad[k]);
  }
  return out;
}

void FitProblem::validate() const {
  detail::require(!throws.empty(), "FitProblem::throws size", 0, ">= 1");
  detail::require(std::isfinite(noise.pos_m) && noise.pos_m > 0, "FitProblem::noise.pos_m",
                  noise.pos_m, "> 0");
  detail::require(std::isfinite(noise.phi_rad) && noise.phi_rad > 0, "FitProblem::noise.phi_rad",
                  noise.phi_rad, "> 0");
  detail::require(std::isfinite(tape_sigma_m) && tape_sigma_m > 0, "FitProblem::tape_sigma_m",
                  tape_sigma_m, "> 0");
  for (auto& t : throws) {
    detail::require(t.flight.size() >= 3,
                    "FitProblem throw " + std::to_string(t.id) + " flight samples",
                    static_cast<double>(t.flight.size()), ">= 3");
    for (double s : t.prior_std)
      detail::require(std::isfinite(s) && s > 0,
                      "FitProblem throw " + std::to_string(t.id) + " prior_std", s, "> 0");
  }
  size_t n_params = 0;
  for (auto& e : effects) n_params += make_effect(e)->params().size();
  for (size_t k = 0; k < penalties.size(); ++k) {
    const FitPenalty& q = penalties[k];
    const std::string f = "FitProblem::penalties[" + std::to_string(k) + "]";
    detail::require(std::isfinite(q.lambda) && q.lambda >= 0, f + ".lambda", q.lambda, ">= 0");
    detail::require(q.first >= 0 && q.first + q.rows.cols() <= static_cast<Eigen::Index>(n_params),
                    f + ".first", q.first,
                    "first + R.cols() <= " + std::to_string(n_params) + " fitted parameters");
    detail::require(q.rows.allFinite(), f + ".rows", 0, "finite entries");
  }
  for (size_t i = 0; i < instruments.size(); ++i) {
    (void)instrument_param_name(instruments[i].name);
    detail::require(instruments[i].initial.size() <= 1,
                    "FitProblem::instruments[" + std::to_string(i) + "] initial size",
                    static_cast<double>(instruments[i].initial.size()), "0 or 1");
    for (size_t j = 0; j < i; ++j)
      if (instruments[j].name == instruments[i].name)
        throw InvalidInput("FitProblem::instruments: '" + instruments[i].name + "' given twice");
  }
  detail::require(start.empty() || start.size() == throws.size(), "FitProblem::start size",
                  static_cast<double>(start.size()), "0 or the number of throws");
}

void FitOptions::validate() const {
  detail::require(max_iterations >= 0, "FitOptions::max_iterations", max_iterations, ">= 0");
  detail::require(rtol > 0 && rtol < 1e-3, "FitOptions::rtol", rtol, "0 < rtol < 1e-3");
  detail::require(ftol > 0, "FitOptions::ftol", ftol, "> 0");
}

ThrowJacobian throw_jacobian(const FlightModel& model, const Environment& env,
                             const Release& release, const std::vector<double>& sample_times_s,
                             const std::vector<int>& fitted_effects, double rtol) {
  detail::require(std::isfinite(rtol) && rtol > 0 && rtol < 1e-3, "throw_jacobian rtol", rtol,
                  "0 < rtol < 1e-3");
  SimOptions so;
  so.rtol = so.atol = rtol;
  detail::VariationalParams vp;
  vp.effects = fitted_effects;
  detail::VariationalDopri5 var;
  const detail::VariationalResult& v = var.run(model, env, release, sample_times_s, vp, so);
  ThrowJacobian tj;
  if (!outputs_of(v, static_cast<int>(sample_times_s.size()), &tj.outputs, tj.jacobian))
    throw SolverError(
        "throw_jacobian: the flight did not land before t_max_s or the last sample time", -1,
        v.flight_time_s);
  tj.n_steps = v.n_steps;
  tj.n_rhs = v.n_rhs;
  return tj;
}

namespace {

// The trajectory-matching problem as fit() iterates it: the parameter layout (effect
// parameters, then one per instrument term), the release priors, the per-sample weights, the
// penalty form, one workspace per thread and the simulation counters; residuals and Jacobians
// of one throw at given parameters.
struct Matcher {
  const FitProblem& pb;
  const FitOptions& opt;
  int nt = 0, threads = 0;
  std::vector<Workspace> ws;
  int Pe = 0, P = 0, Pi = 0;  // effect parameters, all, instruments'
  std::vector<std::string> ins_names;
  std::vector<Nuis> mu, sig;  // release priors and their sigmas
  Mat Q;                      // penalties as one P x P form Q = sum lambda R^T R
  bool penalised = false;
  std::vector<detail::SampleWeights> sw;
  std::vector<int> fitted;  // indices of the fitted effects in the model's effect list
  std::atomic<long> nsim{0}, nvar{0}, nfallback{0};

  // Sets up the layout; g: the start of the shared parameters, param_names their names, n the
  // start of the releases.
  Matcher(const FitProblem& problem, const FitOptions& options, Vec& g,
          std::vector<std::string>& param_names, std::vector<Nuis>& n)
      : pb(problem), opt(options) {
    nt = static_cast<int>(pb.throws.size());
    threads = std::min(resolve_threads(opt.threads), nt);
    ws = std::vector<Workspace>(threads);
    for (auto& e : pb.effects) {
      const EffectPtr proto = make_effect(e);
      for (auto& nm : proto->param_names()) param_names.push_back(proto->name() + "." + nm);
      const auto p = proto->params();
      const Eigen::Index old = g.size();
      g.conservativeResize(old + static_cast<Eigen::Index>(p.size()));
      for (size_t i = 0; i < p.size(); ++i) g[old + static_cast<Eigen::Index>(i)] = p[i];
    }
    Pe = static_cast<int>(g.size());
    for (auto& e : pb.instruments) {
      ins_names.push_back(e.name);
      param_names.push_back(e.name + "." + instrument_param_name(e.name));
      g.conservativeResize(g.size() + 1);
      g[g.size() - 1] = e.initial.empty() ? instrument_neutral(e.name) : e.initial[0];
    }
    P = static_cast<int>(g.size());
    Pi = P - Pe;
    n.resize(nt);
    mu.resize(nt);
    sig.resize(nt);
    for (int i = 0; i < nt; ++i) {
      mu[i] = release_vector(pb.throws[i].prior);
      n[i] = pb.start.size() == pb.throws.size() ? release_vector(pb.start[i]) : mu[i];
      for (int j = 0; j < 5; ++j) sig[i][j] = pb.throws[i].prior_std[j];
    }
    Q = Mat::Zero(P, P);
    for (const FitPenalty& q : pb.penalties) {
      const Eigen::Index c = q.rows.cols();
      Q.block(q.first, q.first, c, c) += q.lambda * q.rows.transpose() * q.rows;
    }
    penalised = !pb.penalties.empty();
    // Per-sample weights (sample_weights.hpp): the tracker's sigmas when the track has them,
    // else the pooled noise.
    for (const FitThrow& t : pb.throws) sw.emplace_back(t.flight, pb.noise);
    fitted.resize(pb.effects.size());
    std::iota(fitted.begin(), fitted.end(), static_cast<int>(pb.base_model.effects.size()));
  }

  FieldInstrument instrument_of(const Vec& gp) const {
    return field_instrument(ins_names, std::vector<double>(gp.data() + Pe, gp.data() + P));
  }

  // Samples the simulation is compared with: t_true of every frame; frames before the release
  // instant (t_true < 0, only with a time offset) are left out (zero residual rows).
  static std::vector<double> sample_times(const FitThrow& t, const FieldInstrument& ins, int& k0) {
    std::vector<double> tt;
    k0 = 0;
    for (size_t k = 0; k < t.flight.size(); ++k) {
      const double tk = ins.true_time_s(t.flight.t_s[k]);
      if (tk < 0.0) {
        ++k0;
        continue;
      }
      tt.push_back(tk);
    }
    return tt;
  }

  double penalty(const Vec& gp) const { return penalised ? gp.dot(Q * gp) : 0.0; }

  double prior_chi2(int i, const Nuis& ni) const {
    return pb.refine_release ? ((ni - mu[i]).cwiseQuotient(sig[i])).squaredNorm() : 0.0;
  }

  // Residual of throw i (flight samples then tape), whitened by the sample weights.
  bool residual(int w, int i, const Vec& gp, const Nuis& ni, Vec& r) {
    const FitThrow& t = pb.throws[i];
    const FlightModel m = model_with_effects(pb.base_model, pb.effects,
                                             std::vector<double>(gp.data(), gp.data() + gp.size()));
    const Release rel = release_from_vector(ni);
    try {
      rel.validate();
    } catch (const InvalidInput&) {
      return false;
    }
    const int ns = static_cast<int>(t.flight.size());
    r.resize(3 * ns + 1);
    if (Pi == 0) {
      ThrowPrediction p = predict_throw(ws[w].sim, m, pb.env, rel, t.flight, opt.rtol);
      ++nsim;
      const auto& s = p.sim.samples;
      if (s.rows() != ns || !std::isfinite(p.distance_m)) return false;
      for (int k = 0; k < ns; ++k)
        sw[i].apply(k, s(k, kColX) - t.flight.x_m[k], s(k, kColY) - t.flight.y_m[k],
                    s(k, kColPhi) - t.flight.phi_rad[k], r[3 * k], r[3 * k + 1], r[3 * k + 2]);
      r[3 * ns] = (p.distance_m - t.tape_m) / pb.tape_sigma_m;
      return true;
    }
    // Measurement model: simulation at t_true, positions times pos_scale (fit.hpp).
    FieldInstrument ins;
    try {
      ins = instrument_of(gp);
    } catch (const InvalidInput&) {
      return false;
    }
    int k0 = 0;
    Track at;
    at.t_s = sample_times(t, ins, k0);
    if (at.t_s.empty()) return false;
    ThrowPrediction p = predict_throw(ws[w].sim, m, pb.env, rel, at, opt.rtol);
    ++nsim;
    const auto& s = p.sim.samples;
    if (s.rows() != ns - k0 || !std::isfinite(p.distance_m)) return false;
    r.setZero();
    for (int k = k0; k < ns; ++k)
      sw[i].apply(k, ins.pos_scale * s(k - k0, kColX) - t.flight.x_m[k],
                  ins.pos_scale * s(k - k0, kColY) - t.flight.y_m[k],
                  s(k - k0, kColPhi) - t.flight.phi_rad[k], r[3 * k], r[3 * k + 1], r[3 * k + 2]);
    r[3 * ns] = (p.distance_m - t.tape_m) / pb.tape_sigma_m;
    return true;
  }

  // Jacobian of throw i at (g, ni) in residual units from one variational Dopri5 run (fitted
  // effects are appended to the base model's, so their indices follow its effects). Every
  // column is exact this way: the release enters through the initial state, every effect
  // parameter through the RHS. false (forward differences then) if the run fails.
  bool variational(int w, int i, const FlightModel& m, const Vec& g, const Nuis& ni, Mat& Ai,
                   Mat& Bi) {
    const FitThrow& t = pb.throws[i];
    SimOptions so;  // predict_throw()'s options: centre-of-mass landing, default limits
    so.rtol = so.atol = opt.rtol;
    detail::VariationalParams vp;
    vp.release = pb.refine_release;
    vp.effects = fitted;
    const int ns = static_cast<int>(t.flight.size());
    Mat J;
    Mat Jins;  // instrument columns (unweighted), 3 ns + 1 x Pi
    try {
      ++nvar;
      if (Pi == 0) {
        if (!outputs_of(ws[w].var.run(m, pb.env, release_from_vector(ni), t.flight.t_s, vp, so), ns,
                        nullptr, J))
          return false;
      } else if (!instrument_jacobian(w, t, m, g, ni, vp, so, J, Jins)) {
        return false;
      }
    } catch (const SolverError&) {
      return false;
    } catch (const InvalidInput&) {
      return false;
    }
    if (Pi > 0) {
      J.conservativeResize(Eigen::NoChange, J.cols() + Pi);
      J.rightCols(Pi) = Jins;
    }
    for (int k = 0; k < ns; ++k)
      sw[i].apply_rows(k, J.row(3 * k), J.row(3 * k + 1), J.row(3 * k + 2));
    J.row(3 * ns) /= pb.tape_sigma_m;
    const int nc = pb.refine_release ? 5 : 0;
    if (pb.refine_release) Ai = J.leftCols(5);
    Bi = J.rightCols(J.cols() - nc);
    return true;
  }

  // The variational Jacobian through the measurement model (instrument terms fitted): the
  // chain rule d(ps z(t_true))/dp = ps dz/dp for the flight's parameters; d/d time_scale =
  // ps z'(t_true) (-t_true / ts), d/d offset = ps z'(t_true) (-1 / ts), with z' the state
  // derivative at the frame; d/d pos_scale = z. J: flight columns, Jins: instrument columns.
  bool instrument_jacobian(int w, const FitThrow& t, const FlightModel& m, const Vec& g,
                           const Nuis& ni, const detail::VariationalParams& vp,
                           const SimOptions& so, Mat& J, Mat& Jins) {
    const int ns = static_cast<int>(t.flight.size());
    const FieldInstrument ins = instrument_of(g);
    int k0 = 0;
    const std::vector<double> tt = sample_times(t, ins, k0);
    if (tt.empty()) return false;
    const detail::VariationalResult& v =
        ws[w].var.run(m, pb.env, release_from_vector(ni), tt, vp, so);
    Mat Js;
    if (!outputs_of(v, ns - k0, nullptr, Js)) return false;
    J = Mat::Zero(3 * ns + 1, Js.cols());
    Jins = Mat::Zero(3 * ns + 1, Pi);
    for (int k = k0; k < ns; ++k) {
      const int q = k - k0;
      J.row(3 * k) = ins.pos_scale * Js.row(3 * q);
      J.row(3 * k + 1) = ins.pos_scale * Js.row(3 * q + 1);
      J.row(3 * k + 2) = Js.row(3 * q + 2);
      const double dz[3] = {ins.pos_scale * v.states(q, kVx), ins.pos_scale * v.states(q, kVy),
                            v.states(q, kPhidot)};
      for (int c = 0; c < Pi; ++c) {
        const std::string& nm = ins_names[c];
        for (int a = 0; a < 3; ++a) {
          double d = 0.0;
          if (nm == "field_time_scale")
            d = dz[a] * (-tt[q] / ins.time_scale);
          else if (nm == "field_time_offset")
            d = dz[a] * (-1.0 / ins.time_scale);
          else if (a < 2)
            d = v.states(q, a == 0 ? kX : kY);
          Jins(3 * k + a, c) = d;
        }
      }
    }
    J.row(3 * ns) = Js.row(3 * (ns - k0));
    return true;
  }

  // Total chi^2 (residuals, priors, penalty) at (gp, nn), every throw in parallel; rr and cc
  // get each throw's residuals and their chi^2. Infinite if a simulation failed.
  double evaluate_all(const Vec& gp, const std::vector<Nuis>& nn, std::vector<Vec>& rr,
                      std::vector<double>& cc) {
    std::vector<char> ok(nt, 1);
    parallel_for(nt, threads, [&](int w, int i) { ok[i] = residual(w, i, gp, nn[i], rr[i]); });
    double total = 0;
    for (int i = 0; i < nt; ++i) {
      if (!ok[i]) return std::numeric_limits<double>::infinity();
      cc[i] = rr[i].squaredNorm();
      total += cc[i] + prior_chi2(i, nn[i]);
    }
    return total + penalty(gp);
  }

  // Forward-difference Jacobian of throw i at (g, n[i]) with residuals r[i].
  void forward_differences(int w, int i, const Vec& g, const std::vector<Nuis>& n,
                           const std::vector<Vec>& r, Mat& Ai, Mat& Bi) {
    const int m = static_cast<int>(r[i].size());
    Vec rp;
    if (pb.refine_release) {
      Ai.resize(m, 5);
      for (int j = 0; j < 5; ++j) {
        Nuis np = n[i];
        np[j] += kNuisStep[j];
        if (!residual(w, i, g, np, rp)) {
          np[j] = n[i][j] - kNuisStep[j];
          residual(w, i, g, np, rp);
          Ai.col(j) = (r[i] - rp) / kNuisStep[j];
        } else {
          Ai.col(j) = (rp - r[i]) / kNuisStep[j];
        }
      }
    }
    Bi.resize(m, P);
    for (int j = 0; j < P; ++j) {
      Vec gp = g;
      const double h = 1e-5 * std::max(1.0, std::fabs(g[j]));
      gp[j] += h;
      residual(w, i, gp, n[i], rp);
      Bi.col(j) = (rp - r[i]) / h;
    }
  }

  // Jacobians, throws in parallel: variational, or forward differences (the option, or a throw
  // whose variational run failed).
  void jacobians(const Vec& g, const std::vector<Nuis>& n, const std::vector<Vec>& r,
                 std::vector<Mat>& A, std::vector<Mat>& B) {
    const bool use_variational =
        opt.jacobian == FitJacobian::kVariational && (pb.refine_release || P > 0);
    const FlightModel jac_model =  // the model at the current parameters, built once per iteration
        use_variational ? model_with_effects(pb.base_model, pb.effects,
                                             std::vector<double>(g.data(), g.data() + g.size()))
                        : FlightModel{};
    parallel_for(nt, threads, [&](int w, int i) {
      if (use_variational) {
        if (variational(w, i, jac_model, g, n[i], A[i], B[i])) return;
        ++nfallback;
      }
      forward_differences(w, i, g, n, r, A[i], B[i]);
    });
  }
};

// The block-arrow normal equations: per throw U_i = A_i^T A_i + prior, W_i = A_i^T B_i, e_i;
// shared V = sum B_i^T B_i (+ Q), eg.
struct NormalEquations {
  std::vector<Eigen::Matrix<double, 5, 5>> U;
  std::vector<Mat> W;
  std::vector<Nuis> e;
  Mat V;
  Vec eg;
};

NormalEquations normal_equations(const Matcher& mt, const Vec& g, const std::vector<Nuis>& n,
                                 const std::vector<Vec>& r, const std::vector<Mat>& A,
                                 const std::vector<Mat>& B) {
  const int nt = mt.nt;
  NormalEquations ne;
  ne.U.resize(nt);
  ne.W.resize(nt);
  ne.e.resize(nt);
  ne.V = Mat::Zero(mt.P, mt.P);
  ne.eg = Vec::Zero(mt.P);
  for (int i = 0; i < nt; ++i) {
    if (mt.pb.refine_release) {
      const Nuis d = mt.sig[i].cwiseInverse();
      ne.U[i] = A[i].transpose() * A[i];
      ne.U[i].diagonal() += d.cwiseProduct(d);
      ne.W[i] = A[i].transpose() * B[i];
      ne.e[i] = A[i].transpose() * r[i] + (n[i] - mt.mu[i]).cwiseProduct(d).cwiseProduct(d);
    }
    ne.V += B[i].transpose() * B[i];
    ne.eg += B[i].transpose() * r[i];
  }
  if (mt.penalised) {
    ne.V += mt.Q;
    ne.eg += mt.Q * g;
  }
  return ne;
}

// The damped step (Schur complement on the shared parameters): dg and the releases n2.
void damped_step(const Matcher& mt, const NormalEquations& ne, double lambda,
                 const std::vector<Nuis>& n, Vec& dg, std::vector<Nuis>& n2) {
  const int nt = mt.nt, P = mt.P;
  Mat S = ne.V;
  S.diagonal() *= (1.0 + lambda);
  Vec rhs = -ne.eg;
  std::vector<Eigen::Matrix<double, 5, 5>> Ui(nt);
  if (mt.pb.refine_release)
    for (int i = 0; i < nt; ++i) {
      Eigen::Matrix<double, 5, 5> Ud = ne.U[i];
      Ud.diagonal() *= (1.0 + lambda);
      Ui[i] = Ud.inverse();
      if (P > 0) {
        S -= ne.W[i].transpose() * Ui[i] * ne.W[i];
        rhs += ne.W[i].transpose() * Ui[i] * ne.e[i];
      }
    }
  dg = P > 0 ? Vec(S.ldlt().solve(rhs)) : Vec();
  n2 = n;
  if (mt.pb.refine_release)
    for (int i = 0; i < nt; ++i) {
      Nuis rhs_i = -ne.e[i];
      if (P > 0) rhs_i -= ne.W[i] * dg;
      n2[i] = n[i] + Ui[i] * rhs_i;
    }
}

// chi^2 the linearised model predicts after the step (dg, n2) from (g + dg ..., n).
double predicted_chi2(const Matcher& mt, double chi2, const std::vector<Vec>& r,
                      const std::vector<Mat>& A, const std::vector<Mat>& B, const Vec& dg,
                      const std::vector<Nuis>& n, const std::vector<Nuis>& n2, const Vec& g2) {
  double predicted = chi2;
  for (int i = 0; i < mt.nt; ++i) {
    Vec lin = r[i];
    if (mt.P > 0) lin += B[i] * dg;
    if (mt.pb.refine_release) lin += A[i] * (n2[i] - n[i]);
    predicted -= lin.squaredNorm() + mt.prior_chi2(i, n2[i]);
  }
  return predicted - mt.penalty(g2);
}

// Statistics, Gauss-Newton covariance of the shared parameters (Schur complement, lambda 0)
// and the message, at the solution (g, n) with residuals r and Jacobians A, B.
void fill_result(const Matcher& mt, const Vec& g, const std::vector<Nuis>& n,
                 const std::vector<Vec>& r, const std::vector<Mat>& A, const std::vector<Mat>& B,
                 FitResult& res) {
  const int nt = mt.nt, P = mt.P;
  const FitProblem& pb = mt.pb;
  res.params.assign(g.data(), g.data() + P);
  res.chi2_penalty = mt.penalty(g);
  long ntr = 0;
  double ctr = 0;
  for (int i = 0; i < nt; ++i) {
    const long ns = static_cast<long>(pb.throws[i].flight.size());
    ntr += 3 * ns;
    ctr += r[i].head(3 * ns).squaredNorm();
    res.releases.push_back(release_from_vector(n[i]));
  }
  res.chi2_tracks = ctr;
  res.n_track_residuals = ntr;
  res.n_residuals = ntr + nt + (pb.refine_release ? 5L * nt : 0L);
  const long dof = std::max(1L, res.n_residuals - P - (pb.refine_release ? 5L * nt : 0L));
  res.reduced_chi2 = res.chi2 / static_cast<double>(dof);
  res.bic = res.chi2 + P * std::log(static_cast<double>(res.n_residuals));
  res.rms_normalised = std::sqrt(ctr / static_cast<double>(ntr));
  if (P > 0) {
    Mat S = mt.Q;  // penalised Gauss-Newton: the penalty's curvature is part of the information
    for (int i = 0; i < nt; ++i) {
      S += B[i].transpose() * B[i];
      if (pb.refine_release) {
        const Nuis d = mt.sig[i].cwiseInverse();
        Eigen::Matrix<double, 5, 5> Ui = A[i].transpose() * A[i];
        Ui.diagonal() += d.cwiseProduct(d);
        const Mat Wi = A[i].transpose() * B[i];
        S -= Wi.transpose() * Ui.inverse() * Wi;
      }
    }
    res.covariance = S.inverse() * std::max(1.0, res.reduced_chi2);
    for (int j = 0; j < P; ++j)
      res.params_std.push_back(std::sqrt(std::max(0.0, res.covariance(j, j))));
  }
  res.n_simulations = mt.nsim;
  res.n_variational_runs = mt.nvar;
  res.n_jacobian_fallbacks = mt.nfallback;
  std::ostringstream os;
  os << (res.converged ? "converged" : "stopped at max_iterations") << " after " << res.iterations
     << " iterations, " << res.n_simulations << " simulations";
  if (res.n_variational_runs > 0) {
    os << ", " << res.n_variational_runs << " variational Jacobian runs";
    if (res.n_jacobian_fallbacks > 0)
      os << " (" << res.n_jacobian_fallbacks << " fell back to forward differences)";
  }
  res.message = os.str();
}

}  // namespace

FitResult fit(const FitProblem& pb, const FitOptions& opt) {
  pb.validate();
  opt.validate();
  FitResult res;
  Vec g;  // shared parameters
  std::vector<Nuis> n;
  Matcher mt(pb, opt, g, res.param_names, n);
  const int nt = mt.nt;
  std::vector<Vec> r(nt);
  std::vector<double> c2(nt);
  double chi2 = mt.evaluate_all(g, n, r, c2);
  if (!std::isfinite(chi2))
    throw SolverError("fit: a simulation failed at the starting point (release priors)", 0, 0);

  // Levenberg-Marquardt on (g, n).
  std::vector<Mat> A(nt), B(nt);
  double lambda = 1e-3;
  bool converged = false;
  int it = 0;
  for (; it < opt.max_iterations; ++it) {
    mt.jacobians(g, n, r, A, B);
    const NormalEquations ne = normal_equations(mt, g, n, r, A, B);
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Vec dg;
      std::vector<Nuis> n2;
      damped_step(mt, ne, lambda, n, dg, n2);
      Vec g2 = mt.P > 0 ? Vec(g + dg) : g;
      std::vector<Vec> r2(nt);
      std::vector<double> c22(nt);
      const double chi2_new = mt.evaluate_all(g2, n2, r2, c22);
      if (chi2_new < chi2) {
        const double drop = (chi2 - chi2_new) / chi2;
        g = g2;
        n = n2;
        r = r2;
        c2 = c22;
        chi2 = chi2_new;
        lambda = std::max(1e-9, lambda / 3.0);
        improved = true;
        if (opt.verbose)
          std::cerr << "  fit iteration " << it + 1 << ": chi2 " << chi2 << " (lambda " << lambda
                    << ")\n";
        if (drop < opt.ftol) converged = true;
      } else {
        // A rejected step whose linearised model promises less than ftol cannot pass the
        // convergence test even if it succeeded: the minimum is reached to ftol, and what is
        // left is the residuals' integration noise (an exact Jacobian gets there; forward
        // differences rarely do). Stop instead of shrinking the step further.
        if (predicted_chi2(mt, chi2, r, A, B, dg, n, n2, g2) < opt.ftol * chi2) break;
        lambda *= 4.0;
      }
    }
    if (!improved) {
      converged = true;  // no descent direction left at this precision
      break;
    }
    if (converged) break;
  }
  res.converged = converged;
  res.iterations = it + (converged ? 1 : 0);
  res.chi2 = chi2;
  res.chi2_per_throw = c2;
  fill_result(mt, g, n, r, A, B, res);
  return res;
}

std::string FitResult::brief_report() const {
  std::ostringstream os;
  os.precision(5);
  os << message << "; chi2 " << chi2 << " (" << n_residuals << " residuals), normalised RMS "
     << rms_normalised << ", BIC " << bic;
  for (size_t i = 0; i < params.size(); ++i)
    os << "; " << param_names[i] << " = " << params[i] << " +- "
       << (i < params_std.size() ? params_std[i] : 0.0);
  return os.str();
}

}  // namespace turbojav

// The nonparametric correction dC(alpha): penalised trajectory matching, linearised
// leave-throws-out cross-validation over the penalty weight, the band, the corrected table.
#include "turbojav/discrepancy.hpp"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>

#include "loop/residual_concentration.hpp"
#include "loop/sample_weights.hpp"
#include "turbojav/io.hpp"
#include "turbojav/parallel.hpp"

namespace turbojav {

int coefficient_index(const std::string& name) {
  if (name == "Cd") return 0;
  if (name == "Cl") return 1;
  if (name == "Cm") return 2;
  throw InvalidInput("coefficient = '" + name + "', need 'Cm', 'Cl' or 'Cd'");
}

std::string coefficient_name(int index) {
  detail::require(index >= 0 && index <= 2, "coefficient index", index, "0 (Cd), 1 (Cl) or 2 (Cm)");
  return index == 0 ? "Cd" : (index == 1 ? "Cl" : "Cm");
}

void DiscrepancyOptions::validate() const {
  (void)coefficient_index(coefficient);
  detail::require(!rho.empty(), "DiscrepancyOptions::rho size", 0, ">= 1");
  for (size_t i = 0; i < rho.size(); ++i) {
    detail::require(std::isfinite(rho[i]) && rho[i] > 0,
                    "DiscrepancyOptions::rho[" + std::to_string(i) + "]", rho[i], "> 0");
    if (i > 0)
      detail::require(rho[i] > rho[i - 1], "DiscrepancyOptions::rho[" + std::to_string(i) + "]",
                      rho[i], "> previous (increasing)");
  }
  detail::require(max_rounds >= 1, "DiscrepancyOptions::max_rounds", max_rounds, ">= 1");
  detail::require(cv_folds >= 2, "DiscrepancyOptions::cv_folds", cv_folds, ">= 2");
  detail::require(cv_tie >= 0 && cv_tie < 1, "DiscrepancyOptions::cv_tie", cv_tie, "0 <= x < 1");
  detail::require(cv_margin >= 0 && cv_margin < 1, "DiscrepancyOptions::cv_margin", cv_margin,
                  "0 <= x < 1");
  detail::require(std::isfinite(tape_sigma_m) && tape_sigma_m > 0,
                  "DiscrepancyOptions::tape_sigma_m", tape_sigma_m, "> 0");
  detail::require(rtol > 0 && rtol < 1e-3, "DiscrepancyOptions::rtol", rtol, "0 < rtol < 1e-3");
  detail::require(alpha_max_deg > 0 && alpha_max_deg < 89, "DiscrepancyOptions::alpha_max_deg",
                  alpha_max_deg, "0 < x < 89");
  detail::require(support_min_throws >= 1, "DiscrepancyOptions::support_min_throws",
                  support_min_throws, ">= 1");
  detail::require(support_fraction >= 0 && support_fraction <= 1,
                  "DiscrepancyOptions::support_fraction", support_fraction, "0 <= x <= 1");
}

namespace {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using json = nlohmann::json;

constexpr double kFtol = 1e-5;  // chi^2 to ~1e-5 relative, as analyze's fits

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

// Roughness rows of a correction: h^2 times the divided second difference at every interior knot
// of the mirrored sequence with alpha >= 0 (rows identically zero by symmetry dropped).
Mat roughness_rows(const CoefficientCorrection& c) {
  const std::vector<double>& k = c.knots_deg();
  const int n = static_cast<int>(k.size()), np = static_cast<int>(c.n_params()),
            sk = static_cast<int>(c.skip());
  const bool odd = c.which() != 0, zero = k.front() == 0.0;
  std::vector<double> x;
  std::vector<Vec> v;
  auto unit = [&](int j, double sign) {  // fixed knots (dC(0) of an odd one, the tail) are 0
    Vec e = Vec::Zero(np);
    if (j >= sk && j - sk < np) e[j - sk] = sign;
    return e;
  };
  for (int j = n - 1; j >= (zero ? 1 : 0); --j) {
    x.push_back(-k[j]);
    v.push_back(unit(j, odd ? -1.0 : 1.0));
  }
  if (zero) {
    x.push_back(0.0);
    v.push_back(odd ? Vec(Vec::Zero(np)) : unit(0, 1.0));
  }
  for (int j = zero ? 1 : 0; j < n; ++j) {
    x.push_back(k[j]);
    v.push_back(unit(j, 1.0));
  }
  const double h = (k.back() - k.front()) / (n - 1);
  std::vector<Vec> rows;
  for (size_t m = 1; m + 1 < x.size(); ++m) {
    if (x[m] < 0.0) continue;
    const double h0 = x[m] - x[m - 1], h1 = x[m + 1] - x[m];
    Vec r = h * h * 2.0 / (h0 + h1) * ((v[m + 1] - v[m]) / h1 - (v[m] - v[m - 1]) / h0);
    if (r.norm() > 1e-12) rows.push_back(r);
  }
  Mat R(static_cast<Eigen::Index>(rows.size()), np);
  for (size_t i = 0; i < rows.size(); ++i)
    R.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return R;
}

// Per-throw Schur-reduced normal equations (releases eliminated with their priors) at shared
// parameters g and releases n: S_i = B'B - W'U^-1 W, b_i = B'r - W'U^-1 e. Empty on failure.
struct Linearisation {
  std::vector<Mat> S;
  std::vector<Vec> b;
  bool ok = false;
};

Linearisation linearise(const FitProblem& pb, const std::vector<double>& g,
                        const std::vector<Release>& rel, double rtol, int threads) {
  const int nt = static_cast<int>(pb.throws.size());
  const FlightModel m = model_with_effects(pb.base_model, pb.effects, g);
  std::vector<int> fitted(pb.effects.size());
  std::iota(fitted.begin(), fitted.end(), static_cast<int>(pb.base_model.effects.size()));
  Linearisation L;
  L.S.resize(nt);
  L.b.resize(nt);
  std::vector<char> ok(nt, 0);
  const int P = static_cast<int>(g.size());
  parallel_for(nt, threads, [&](int, int i) {
    const FitThrow& t = pb.throws[i];
    ThrowJacobian tj;
    try {
      tj = throw_jacobian(m, pb.env, rel[i], t.flight.t_s, fitted, rtol);
    } catch (const std::exception&) {
      return;
    }
    const int ns = static_cast<int>(t.flight.size());
    Vec r(3 * ns + 1);
    Mat J = tj.jacobian;
    const detail::SampleWeights sw(t.flight, pb.noise);  // as fit()'s rows
    for (int k = 0; k < ns; ++k) {
      sw.apply(k, tj.outputs[3 * k] - t.flight.x_m[k], tj.outputs[3 * k + 1] - t.flight.y_m[k],
               tj.outputs[3 * k + 2] - t.flight.phi_rad[k], r[3 * k], r[3 * k + 1], r[3 * k + 2]);
      sw.apply_rows(k, J.row(3 * k), J.row(3 * k + 1), J.row(3 * k + 2));
    }
    r[3 * ns] = (tj.outputs[3 * ns] - t.tape_m) / pb.tape_sigma_m;
    J.row(3 * ns) /= pb.tape_sigma_m;
    const Mat A = J.leftCols(5), B = J.rightCols(P);
    Eigen::Matrix<double, 5, 1> d, dn;
    const Release& mu = t.prior;
    const Release& ni = rel[i];
    dn << ni.V0_mps - mu.V0_mps, ni.theta0_rad - mu.theta0_rad, ni.phi0_rad - mu.phi0_rad,
        ni.phidot0_rad_s - mu.phidot0_rad_s, ni.y0_m - mu.y0_m;
    for (int j = 0; j < 5; ++j) d[j] = 1.0 / (t.prior_std[j] * t.prior_std[j]);
    Mat U = A.transpose() * A;
    U.diagonal() += d;
    const Vec e = A.transpose() * r + dn.cwiseProduct(d);
    const Mat W = A.transpose() * B;
    const Eigen::LDLT<Mat> Uf(U);
    L.S[i] = B.transpose() * B - W.transpose() * Uf.solve(W);
    L.b[i] = B.transpose() * r - W.transpose() * Uf.solve(e);
    ok[i] = 1;
  });
  L.ok = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  return L;
}

// Linearised K-fold CV at the point g: per lambda the fold's Gauss-Newton step, then the held-out
// throws simulated from their release-camera estimates. lambdas empty = no penalty (one point).
std::vector<DiscrepancyCvPoint> linear_cv(const FitProblem& pb, const Linearisation& L,
                                          const std::vector<double>& g0, const Mat& Q,
                                          const std::vector<double>& lambdas, int K, double rtol,
                                          int threads) {
  const int nt = static_cast<int>(pb.throws.size());
  K = std::min(K, nt);
  const int P = static_cast<int>(g0.size());
  const Vec g = Eigen::Map<const Vec>(g0.data(), P);
  const std::vector<double> lam = lambdas.empty() ? std::vector<double>{0.0} : lambdas;
  const int G = static_cast<int>(lam.size());
  // Parameters of each (fold, lambda).
  std::vector<std::vector<std::vector<double>>> gp(K, std::vector<std::vector<double>>(G));
  std::vector<DiscrepancyCvPoint> out(G);
  Mat S_all = Mat::Zero(P, P);
  for (int i = 0; i < nt; ++i) S_all += L.S[i];
  for (int q = 0; q < G; ++q) {
    out[q].lambda = lam[q];
    out[q].edf = P > 0 ? Mat((S_all + lam[q] * Q).ldlt().solve(S_all)).trace() : 0.0;
  }
  for (int f = 0; f < K; ++f) {
    Mat S = Mat::Zero(P, P);
    Vec b = Vec::Zero(P);
    for (int i = 0; i < nt; ++i)
      if (i % K != f) {
        S += L.S[i];
        b += L.b[i];
      }
    for (int q = 0; q < G; ++q) {
      Vec gf = g;
      if (P > 0) gf -= Mat(S + lam[q] * Q).ldlt().solve(b + lam[q] * (Q * g));
      gp[f][q].assign(gf.data(), gf.data() + P);
    }
  }
  // Held-out predictions: task (lambda q, throw i) in i's own fold.
  std::vector<double> se(static_cast<size_t>(G) * nt, 0.0);
  std::vector<long> cnt(static_cast<size_t>(G) * nt, 0);
  const int nw = std::min(resolve_threads(threads), G * nt);
  std::vector<Simulator> sims(nw);
  parallel_for(G * nt, nw, [&](int w, int task) {
    const int q = task / nt, i = task % nt;
    const FitThrow& t = pb.throws[i];
    double s = std::numeric_limits<double>::infinity();
    try {
      const FlightModel m = model_with_effects(pb.base_model, pb.effects, gp[i % K][q]);
      const ThrowPrediction pr = predict_throw(sims[w], m, pb.env, t.prior, t.flight, rtol);
      if (pr.sim.samples.rows() == static_cast<Eigen::Index>(t.flight.size())) {
        s = 0.0;
        for (size_t k = 0; k < t.flight.size(); ++k) {
          const double dx = pr.sim.samples(k, kColX) - t.flight.x_m[k];
          const double dy = pr.sim.samples(k, kColY) - t.flight.y_m[k];
          s += dx * dx + dy * dy;
        }
      }
    } catch (const std::exception&) {
    }
    se[task] = s;
    cnt[task] = static_cast<long>(t.flight.size());
  });
  for (int q = 0; q < G; ++q) {
    double s = 0.0;
    long c = 0;
    for (int i = 0; i < nt; ++i) {
      s += se[q * nt + i];
      c += cnt[q * nt + i];
    }
    out[q].cv_rmse_m = std::sqrt(s / std::max(1L, c));
  }
  return out;
}

// Index of the chosen weight: the largest lambda within cv_tie of the lowest CV RMSE.
size_t choose(const std::vector<DiscrepancyCvPoint>& cv, double tie) {
  double best = std::numeric_limits<double>::infinity();
  for (auto& p : cv) best = std::min(best, p.cv_rmse_m);
  size_t k = 0;
  for (size_t q = 0; q < cv.size(); ++q)
    if (cv[q].cv_rmse_m <= best * (1.0 + tie)) k = q;
  return k;
}

// The correction's value at |alpha| = a_deg per unit of each parameter (it is linear in them).
Vec basis_at(const CoefficientCorrection& c, double a_deg) {
  const int np = static_cast<int>(c.n_params());
  Vec w(np);
  for (int j = 0; j < np; ++j) {
    std::vector<double> e(np, 0.0);
    e[j] = 1.0;
    const CoefficientCorrection u(c.which(), c.knots_deg(), e, c.fixed_tail());
    const AeroCoefficients d = u.eval(deg_to_rad(a_deg));
    w[j] = c.which() == 0 ? d.cd : (c.which() == 1 ? d.cl : d.cm);
  }
  return w;
}

double column(const AeroCoefficients& a, int which) {
  return which == 0 ? a.cd : (which == 1 ? a.cl : a.cm);
}

// Every throw's |alpha| [deg] over its frames above the ground, simulated from releases rel with
// the problem's model at parameters g (a throw whose simulation fails contributes nothing).
std::vector<std::vector<double>> throw_alphas_deg(const FitProblem& pb,
                                                  const std::vector<double>& g,
                                                  const std::vector<Release>& rel, double rtol,
                                                  int threads) {
  const int nt = static_cast<int>(pb.throws.size());
  const FlightModel m = model_with_effects(pb.base_model, pb.effects, g);
  std::vector<std::vector<double>> a(nt);
  const int nw = std::min(resolve_threads(threads), nt);
  std::vector<Simulator> sims(nw);
  parallel_for(nt, nw, [&](int w, int i) {
    try {
      const ThrowPrediction p =
          predict_throw(sims[w], m, pb.env, rel[i], pb.throws[i].flight, rtol);
      for (Eigen::Index k = 0; k < p.sim.samples.rows(); ++k)
        if (p.sim.samples(k, kColY) >= 0.0)
          a[i].push_back(std::fabs(rad_to_deg(p.sim.samples(k, kColAlpha))));
    } catch (const std::exception&) {
    }
  });
  return a;
}

// The |alpha| the flights reach: kVisitedQuantile of |alpha| over every throw's frames.
constexpr double kVisitedQuantile = 0.99;
double visited_alpha_deg(const std::vector<std::vector<double>>& a) {
  std::vector<double> all;
  for (auto& v : a) all.insert(all.end(), v.begin(), v.end());
  if (all.empty()) return 0.0;
  const size_t q = std::min(all.size() - 1, static_cast<size_t>(kVisitedQuantile * all.size()));
  std::nth_element(all.begin(), all.begin() + static_cast<long>(q), all.end());
  return all[q];
}

// Index of the last knot the flights inform: knots 1..J (J contiguous from the start) each have
// at least min_throws throws with kSupportFrames frames or more in (k[j-1], k[j+1]), where that
// knot's spline weight is largest, and lie at or below alpha_max_deg. Knot 0 (alpha = 0, or the
// first row) always counts; at least the first free knot is returned.
constexpr int kSupportFrames = 3;
size_t last_supported_knot(const std::vector<double>& k, const std::vector<std::vector<double>>& a,
                           int min_throws, double alpha_max_deg, size_t first_free) {
  size_t J = 0;
  for (size_t j = 1; j < k.size(); ++j) {
    if (k[j] > alpha_max_deg + 1e-9) break;
    const double lo = k[j - 1], hi = j + 1 < k.size() ? k[j + 1] : 90.0;
    int n = 0;
    for (auto& v : a) {
      int f = 0;
      for (double x : v) f += (x > lo && x < hi) ? 1 : 0;
      n += f >= kSupportFrames ? 1 : 0;
    }
    if (n < min_throws) break;
    J = j;
  }
  return std::max(J, first_free);
}
}  // namespace

namespace {

// The study without some throws (indices into its throws).
Study without_throws(const Study& s, const std::vector<size_t>& drop) {
  Study k = s;
  k.campaign.throws.clear();
  k.releases.clear();
  k.fit_throws.clear();
  for (size_t i = 0; i < s.fit_throws.size(); ++i) {
    if (std::find(drop.begin(), drop.end(), i) != drop.end()) continue;
    if (i < s.campaign.throws.size()) k.campaign.throws.push_back(s.campaign.throws[i]);
    if (i < s.releases.size()) k.releases.push_back(s.releases[i]);
    k.fit_throws.push_back(s.fit_throws[i]);
  }
  return k;
}

DiscrepancyResult fit_discrepancy_once(const Study& s, const FlightModel& library_model,
                                       const DiscrepancyOptions& o);

}  // namespace

DiscrepancyResult fit_discrepancy(const Study& s, const FlightModel& library_model,
                                  const DiscrepancyOptions& o) {
  o.validate();
  DiscrepancyResult first = fit_discrepancy_once(s, library_model, o);
  if (!o.exclude_outliers || first.status == Status::kFailed) return first;
  // Throws that even the corrected model leaves far above the others (a tumble past the
  // tunnel's range, a tracking failure; residual_concentration.hpp, the rule of analyze's
  // words) pull the least-squares correction toward what it cannot explain and weigh on its
  // cross-validation: refit once without them, if enough throws remain for the folds.
  const detail::ResidualConcentration c =
      detail::concentrated_throws(predict_study(s, first.corrected_model, o.threads), s.noise);
  const size_t min_kept = std::max<size_t>(10, 2 * static_cast<size_t>(o.cv_folds));
  if (c.throws.empty() || s.fit_throws.size() - c.throws.size() < min_kept) return first;
  DiscrepancyOptions o2 = o;
  o2.start.clear();
  for (size_t i = 0; i < o.start.size(); ++i)
    if (std::find(c.throws.begin(), c.throws.end(), i) == c.throws.end())
      o2.start.push_back(o.start[i]);
  if (o.verbose) std::cerr << "discrepancy: refit without " << c.throws.size() << " throws\n";
  DiscrepancyResult r = fit_discrepancy_once(without_throws(s, c.throws), library_model, o2);
  if (r.status == Status::kFailed) return first;
  for (size_t i : c.throws) r.excluded_throws.push_back(s.fit_throws[i].id);
  r.seconds += first.seconds;
  return r;
}

namespace {

void discrepancy_say(const DiscrepancyOptions& o, const std::string& m) {
  if (o.verbose) std::cerr << "discrepancy: " << m << "\n";
}

// 1. The library model: its fit (warm) and linearised CV, the reference of the comparison
// (res.library_cv_rmse_m).
FitResult library_reference(const FitProblem& pl, const FitOptions& fo, const DiscrepancyOptions& o,
                            DiscrepancyResult& res) {
  FitResult lib_fit = fit(pl, fo);
  const Linearisation Ll = linearise(pl, lib_fit.params, lib_fit.releases, o.rtol, o.threads);
  if (!Ll.ok)
    throw SolverError("fit_discrepancy: a variational run failed at the library fit", -1, 0);
  const int Pl = static_cast<int>(lib_fit.params.size());
  res.library_cv_rmse_m =
      linear_cv(pl, Ll, lib_fit.params, Mat::Zero(Pl, Pl), {}, o.cv_folds, o.rtol, o.threads)[0]
          .cv_rmse_m;
  discrepancy_say(o, "library model (" + std::to_string(pl.effects.size()) +
                         " refitted terms): normalised RMS " + fmt(lib_fit.rms_normalised, 4) +
                         ", linearised CV RMSE " + fmt(res.library_cv_rmse_m, 4) + " m");
  return lib_fit;
}

// Which knots the flights inform, at the library fit: beyond them the tunnel is kept (the
// correction's tail is held at 0), so a sparse edge cannot carry the finding. Sets
// res.alpha_supported_deg; returns the correction with its fixed tail.
CoefficientCorrection supported_correction(const FitProblem& pl, const FitResult& lib_fit,
                                           int which, const std::vector<double>& knots,
                                           const DiscrepancyOptions& o, DiscrepancyResult& res) {
  const int nt = static_cast<int>(pl.throws.size());
  const int min_throws =
      std::max(o.support_min_throws, static_cast<int>(std::ceil(o.support_fraction * nt - 1e-9)));
  const size_t first_free = which != 0 && knots.front() == 0.0 ? 1 : 0;
  const size_t J = last_supported_knot(
      knots, throw_alphas_deg(pl, lib_fit.params, lib_fit.releases, o.rtol, o.threads), min_throws,
      o.alpha_max_deg, first_free);
  res.alpha_supported_deg = knots[J];
  CoefficientCorrection proto(which, knots, {}, knots.size() - 1 - J);
  discrepancy_say(o, "correction free at the knots up to " + fmt(res.alpha_supported_deg) +
                         " deg (" + std::to_string(proto.n_params()) +
                         " parameters; each knot flown through by >= " +
                         std::to_string(min_throws) + " throws)");
  return proto;
}

// 3. Rounds: linearised CV at the current point (g, rel, L), full fit at the chosen weight,
// until the chosen weight is the one fitted. Updates g, rel, L, res (cv_curve, rho, lambda);
// returns the last full fit.
FitResult cv_rounds(FitProblem& pb, const FitOptions& fo, const Mat& Q,
                    const std::vector<double>& lambdas, const DiscrepancyOptions& o,
                    std::vector<double>& g, std::vector<Release>& rel, Linearisation& L,
                    DiscrepancyResult& res) {
  double fitted_lambda = -1.0;
  FitResult cur;
  for (int round = 0;; ++round) {
    res.cv_curve = linear_cv(pb, L, g, Q, lambdas, o.cv_folds, o.rtol, o.threads);
    for (size_t q = 0; q < res.cv_curve.size(); ++q) res.cv_curve[q].rho = o.rho[q];
    const size_t k = choose(res.cv_curve, o.cv_tie);
    discrepancy_say(o, "round " + std::to_string(round + 1) + ": CV RMSE min " +
                           fmt(res.cv_curve[k].cv_rmse_m, 4) + " m at rho " + fmt(o.rho[k]) +
                           " (edf " + fmt(res.cv_curve[k].edf) + ")");
    if (lambdas[k] == fitted_lambda || round >= o.max_rounds) break;
    pb.penalties[0].lambda = lambdas[k];
    pb.start = rel;
    for (size_t e = 0, at = 0; e < pb.effects.size(); ++e) {
      const size_t np = make_effect(pb.effects[e])->params().size();
      pb.effects[e].initial.assign(g.begin() + at, g.begin() + at + np);
      at += np;
    }
    cur = fit(pb, fo);
    fitted_lambda = lambdas[k];
    res.rho = o.rho[k];
    res.lambda = lambdas[k];
    g = cur.params;
    rel = cur.releases;
    discrepancy_say(o, "  full fit at rho " + fmt(o.rho[k]) + ": normalised RMS " +
                           fmt(cur.rms_normalised, 4) + ", " + std::to_string(cur.iterations) +
                           " iterations");
    L = linearise(pb, g, rel, o.rtol, o.threads);
    if (!L.ok)
      throw SolverError("fit_discrepancy: a variational run failed at the penalised fit", -1, 0);
  }
  return cur;
}

// 4a. The correction at the knots with its band: Gauss-Newton variance plus the square of the
// penalty's plug-in smoothing bias, bias = -(S + lambda Q)^-1 lambda Q g (the estimate's own
// curvature pulled toward the penalty's null space), so that the band is an RMS error where
// the penalty flattens a peak. Returns the bias of every parameter.
Vec correction_band(const CoefficientCorrection& proto, const std::vector<double>& knots,
                    const Mat& C, const Linearisation& L, const Mat& Q,
                    const std::vector<double>& g, const DiscrepancyOptions& o,
                    DiscrepancyResult& res) {
  const int Pc = static_cast<int>(proto.n_params());
  const int P = static_cast<int>(g.size());
  res.alpha_deg = knots;
  res.delta.assign(knots.size(), 0.0);
  res.delta_std.assign(knots.size(), 0.0);
  Mat S_fin = Mat::Zero(P, P);
  for (auto& Si : L.S) S_fin += Si;
  const Vec gv = Eigen::Map<const Vec>(g.data(), P);
  // Pilot: the fit at lambda / kPilot (the Gauss-Newton step from this fit, where the data's
  // gradient balances the penalty's, b = -lambda Q g), less flattened than the estimate.
  Vec bias = Vec::Zero(P);
  if (o.bias_pilot > 0) {
    const double lp = res.lambda / o.bias_pilot;
    const Vec pilot = gv + Mat(S_fin + lp * Q).ldlt().solve((res.lambda - lp) * (Q * gv));
    bias = -Mat(S_fin + res.lambda * Q).ldlt().solve(res.lambda * (Q * pilot));
  }
  res.delta_bias.assign(knots.size(), 0.0);
  for (int j = 0; j < Pc; ++j) {
    res.delta[j + proto.skip()] = g[j];
    res.delta_bias[j + proto.skip()] = bias[j];
    res.delta_std[j + proto.skip()] = std::sqrt(std::max(0.0, C(j, j)) + bias[j] * bias[j]);
  }
  return bias;
}

// 4b. The largest |correction| over the alpha range flown (and supported), with its sigma.
void correction_peak(const CoefficientCorrection& fitted, int Pc, const AeroTable& table, int which,
                     const Mat& C, const Vec& bias, DiscrepancyResult& res) {
  const std::vector<double>& knots = res.alpha_deg;
  const double a_hi =
      std::min(res.alpha_supported_deg, std::max(knots.front(), res.alpha_visited_deg));
  double best = -1.0;
  for (double a = knots.front(); a <= a_hi + 1e-9; a += 0.1) {
    const double d = column(fitted.eval(deg_to_rad(a)), which);
    if (std::fabs(d) > best) {
      best = std::fabs(d);
      res.peak_alpha_deg = a;
      res.peak_delta = d;
    }
  }
  const Vec w = basis_at(fitted, res.peak_alpha_deg);
  const double wb = w.dot(bias.head(Pc));
  res.peak_delta_std =
      std::sqrt(std::max(0.0, double(w.dot(C.topLeftCorner(Pc, Pc) * w))) + wb * wb);
  res.peak_tunnel = column(table.eval(deg_to_rad(res.peak_alpha_deg)), which);
}

// 4c. The refitted library terms, the corrected model and the verdict against the library.
void corrected_verdict(const FlightModel& library_model, const FitProblem& pb, int Pc, size_t n_lib,
                       const std::vector<double>& g, const FitResult& cur,
                       const DiscrepancyOptions& o, DiscrepancyResult& res) {
  for (size_t e = 1, at = static_cast<size_t>(Pc); e < pb.effects.size(); ++e) {
    const size_t np = make_effect(pb.effects[e])->params().size();
    res.library.push_back(
        {pb.effects[e].name, std::vector<double>(g.begin() + at, g.begin() + at + np), nullptr});
    at += np;
  }
  res.corrected_model = library_model;
  res.corrected_model.aero = corrected_table(library_model.aero, res);
  res.corrected_model.effects.clear();
  for (size_t e = 0; e < n_lib; ++e)
    res.corrected_model.effects.push_back(make_effect(res.library[e]));
  const bool wins = res.cv_rmse_m < res.library_cv_rmse_m * (1.0 - o.cv_margin);
  res.wins = wins;
  res.status = cur.converged ? Status::kConverged : Status::kNotConverged;
  res.message =
      std::string(wins ? "the correction predicts held-out throws better"
                       : "held-out throws are not predicted better than by the library model") +
      ": CV RMSE " + fmt(res.cv_rmse_m, 4) + " m vs " + fmt(res.library_cv_rmse_m, 4) + " m";
}

DiscrepancyResult fit_discrepancy_once(const Study& s, const FlightModel& library_model,
                                       const DiscrepancyOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  DiscrepancyResult res;
  res.coefficient = o.coefficient;
  const int which = coefficient_index(o.coefficient);
  const AeroTable& table = library_model.aero;
  const std::vector<double>& knots = table.data().alpha_deg;
  detail::require(!s.fit_throws.empty(), "fit_discrepancy study throws", 0, ">= 1");

  // Library terms; the coefficient's own scale is absorbed into the correction's start.
  const char* own_scale =
      which == 0 ? DragScale::kName : (which == 1 ? LiftScale::kName : MomentScale::kName);
  const std::vector<double>& col =
      which == 0 ? table.data().cd : (which == 1 ? table.data().cl : table.data().cm);
  std::vector<EffectSpec> lib;
  double own_scale_value = 1.0;
  for (const EffectPtr& e : library_model.effects) {
    if (e->name() == own_scale) {
      own_scale_value = e->params()[0];
      continue;
    }
    lib.push_back({e->name(), e->params(), nullptr});
  }
  FlightModel base = library_model;
  base.effects.clear();

  FitProblem pb;
  pb.base_model = base;
  pb.env = s.env;
  pb.throws = s.fit_throws;
  pb.noise = s.noise;
  pb.tape_sigma_m = o.tape_sigma_m;
  pb.start = o.start;
  FitOptions fo;
  fo.rtol = o.rtol;
  fo.ftol = kFtol;
  fo.threads = o.threads;

  try {
    FitProblem pl = pb;
    pl.effects = lib;
    const FitResult lib_fit = library_reference(pl, fo, o, res);
    const int Pl = static_cast<int>(lib_fit.params.size());
    const CoefficientCorrection proto = supported_correction(pl, lib_fit, which, knots, o, res);
    std::vector<double> c0(proto.n_params(), 0.0);
    for (size_t j = 0; j < c0.size(); ++j) c0[j] = (own_scale_value - 1.0) * col[j + proto.skip()];

    // 2. The correction problem, correction first so that it acts on the table's coefficients.
    pb.effects.push_back({proto.name(), c0, std::make_shared<CoefficientCorrection>(proto)});
    for (size_t k = 0, at = 0; k < lib.size(); ++k) {  // each library term at its fitted values
      const size_t np = make_effect(lib[k])->params().size();
      pb.effects.push_back(
          {lib[k].name, {lib_fit.params.begin() + at, lib_fit.params.begin() + at + np}, nullptr});
      at += np;
    }
    pb.start = lib_fit.releases;
    const Mat R = roughness_rows(proto);
    const int Pc = static_cast<int>(proto.n_params());
    const int P = Pc + Pl;
    Mat Q = Mat::Zero(P, P);
    Q.topLeftCorner(Pc, Pc) = R.transpose() * R;
    pb.penalties = {{0, R, 0.0}};

    std::vector<double> g(c0);
    g.insert(g.end(), lib_fit.params.begin(), lib_fit.params.end());
    std::vector<Release> rel = lib_fit.releases;
    Linearisation L = linearise(pb, g, rel, o.rtol, o.threads);
    if (!L.ok) throw SolverError("fit_discrepancy: a variational run failed at the start", -1, 0);
    Mat S_all = Mat::Zero(P, P);
    for (auto& Si : L.S) S_all += Si;
    const double scale = S_all.topLeftCorner(Pc, Pc).trace() / Pc;
    std::vector<double> lambdas;
    for (double r : o.rho) lambdas.push_back(r * scale);

    const FitResult cur = cv_rounds(pb, fo, Q, lambdas, o, g, rel, L, res);
    res.fit = cur;
    for (auto& p : res.cv_curve)
      if (p.lambda == res.lambda) {
        res.cv_rmse_m = p.cv_rmse_m;
        res.edf = p.edf;
      }

    // 4. Knots, band, peak, the corrected model.
    const Mat& C = cur.covariance;
    const Vec bias = correction_band(proto, knots, C, L, Q, g, o, res);
    for (size_t i = 0; i < knots.size(); ++i)
      res.tunnel.push_back(column(table.eval(deg_to_rad(knots[i])), which));
    const CoefficientCorrection fitted(which, knots, std::vector<double>(g.begin(), g.begin() + Pc),
                                       proto.fixed_tail());
    res.alpha_visited_deg = visited_alpha_deg(throw_alphas_deg(pb, g, rel, o.rtol, o.threads));
    correction_peak(fitted, Pc, table, which, C, bias, res);
    corrected_verdict(library_model, pb, Pc, lib.size(), g, cur, o, res);
  } catch (const SolverError& e) {
    res.status = Status::kFailed;
    res.message = e.what();
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  discrepancy_say(o, res.brief_report());
  return res;
}

}  // namespace

EffectPtr discrepancy_effect(const DiscrepancyResult& r) {
  const int which = coefficient_index(r.coefficient);
  const CoefficientCorrection proto(which, r.alpha_deg);
  return std::make_shared<CoefficientCorrection>(
      which, r.alpha_deg,
      std::vector<double>(r.delta.begin() + static_cast<long>(proto.skip()), r.delta.end()));
}

AeroTable corrected_table(const AeroTable& table, const DiscrepancyResult& r) {
  const int which = coefficient_index(r.coefficient);
  AeroTableData d = table.data();
  detail::require(r.alpha_deg == d.alpha_deg && r.delta.size() == d.alpha_deg.size(),
                  "corrected_table knots", static_cast<double>(r.alpha_deg.size()),
                  "the table's alpha rows (" + std::to_string(d.alpha_deg.size()) + ")");
  std::vector<double>& c = which == 0 ? d.cd : (which == 1 ? d.cl : d.cm);
  for (size_t i = 0; i < c.size(); ++i) c[i] += r.delta[i];
  return AeroTable(d);
}

std::string corrected_aero_csv(const AeroTable& t, const DiscrepancyResult& r) {
  const AeroTableData& d = t.data();
  const bool re = t.has_reynolds();
  const bool cols = r.alpha_deg == d.alpha_deg && r.delta_std.size() == d.alpha_deg.size();
  std::ostringstream os;
  os << "alpha_deg,Cd,Cl,Cm";
  if (re) os << ",dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref";
  if (cols) os << ",d" << r.coefficient << "_correction,d" << r.coefficient << "_correction_std";
  os << "\n";
  for (size_t i = 0; i < d.alpha_deg.size(); ++i) {
    os << format_double(d.alpha_deg[i]) << "," << format_double(d.cd[i]) << ","
       << format_double(d.cl[i]) << "," << format_double(d.cm[i]);
    if (re)
      os << "," << format_double(d.dcd_dlnre[i]) << "," << format_double(d.dcl_dlnre[i]) << ","
         << format_double(d.dcm_dlnre[i]) << "," << format_double(d.re_ref);
    if (cols) os << "," << format_double(r.delta[i]) << "," << format_double(r.delta_std[i]);
    os << "\n";
  }
  return os.str();
}

std::string discrepancy_json(const DiscrepancyResult& r) {
  json j;
  j["coefficient"] = r.coefficient;
  j["status"] = to_string(r.status);
  j["wins"] = r.wins;
  j["message"] = r.message;
  j["alpha_deg"] = r.alpha_deg;
  j["delta"] = r.delta;
  j["delta_std"] = r.delta_std;
  j["delta_bias"] = r.delta_bias;
  j["tunnel"] = r.tunnel;
  j["peak_alpha_deg"] = r.peak_alpha_deg;
  j["peak_delta"] = r.peak_delta;
  j["peak_delta_std"] = r.peak_delta_std;
  j["peak_tunnel"] = r.peak_tunnel;
  j["alpha_visited_deg"] = r.alpha_visited_deg;
  j["alpha_supported_deg"] = r.alpha_supported_deg;
  j["cv_rmse_m"] = r.cv_rmse_m >= 0 ? json(r.cv_rmse_m) : json(nullptr);
  j["library_cv_rmse_m"] = r.library_cv_rmse_m >= 0 ? json(r.library_cv_rmse_m) : json(nullptr);
  j["rho"] = r.rho;
  j["lambda"] = r.lambda;
  j["edf"] = r.edf;
  j["rms_normalised"] = r.fit.rms_normalised;
  json cv = json::array();
  for (auto& p : r.cv_curve)
    cv.push_back({{"rho", p.rho},
                  {"lambda", p.lambda},
                  {"cv_rmse_m", std::isfinite(p.cv_rmse_m) ? json(p.cv_rmse_m) : json(nullptr)},
                  {"edf", p.edf}});
  j["cv_curve"] = cv;
  json lib = json::array();
  for (auto& e : r.library) lib.push_back({{"effect", e.name}, {"params", e.initial}});
  j["library"] = lib;
  j["excluded_throws"] = r.excluded_throws;
  j["seconds"] = r.seconds;
  return j.dump(2);
}

std::string discrepancy_words(const DiscrepancyResult& r) {
  if (r.status == Status::kFailed)
    return "the " + r.coefficient + " correction failed: " + r.message;
  const int which = coefficient_index(r.coefficient);
  const double d = r.peak_delta, t = r.peak_tunnel;
  // Where |dC| >= half its peak (same sign), around the peak.
  const CoefficientCorrection c =
      *std::static_pointer_cast<const CoefficientCorrection>(discrepancy_effect(r));
  auto at = [&](double a) { return column(c.eval(deg_to_rad(a)), which); };
  double lo = r.peak_alpha_deg, hi = r.peak_alpha_deg;
  const double a0 = r.alpha_deg.front(), a1 = r.alpha_deg.back();
  while (lo - 0.1 >= a0 - 1e-9 && at(lo - 0.1) * d > 0 &&
         std::fabs(at(lo - 0.1)) >= 0.5 * std::fabs(d))
    lo -= 0.1;
  const double a_hi = std::min(std::min(a1, r.alpha_supported_deg > 0 ? r.alpha_supported_deg : a1),
                               std::max(a0, r.alpha_visited_deg));
  while (hi + 0.1 <= a_hi + 1e-9 && at(hi + 0.1) * d > 0 &&
         std::fabs(at(hi + 0.1)) >= 0.5 * std::fabs(d))
    hi += 0.1;
  std::string rel;
  if (t < 0)
    rel = d > 0 ? "less negative" : "more negative";
  else
    rel = d > 0 ? "larger" : "smaller";
  std::ostringstream os;
  os.precision(3);
  os << "the in-flight " << r.coefficient << " is " << std::fabs(d) << " " << rel
     << " than the tunnel's between " << std::round(lo * 10) / 10 << " and "
     << std::round(hi * 10) / 10 << " deg (peak " << std::showpos << d << std::noshowpos << " +- "
     << r.peak_delta_std << " at " << std::round(r.peak_alpha_deg * 10) / 10 << " deg";
  if (t != 0.0) os << ", " << std::fabs(100.0 * d / t) << " % of the tunnel's " << t << " there";
  os << ")";
  constexpr double kSignificant = 2.0;  // peak in sigmas below which the shape is not resolved
  if (std::fabs(d) < kSignificant * r.peak_delta_std)
    os << "; not significant (peak below " << kSignificant << " sigma)";
  if (r.alpha_supported_deg > 0 && r.alpha_supported_deg < a1)
    os << "; above " << r.alpha_supported_deg
       << " deg too few throws fly for a finding, and the tunnel's value is kept";
  os << "; cross-validated RMS position error " << r.cv_rmse_m << " m against the library model's "
     << r.library_cv_rmse_m << " m (" << (r.wins ? "the correction wins" : "no better") << ")";
  if (!r.excluded_throws.empty()) {
    os << "; fitted without throw" << (r.excluded_throws.size() > 1 ? "s " : " ");
    for (size_t k = 0; k < r.excluded_throws.size(); ++k)
      os << (k ? (k + 1 == r.excluded_throws.size() ? " and " : ", ") : "") << r.excluded_throws[k];
    os << ", whose residual the correction leaves far above the other throws'";
  }
  return os.str();
}

std::string DiscrepancyResult::brief_report() const {
  std::ostringstream os;
  os.precision(4);
  os << coefficient << " correction: " << to_string(status) << (wins ? ", wins" : "") << "; "
     << message;
  if (status != Status::kFailed)
    os << "; peak " << peak_delta << " +- " << peak_delta_std << " at " << peak_alpha_deg
       << " deg (tunnel " << peak_tunnel << "), rho " << rho << " (edf " << edf
       << "), normalised RMS " << fit.rms_normalised << ", " << seconds << " s";
  return os.str();
}

}  // namespace turbojav

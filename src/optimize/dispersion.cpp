// Release scatter: the scatter model, the scattered flights, the distance distribution and the
// Saltelli/Jansen Sobol indices with bootstrap intervals (dispersion.hpp).
#include "turbojav/dispersion.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "optimize/scatter_flights.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/parallel.hpp"
#include "turbojav/sobol.hpp"
#include "turbojav/synth.hpp"

namespace turbojav {
namespace {

constexpr const char* kReleaseField[5] = {"V0", "theta0", "alpha0", "phidot0", "y0"};
// Largest |z| of the Sobol points: Phi^-1(1 - 0.5 / 2^32) = 6.4; a 7-sigma draw must still be
// a valid release (V0 > 0, y0 > 0).
constexpr double kMaxSigma = 7.0;
// Relative pivot below which semidefinite_cholesky() sets a column to zero.
constexpr double kPivotTol = 1e-12;
// Stream of the bootstrap draws (derive_seed of the user's seed).
constexpr std::uint64_t kStreamBootstrap = 0xb0075;

}  // namespace

const std::array<const char*, kNumScatterInputs>& scatter_input_names() {
  static const std::array<const char*, kNumScatterInputs> names{"V0",      "theta0", "alpha0",
                                                                "phidot0", "y0",     "wind"};
  return names;
}

void ReleaseAim::validate() const {
  detail::require(std::isfinite(V0_mps) && V0_mps > 0.0 && V0_mps <= 60.0, "ReleaseAim::V0_mps",
                  V0_mps, "0 < V0 <= 60");
  detail::require(std::isfinite(y0_m) && y0_m > 0.0 && y0_m <= 100.0, "ReleaseAim::y0_m", y0_m,
                  "0 < y0 <= 100");
  FixedRelease f;  // the release domain of optimize.hpp
  f.theta0_deg = theta0_deg;
  f.alpha0_deg = alpha0_deg;
  f.phidot0_rad_s = phidot0_rad_s;
  f.validate();
}

Eigen::Matrix<double, 5, 5> ReleaseScatter::release_covariance() const {
  if (covariance) return *covariance;
  Eigen::Matrix<double, 5, 5> c = Eigen::Matrix<double, 5, 5>::Zero();
  for (int k = 0; k < 5; ++k) c(k, k) = sd[k] * sd[k];
  return c;
}

void ReleaseScatter::validate(const ReleaseAim& aim) const {
  for (int k = 0; k < 5; ++k)
    detail::require(std::isfinite(sd[k]) && sd[k] >= 0.0,
                    std::string("ReleaseScatter::sd_") + kReleaseField[k], sd[k], ">= 0");
  detail::require(std::isfinite(wind_mps) && std::fabs(wind_mps) <= 30.0,
                  "ReleaseScatter::wind_mps", wind_mps, "|wind| <= 30");
  detail::require(std::isfinite(wind_sd_mps) && wind_sd_mps >= 0.0 && wind_sd_mps <= 10.0,
                  "ReleaseScatter::wind_sd_mps", wind_sd_mps, "0 <= wind_sd <= 10");
  if (covariance) {
    const auto& c = *covariance;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) {
        const std::string f = std::string("ReleaseScatter::covariance(") + kReleaseField[i] + ", " +
                              kReleaseField[j] + ")";
        detail::require(std::isfinite(c(i, j)), f, c(i, j), "finite");
        const double tol = 1e-9 * std::sqrt(std::fabs(c(i, i) * c(j, j))) + 1e-300;
        detail::require(
            std::fabs(c(i, j) - c(j, i)) <= tol, f, c(i, j),
            "a symmetric matrix (its transpose element is " + format_double(c(j, i)) + ")");
      }
    semidefinite_cholesky(c);  // throws if indefinite
  }
  const auto C = release_covariance();
  const double v0_sd = std::sqrt(C(0, 0)), y0_sd = std::sqrt(C(4, 4));
  detail::require(aim.V0_mps - kMaxSigma * v0_sd > 0.0, "ReleaseScatter sd of V0", v0_sd,
                  "V0 - 7 sd > 0 at the aim V0 = " + format_double(aim.V0_mps) + " m/s");
  detail::require(aim.y0_m - kMaxSigma * y0_sd > 0.0, "ReleaseScatter sd of y0", y0_sd,
                  "y0 - 7 sd > 0 at the aim y0 = " + format_double(aim.y0_m) + " m");
}

Eigen::Matrix<double, 5, 5> semidefinite_cholesky(const Eigen::Matrix<double, 5, 5>& C) {
  Eigen::Matrix<double, 5, 5> L = Eigen::Matrix<double, 5, 5>::Zero();
  const double scale = std::max(C.diagonal().maxCoeff(), 0.0);
  for (int j = 0; j < 5; ++j) {
    double d = C(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (d <= kPivotTol * scale) {
      // Column j carries no scatter of its own; what remains of the row must be zero too.
      for (int i = j + 1; i < 5; ++i) {
        double r = C(i, j);
        for (int k = 0; k < j; ++k) r -= L(i, k) * L(j, k);
        detail::require(
            std::fabs(r) <= 1e-6 * std::sqrt(scale * std::max(C(i, i), 0.0)) + 1e-300,
            std::string("covariance(") + kReleaseField[i] + ", " + kReleaseField[j] + ")", C(i, j),
            "a positive semidefinite covariance (this entry makes it indefinite)");
      }
      detail::require(d >= -1e-9 * scale,
                      std::string("covariance(") + kReleaseField[j] + ", " + kReleaseField[j] +
                          ") after elimination",
                      d, ">= 0 (a positive semidefinite covariance)");
      continue;
    }
    L(j, j) = std::sqrt(d);
    for (int i = j + 1; i < 5; ++i) {
      double r = C(i, j);
      for (int k = 0; k < j; ++k) r -= L(i, k) * L(j, k);
      L(i, j) = r / L(j, j);
    }
  }
  return L;
}

double normal_quantile(double p) {
  detail::require(p > 0.0 && p < 1.0, "normal_quantile p", p, "0 < p < 1");
  // P. J. Acklam's rational approximation (relative error 1.15e-9), then one Halley step.
  static const double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,
                              -2.759285104469687e+02, 1.383577518672690e+02,
                              -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                              6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01,
                              -2.400758277161838e+00, -2.549732539343734e+00,
                              4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[4] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                              3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // Halley refinement on Phi(x) = erfc(-x / sqrt 2) / 2 (the tail form keeps small p accurate).
  const double e = (x < 0.0 ? 0.5 * std::erfc(-x / std::sqrt(2.0)) - p
                            : (1.0 - p) - 0.5 * std::erfc(x / std::sqrt(2.0)));
  const double u = e * std::sqrt(2.0 * kPi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double sorted_quantile(const std::vector<double>& s, double q) {
  detail::require(!s.empty(), "sorted_quantile sample size", 0, ">= 1");
  detail::require(q >= 0.0 && q <= 1.0, "sorted_quantile q", q, "0 <= q <= 1");
  const double h = q * static_cast<double>(s.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, s.size() - 1);
  return s[lo] + (h - static_cast<double>(lo)) * (s[hi] - s[lo]);
}

DistanceStats DistanceStats::of(std::vector<double> d) {
  detail::require(d.size() >= 2, "DistanceStats sample size", static_cast<double>(d.size()),
                  ">= 2");
  std::sort(d.begin(), d.end());
  DistanceStats s;
  const double n = static_cast<double>(d.size());
  s.mean_m = std::accumulate(d.begin(), d.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : d) ss += (x - s.mean_m) * (x - s.mean_m);
  s.std_m = std::sqrt(ss / (n - 1.0));
  s.p05_m = sorted_quantile(d, 0.05);
  s.p10_m = sorted_quantile(d, 0.10);
  s.p50_m = sorted_quantile(d, 0.50);
  s.p90_m = sorted_quantile(d, 0.90);
  s.p95_m = sorted_quantile(d, 0.95);
  return s;
}

void DispersionOptions::validate() const {
  detail::require(n_samples >= 16 && n_samples <= (1 << 24), "DispersionOptions::n_samples",
                  n_samples, "16 <= n_samples <= 2^24");
  detail::require(n_bootstrap >= 10 && n_bootstrap <= 100000, "DispersionOptions::n_bootstrap",
                  n_bootstrap, "10 <= n_bootstrap <= 100000");
  detail::require(conf_level > 0.0 && conf_level < 1.0, "DispersionOptions::conf_level", conf_level,
                  "0 < conf_level < 1");
  detail::require(n_threads >= 1 && n_threads <= 256, "DispersionOptions::n_threads", n_threads,
                  "1 <= n_threads <= 256");
  for (size_t i = 0; i < marks_m.size(); ++i)
    detail::require(std::isfinite(marks_m[i]),
                    "DispersionOptions::marks_m[" + std::to_string(i) + "]", marks_m[i], "finite");
  sim.validate();
}

// ---------------------------------------------------------------------------------------------
// Scattered flights.

namespace detail {

struct ScatterFlights::Worker {
  Simulator sim;
  FlightModel model;
};

ScatterFlights::ScatterFlights(const FlightModel& model, const Environment& env,
                               const ReleaseScatter& scatter, const SimOptions& sim, int n_threads)
    : env_(env),
      scatter_(scatter),
      L_(semidefinite_cholesky(scatter.release_covariance())),
      sim_(sim) {
  require(n_threads >= 1 && n_threads <= 256, "n_threads", n_threads, "1 <= n_threads <= 256");
  sim_.validate();
  sim_.rate_hz = 0.0;
  sim_.sample_times_s.clear();
  sim_.include_landing_sample = false;
  wind_effect_ = scatter.wind_mps != 0.0 || scatter.wind_sd_mps > 0.0;
  for (int w = 0; w < n_threads; ++w) {
    auto wk = std::make_unique<Worker>();
    wk->model = model;
    if (wind_effect_) wk->model.effects.push_back(make_effect(Wind::kName, {scatter.wind_mps}));
    workers_.push_back(std::move(wk));
  }
}

ScatterFlights::~ScatterFlights() = default;

bool ScatterFlights::active(int k) const {
  if (k == kInWind) return scatter_.wind_sd_mps > 0.0;
  return L_.col(k).cwiseAbs().maxCoeff() > 0.0;
}

ScatterDraw ScatterFlights::draw(const std::array<double, 5>& aim,
                                 const std::array<double, kNumScatterInputs>& z) const {
  ScatterDraw d{};
  for (int i = 0; i < 5; ++i) {
    double x = aim[i];
    for (int k = 0; k <= i; ++k) x += L_(i, k) * z[k];
    d[i] = x;
  }
  d[kInWind] = scatter_.wind_mps + scatter_.wind_sd_mps * z[kInWind];
  return d;
}

void ScatterFlights::fly(const std::vector<ScatterDraw>& draws, std::vector<double>& distance_m,
                         std::vector<double>* beyond_s) {
  const int n = static_cast<int>(draws.size());
  distance_m.assign(draws.size(), 0.0);
  if (beyond_s) beyond_s->assign(draws.size(), 0.0);
  parallel_for(n, static_cast<int>(workers_.size()), [&](int w, int i) {
    Worker& wk = *workers_[static_cast<size_t>(w)];
    const ScatterDraw& d = draws[static_cast<size_t>(i)];
    if (wind_effect_) wk.model.effects.back() = make_effect(Wind::kName, {d[kInWind]});
    const SimResult r = release_flight(wk.sim, wk.model, env_, d[kInV0], d[kInY0], d[kInTheta0],
                                       d[kInAlpha0], d[kInPhidot0], sim_);
    distance_m[static_cast<size_t>(i)] = r.distance_m;
    if (beyond_s) (*beyond_s)[static_cast<size_t>(i)] = r.time_beyond_table_s;
  });
  n_flights_ += n;
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// dispersion()

namespace {

// Saltelli 2010 first order and Jansen total order of input column `col` over rows idx.
struct SobolPair {
  double first, total;
};
SobolPair sobol_estimates(const std::vector<double>& fA, const std::vector<double>& fB,
                          const std::vector<double>& fAB, const std::vector<size_t>* idx) {
  const size_t n = idx ? idx->size() : fA.size();
  auto at = [&](size_t r) { return idx ? (*idx)[r] : r; };
  double sum = 0.0;
  for (size_t r = 0; r < n; ++r) sum += fA[at(r)] + fB[at(r)];
  const double mean = sum / (2.0 * static_cast<double>(n));
  double var = 0.0, s1 = 0.0, st = 0.0;
  for (size_t r = 0; r < n; ++r) {
    const size_t i = at(r);
    var += (fA[i] - mean) * (fA[i] - mean) + (fB[i] - mean) * (fB[i] - mean);
    s1 += fB[i] * (fAB[i] - fA[i]);
    st += (fA[i] - fAB[i]) * (fA[i] - fAB[i]);
  }
  var /= 2.0 * static_cast<double>(n);
  // A constant distance (no scatter that matters) has no sensitivity: 0, as SALib.
  if (!(var > 1e-300)) return {0.0, 0.0};
  return {s1 / static_cast<double>(n) / var, 0.5 * st / static_cast<double>(n) / var};
}

// The draws of one dispersion run in one batch: A (N rows), then -- for the Sobol indices -- B
// and AB_c (A with column c from B) for each active input c. Sobol dimensions: columns of A
// (0..d-1) and B (d..2d-1); at least one for a zero scatter.
std::vector<detail::ScatterDraw> saltelli_draws(const detail::ScatterFlights& flights,
                                                const ReleaseAim& aim, const std::vector<int>& act,
                                                bool sobol, const DispersionOptions& o) {
  const int d = static_cast<int>(act.size());
  const size_t N = static_cast<size_t>(o.n_samples);
  const SobolSequence seq(std::max(1, sobol ? 2 * d : d), o.seed);
  const std::array<double, 5> a5 = aim.as_array();
  auto z_of = [&](std::uint32_t i, int offset) {
    std::array<double, kNumScatterInputs> z{};
    for (int c = 0; c < d; ++c) z[act[c]] = normal_quantile(seq.uniform(i, offset + c));
    return z;
  };
  std::vector<detail::ScatterDraw> draws;
  draws.reserve(N * (sobol ? d + 2 : 1));
  std::vector<std::array<double, kNumScatterInputs>> zA(N), zB;
  for (size_t i = 0; i < N; ++i) zA[i] = z_of(static_cast<std::uint32_t>(i), 0);
  for (size_t i = 0; i < N; ++i) draws.push_back(flights.draw(a5, zA[i]));
  if (sobol) {
    zB.resize(N);
    for (size_t i = 0; i < N; ++i) zB[i] = z_of(static_cast<std::uint32_t>(i), d);
    for (size_t i = 0; i < N; ++i) draws.push_back(flights.draw(a5, zB[i]));
    for (int c = 0; c < d; ++c)
      for (size_t i = 0; i < N; ++i) {
        auto z = zA[i];
        z[act[c]] = zB[i][act[c]];
        draws.push_back(flights.draw(a5, z));
      }
  }
  return draws;
}

// The distance statistics of the first N flights: percentiles, the marks' probabilities, the
// share of flights beyond the alpha table.
void distance_summary(const DispersionOptions& o, DispersionResult& r) {
  const size_t N = r.distance_m.size();
  r.distance = DistanceStats::of(r.distance_m);
  for (double m : o.marks_m) {
    const auto beat =
        std::count_if(r.distance_m.begin(), r.distance_m.end(), [&](double x) { return x > m; });
    r.marks_m.push_back(m);
    r.mark_probability.push_back(static_cast<double>(beat) / static_cast<double>(N));
  }
  r.fraction_beyond_alpha_range =
      static_cast<double>(std::count_if(r.time_beyond_table_s.begin(), r.time_beyond_table_s.end(),
                                        [](double t) { return t > 0.0; })) /
      static_cast<double>(N);
}

// Saltelli/Jansen first-order and total indices of the active inputs from the N (d + 2)
// distances f (A, B, AB_c), with bootstrap intervals; fills r.f_B and r.f_AB.
SobolIndices sobol_indices(const std::vector<double>& f, const std::vector<int>& act,
                           const DispersionOptions& o, DispersionResult& r) {
  const int d = static_cast<int>(act.size());
  const size_t N = static_cast<size_t>(o.n_samples);
  SobolIndices s;
  r.f_B.assign(f.begin() + static_cast<long>(N), f.begin() + static_cast<long>(2 * N));
  for (int c = 0; c < d; ++c)
    r.f_AB.emplace_back(f.begin() + static_cast<long>((2 + c) * N),
                        f.begin() + static_cast<long>((3 + c) * N));
  const double zq = normal_quantile(0.5 * (1.0 + o.conf_level));
  // The estimators on outputs centred by their mean over all N (d + 2) flights, as SALib
  // (which standardises Y): the indices are ratios, so only the centring matters, and it
  // removes the mean distance's contribution to the first-order estimator's variance.
  const double centre = std::accumulate(f.begin(), f.end(), 0.0) / static_cast<double>(f.size());
  auto centred = [&](const std::vector<double>& v) {
    std::vector<double> c(v);
    for (double& x : c) x -= centre;
    return c;
  };
  const std::vector<double> cA = centred(r.distance_m), cB = centred(r.f_B);
  std::vector<std::vector<double>> cAB;
  for (const auto& v : r.f_AB) cAB.push_back(centred(v));
  // Bootstrap: resample b draws its N rows from its own stream (serially, so deterministic;
  // the same rows for every input, O(N) memory).
  std::vector<double> m1(d, 0.0), mt(d, 0.0), q1(d, 0.0), qt(d, 0.0);
  std::vector<size_t> rows(N);
  for (int b = 0; b < o.n_bootstrap; ++b) {
    SynthRng rng(derive_seed(o.seed, kStreamBootstrap + static_cast<std::uint64_t>(b)));
    for (auto& i : rows) i = static_cast<size_t>(rng.next() % N);
    for (int c = 0; c < d; ++c) {
      const SobolPair eb = sobol_estimates(cA, cB, cAB[c], &rows);
      m1[c] += eb.first;
      mt[c] += eb.total;
      q1[c] += eb.first * eb.first;
      qt[c] += eb.total * eb.total;
    }
  }
  const double nb = static_cast<double>(o.n_bootstrap);
  auto sd_of = [&](double sum, double sq) {
    return std::sqrt(std::max(0.0, (sq - sum * sum / nb) / (nb - 1.0)));
  };
  for (int c = 0; c < d; ++c) {
    const int k = act[c];
    const SobolPair e = sobol_estimates(cA, cB, cAB[c], nullptr);
    s.active[k] = true;
    s.first[k] = e.first;
    s.total[k] = e.total;
    s.first_conf[k] = zq * sd_of(m1[c], q1[c]);
    s.total_conf[k] = zq * sd_of(mt[c], qt[c]);
  }
  s.conf_level = o.conf_level;
  s.n_bootstrap = o.n_bootstrap;
  std::vector<double> all(r.distance_m);
  all.insert(all.end(), r.f_B.begin(), r.f_B.end());
  const double mean =
      std::accumulate(all.begin(), all.end(), 0.0) / static_cast<double>(all.size());
  double var = 0.0;
  for (double x : all) var += (x - mean) * (x - mean);
  s.variance_m2 = var / static_cast<double>(all.size());
  return s;
}

}  // namespace

DispersionResult dispersion(const FlightModel& model, const Environment& env, const ReleaseAim& aim,
                            const ReleaseScatter& scatter, const DispersionOptions& o) {
  aim.validate();
  scatter.validate(aim);
  o.validate();
  detail::ScatterFlights flights(model, env, scatter, o.sim, o.n_threads);
  std::vector<int> act;  // active inputs, in scatter_input_names() order
  for (int k = 0; k < kNumScatterInputs; ++k)
    if (flights.active(k)) act.push_back(k);
  const int d = static_cast<int>(act.size());
  const bool sobol = o.sobol && d > 0;
  const size_t N = static_cast<size_t>(o.n_samples);
  const std::vector<detail::ScatterDraw> draws = saltelli_draws(flights, aim, act, sobol, o);
  std::vector<double> f, beyond;
  flights.fly(draws, f, &beyond);

  DispersionResult r;
  r.aim = aim;
  r.scatter = scatter;
  r.n_samples = o.n_samples;
  r.seed = o.seed;
  r.inputs.assign(draws.begin(), draws.begin() + static_cast<long>(N));
  r.distance_m.assign(f.begin(), f.begin() + static_cast<long>(N));
  r.time_beyond_table_s.assign(beyond.begin(), beyond.begin() + static_cast<long>(N));
  distance_summary(o, r);
  if (sobol) r.sobol = sobol_indices(f, act, o, r);
  r.n_flights = flights.n_flights();
  std::ostringstream msg;
  msg << r.n_flights << " flights (" << N << " draws"
      << (sobol ? ", Sobol indices of " + std::to_string(d) + " inputs" : "") << ")";
  r.message = msg.str();
  return r;
}

std::string DispersionResult::brief_report() const {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3);
  os << "aim V0 " << aim.V0_mps << " m/s, theta0 " << aim.theta0_deg << " deg, alpha0 "
     << aim.alpha0_deg << " deg, phidot0 " << aim.phidot0_rad_s << " rad/s, y0 " << aim.y0_m
     << " m\n";
  const auto C = scatter.release_covariance();
  os << "scatter (sd): V0 " << std::sqrt(C(0, 0)) << " m/s, theta0 " << std::sqrt(C(1, 1))
     << " deg, alpha0 " << std::sqrt(C(2, 2)) << " deg, phidot0 " << std::sqrt(C(3, 3))
     << " rad/s, y0 " << std::sqrt(C(4, 4)) << " m"
     << (scatter.covariance ? " (full covariance)" : "") << ", wind " << scatter.wind_mps << " +- "
     << scatter.wind_sd_mps << " m/s\n";
  os << "distance over " << n_samples << " draws: mean " << distance.mean_m << " m, sd "
     << distance.std_m << " m; p05 " << distance.p05_m << ", p10 " << distance.p10_m << ", p50 "
     << distance.p50_m << ", p90 " << distance.p90_m << ", p95 " << distance.p95_m << " m\n";
  for (size_t i = 0; i < marks_m.size(); ++i)
    os << "P(distance > " << marks_m[i] << " m) = " << mark_probability[i] << "\n";
  os << "flights leaving the measured alpha range: " << 100.0 * fraction_beyond_alpha_range
     << " %\n";
  if (sobol) {
    os << "Sobol indices (first order, total; +- half-width of the interval):\n";
    int best = -1;
    for (int k = 0; k < kNumScatterInputs; ++k) {
      if (!sobol->active[k]) continue;
      if (best < 0 || sobol->total[k] > sobol->total[best]) best = k;
      os << "  " << std::left << std::setw(8) << scatter_input_names()[k] << std::right << " S "
         << std::setw(7) << sobol->first[k] << " +- " << sobol->first_conf[k] << "   ST "
         << std::setw(7) << sobol->total[k] << " +- " << sobol->total_conf[k] << "\n";
    }
    if (best >= 0)
      os << "the release variable that matters most: " << scatter_input_names()[best]
         << " (total index " << sobol->total[best] << ")\n";
  }
  os << message;
  return os.str();
}

}  // namespace turbojav

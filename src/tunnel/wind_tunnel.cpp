// Wind-tunnel reduction: eq. (1) per sample, per-alpha statistics, weighted least-squares
// Reynolds test with run-wise balance offsets, and the CSV outputs of Fig. 2.
#include "turbojav/wind_tunnel.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "common/stats.hpp"
#include "io/csv_cells.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {
namespace {

constexpr const char* kCoefName[3] = {"Cd", "Cl", "Cm"};
// Two speeds (or Re values) closer than this relative amount are the same set point.
constexpr double kSameValueRel = 1e-9;

using detail::parse_finite_double;
using detail::trim;

bool same_value(double a, double b) {
  return std::fabs(a - b) <= kSameValueRel * std::max(std::fabs(a), std::fabs(b));
}

std::string line_ref(const WindTunnelSample& s) {
  return s.line > 0 ? "line " + std::to_string(s.line) : "sample";
}

// Per-sample quantities, folded to alpha >= 0 by symmetry: Cd(-a) = Cd(a), Cl and Cm odd.
struct Derived {
  double re = 0.0, q_Pa = 0.0;
  double alpha_abs_deg = 0.0;    // |alpha|
  double sign = 1.0;             // -1 if the sample was taken at alpha < 0
  std::array<double, 3> c{};     // folded coefficients
  std::array<double, 3> load{};  // as measured (for the weights)
};

Derived derive(const WindTunnelSample& s, const JavelinModel& jav) {
  const Air air = make_air(s.temperature_C, s.pressure_Pa);
  Derived d;
  d.re = reynolds(air, s.U_mps, jav.length_m);
  d.q_Pa = 0.5 * air.rho_kgm3 * s.U_mps * s.U_mps;
  const AeroCoefficients c =
      tunnel_coefficients({s.drag_N, s.lift_N, s.moment_Nm}, air, s.U_mps, jav);
  d.alpha_abs_deg = std::fabs(s.alpha_deg);
  d.sign = s.alpha_deg < 0.0 ? -1.0 : 1.0;
  d.c = {c.cd, d.sign * c.cl, d.sign * c.cm};
  d.load = {s.drag_N, s.lift_N, s.moment_Nm};
  return d;
}

// Plain mean and sample std of common/stats.hpp.
double mean_of(const std::vector<double>& v) { return detail::mean(v); }
double std_of(const std::vector<double>& v) { return detail::sample_std(v); }

// Regularised incomplete beta I_x(a, b) by Lentz's continued fraction.
double betacf(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  double qab = a + b, qap = a + 1.0, qam = a - 1.0, c = 1.0, d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 500; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < kEps) break;
  }
  return h;
}
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double bt = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                             a * std::log(x) + b * std::log(1.0 - x));
  if (x < (a + 1.0) / (a + b + 2.0)) return bt * betacf(a, b, x) / a;
  return 1.0 - bt * betacf(b, a, 1.0 - x) / b;
}
double student_t_cdf(double t, double dof) {
  const double x = dof / (dof + t * t);
  const double tail = 0.5 * incomplete_beta(0.5 * dof, 0.5, x);
  return t >= 0.0 ? 1.0 - tail : tail;
}

}  // namespace

namespace detail {
double student_t_quantile(double p, double dof) {
  require(std::isfinite(p) && p > 0.0 && p < 1.0, "student_t_quantile p", p, "0 < p < 1");
  require(std::isfinite(dof) && dof > 0.0, "student_t_quantile dof", dof, "> 0");
  if (p == 0.5) return 0.0;
  if (p < 0.5) return -student_t_quantile(1.0 - p, dof);
  double lo = 0.0, hi = 1.0;
  while (student_t_cdf(hi, dof) < p && hi < 1e12) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (student_t_cdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Input

WindTunnelData read_wind_tunnel_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "cannot open file for reading");
  long ln = 0;
  const std::vector<std::string> header = detail::read_csv_header(in, path, ln);
  std::string line;
  const std::vector<std::string> need = {"run",       "temperature_C", "pressure_Pa", "U_mps",
                                         "alpha_deg", "drag_N",        "lift_N",      "moment_Nm"};
  std::array<int, 8> col{};
  for (size_t k = 0; k < need.size(); ++k) {
    auto it = std::find(header.begin(), header.end(), need[k]);
    if (it == header.end()) {
      std::string have;
      for (auto& h : header) have += (have.empty() ? "" : ",") + h;
      throw DataError(path, ln, "missing column '" + need[k] + "' (header is: " + have + ")");
    }
    col[k] = static_cast<int>(it - header.begin());
  }
  WindTunnelData data;
  data.path = path;
  // Blank temperature/pressure cells are filled from the run's other rows afterwards.
  std::vector<std::array<bool, 2>> blank;
  while (std::getline(in, line)) {
    ++ln;
    const std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    const auto cells = detail::split_csv_line(tl);
    if (cells.size() != header.size())
      throw DataError(path, ln,
                      "expected " + std::to_string(header.size()) + " fields, found " +
                          std::to_string(cells.size()));
    std::array<double, 8> v{};
    std::array<bool, 2> bl{false, false};
    for (size_t k = 0; k < need.size(); ++k) {
      const std::string& c = cells[col[k]];
      if ((k == 1 || k == 2) && c.empty()) {
        bl[k - 1] = true;
        continue;
      }
      if (!parse_finite_double(c, v[k]))
        throw DataError(path, ln, "field '" + need[k] + "' = '" + c + "' is not a finite number");
    }
    if (v[0] != std::floor(v[0]) || v[0] < 0.0 || v[0] > 1e9)
      throw DataError(path, ln,
                      "field 'run' = '" + cells[col[0]] + "', need a non-negative whole number");
    WindTunnelSample s;
    s.run = static_cast<int>(v[0]);
    s.temperature_C = v[1];
    s.pressure_Pa = v[2];
    s.U_mps = v[3];
    s.alpha_deg = v[4];
    s.drag_N = v[5];
    s.lift_N = v[6];
    s.moment_Nm = v[7];
    s.line = ln;
    data.samples.push_back(s);
    blank.push_back(bl);
  }
  if (data.samples.empty()) throw DataError(path, ln, "no data rows after the header");
  // Fill blank temperature/pressure from the first row of the run that states them.
  for (int k = 0; k < 2; ++k) {
    const char* field = k == 0 ? "temperature_C" : "pressure_Pa";
    std::map<int, double> known;
    for (size_t i = 0; i < data.samples.size(); ++i)
      if (!blank[i][k] && !known.count(data.samples[i].run))
        known[data.samples[i].run] =
            k == 0 ? data.samples[i].temperature_C : data.samples[i].pressure_Pa;
    for (size_t i = 0; i < data.samples.size(); ++i) {
      if (!blank[i][k]) continue;
      auto it = known.find(data.samples[i].run);
      if (it == known.end())
        throw DataError(path, data.samples[i].line,
                        "run " + std::to_string(data.samples[i].run) + " has no " + field +
                            " in any row (need the run's tunnel air " + field + ")");
      (k == 0 ? data.samples[i].temperature_C : data.samples[i].pressure_Pa) = it->second;
    }
  }
  validate_wind_tunnel(data);
  return data;
}

void validate_wind_tunnel(const WindTunnelData& data) {
  const std::string file = data.path.empty() ? "<wind tunnel data>" : data.path;
  if (data.samples.empty()) throw DataError(file, 0, "no samples");
  std::map<int, const WindTunnelSample*> first_of_run;
  std::map<std::tuple<int, double, double>, const WindTunnelSample*> seen;
  for (const auto& s : data.samples) {
    auto bad = [&](const std::string& what) { throw DataError(file, s.line, what); };
    auto fin = [&](double v, const char* f) {
      if (!std::isfinite(v)) bad(std::string("field '") + f + "' is not a finite number");
    };
    fin(s.temperature_C, "temperature_C");
    fin(s.pressure_Pa, "pressure_Pa");
    fin(s.U_mps, "U_mps");
    fin(s.alpha_deg, "alpha_deg");
    fin(s.drag_N, "drag_N");
    fin(s.lift_N, "lift_N");
    fin(s.moment_Nm, "moment_Nm");
    if (s.run < 0) bad("run = " + std::to_string(s.run) + ", need run >= 0");
    if (!(s.U_mps > 0.0))
      bad("U_mps = " + format_double(s.U_mps) + ", need a free-stream speed U_mps > 0");
    if (!(std::fabs(s.alpha_deg) < 89.0))
      bad("alpha_deg = " + format_double(s.alpha_deg) + ", need -89 < alpha_deg < 89");
    try {
      (void)make_air(s.temperature_C, s.pressure_Pa);
    } catch (const InvalidInput& e) {
      bad(std::string("run ") + std::to_string(s.run) + ": " + e.what());
    }
    auto it = first_of_run.find(s.run);
    if (it == first_of_run.end()) {
      first_of_run[s.run] = &s;
    } else {
      const WindTunnelSample& f = *it->second;
      if (s.temperature_C != f.temperature_C || s.pressure_Pa != f.pressure_Pa)
        bad("run " + std::to_string(s.run) + " has temperature_C = " +
            format_double(s.temperature_C) + ", pressure_Pa = " + format_double(s.pressure_Pa) +
            " but " + line_ref(f) + " of the same run has " + format_double(f.temperature_C) +
            ", " + format_double(f.pressure_Pa) +
            " (tunnel air must be constant within a run; give each condition its own run id)");
    }
    const auto key = std::make_tuple(s.run, s.U_mps, s.alpha_deg);
    auto d = seen.find(key);
    if (d != seen.end())
      bad("duplicated row: run " + std::to_string(s.run) + ", U_mps " + format_double(s.U_mps) +
          ", alpha_deg " + format_double(s.alpha_deg) + " already given at " +
          line_ref(*d->second));
    seen[key] = &s;
  }
}

std::string wind_tunnel_csv(const WindTunnelData& data) {
  std::ostringstream os;
  os << "run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm\n";
  for (const auto& s : data.samples)
    os << s.run << "," << format_double(s.temperature_C) << "," << format_double(s.pressure_Pa)
       << "," << format_double(s.U_mps) << "," << format_double(s.alpha_deg) << ","
       << format_double(s.drag_N) << "," << format_double(s.lift_N) << ","
       << format_double(s.moment_Nm) << "\n";
  return os.str();
}

TunnelLoads tunnel_loads(const AeroCoefficients& c, const Air& air, double U_mps,
                         const JavelinModel& jav) {
  detail::require(std::isfinite(U_mps) && U_mps > 0.0, "U_mps", U_mps, "> 0");
  const double qs = 0.5 * air.rho_kgm3 * U_mps * U_mps * jav.area_m2;
  return {qs * c.cd, qs * c.cl, qs * jav.length_m * c.cm};
}

AeroCoefficients tunnel_coefficients(const TunnelLoads& l, const Air& air, double U_mps,
                                     const JavelinModel& jav) {
  detail::require(std::isfinite(U_mps) && U_mps > 0.0, "U_mps", U_mps, "> 0");
  const double qs = 0.5 * air.rho_kgm3 * U_mps * U_mps * jav.area_m2;
  return {l.drag_N / qs, l.lift_N / qs, l.moment_Nm / (qs * jav.length_m)};
}

void ReductionOptions::validate() const {
  detail::require(std::isfinite(confidence) && confidence > 0.0 && confidence < 1.0,
                  "ReductionOptions::confidence", confidence, "0 < confidence < 1");
  detail::require(std::isfinite(rel_uncertainty) && rel_uncertainty >= 0.0,
                  "ReductionOptions::rel_uncertainty", rel_uncertainty, ">= 0");
  detail::require(std::isfinite(force_floor_N) && force_floor_N > 0.0,
                  "ReductionOptions::force_floor_N", force_floor_N, "> 0");
  detail::require(std::isfinite(moment_floor_Nm) && moment_floor_Nm > 0.0,
                  "ReductionOptions::moment_floor_Nm", moment_floor_Nm, "> 0");
  detail::require(std::isfinite(relevance_fraction) && relevance_fraction >= 0.0,
                  "ReductionOptions::relevance_fraction", relevance_fraction, ">= 0");
  detail::require(std::isfinite(peak_window_deg) && peak_window_deg >= 0.0,
                  "ReductionOptions::peak_window_deg", peak_window_deg, ">= 0");
}

// ---------------------------------------------------------------------------------------------
// Reduction

namespace {

struct ChannelFit {
  Eigen::VectorXd beta, se;
  double chi2 = 0.0, dof = 0.0;
};

// Weighted least squares with rank check; covariance scaled by chi^2/dof.
bool wls(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& w,
         ChannelFit& out) {
  const Eigen::VectorXd sw = w.array().sqrt();
  const Eigen::MatrixXd Xw = sw.asDiagonal() * X;
  const Eigen::VectorXd yw = sw.asDiagonal() * y;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xw, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(1e-10);
  if (svd.rank() < X.cols()) return false;
  out.beta = svd.solve(yw);
  const Eigen::VectorXd r = yw - Xw * out.beta;
  out.chi2 = r.squaredNorm();
  out.dof = static_cast<double>(X.rows() - X.cols());
  const Eigen::VectorXd sv = svd.singularValues();
  const Eigen::MatrixXd V = svd.matrixV();
  const Eigen::MatrixXd cov =
      V * sv.array().inverse().square().matrix().asDiagonal() * V.transpose();
  const double phi = out.dof > 0 ? out.chi2 / out.dof : std::numeric_limits<double>::quiet_NaN();
  out.se = (cov.diagonal() * phi).array().sqrt();
  return true;
}

// The passes of reduce_wind_tunnel(), in order; each fills its part of the AeroReduction.

// The samples indexed by their |alpha| and run (both sorted ascending).
struct SampleIndex {
  std::vector<double> alphas;  // distinct |alpha| [deg]
  std::vector<int> runs;       // distinct run ids
  std::vector<int> ai, ri;     // per sample: index into alphas, runs
  bool folded = false;         // some sample had alpha < 0
};

SampleIndex index_samples(const WindTunnelData& data, const std::vector<Derived>& dv) {
  const size_t N = data.samples.size();
  SampleIndex x;
  for (size_t i = 0; i < N; ++i) {
    const auto& s = data.samples[i];
    if (std::find(x.alphas.begin(), x.alphas.end(), dv[i].alpha_abs_deg) == x.alphas.end())
      x.alphas.push_back(dv[i].alpha_abs_deg);
    if (std::find(x.runs.begin(), x.runs.end(), s.run) == x.runs.end()) x.runs.push_back(s.run);
    x.folded = x.folded || dv[i].sign < 0.0;
  }
  std::sort(x.alphas.begin(), x.alphas.end());
  std::sort(x.runs.begin(), x.runs.end());
  detail::require(x.alphas.size() >= 2, "wind tunnel distinct alpha_deg count",
                  static_cast<double>(x.alphas.size()), ">= 2 (a table needs several angles)");
  x.ai.resize(N);
  x.ri.resize(N);
  for (size_t i = 0; i < N; ++i) {
    x.ai[i] = static_cast<int>(
        std::lower_bound(x.alphas.begin(), x.alphas.end(), dv[i].alpha_abs_deg) - x.alphas.begin());
    x.ri[i] = static_cast<int>(std::lower_bound(x.runs.begin(), x.runs.end(), data.samples[i].run) -
                               x.runs.begin());
  }
  return x;
}

// Re range and the slopes' reference exp(mean ln Re).
void reynolds_range(const std::vector<Derived>& dv, AeroReduction& r) {
  double sum_ln = 0.0;
  r.re_min = std::numeric_limits<double>::infinity();
  r.re_max = 0.0;
  for (const auto& d : dv) {
    sum_ln += std::log(d.re);
    r.re_min = std::min(r.re_min, d.re);
    r.re_max = std::max(r.re_max, d.re);
  }
  r.re_ref = std::exp(sum_ln / static_cast<double>(dv.size()));
}

// Plain statistics per alpha (mean, sample std, counts), and the warnings on coverage.
void alpha_statistics(const WindTunnelData& data, const std::vector<Derived>& dv,
                      const SampleIndex& x, AeroReduction& r) {
  const size_t N = data.samples.size(), A = x.alphas.size(), R = x.runs.size();
  r.alphas.resize(A);
  for (size_t a = 0; a < A; ++a) {
    AlphaStats& st = r.alphas[a];
    st.alpha_deg = x.alphas[a];
    std::array<std::vector<double>, 3> c;
    std::set<int> rs;
    std::vector<double> us, res;
    st.re_min = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < N; ++i) {
      if (x.ai[i] != static_cast<int>(a)) continue;
      for (int k = 0; k < 3; ++k) c[k].push_back(dv[i].c[k]);
      rs.insert(data.samples[i].run);
      if (std::none_of(us.begin(), us.end(),
                       [&](double u) { return same_value(u, data.samples[i].U_mps); }))
        us.push_back(data.samples[i].U_mps);
      if (std::none_of(res.begin(), res.end(), [&](double v) { return same_value(v, dv[i].re); }))
        res.push_back(dv[i].re);
      st.re_min = std::min(st.re_min, dv[i].re);
      st.re_max = std::max(st.re_max, dv[i].re);
    }
    st.n = static_cast<int>(c[0].size());
    st.n_runs = static_cast<int>(rs.size());
    st.n_speeds = static_cast<int>(us.size());
    st.slope_testable = res.size() >= 2;
    for (int k = 0; k < 3; ++k) {
      st.mean[k] = mean_of(c[k]);
      st.std[k] = std_of(c[k]);
    }
    if (st.n_runs < static_cast<int>(R))
      r.warnings.push_back("alpha " + format_double(st.alpha_deg) + " deg was measured in " +
                           std::to_string(st.n_runs) + " of " + std::to_string(R) + " runs");
    if (!st.slope_testable)
      r.warnings.push_back("alpha " + format_double(st.alpha_deg) +
                           " deg: a single Reynolds number, the Re dependence cannot be tested");
  }
}

// The Reynolds test: one weighted least-squares fit per channel (intercept and slope per alpha,
// a balance offset per run when identifiable), then the slopes' intervals, significance and
// practical relevance.
void reynolds_test(const WindTunnelData& data, const std::vector<Derived>& dv, const SampleIndex& x,
                   const JavelinModel& jav, const ReductionOptions& opt, AeroReduction& r) {
  const size_t N = data.samples.size(), A = x.alphas.size(), R = x.runs.size();
  std::vector<int> slope_col(A, -1);
  int P = static_cast<int>(A);
  for (size_t a = 0; a < A; ++a)
    if (r.alphas[a].slope_testable) slope_col[a] = P++;
  const int P_no_offsets = P;
  bool offsets = opt.run_offsets;
  r.runs.resize(R);
  for (size_t j = 0; j < R; ++j) {
    r.runs[j].run = x.runs[j];
    for (size_t i = 0; i < N; ++i)
      if (x.ri[i] == static_cast<int>(j)) {
        r.runs[j].temperature_C = data.samples[i].temperature_C;
        r.runs[j].pressure_Pa = data.samples[i].pressure_Pa;
        break;
      }
  }
  std::array<ChannelFit, 3> fits;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const int Pk = offsets ? P_no_offsets + static_cast<int>(R) : P_no_offsets;
    bool ok = static_cast<int>(N) > Pk;
    for (int k = 0; k < 3 && ok; ++k) {
      Eigen::MatrixXd X = Eigen::MatrixXd::Zero(static_cast<int>(N), Pk);
      Eigen::VectorXd y(static_cast<int>(N)), w(static_cast<int>(N));
      for (size_t i = 0; i < N; ++i) {
        const int ii = static_cast<int>(i);
        const double scale = dv[i].q_Pa * jav.area_m2 * (k == 2 ? jav.length_m : 1.0);
        X(ii, x.ai[i]) = 1.0;
        if (slope_col[x.ai[i]] >= 0) X(ii, slope_col[x.ai[i]]) = std::log(dv[i].re / r.re_ref);
        // A folded sample sees the lift/moment offset with the opposite sign.
        if (offsets) X(ii, P_no_offsets + x.ri[i]) = (k == 0 ? 1.0 : dv[i].sign) / scale;
        y(ii) = dv[i].c[k];
        const double floor = k == 2 ? opt.moment_floor_Nm : opt.force_floor_N;
        const double sigma =
            std::max(opt.rel_uncertainty * std::fabs(dv[i].load[k]), floor) / scale;
        w(ii) = 1.0 / (sigma * sigma);
      }
      ok = wls(X, y, w, fits[k]);
    }
    if (ok) break;
    if (offsets && attempt == 0) {
      r.warnings.push_back(
          "run-wise balance offsets are not identifiable from these speeds (each run needs "
          "several speeds); Re test done without them");
      offsets = false;
      continue;
    }
    throw InvalidInput(
        "wind tunnel data: too few samples or speeds to fit the coefficients and their Re "
        "slopes (" +
        std::to_string(N) + " samples)");
  }
  if (x.folded)
    r.warnings.push_back(
        "samples at alpha < 0 were folded onto |alpha| by symmetry (Cd even, "
        "Cl and Cm odd)");
  r.dof = fits[0].dof;
  r.t_quantile = detail::student_t_quantile(0.5 * (1.0 + opt.confidence), r.dof);
  double ns = 0.0;
  for (int k = 0; k < 3; ++k) {
    r.channel_noise_scale[k] = std::sqrt(fits[k].chi2 / fits[k].dof);
    ns += r.channel_noise_scale[k] / 3.0;
  }
  r.noise_scale = ns;
  if (offsets)
    for (size_t j = 0; j < R; ++j)
      for (int k = 0; k < 3; ++k) {
        r.runs[j].offset[k] = fits[k].beta(P_no_offsets + static_cast<int>(j));
        r.runs[j].offset_se[k] = fits[k].se(P_no_offsets + static_cast<int>(j));
      }

  std::array<double, 3> scale{};
  for (const auto& st : r.alphas)
    for (int k = 0; k < 3; ++k) scale[k] = std::max(scale[k], std::fabs(st.mean[k]));
  const double dln = std::log(r.re_max / r.re_min);
  for (size_t a = 0; a < A; ++a) {
    AlphaStats& st = r.alphas[a];
    for (int k = 0; k < 3; ++k) {
      st.intercept[k] = fits[k].beta(static_cast<int>(a));
      st.intercept_se[k] = fits[k].se(static_cast<int>(a));
      if (slope_col[a] < 0) continue;
      st.slope[k] = fits[k].beta(slope_col[a]);
      st.slope_se[k] = fits[k].se(slope_col[a]);
      st.slope_lo[k] = st.slope[k] - r.t_quantile * st.slope_se[k];
      st.slope_hi[k] = st.slope[k] + r.t_quantile * st.slope_se[k];
      // Odd coefficients vanish at alpha = 0 by symmetry: no Re dependence to find there.
      const bool odd_at_zero = k > 0 && st.alpha_deg == 0.0;
      st.significant[k] = !odd_at_zero && (st.slope_lo[k] > 0.0 || st.slope_hi[k] < 0.0);
      const double ref = std::max(std::fabs(st.mean[k]), 0.1 * scale[k]);
      st.relevant[k] =
          st.significant[k] && std::fabs(st.slope[k]) * dln >= opt.relevance_fraction * ref;
    }
  }
}

// The table: plain means; slopes when any is significant and practically relevant.
void build_table(const ReductionOptions& opt, AeroReduction& r) {
  AeroTableData& t = r.table;
  for (const auto& st : r.alphas) {
    t.alpha_deg.push_back(st.alpha_deg);
    t.cd.push_back(st.mean[0]);
    t.cl.push_back(st.mean[1]);
    t.cm.push_back(st.mean[2]);
    r.slopes_in_table = r.slopes_in_table || st.relevant[0] || st.relevant[1] || st.relevant[2];
  }
  std::ostringstream rule;
  rule << "slope columns are written when at least one slope is significant ("
       << opt.confidence * 100
       << " % interval excludes 0) and practically relevant (|slope| ln(Re_max/Re_min) >= "
       << opt.relevance_fraction << " x max(|mean c|, 0.1 max_alpha |mean c|)); then "
       << (opt.zero_insignificant_slopes ? "every significant slope is written as estimated and "
                                           "the others as 0"
                                         : "every slope is written as estimated")
       << "; odd coefficients (Cl, Cm) have slope 0 at alpha = 0 by symmetry";
  r.slope_rule = rule.str();
  if (r.slopes_in_table) {
    t.re_ref = r.re_ref;
    for (const auto& st : r.alphas) {
      std::array<double, 3> s{};
      for (int k = 0; k < 3; ++k) {
        const bool odd_at_zero = k > 0 && st.alpha_deg == 0.0;
        const bool keep = st.slope_testable && !odd_at_zero &&
                          (st.significant[k] || !opt.zero_insignificant_slopes);
        s[k] = keep ? st.slope[k] : 0.0;
      }
      t.dcd_dlnre.push_back(s[0]);
      t.dcl_dlnre.push_back(s[1]);
      t.dcm_dlnre.push_back(s[2]);
    }
  }
}

// The data-quality checks (reported, never fatal), and the status they give.
void quality_checks(const ReductionOptions& opt, AeroReduction& r) {
  const AeroTableData& t = r.table;
  const std::vector<double>& alphas = t.alpha_deg;
  const size_t A = alphas.size();
  ReductionChecks& ch = r.checks;
  ch.cd_monotone = true;
  for (size_t a = 1; a < A; ++a) ch.cd_monotone = ch.cd_monotone && t.cd[a] > t.cd[a - 1];
  size_t pl = 0, pm = 0;
  for (size_t a = 0; a < A; ++a) {
    if (std::fabs(t.cl[a]) > std::fabs(t.cl[pl])) pl = a;
    if (std::fabs(t.cm[a]) > std::fabs(t.cm[pm])) pm = a;
  }
  ch.cl_peak_alpha_deg = alphas[pl];
  ch.cm_peak_alpha_deg = alphas[pm];
  ch.cl_peak_near_40 = std::fabs(alphas[pl] - 40.0) <= opt.peak_window_deg;
  ch.cm_peak_near_40 = std::fabs(alphas[pm] - 40.0) <= opt.peak_window_deg;
  ch.cm_negative = true;
  for (size_t a = 0; a < A; ++a)
    if (alphas[a] > 0.0) ch.cm_negative = ch.cm_negative && t.cm[a] < 0.0;
  std::vector<std::string> failed;
  if (!ch.cd_monotone) failed.push_back("mean Cd does not rise monotonically with alpha");
  if (!ch.cl_peak_near_40)
    failed.push_back("|Cl| peaks at alpha = " + format_double(alphas[pl]) +
                     " deg, not near 40 deg");
  if (!ch.cm_peak_near_40)
    failed.push_back("|Cm| peaks at alpha = " + format_double(alphas[pm]) +
                     " deg, not near 40 deg");
  if (!ch.cm_negative)
    failed.push_back("mean Cm is not negative at every alpha > 0 (statically unstable somewhere)");
  for (const auto& f : failed) r.warnings.push_back("check failed: " + f);
  if (!failed.empty()) {
    r.status = Status::kWarnings;
    r.message =
        std::to_string(failed.size()) + (failed.size() == 1 ? " check" : " checks") + " failed: ";
    for (size_t i = 0; i < failed.size(); ++i) r.message += (i ? "; " : "") + failed[i];
  }
}

}  // namespace

AeroReduction reduce_wind_tunnel(const WindTunnelData& data, const JavelinModel& jav,
                                 const ReductionOptions& opt) {
  opt.validate();
  jav.validate();
  validate_wind_tunnel(data);
  std::vector<Derived> dv(data.samples.size());
  for (size_t i = 0; i < data.samples.size(); ++i) dv[i] = derive(data.samples[i], jav);
  AeroReduction r;
  const SampleIndex x = index_samples(data, dv);
  reynolds_range(dv, r);
  alpha_statistics(data, dv, x, r);
  reynolds_test(data, dv, x, jav, opt, r);
  build_table(opt, r);
  quality_checks(opt, r);
  (void)AeroTable(r.table);  // the table itself must be valid for the simulator
  return r;
}

// ---------------------------------------------------------------------------------------------
// Output

std::string AeroReduction::brief_report() const {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "Reynolds number range " << re_min << " .. " << re_max
     << " (Re_ref = exp(mean ln Re) = " << re_ref << "), " << (runs.size()) << " runs, "
     << alphas.size() << " angles\n";
  os << "noise relative to the nominal balance uncertainty (sqrt chi2/dof): drag "
     << channel_noise_scale[0] << ", lift " << channel_noise_scale[1] << ", moment "
     << channel_noise_scale[2] << "; dof " << dof << "\n\n";
  os << " alpha_deg   n        Cd    Cd_std        Cl    Cl_std        Cm    Cm_std\n";
  for (const auto& s : alphas) {
    os << std::setw(10) << s.alpha_deg << std::setw(4) << s.n;
    for (int k = 0; k < 3; ++k)
      os << std::setw(10) << std::setprecision(5) << s.mean[k] << std::setw(10)
         << std::setprecision(3) << s.std[k];
    os << "\n";
  }
  os << std::setprecision(4);
  os << "\nReynolds dependence, slope dc/dlnRe ["
     << "interval], * = significant, ! = also "
        "practically relevant:\n alpha_deg";
  for (int k = 0; k < 3; ++k) os << std::setw(31) << (std::string("d") + kCoefName[k] + "/dlnRe ");
  os << "\n";
  for (const auto& s : alphas) {
    os << std::setw(10) << s.alpha_deg;
    for (int k = 0; k < 3; ++k) {
      std::ostringstream c;
      c << std::setprecision(3);
      if (!s.slope_testable) {
        c << "untestable";
      } else {
        c << s.slope[k] << " [" << s.slope_lo[k] << "," << s.slope_hi[k] << "]"
          << (s.relevant[k] ? "!" : (s.significant[k] ? "*" : " "));
      }
      os << std::setw(31) << c.str();
    }
    os << "\n";
  }
  os << "\nrun-wise balance offsets (drag N, lift N, moment N m):\n";
  for (const auto& ro : runs)
    os << "  run " << ro.run << " (T " << ro.temperature_C << " C, p " << ro.pressure_Pa
       << " Pa): " << ro.offset[0] << " +- " << ro.offset_se[0] << ", " << ro.offset[1] << " +- "
       << ro.offset_se[1] << ", " << ro.offset[2] << " +- " << ro.offset_se[2] << "\n";
  os << "\n"
     << (slopes_in_table ? "Re dependence found: the table carries dCd_dlnRe,dCl_dlnRe,dCm_dlnRe "
                           "and Re_ref"
                         : "no significant, relevant Re dependence: plain means only")
     << "\n(rule: " << slope_rule << ")\n";
  os << "\nchecks: Cd monotone " << (checks.cd_monotone ? "yes" : "NO") << "; |Cl| peak at "
     << checks.cl_peak_alpha_deg << " deg "
     << (checks.cl_peak_near_40 ? "(near 40)" : "(NOT near 40)") << "; |Cm| peak at "
     << checks.cm_peak_alpha_deg << " deg "
     << (checks.cm_peak_near_40 ? "(near 40)" : "(NOT near 40)") << "; Cm < 0 for alpha > 0 "
     << (checks.cm_negative ? "yes" : "NO") << "\n";
  return os.str();
}

std::string reduction_csv(const AeroReduction& r) {
  std::ostringstream os;
  os << "alpha_deg,Cd,Cl,Cm,Cd_std,Cl_std,Cm_std,n";
  if (r.slopes_in_table) os << ",dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref";
  os << "\n";
  for (size_t a = 0; a < r.alphas.size(); ++a) {
    const AlphaStats& s = r.alphas[a];
    os << format_double(s.alpha_deg);
    for (int k = 0; k < 3; ++k) os << "," << format_double(s.mean[k]);
    for (int k = 0; k < 3; ++k) os << "," << format_double(s.std[k]);
    os << "," << s.n;
    if (r.slopes_in_table)
      os << "," << format_double(r.table.dcd_dlnre[a]) << "," << format_double(r.table.dcl_dlnre[a])
         << "," << format_double(r.table.dcm_dlnre[a]) << "," << format_double(r.table.re_ref);
    os << "\n";
  }
  return os.str();
}

std::string re_slopes_csv(const AeroReduction& r) {
  std::ostringstream os;
  os << "alpha_deg,n,coefficient,mean,std,intercept,intercept_se,slope_per_lnRe,slope_se,"
        "slope_lo,slope_hi,significant,relevant\n";
  for (const auto& s : r.alphas)
    for (int k = 0; k < 3; ++k) {
      os << format_double(s.alpha_deg) << "," << s.n << "," << kCoefName[k] << ","
         << format_double(s.mean[k]) << "," << format_double(s.std[k]) << ","
         << format_double(s.intercept[k]) << "," << format_double(s.intercept_se[k]) << ",";
      if (s.slope_testable)
        os << format_double(s.slope[k]) << "," << format_double(s.slope_se[k]) << ","
           << format_double(s.slope_lo[k]) << "," << format_double(s.slope_hi[k]) << ","
           << (s.significant[k] ? 1 : 0) << "," << (s.relevant[k] ? 1 : 0) << "\n";
      else
        os << ",,,,0,0\n";
    }
  return os.str();
}

std::vector<SpeedGroupStats> coefficients_vs_re(const WindTunnelData& data, const JavelinModel& jav,
                                                const std::vector<double>& alphas_deg) {
  validate_wind_tunnel(data);
  std::vector<SpeedGroupStats> out;
  for (double a : alphas_deg) {
    // Group the samples at this alpha by speed.
    std::vector<double> speeds;
    std::vector<std::vector<size_t>> groups;
    for (size_t i = 0; i < data.samples.size(); ++i) {
      const auto& s = data.samples[i];
      if (!same_value(std::fabs(s.alpha_deg), std::fabs(a)) && !(s.alpha_deg == 0.0 && a == 0.0))
        continue;
      size_t g = 0;
      while (g < speeds.size() && !same_value(speeds[g], s.U_mps)) ++g;
      if (g == speeds.size()) {
        speeds.push_back(s.U_mps);
        groups.emplace_back();
      }
      groups[g].push_back(i);
    }
    if (speeds.empty()) {
      std::set<double> have;
      for (const auto& s : data.samples) have.insert(std::fabs(s.alpha_deg));
      std::string list;
      for (double h : have) list += (list.empty() ? "" : ",") + format_double(h);
      throw InvalidInput("Fig. 2 alpha_deg = " + format_double(a) +
                         " has no samples in the tunnel data (measured: " + list + ")");
    }
    std::vector<size_t> order(speeds.size());
    for (size_t g = 0; g < order.size(); ++g) order[g] = g;
    std::sort(order.begin(), order.end(),
              [&](size_t x, size_t y) { return speeds[x] < speeds[y]; });
    for (size_t g : order) {
      std::vector<double> re;
      std::array<std::vector<double>, 3> c;
      for (size_t i : groups[g]) {
        const Derived d = derive(data.samples[i], jav);
        re.push_back(d.re);
        for (int k = 0; k < 3; ++k) c[k].push_back(d.c[k]);
      }
      SpeedGroupStats row;
      row.alpha_deg = std::fabs(a);
      row.U_mps = speeds[g];
      row.re = mean_of(re);
      row.n_runs = static_cast<int>(re.size());
      for (int k = 0; k < 3; ++k) {
        row.mean[k] = mean_of(c[k]);
        row.std[k] = c[k].size() >= 2 ? std_of(c[k]) : std::numeric_limits<double>::quiet_NaN();
      }
      out.push_back(row);
    }
  }
  return out;
}

std::string coefficients_vs_re_csv(const WindTunnelData& data, const JavelinModel& jav,
                                   const std::vector<double>& alphas_deg) {
  std::ostringstream os;
  os << "alpha_deg,U_mps,Re,n_runs,Cd,Cd_std,Cl,Cl_std,Cm,Cm_std\n";
  for (const SpeedGroupStats& row : coefficients_vs_re(data, jav, alphas_deg)) {
    os << format_double(row.alpha_deg) << "," << format_double(row.U_mps) << ","
       << format_double(row.re) << "," << row.n_runs;
    for (int k = 0; k < 3; ++k) {
      os << "," << format_double(row.mean[k]) << ",";
      if (row.n_runs >= 2) os << format_double(row.std[k]);  // empty: one run only
    }
    os << "\n";
  }
  return os.str();
}

std::string coefficients_vs_alpha_points_csv(const AeroReduction& r) {
  std::ostringstream os;
  os << "alpha_deg,Cd,Cd_std,Cl,Cl_std,Cm,Cm_std,n\n";
  auto row = [&](const AlphaStats& s, double sign) {
    os << format_double(sign * s.alpha_deg) << "," << format_double(s.mean[0]) << ","
       << format_double(s.std[0]) << "," << format_double(sign * s.mean[1]) << ","
       << format_double(s.std[1]) << "," << format_double(sign * s.mean[2]) << ","
       << format_double(s.std[2]) << "," << s.n << "\n";
  };
  for (size_t j = r.alphas.size(); j-- > 0;)
    if (r.alphas[j].alpha_deg > 0.0) row(r.alphas[j], -1.0);
  for (const auto& s : r.alphas) row(s, 1.0);
  return os.str();
}

std::string coefficients_vs_alpha_spline_csv(const AeroReduction& r, double step_deg) {
  detail::require(std::isfinite(step_deg) && step_deg > 0.0, "spline step_deg", step_deg, "> 0");
  const AeroTable table(r.table);
  const double edge = rad_to_deg(table.alpha_edge_rad());
  const long n = static_cast<long>(std::ceil(2.0 * edge / step_deg - 1e-9));
  std::ostringstream os;
  os << "alpha_deg,Cd,Cl,Cm\n";
  for (long i = 0; i <= n; ++i) {
    const double a = i == n ? edge : -edge + static_cast<double>(i) * step_deg;
    const AeroCoefficients c = table.eval(deg_to_rad(a), r.table.re_ref > 0 ? r.table.re_ref : 0.0);
    os << format_double(a) << "," << format_double(c.cd) << "," << format_double(c.cl) << ","
       << format_double(c.cm) << "\n";
  }
  return os.str();
}

}  // namespace turbojav

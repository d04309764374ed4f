// Optimal release with NLopt (the only translation unit of optimize.hpp that sees NLopt), and
// the multi-threaded distance map.
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <iomanip>
#include <limits>
#include <sstream>
#include <thread>

#include "optimize/release_search.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/parallel.hpp"

namespace turbojav {
namespace {

constexpr const char* kVarName[3] = {"theta0_deg", "alpha0_deg", "phidot0_rad_s"};
// Domain of the release variables (Release::validate), in user units.
constexpr double kDomain[3] = {89.9, 180.0, 100.0};
// A variable within this fraction of its bound width is reported as on the bound.
constexpr double kAtBoundFraction = 1e-6;

void check_domain(double v, int k, const std::string& field) {
  const bool open = k == kVarTheta0;  // |theta0| < 89.9, the others <= their limit
  detail::require(
      std::isfinite(v) && (open ? std::fabs(v) < kDomain[k] : std::fabs(v) <= kDomain[k]), field, v,
      std::string("|") + kVarName[k] + "| " + (open ? "< " : "<= ") + format_double(kDomain[k]));
}

}  // namespace

double ReleaseBounds::lower(int v) const {
  return v == kVarTheta0 ? theta0_min_deg : (v == kVarAlpha0 ? alpha0_min_deg : phidot0_min_rad_s);
}
double ReleaseBounds::upper(int v) const {
  return v == kVarTheta0 ? theta0_max_deg : (v == kVarAlpha0 ? alpha0_max_deg : phidot0_max_rad_s);
}

void ReleaseBounds::validate() const {
  const char* mn[3] = {"theta0_min_deg", "alpha0_min_deg", "phidot0_min_rad_s"};
  const char* mx[3] = {"theta0_max_deg", "alpha0_max_deg", "phidot0_max_rad_s"};
  for (int k = 0; k < 3; ++k) {
    check_domain(lower(k), k, std::string("ReleaseBounds::") + mn[k]);
    check_domain(upper(k), k, std::string("ReleaseBounds::") + mx[k]);
    detail::require(lower(k) < upper(k), std::string("ReleaseBounds::") + mn[k], lower(k),
                    std::string("< ") + mx[k] + " = " + format_double(upper(k)) +
                        " (inverted or empty bounds; to hold a variable fix it instead)");
  }
}

std::optional<double> FixedRelease::get(int v) const {
  return v == kVarTheta0 ? theta0_deg : (v == kVarAlpha0 ? alpha0_deg : phidot0_rad_s);
}

void FixedRelease::validate() const {
  for (int k = 0; k < 3; ++k)
    if (get(k)) check_domain(*get(k), k, std::string("FixedRelease::") + kVarName[k]);
}

void OptimizeOptions::validate() const {
  detail::require(global_max_evals >= 10, "OptimizeOptions::global_max_evals", global_max_evals,
                  ">= 10");
  detail::require(local_max_evals >= 10, "OptimizeOptions::local_max_evals", local_max_evals,
                  ">= 10");
  detail::require(std::isfinite(xtol_scaled) && xtol_scaled > 0.0 && xtol_scaled < 0.1,
                  "OptimizeOptions::xtol_scaled", xtol_scaled, "0 < xtol_scaled < 0.1");
  detail::require(n_starts >= 0 && n_starts <= 100, "OptimizeOptions::n_starts", n_starts,
                  "0 <= n_starts <= 100");
  detail::require(std::isfinite(agree_tol_m) && agree_tol_m > 0.0, "OptimizeOptions::agree_tol_m",
                  agree_tol_m, "> 0");
  sim.validate();
}

void MapOptions::validate() const {
  detail::require(grid >= 2 && grid <= 2001, "MapOptions::grid", grid, "2 <= grid <= 2001");
  detail::require(n_threads >= 1 && n_threads <= 256, "MapOptions::n_threads", n_threads,
                  "1 <= n_threads <= 256");
  check_domain(alpha0_min_deg, kVarAlpha0, "MapOptions::alpha0_min_deg");
  check_domain(alpha0_max_deg, kVarAlpha0, "MapOptions::alpha0_max_deg");
  check_domain(phidot0_min_rad_s, kVarPhidot0, "MapOptions::phidot0_min_rad_s");
  check_domain(phidot0_max_rad_s, kVarPhidot0, "MapOptions::phidot0_max_rad_s");
  detail::require(alpha0_min_deg < alpha0_max_deg, "MapOptions::alpha0_min_deg", alpha0_min_deg,
                  "< alpha0_max_deg = " + format_double(alpha0_max_deg));
  detail::require(phidot0_min_rad_s < phidot0_max_rad_s, "MapOptions::phidot0_min_rad_s",
                  phidot0_min_rad_s, "< phidot0_max_rad_s = " + format_double(phidot0_max_rad_s));
  sim.validate();
}

SimResult release_flight(Simulator& sim, const FlightModel& model, const Environment& env,
                         double V0_mps, double y0_m, double theta0_deg, double alpha0_deg,
                         double phidot0_rad_s, const SimOptions& options) {
  const Release rel = Release::from_degrees(V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m);
  SimResult r = sim.run(model, env, rel, options);
  if (r.status != SimStatus::kLanded || !std::isfinite(r.distance_m))
    throw SolverError("flight did not land (" + r.message + ") at theta0 " +
                          format_double(theta0_deg) + " deg, alpha0 " + format_double(alpha0_deg) +
                          " deg, phidot0 " + format_double(phidot0_rad_s) + " rad/s",
                      0, r.flight_time_s);
  return r;
}

double release_distance(Simulator& sim, const FlightModel& model, const Environment& env,
                        double V0_mps, double y0_m, double theta0_deg, double alpha0_deg,
                        double phidot0_rad_s, const SimOptions& options) {
  return release_flight(sim, model, env, V0_mps, y0_m, theta0_deg, alpha0_deg, phidot0_rad_s,
                        options)
      .distance_m;
}

namespace {

// Objective in scaled free variables u in [0, 1]^n.
struct Problem {
  const FlightModel* model = nullptr;
  const Environment* env = nullptr;
  double V0 = 0.0, y0 = 0.0;
  std::vector<int> free;         // variable index of each free coordinate
  std::array<double, 3> base{};  // fixed values (and placeholders for free ones)
  std::array<double, 3> lo{}, hi{};
  SimOptions sim_options;
  Simulator sim;
  detail::ReleaseObjective fn;  // set: maximise fn(x) instead of the distance
  std::exception_ptr error;
  nlopt_opt running = nullptr;
  int evals = 0;

  std::array<double, 3> physical(const double* u) const {
    std::array<double, 3> x = base;
    for (size_t i = 0; i < free.size(); ++i) {
      const int k = free[i];
      x[k] = lo[k] + std::clamp(u[i], 0.0, 1.0) * (hi[k] - lo[k]);
    }
    return x;
  }
  double distance(const std::array<double, 3>& x) {
    ++evals;
    if (fn) return fn(x);
    return release_distance(sim, *model, *env, V0, y0, x[0], x[1], x[2], sim_options);
  }
  static double objective(unsigned, const double* u, double*, void* data) {
    auto* p = static_cast<Problem*>(data);
    if (p->error) return -1e30;
    try {
      return p->distance(p->physical(u));
    } catch (...) {
      p->error = std::current_exception();
      if (p->running) nlopt_force_stop(p->running);
      return -1e30;
    }
  }
};

struct OptGuard {
  nlopt_opt o;
  explicit OptGuard(nlopt_opt x) : o(x) {
    if (!o) throw SolverError("nlopt_create failed", -1, 0.0);
  }
  ~OptGuard() { nlopt_destroy(o); }
};

// Run one NLopt algorithm from u (in/out) on the unit box; returns f at u.
double run_nlopt(Problem& p, nlopt_algorithm alg, std::vector<double>& u, int max_evals,
                 double xtol, const char* stage) {
  const unsigned n = static_cast<unsigned>(u.size());
  OptGuard g(nlopt_create(alg, n));
  std::vector<double> zero(n, 0.0), one(n, 1.0);
  nlopt_set_lower_bounds(g.o, zero.data());
  nlopt_set_upper_bounds(g.o, one.data());
  nlopt_set_max_objective(g.o, &Problem::objective, &p);
  nlopt_set_maxeval(g.o, max_evals);
  if (xtol > 0.0) nlopt_set_xtol_abs1(g.o, xtol);
  std::unique_ptr<OptGuard> local;
  if (alg == NLOPT_G_MLSL_LDS) {
    local = std::make_unique<OptGuard>(nlopt_create(NLOPT_LN_BOBYQA, n));
    nlopt_set_xtol_abs1(local->o, 1e-4);
    nlopt_set_local_optimizer(g.o, local->o);
  }
  if (alg == NLOPT_LN_BOBYQA || alg == NLOPT_LN_SBPLX) {
    // First step: 5 % of each bound width.
    std::vector<double> dx(n, 0.05);
    nlopt_set_initial_step(g.o, dx.data());
  }
  p.running = g.o;
  double f = 0.0;
  const nlopt_result res = nlopt_optimize(g.o, u.data(), &f);
  p.running = nullptr;
  if (p.error) std::rethrow_exception(p.error);
  // ROUNDOFF_LIMITED still returns the best point found; the other failures are real.
  if (res < 0 && res != NLOPT_ROUNDOFF_LIMITED)
    throw SolverError(std::string("NLopt ") + stage + " failed: " + nlopt_result_to_string(res),
                      static_cast<int>(res), 0.0);
  return f;
}

nlopt_algorithm global_alg(GlobalAlgorithm g) {
  switch (g) {
    case GlobalAlgorithm::kCrs2:
      return NLOPT_GN_CRS2_LM;
    case GlobalAlgorithm::kMlsl:
      return NLOPT_G_MLSL_LDS;
    default:
      return NLOPT_GN_DIRECT_L;
  }
}
const char* global_name(GlobalAlgorithm g) {
  switch (g) {
    case GlobalAlgorithm::kCrs2:
      return "CRS2";
    case GlobalAlgorithm::kMlsl:
      return "MLSL";
    default:
      return "DIRECT-L";
  }
}

// The free variables of p with their bounds, the fixed ones at their values. Bounds are only
// checked for the variables they apply to (a fixed variable's bounds do not apply).
void set_free_variables(Problem& p, const ReleaseBounds& bounds, const FixedRelease& fixed) {
  for (int k = 0; k < 3; ++k) {
    if (fixed.get(k)) {
      p.base[k] = *fixed.get(k);
      continue;
    }
    // Validate this variable's pair only (a fixed variable's bounds do not apply).
    const double lo = bounds.lower(k), hi = bounds.upper(k);
    check_domain(lo, k, std::string("ReleaseBounds::") + kVarName[k] + " lower bound");
    check_domain(hi, k, std::string("ReleaseBounds::") + kVarName[k] + " upper bound");
    detail::require(lo < hi, std::string("ReleaseBounds::") + kVarName[k] + " lower bound", lo,
                    "< upper bound " + format_double(hi) +
                        " (inverted or empty bounds; to hold a variable fix it instead)");
    p.free.push_back(k);
    p.lo[k] = lo;
    p.hi[k] = hi;
    p.base[k] = 0.5 * (lo + hi);
  }
}

}  // namespace

namespace detail {

PolishResult polish_release(const ReleaseObjective& objective, const std::array<double, 3>& start,
                            const ReleaseBounds& bounds, const FixedRelease& fixed,
                            const OptimizeOptions& opt) {
  fixed.validate();
  opt.validate();
  Problem p;
  p.fn = objective;
  set_free_variables(p, bounds, fixed);
  PolishResult out;
  const size_t n = p.free.size();
  if (n == 0) {
    out.x = p.base;
    out.value = p.distance(p.base);
    out.n_evals = p.evals;
    return out;
  }
  std::vector<double> u(n);
  for (size_t i = 0; i < n; ++i) {
    const int k = p.free[i];
    u[i] = std::clamp((start[k] - p.lo[k]) / (p.hi[k] - p.lo[k]), 0.0, 1.0);
  }
  const nlopt_algorithm local =
      opt.local == LocalAlgorithm::kSbplx || n == 1 ? NLOPT_LN_SBPLX : NLOPT_LN_BOBYQA;
  out.value = run_nlopt(p, local, u, opt.local_max_evals, opt.xtol_scaled, "robust polish");
  out.x = p.physical(u.data());
  out.n_evals = p.evals;
  return out;
}

}  // namespace detail

namespace {

// The global + local searches (the configured global algorithm, then n_starts seeded CRS2
// starts), each polished by the local algorithm; every start goes to r.starts. Returns the best
// start's distance and sets best_x (p.base with all variables fixed).
double run_starts(Problem& p, const OptimizeOptions& opt, OptimizeResult& r,
                  std::array<double, 3>& best_x) {
  const size_t n = p.free.size();
  best_x = p.base;
  double best_d = -std::numeric_limits<double>::infinity();
  if (n == 0) {
    best_d = p.distance(p.base);
    r.starts.push_back({"all variables fixed", p.base, best_d, p.evals});
    return best_d;
  }
  const nlopt_algorithm local =
      opt.local == LocalAlgorithm::kSbplx || n == 1 ? NLOPT_LN_SBPLX : NLOPT_LN_BOBYQA;
  const std::string local_name = local == NLOPT_LN_SBPLX ? "SBPLX" : "BOBYQA";
  auto search = [&](GlobalAlgorithm g, unsigned seed, bool seeded) {
    const int before = p.evals;
    if (seeded) nlopt_srand(seed);
    std::vector<double> u(n, 0.5);
    const int budget = std::max(10, static_cast<int>(opt.global_max_evals * n / 3.0));
    run_nlopt(p, global_alg(g), u, budget, 0.0, global_name(g));
    const double f =
        run_nlopt(p, local, u, opt.local_max_evals, opt.xtol_scaled, local_name.c_str());
    OptimizeStart s;
    s.method = std::string(global_name(g)) +
               (seeded ? "(seed " + std::to_string(seed) + ")" : std::string()) + "+" + local_name;
    s.x = p.physical(u.data());
    s.distance_m = f;
    s.n_evals = p.evals - before;
    r.starts.push_back(s);
    if (f > best_d) {
      best_d = f;
      best_x = s.x;
    }
  };
  search(opt.global, opt.seed, opt.global != GlobalAlgorithm::kDirectL);
  for (int i = 0; i < opt.n_starts; ++i)
    search(GlobalAlgorithm::kCrs2, opt.seed + 1 + static_cast<unsigned>(i), true);
  return best_d;
}

// Agreement of the starts: spreads of distance and variables, status and message.
void starts_agreement(const std::array<double, 3>& best_x, double best_d,
                      const OptimizeOptions& opt, OptimizeResult& r) {
  double dmin = best_d, dmax = best_d;
  std::array<double, 3> xmin = best_x, xmax = best_x;
  for (const auto& s : r.starts) {
    dmin = std::min(dmin, s.distance_m);
    dmax = std::max(dmax, s.distance_m);
    for (int k = 0; k < 3; ++k) {
      xmin[k] = std::min(xmin[k], s.x[k]);
      xmax[k] = std::max(xmax[k], s.x[k]);
    }
  }
  r.spread_distance_m = dmax - dmin;
  for (int k = 0; k < 3; ++k) r.spread_x[k] = xmax[k] - xmin[k];
  r.starts_agree = r.spread_distance_m <= opt.agree_tol_m;
  if (!r.starts_agree) {
    r.status = Status::kStartsDisagree;
    r.message = "the starts' distances differ by " + format_double(r.spread_distance_m) +
                " m > agree_tol_m = " + format_double(opt.agree_tol_m) +
                " m: several local optima; the best is reported";
  } else {
    r.message = std::to_string(r.starts.size()) + " searches agree within " +
                format_double(opt.agree_tol_m) + " m";
  }
}

// Curvature: the coach's table (evaluated even beyond the bounds, inside the release domain).
void release_curvature(Problem& p, const std::array<double, 3>& best_x, double best_d,
                       ReleaseCurvature& c) {
  for (int k = 0; k < 3; ++k) {
    std::array<double, 3> xm = best_x, xp = best_x;
    xm[k] -= c.step[k];
    xp[k] += c.step[k];
    if (std::fabs(xm[k]) >= kDomain[k] || std::fabs(xp[k]) >= kDomain[k]) {
      c.loss_m[k] = c.loss_minus_m[k] = c.loss_plus_m[k] = c.d2_distance[k] =
          std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const double dm = p.distance(xm), dp = p.distance(xp);
    c.loss_minus_m[k] = best_d - dm;
    c.loss_plus_m[k] = best_d - dp;
    c.loss_m[k] = best_d - 0.5 * (dm + dp);
    c.d2_distance[k] = (dp - 2.0 * best_d + dm) / (c.step[k] * c.step[k]);
  }
}

}  // namespace

OptimizeResult optimize_release(const FlightModel& model, const Environment& env, double V0_mps,
                                double y0_m, const ReleaseBounds& bounds, const FixedRelease& fixed,
                                const OptimizeOptions& opt) {
  detail::require(std::isfinite(V0_mps) && V0_mps > 0.0 && V0_mps <= 60.0, "V0_mps", V0_mps,
                  "0 < V0 <= 60");
  detail::require(std::isfinite(y0_m) && y0_m > 0.0 && y0_m <= 100.0, "y0_m", y0_m,
                  "0 < y0 <= 100");
  fixed.validate();
  opt.validate();
  Problem p;
  p.model = &model;
  p.env = &env;
  p.V0 = V0_mps;
  p.y0 = y0_m;
  p.sim_options = opt.sim;
  p.sim_options.rate_hz = 0.0;
  p.sim_options.sample_times_s.clear();
  p.sim_options.include_landing_sample = false;
  set_free_variables(p, bounds, fixed);
  OptimizeResult r;
  r.V0_mps = V0_mps;
  r.y0_m = y0_m;
  for (int k = 0; k < 3; ++k) r.fixed[k] = fixed.get(k).has_value();

  std::array<double, 3> best_x;
  const double best_d = run_starts(p, opt, r, best_x);
  r.theta0_deg = best_x[0];
  r.alpha0_deg = best_x[1];
  r.phidot0_rad_s = best_x[2];
  r.distance_m = best_d;
  for (int k : p.free) {
    const double tol = kAtBoundFraction * (p.hi[k] - p.lo[k]);
    r.at_lower[k] = best_x[k] <= p.lo[k] + tol;
    r.at_upper[k] = best_x[k] >= p.hi[k] - tol;
  }
  starts_agreement(best_x, best_d, opt, r);
  release_curvature(p, best_x, best_d, r.curvature);
  SimOptions so = p.sim_options;
  r.flight = p.sim.run(model, env,
                       Release::from_degrees(V0_mps, best_x[0], best_x[1], best_x[2], y0_m), so);
  ++p.evals;
  r.n_evals = p.evals;
  return r;
}

std::string OptimizeResult::brief_report() const {
  std::ostringstream os;
  os << std::setprecision(6);
  os << "optimal release at V0 " << V0_mps << " m/s, y0 " << y0_m << " m: theta0 " << theta0_deg
     << " deg" << (fixed[0] ? " (fixed)" : "") << (at_lower[0] || at_upper[0] ? " (on bound)" : "")
     << ", alpha0 " << alpha0_deg << " deg" << (fixed[1] ? " (fixed)" : "")
     << (at_lower[1] || at_upper[1] ? " (on bound)" : "") << ", phidot0 " << phidot0_rad_s
     << " rad/s" << (fixed[2] ? " (fixed)" : "")
     << (at_lower[2] || at_upper[2] ? " (on bound)" : "") << "\ndistance " << distance_m
     << " m, flight time " << flight.flight_time_s << " s, apex " << flight.apex_m << " m, alpha "
     << rad_to_deg(flight.alpha_min_rad) << " .. " << rad_to_deg(flight.alpha_max_rad) << " deg\n";
  os << std::setprecision(4);
  os << "distance lost (two-sided mean [minus side, plus side]): per 1 deg theta0 "
     << curvature.loss_m[0] << " m [" << curvature.loss_minus_m[0] << ", "
     << curvature.loss_plus_m[0] << "], per 1 deg alpha0 " << curvature.loss_m[1] << " m ["
     << curvature.loss_minus_m[1] << ", " << curvature.loss_plus_m[1] << "], per 0.1 rad/s phidot0 "
     << curvature.loss_m[2] << " m [" << curvature.loss_minus_m[2] << ", "
     << curvature.loss_plus_m[2] << "]\n";
  os << "searches:\n";
  os << std::setprecision(7);
  for (const auto& s : starts)
    os << "  " << std::left << std::setw(26) << s.method << std::right << " theta0 " << s.x[0]
       << ", alpha0 " << s.x[1] << ", phidot0 " << s.x[2] << " -> " << s.distance_m << " m ("
       << s.n_evals << " flights)\n";
  os << std::setprecision(4) << "spread over the searches: distance " << spread_distance_m
     << " m, theta0 " << spread_x[0] << " deg, alpha0 " << spread_x[1] << " deg, phidot0 "
     << spread_x[2] << " rad/s; " << message << "; " << n_evals << " flights in total";
  return os.str();
}

DistanceMap distance_map(const FlightModel& model, const Environment& env, double V0_mps,
                         double y0_m, const std::vector<double>& theta0_deg, const MapOptions& o) {
  o.validate();
  detail::require(std::isfinite(V0_mps) && V0_mps > 0.0 && V0_mps <= 60.0, "V0_mps", V0_mps,
                  "0 < V0 <= 60");
  detail::require(std::isfinite(y0_m) && y0_m > 0.0 && y0_m <= 100.0, "y0_m", y0_m,
                  "0 < y0 <= 100");
  detail::require(!theta0_deg.empty(), "theta0 list size", 0, ">= 1");
  for (size_t i = 0; i < theta0_deg.size(); ++i)
    check_domain(theta0_deg[i], kVarTheta0, "theta0_deg[" + std::to_string(i) + "]");
  DistanceMap m;
  m.V0_mps = V0_mps;
  m.y0_m = y0_m;
  m.theta0_deg = theta0_deg;
  const int g = o.grid;
  for (int i = 0; i < g; ++i) {
    const double f = static_cast<double>(i) / (g - 1);
    m.alpha0_deg.push_back(i == g - 1
                               ? o.alpha0_max_deg
                               : o.alpha0_min_deg + f * (o.alpha0_max_deg - o.alpha0_min_deg));
    m.phidot0_rad_s.push_back(i == g - 1 ? o.phidot0_max_rad_s
                                         : o.phidot0_min_rad_s +
                                               f * (o.phidot0_max_rad_s - o.phidot0_min_rad_s));
  }
  const size_t total = theta0_deg.size() * static_cast<size_t>(g) * static_cast<size_t>(g);
  m.distance_m.assign(total, std::numeric_limits<double>::quiet_NaN());
  SimOptions so = o.sim;
  so.rate_hz = 0.0;
  so.sample_times_s.clear();
  so.include_landing_sample = false;
  const int nt = static_cast<int>(std::min<size_t>(static_cast<size_t>(o.n_threads), total));
  // One Simulator workspace per worker of the shared pool (parallel.hpp); every point is its own
  // flight, so the map does not depend on the schedule.
  std::vector<Simulator> sims(static_cast<size_t>(nt));
  parallel_for(static_cast<int>(total), nt, [&](int w, int k) {
    const size_t idx = static_cast<size_t>(k);
    const size_t j = idx % g, i = (idx / g) % g, t = idx / (static_cast<size_t>(g) * g);
    m.distance_m[idx] = release_distance(sims[static_cast<size_t>(w)], model, env, V0_mps, y0_m,
                                         theta0_deg[t], m.alpha0_deg[i], m.phidot0_rad_s[j], so);
  });
  m.n_threads = nt;
  return m;
}

std::string DistanceMap::brief_report() const {
  std::ostringstream os;
  os << std::setprecision(6) << "distance map at V0 " << V0_mps << " m/s, y0 " << y0_m
     << " m: " << theta0_deg.size() << " x " << alpha0_deg.size() << " x " << phidot0_rad_s.size()
     << " flights on " << n_threads << " threads";
  for (size_t t = 0; t < theta0_deg.size(); ++t) {
    size_t bi = 0, bj = 0;
    for (size_t i = 0; i < alpha0_deg.size(); ++i)
      for (size_t j = 0; j < phidot0_rad_s.size(); ++j)
        if (at(t, i, j) > at(t, bi, bj)) {
          bi = i;
          bj = j;
        }
    if (alpha0_deg.empty() || phidot0_rad_s.empty()) continue;
    os << "\ntheta0 " << theta0_deg[t] << " deg: longest " << at(t, bi, bj) << " m at alpha0 "
       << alpha0_deg[bi] << " deg, phidot0 " << phidot0_rad_s[bj] << " rad/s";
  }
  return os.str();
}

std::string distance_map_csv(const DistanceMap& m) {
  std::ostringstream os;
  os << "theta0_deg,alpha0_deg,phidot0_rad_s,distance_m\n";
  for (size_t t = 0; t < m.theta0_deg.size(); ++t)
    for (size_t i = 0; i < m.alpha0_deg.size(); ++i)
      for (size_t j = 0; j < m.phidot0_rad_s.size(); ++j)
        os << format_double(m.theta0_deg[t]) << "," << format_double(m.alpha0_deg[i]) << ","
           << format_double(m.phidot0_rad_s[j]) << "," << format_double(m.at(t, i, j)) << "\n";
  return os.str();
}

}  // namespace turbojav

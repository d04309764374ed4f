// The robust aim: maximise a statistic of the scattered distance with common random numbers,
// by the local polish of optimize.cpp from the nominal optimum, checked on a new sample.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "optimize/release_search.hpp"
#include "optimize/scatter_flights.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/sobol.hpp"
#include "turbojav/synth.hpp"

namespace turbojav {
namespace {

// Stream of the independent check's pseudo-random draws (derive_seed of the user's seed).
constexpr std::uint64_t kStreamCheck = 0xc4ec;
// Stream of the paired bootstrap of the gain's standard error.
constexpr std::uint64_t kStreamGain = 0x6a1e;
// The check holds if the robust aim's statistic is at least the nominal's less this rounding
// allowance [m] (both are evaluated on the same draws, so only rounding separates equal aims).
constexpr double kCheckRounding_m = 1e-9;

std::string explain_move(int k, double move, double tol, const ReleaseCurvature& c, bool fixed) {
  static const char* name[3] = {"theta0", "alpha0", "phidot0"};
  static const char* unit[3] = {"deg", "deg", "rad/s"};
  static const char* step[3] = {"1 deg", "1 deg", "0.1 rad/s"};
  std::ostringstream os;
  if (fixed) return std::string(name[k]) + " fixed";
  const double below = c.loss_minus_m[k], above = c.loss_plus_m[k];
  std::ostringstream loss;
  loss << std::setprecision(3) << "(loss per " << step[k] << " from the nominal optimum: " << below
       << " m below, " << above << " m above)";
  os << std::setprecision(3);
  if (std::fabs(move) < tol) {
    os << name[k] << " unchanged (moved " << move << " " << unit[k] << ", below " << tol
       << "): the distance falls off about equally on both sides or this variable barely matters "
       << loss.str();
    return os.str();
  }
  const bool up = move > 0.0;
  os << "aim " << name[k] << " " << std::fabs(move) << " " << unit[k]
     << (up ? " higher" : " lower");
  // Moving up pays when falling below costs more than going above (and vice versa).
  const bool one_dim = up ? below > above : above > below;
  if (one_dim)
    os << ": the distance falls off faster " << (up ? "below" : "above") << " the optimum than "
       << (up ? "above " : "below ") << loss.str();
  else
    os << ": not explained by " << name[k]
       << " alone, it trades against the scatter of the other variables " << loss.str();
  return os.str();
}

// A variable the significance gate kept at the nominal optimum, in words (k: 0 theta0,
// 1 alpha0, 2 phidot0; searched_move: where the search's best aim had moved it).
std::string explain_kept(int k, double searched_move, const RobustResult& r, double gain_sigmas) {
  static const char* name[3] = {"theta0", "alpha0", "phidot0"};
  const double below = r.nominal.curvature.loss_minus_m[k],
               above = r.nominal.curvature.loss_plus_m[k];
  std::ostringstream os;
  os << std::setprecision(3) << name[k]
     << " kept at the nominal optimum: the search's best aim moved it by " << searched_move
     << (k == 2 ? " rad/s" : " deg") << " for a gain of " << r.searched_gain_m << " m, within "
     << gain_sigmas << " standard errors (" << r.searched_gain_se_m
     << " m) of the sampling noise; the distance falls off "
     << (std::fabs(below - above) <= 0.1 * std::max(below, above)
             ? "about equally on both sides"
             : (below > above ? "faster below" : "faster above"))
     << " (loss per " << (k == 2 ? "0.1 rad/s" : "1 deg") << ": " << below << " m below, " << above
     << " m above)";
  return os.str();
}

// RobustResult::message: the gain (or why the nominal optimum is kept) and the check.
std::string robust_message(const RobustResult& r, double gain_sigmas) {
  std::ostringstream msg;
  msg << std::setprecision(4);
  if (r.significant)
    msg << "robust " << robust_stat_name(r.stat) << " gains " << r.gain_m << " m (+- "
        << r.searched_gain_se_m << " m) over the nominal optimum on " << r.n_samples
        << " common draws";
  else
    msg << "the nominal optimum is robust: the search's best gain " << r.searched_gain_m
        << " m is within " << gain_sigmas << " standard errors (" << r.searched_gain_se_m
        << " m) on " << r.n_samples << " common draws";
  msg << "; on " << r.n_check << " independent draws " << r.check_stat_distance_m << " m vs "
      << r.check_nominal_stat_distance_m << " m";
  if (!r.check_holds)
    msg << ": the nominal aim does better on the new sample (more --robust-samples?)";
  return msg.str();
}

}  // namespace

RobustStat robust_stat_from_name(const std::string& name) {
  if (name == "mean") return RobustStat::kMean;
  if (name == "p10") return RobustStat::kP10;
  if (name == "p50") return RobustStat::kP50;
  throw InvalidInput("robust statistic '" + name + "', need mean, p10 or p50");
}

const char* robust_stat_name(RobustStat s) {
  switch (s) {
    case RobustStat::kMean:
      return "mean";
    case RobustStat::kP50:
      return "p50";
    default:
      return "p10";
  }
}

double robust_statistic(std::vector<double> d, RobustStat s) {
  detail::require(!d.empty(), "robust_statistic sample size", 0, ">= 1");
  if (s == RobustStat::kMean) {
    double sum = 0.0;
    for (double x : d) sum += x;
    return sum / static_cast<double>(d.size());
  }
  std::sort(d.begin(), d.end());
  return sorted_quantile(d, s == RobustStat::kP10 ? 0.10 : 0.50);
}

namespace {
// Standard error of the gain stat(d_rob) - stat(d_nom): paired bootstrap over the common draws
// (the same rows for both aims).
double gain_standard_error(const std::vector<double>& d_rob, const std::vector<double>& d_nom,
                           const RobustOptions& o) {
  SynthRng rng(derive_seed(o.seed, kStreamGain));
  const size_t M = d_nom.size();
  std::vector<double> a(M), b(M);
  double s1 = 0.0, s2 = 0.0;
  for (int rep = 0; rep < o.n_bootstrap; ++rep) {
    for (size_t i = 0; i < M; ++i) {
      const size_t j = static_cast<size_t>(rng.next() % M);
      a[i] = d_rob[j];
      b[i] = d_nom[j];
    }
    const double g = robust_statistic(a, o.stat) - robust_statistic(b, o.stat);
    s1 += g;
    s2 += g * g;
  }
  const double nb = static_cast<double>(o.n_bootstrap);
  return std::sqrt(std::max(0.0, (s2 - s1 * s1 / nb) / (nb - 1.0)));
}
}  // namespace

void RobustOptions::validate() const {
  detail::require(n_samples >= 16 && n_samples <= (1 << 20), "RobustOptions::n_samples", n_samples,
                  "16 <= n_samples <= 2^20");
  detail::require(n_check >= 16 && n_check <= (1 << 24), "RobustOptions::n_check", n_check,
                  "16 <= n_check <= 2^24");
  detail::require(n_threads >= 1 && n_threads <= 256, "RobustOptions::n_threads", n_threads,
                  "1 <= n_threads <= 256");
  detail::require(std::isfinite(gain_sigmas) && gain_sigmas >= 0.0, "RobustOptions::gain_sigmas",
                  gain_sigmas, ">= 0");
  detail::require(n_bootstrap >= 10 && n_bootstrap <= 100000, "RobustOptions::n_bootstrap",
                  n_bootstrap, "10 <= n_bootstrap <= 100000");
  for (int k = 0; k < 3; ++k)
    detail::require(std::isfinite(move_tol[k]) && move_tol[k] > 0.0,
                    "RobustOptions::move_tol[" + std::to_string(k) + "]", move_tol[k], "> 0");
  optimize.validate();
}

RobustResult optimize_robust_release(const FlightModel& model, const Environment& env,
                                     double V0_mps, double y0_m, const ReleaseScatter& scatter,
                                     const ReleaseBounds& bounds, const FixedRelease& fixed,
                                     const RobustOptions& o) {
  o.validate();
  ReleaseAim probe;
  probe.V0_mps = V0_mps;
  probe.y0_m = y0_m;
  probe.validate();
  scatter.validate(probe);

  RobustResult r;
  r.stat = o.stat;
  r.V0_mps = V0_mps;
  r.y0_m = y0_m;
  r.nominal = optimize_release(model, env, V0_mps, y0_m, bounds, fixed, o.optimize);

  detail::ScatterFlights flights(model, env, scatter, o.optimize.sim, o.n_threads);
  // Common random numbers: the same N standard normal draws (all six inputs, shifted Sobol
  // points) for every candidate aim.
  const SobolSequence seq(kNumScatterInputs, o.seed);
  std::vector<std::array<double, kNumScatterInputs>> z(static_cast<size_t>(o.n_samples));
  for (size_t i = 0; i < z.size(); ++i)
    for (int k = 0; k < kNumScatterInputs; ++k)
      z[i][k] = normal_quantile(seq.uniform(static_cast<std::uint32_t>(i), k));
  auto distances_at = [&](const std::array<double, 3>& x,
                          const std::vector<std::array<double, kNumScatterInputs>>& zs) {
    std::vector<detail::ScatterDraw> draws;
    draws.reserve(zs.size());
    for (const auto& zi : zs) draws.push_back(flights.draw({V0_mps, x[0], x[1], x[2], y0_m}, zi));
    std::vector<double> dist;
    flights.fly(draws, dist, nullptr);
    return dist;
  };
  auto stat_at = [&](const std::array<double, 3>& x,
                     const std::vector<std::array<double, kNumScatterInputs>>& zs) {
    return robust_statistic(distances_at(x, zs), o.stat);
  };
  const std::array<double, 3> x_nom{r.nominal.theta0_deg, r.nominal.alpha0_deg,
                                    r.nominal.phidot0_rad_s};
  const std::vector<double> d_nom = distances_at(x_nom, z);
  r.nominal_stat_distance_m = robust_statistic(d_nom, o.stat);
  const detail::PolishResult pol =
      detail::polish_release([&](const std::array<double, 3>& x) { return stat_at(x, z); }, x_nom,
                             bounds, fixed, o.optimize);
  r.searched = pol.x;
  r.searched_stat_distance_m = pol.value;
  if (pol.value <
      r.nominal_stat_distance_m) {  // the polish returns its best; keep the start if better
    r.searched = x_nom;
    r.searched_stat_distance_m = r.nominal_stat_distance_m;
  }
  r.searched_gain_m = r.searched_stat_distance_m - r.nominal_stat_distance_m;
  r.searched_gain_se_m = gain_standard_error(distances_at(r.searched, z), d_nom, o);
  r.significant =
      r.searched_gain_m > o.gain_sigmas * r.searched_gain_se_m && r.searched_gain_m > 0.0;
  const std::array<double, 3> x_rob = r.significant ? r.searched : x_nom;
  r.stat_distance_m = r.significant ? r.searched_stat_distance_m : r.nominal_stat_distance_m;
  r.theta0_deg = x_rob[0];
  r.alpha0_deg = x_rob[1];
  r.phidot0_rad_s = x_rob[2];
  r.gain_m = r.stat_distance_m - r.nominal_stat_distance_m;
  r.n_evals = pol.n_evals;
  for (int k = 0; k < 3; ++k) {
    r.move[k] = x_rob[k] - x_nom[k];
    r.why[k] =
        r.significant || r.nominal.fixed[k]
            ? explain_move(k, r.move[k], o.move_tol[k], r.nominal.curvature, r.nominal.fixed[k])
            : explain_kept(k, r.searched[k] - x_nom[k], r, o.gain_sigmas);
  }

  // Independent check: pseudo-random normals from another stream, the same for both aims.
  r.n_samples = o.n_samples;
  r.n_check = o.n_check;
  r.seed = o.seed;
  r.check_seed = derive_seed(o.seed, kStreamCheck);
  SynthRng rng(r.check_seed);
  std::vector<std::array<double, kNumScatterInputs>> zc(static_cast<size_t>(o.n_check));
  for (auto& zi : zc)
    for (auto& v : zi) v = rng.normal();
  r.check_stat_distance_m = stat_at(x_rob, zc);
  r.check_nominal_stat_distance_m = stat_at(x_nom, zc);
  r.check_searched_stat_distance_m =
      r.significant ? r.check_stat_distance_m : stat_at(r.searched, zc);
  r.check_holds = r.check_stat_distance_m >= r.check_nominal_stat_distance_m - kCheckRounding_m;
  r.n_flights = flights.n_flights() + r.nominal.n_evals;
  if (!r.check_holds) r.status = Status::kCheckFailed;
  r.message = robust_message(r, o.gain_sigmas);
  return r;
}

std::string RobustResult::brief_report() const {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3);
  os << "robust aim (" << robust_stat_name(stat) << " of the distance) at V0 " << V0_mps
     << " m/s, y0 " << y0_m << " m: theta0 " << theta0_deg << " deg, alpha0 " << alpha0_deg
     << " deg, phidot0 " << phidot0_rad_s << " rad/s -> " << robust_stat_name(stat) << " "
     << stat_distance_m << " m\n";
  os << "nominal optimum: theta0 " << nominal.theta0_deg << " deg, alpha0 " << nominal.alpha0_deg
     << " deg, phidot0 " << nominal.phidot0_rad_s << " rad/s, distance " << nominal.distance_m
     << " m -> " << robust_stat_name(stat) << " " << nominal_stat_distance_m
     << " m under the same scatter\n";
  os << "gain " << std::setprecision(4) << gain_m << " m (search's best aim: theta0 " << searched[0]
     << " deg, alpha0 " << searched[1] << " deg, phidot0 " << searched[2] << " rad/s, gain "
     << searched_gain_m << " +- " << searched_gain_se_m
     << " m: " << (significant ? "significant" : "not significant, nominal kept") << ")\n";
  for (int k = 0; k < 3; ++k) os << "  " << why[k] << "\n";
  os << "check on " << n_check << " independent draws: robust " << check_stat_distance_m
     << " m, nominal " << check_nominal_stat_distance_m << " m ("
     << (check_holds ? "holds" : "FAILS") << "); the search's best aim "
     << check_searched_stat_distance_m << " m\n";
  os << n_evals << " candidate aims x " << n_samples << " draws; " << n_flights
     << " flights in total";
  return os.str();
}

}  // namespace turbojav

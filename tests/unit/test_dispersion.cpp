// Release scatter (dispersion.hpp, sobol.hpp): the Sobol points against scipy's, the normal
// quantile, percentiles and Sobol indices against closed forms of the vacuum flight, thread
// independence, the robust aim (zero scatter = nominal optimum; vacuum mean-robust aim against
// quadrature; the independent check), the campaign scatter, and bad input.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "catch.hpp"
#include "temp_dir.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/sobol.hpp"
#include "turbojav/synth.hpp"

using namespace turbojav;

namespace {

// Vacuum range from height h at speed V and angle t [rad] (test_optimize.cpp's closed form).
double vacuum_range(double V, double h, double t, double g) {
  return V * std::cos(t) / g *
         (V * std::sin(t) + std::sqrt(V * V * std::sin(t) * std::sin(t) + 2 * g * h));
}

FlightModel vacuum() {
  FlightModel m;
  m.aero_off = true;
  return m;
}

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

}  // namespace

TEST_CASE("Sobol points: scipy's unscrambled integers and the (0, m, 1)-net of every dimension",
          "[unit]") {
  // scipy.stats.qmc.Sobol(12, scramble=False, bits=32).random(8) * 2^32, rows 2 and 4.
  const SobolSequence s(12, 0);
  const std::uint32_t row2[12] = {3221225472u, 1073741824u, 1073741824u, 1073741824u,
                                  3221225472u, 3221225472u, 1073741824u, 3221225472u,
                                  3221225472u, 3221225472u, 3221225472u, 3221225472u};
  const std::uint32_t row4[12] = {1610612736u, 1610612736u, 2684354560u, 3758096384u,
                                  1610612736u, 536870912u,  1610612736u, 3758096384u,
                                  3758096384u, 2684354560u, 3758096384u, 1610612736u};
  for (int j = 0; j < 12; ++j) {
    REQUIRE(s.integer(2, j) == row2[j]);
    REQUIRE(s.integer(4, j) == row4[j]);
  }
  // Each dimension of the first 2^m points, shifted or not, puts one point in each of the 2^m
  // dyadic intervals (a digital shift permutes the intervals).
  constexpr int m = 10;
  for (std::uint64_t seed : {0ull, 7ull}) {
    const SobolSequence q(SobolSequence::kMaxDims, seed);
    for (int j = 0; j < q.dims(); ++j) {
      std::vector<int> count(1 << m, 0);
      for (std::uint32_t i = 0; i < (1u << m); ++i) {
        const double u = q.uniform(i, j);
        REQUIRE(u > 0.0);
        REQUIRE(u < 1.0);
        ++count[q.integer(i, j) >> (32 - m)];
      }
      REQUIRE(std::all_of(count.begin(), count.end(), [](int c) { return c == 1; }));
    }
  }
  REQUIRE_THROWS_AS(SobolSequence(SobolSequence::kMaxDims + 1, 0), InvalidInput);
}

TEST_CASE("normal quantile inverts erfc to rounding; type-7 quantiles", "[unit]") {
  // One Halley step on Acklam's 1e-9 start leaves an error of order 1e-18 relative; erfc itself
  // is good to a few ulp, so Phi(x(p)) = p to 1e-13 relative.
  constexpr double kRel = 1e-13;
  for (double p : {1e-12, 1e-6, 0.01, 0.02425, 0.1, 0.3, 0.5, 0.7, 0.975, 0.999, 1 - 1e-9}) {
    const double x = normal_quantile(p);
    const double back = p < 0.5 ? Phi(x) : 1.0 - 0.5 * std::erfc(x / std::sqrt(2.0));
    INFO("p " << p << " x " << x);
    REQUIRE_THAT(back, WithinRel(p, kRel));
  }
  REQUIRE_THAT(normal_quantile(0.975), WithinAbs(1.959963984540054, 1e-14));
  REQUIRE_THAT(normal_quantile(0.5), WithinAbs(0.0, 1e-15));
  REQUIRE_THROWS_AS(normal_quantile(0.0), InvalidInput);
  REQUIRE_THROWS_AS(normal_quantile(1.0), InvalidInput);
  // numpy.percentile([1, 2, 3, 4], [10, 50, 95]) = 1.3, 2.5, 3.85.
  const std::vector<double> v{1, 2, 3, 4};
  REQUIRE_THAT(sorted_quantile(v, 0.10), WithinAbs(1.3, 1e-15));
  REQUIRE_THAT(sorted_quantile(v, 0.50), WithinAbs(2.5, 1e-15));
  REQUIRE_THAT(sorted_quantile(v, 0.95), WithinAbs(3.85, 1e-15));
}

TEST_CASE("vacuum, theta0 scatter only: percentiles are the closed-form range at the shifted angle",
          "[unit]") {
  // Below the optimum the range grows with theta0, so its p-quantile is D(theta0 + sd z_p).
  // Tolerance: the range change over +-2 binomial sd of the sample fraction, sqrt(p(1-p)/N)
  // (a plain Monte Carlo bound; the quasi-random sample is closer).
  const Environment env;
  ReleaseAim aim;
  aim.V0_mps = 16.0;
  aim.y0_m = 2.0;
  aim.theta0_deg = 30.0;
  ReleaseScatter sc;
  sc.sd[kInTheta0] = 2.0;
  sc.sd[kInAlpha0] = 5.0;  // no effect in vacuum
  DispersionOptions o;
  o.n_samples = 2048;
  o.marks_m = {vacuum_range(16.0, 2.0, deg_to_rad(30.0), env.g_mps2)};
  const DispersionResult r = dispersion(vacuum(), env, aim, sc, o);
  REQUIRE(r.status == Status::kOk);
  REQUIRE(r.distance_m.size() == 2048u);
  auto D = [&](double z) {
    return vacuum_range(16.0, 2.0, deg_to_rad(30.0 + 2.0 * z), env.g_mps2);
  };
  const std::pair<double, double> ps[] = {{0.05, r.distance.p05_m},
                                          {0.10, r.distance.p10_m},
                                          {0.50, r.distance.p50_m},
                                          {0.90, r.distance.p90_m},
                                          {0.95, r.distance.p95_m}};
  for (auto [p, got] : ps) {
    const double dp = 2.0 * std::sqrt(p * (1 - p) / o.n_samples);
    const double tol = D(normal_quantile(p + dp)) - D(normal_quantile(p - dp));
    INFO("p " << p << ": " << got << " vs " << D(normal_quantile(p)) << " tol " << tol);
    REQUIRE_THAT(got, WithinAbs(D(normal_quantile(p)), tol));
  }
  // The aim itself is the median: P(beat the aim's range) = 1/2 within 2 binomial sd.
  REQUIRE_THAT(r.mark_probability[0], WithinAbs(0.5, 2.0 * std::sqrt(0.25 / o.n_samples)));
  REQUIRE(r.fraction_beyond_alpha_range == 0.0);  // vacuum: no aerodynamics, no table
  // alpha0 does nothing in vacuum: both indices 0 up to the integrator's step control, which
  // sees phi and so moves the landing point at rounding level (1e-12 of the variance).
  REQUIRE(r.sobol);
  REQUIRE_THAT(r.sobol->total[kInAlpha0], WithinAbs(0.0, 1e-12));
  REQUIRE_THAT(r.sobol->first[kInAlpha0], WithinAbs(0.0, 1e-12));
  // theta0 is then everything, to the estimators' sampling error (f(AB) = f(B) here, but the
  // estimators still average over N rows): within 3 x the 95 % half-width.
  INFO("theta0: S " << r.sobol->first[kInTheta0] << " +- " << r.sobol->first_conf[kInTheta0]
                    << ", ST " << r.sobol->total[kInTheta0] << " +- "
                    << r.sobol->total_conf[kInTheta0]);
  REQUIRE_THAT(r.sobol->first[kInTheta0], WithinAbs(1.0, 3 * r.sobol->first_conf[kInTheta0]));
  REQUIRE_THAT(r.sobol->total[kInTheta0], WithinAbs(1.0, 3 * r.sobol->total_conf[kInTheta0]));
}

TEST_CASE("vacuum, small scatter: Sobol indices equal the linearised variance shares", "[unit]") {
  // With small sd the range is linear in the inputs, D ~ D0 + sum g_i dx_i, so S_i = ST_i =
  // g_i^2 sd_i^2 / sum_j g_j^2 sd_j^2. Tolerance: 3 x the reported half-width (95 %) plus 0.01
  // for the neglected curvature (relative size sd D'' / D' ~ 1e-3 here).
  const Environment env;
  ReleaseAim aim;
  aim.theta0_deg = 30.0;
  ReleaseScatter sc;
  sc.sd = {0.2, 0.5, 0.0, 0.0, 0.1};  // V0, theta0, -, -, y0
  DispersionOptions o;
  o.n_samples = 1024;
  const DispersionResult r = dispersion(vacuum(), env, aim, sc, o);
  REQUIRE(r.sobol);
  const double h = 1e-5;
  auto D = [&](double V, double t_deg, double y) {
    return vacuum_range(V, y, deg_to_rad(t_deg), env.g_mps2);
  };
  const double g[3] = {(D(16 + h, 30, 2) - D(16 - h, 30, 2)) / (2 * h),
                       (D(16, 30 + h, 2) - D(16, 30 - h, 2)) / (2 * h),
                       (D(16, 30, 2 + h) - D(16, 30, 2 - h)) / (2 * h)};
  const int idx[3] = {kInV0, kInTheta0, kInY0};
  double tot = 0;
  for (int i = 0; i < 3; ++i) tot += g[i] * g[i] * sc.sd[idx[i]] * sc.sd[idx[i]];
  for (int i = 0; i < 3; ++i) {
    const int k = idx[i];
    const double share = g[i] * g[i] * sc.sd[k] * sc.sd[k] / tot;
    INFO(scatter_input_names()[k] << ": S " << r.sobol->first[k] << " +- " << r.sobol->first_conf[k]
                                  << ", ST " << r.sobol->total[k] << " +- "
                                  << r.sobol->total_conf[k] << ", linear share " << share);
    REQUIRE_THAT(r.sobol->first[k], WithinAbs(share, 3 * r.sobol->first_conf[k] + 0.01));
    REQUIRE_THAT(r.sobol->total[k], WithinAbs(share, 3 * r.sobol->total_conf[k] + 0.01));
    REQUIRE(r.sobol->first_conf[k] > 0.0);
  }
  REQUIRE_FALSE(r.sobol->active[kInAlpha0]);
  REQUIRE(r.n_flights == 1024 * (3 + 2));
}

TEST_CASE("dispersion with the aerodynamic model: same result on 1 and 2 threads, seed matters",
          "[unit]") {
  FlightModel m;
  m.aero = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  const Environment env;
  ReleaseScatter sc;
  sc.sd = {0.5, 2.0, 3.0, 1.0, 0.05};
  sc.wind_sd_mps = 1.0;
  DispersionOptions o;
  o.n_samples = 64;
  o.n_threads = 1;
  const DispersionResult a = dispersion(m, env, ReleaseAim{}, sc, o);
  o.n_threads = 2;
  const DispersionResult b = dispersion(m, env, ReleaseAim{}, sc, o);
  REQUIRE(a.distance_m == b.distance_m);
  REQUIRE(a.f_B == b.f_B);
  REQUIRE(a.f_AB == b.f_AB);
  REQUIRE(dispersion_result_json(a, "m") == dispersion_result_json(b, "m"));
  REQUIRE(a.n_flights == 64 * 8);
  o.seed = 2;
  const DispersionResult c = dispersion(m, env, ReleaseAim{}, sc, o);
  REQUIRE(c.distance_m != a.distance_m);
  // The total index is at least the first-order one (up to the interval) for every input.
  for (int k = 0; k < kNumScatterInputs; ++k)
    REQUIRE(a.sobol->total[k] + a.sobol->total_conf[k] + a.sobol->first_conf[k] >=
            a.sobol->first[k]);
}

TEST_CASE("zero scatter: every draw is the aim's flight; the robust aim is the nominal optimum",
          "[unit]") {
  const FlightModel m = vacuum();
  const Environment env;
  ReleaseAim aim;
  aim.theta0_deg = 35.0;
  DispersionOptions o;
  o.n_samples = 16;
  const DispersionResult r = dispersion(m, env, aim, ReleaseScatter{}, o);
  const double d0 = vacuum_range(16.0, 2.0, deg_to_rad(35.0), env.g_mps2);
  REQUIRE_THAT(r.distance.p05_m, WithinAbs(d0, 1e-6));
  REQUIRE_THAT(r.distance.p95_m, WithinAbs(r.distance.p05_m, 1e-12));
  REQUIRE_FALSE(r.sobol);  // no input with scatter: nothing to attribute

  RobustOptions ro;
  ro.optimize.global_max_evals = 300;
  ro.optimize.n_starts = 0;
  ro.n_samples = 16;
  ro.n_check = 16;
  const RobustResult rr = optimize_robust_release(m, env, 16.0, 2.0, ReleaseScatter{}, {}, {}, ro);
  // The polish starts at the nominal optimum of the same objective: it may only wander within
  // its stopping step, 1e-7 of each bound width (6e-6 deg, 4e-6 deg, 2e-6 rad/s).
  REQUIRE_THAT(rr.theta0_deg, WithinAbs(rr.nominal.theta0_deg, 1e-4));
  REQUIRE_THAT(rr.gain_m, WithinAbs(0.0, 1e-9));
  REQUIRE(rr.check_holds);
  REQUIRE(rr.why[0].find("unchanged") != std::string::npos);
}

TEST_CASE("vacuum, theta0 scatter: the mean-robust aim matches quadrature and passes the check",
          "[unit]") {
  // E[D(theta + sd z)] by the trapezoid rule on z in [-8, 8] (2001 points) and a golden-section
  // search: the independent route. The robust search sees 256 quasi-random draws whose only
  // active coordinate is van der Corput (error ~ 1/N in the mean); 0.05 deg covers that.
  constexpr double kAimTol_deg = 0.05;
  const FlightModel m = vacuum();
  const Environment env;
  ReleaseScatter sc;
  sc.sd[kInTheta0] = 8.0;
  RobustOptions ro;
  ro.stat = RobustStat::kMean;
  ro.optimize.global_max_evals = 300;
  ro.optimize.n_starts = 0;
  ro.n_check = 2048;
  // The true gain of the 0.23 deg move is ~1 mm, below the gate's bootstrap noise (which treats
  // the quasi-random draws as independent, so it overstates their error): take the searched aim
  // as it is (gain_sigmas = 0) to compare the search itself with the quadrature.
  ro.gain_sigmas = 0.0;
  FixedRelease f;  // alpha0 and phidot0 do nothing in vacuum: hold them
  f.alpha0_deg = 0.0;
  f.phidot0_rad_s = 0.0;
  const RobustResult r = optimize_robust_release(m, env, 16.0, 2.0, sc, {}, f, ro);
  auto mean_at = [&](double t_deg) {
    double s = 0, w = 0;
    for (int i = 0; i <= 2000; ++i) {
      const double z = -8.0 + 16.0 * i / 2000.0,
                   p = std::exp(-0.5 * z * z) * (i == 0 || i == 2000 ? 0.5 : 1.0);
      s += p * vacuum_range(16.0, 2.0, deg_to_rad(t_deg + 8.0 * z), env.g_mps2);
      w += p;
    }
    return s / w;
  };
  double a = 20.0, b = 60.0;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 100; ++it) {
    const double c = b - gr * (b - a), d = a + gr * (b - a);
    (mean_at(c) > mean_at(d) ? b : a) = (mean_at(c) > mean_at(d) ? d : c);
  }
  const double t_star = 0.5 * (a + b);
  INFO("robust theta0 " << r.theta0_deg << ", quadrature " << t_star << ", nominal "
                        << r.nominal.theta0_deg);
  REQUIRE_THAT(r.theta0_deg, WithinAbs(t_star, kAimTol_deg));
  // The range falls off faster above the vacuum optimum than below: aim lower, by what the
  // quadrature says (0.23 deg).
  REQUIRE(r.move[0] < 0.0);
  REQUIRE_THAT(r.move[0], WithinAbs(t_star - r.nominal.theta0_deg, kAimTol_deg));
  REQUIRE(r.why[0].find("lower") != std::string::npos);
  REQUIRE(r.gain_m > 0.0);
  REQUIRE(r.significant);
  REQUIRE(r.searched_gain_se_m > 0.0);
  INFO("gain " << r.gain_m << " +- " << r.searched_gain_se_m << " m");
  REQUIRE(r.check_holds);
  REQUIRE(r.check_stat_distance_m > r.check_nominal_stat_distance_m);
  REQUIRE(r.status == Status::kOk);
  REQUIRE(robust_result_json(r, "vacuum").find("\"stat\": \"mean\"") != std::string::npos);
}

TEST_CASE("campaign scatter: sample covariance less the estimation covariance recovers the truth",
          "[unit]") {
  // 4000 synthetic estimates: true release scatter Ct plus estimation noise Ce (each throw
  // reports Ce). The recovered covariance's sd are within 5 % of the truth (sampling sd of a
  // variance estimate from n = 4000 is sqrt(2/n) ~ 2 % of the total, doubled for the difference).
  SynthRng rng(11);
  const double sd_true[5] = {0.5, 2.0, 3.0, 1.0,
                             0.05};  // V0, theta0, alpha0, phidot0, y0 (user units)
  const double sd_est[5] = {0.2, 0.5, 1.0, 0.4, 0.02};  // estimation noise, user units
  std::vector<ReleaseEstimate> est(4000);
  for (auto& e : est) {
    double u[5];
    for (int k = 0; k < 5; ++k)
      u[k] = (k == 0   ? 16.0
              : k == 1 ? 40.0
              : k == 4 ? 2.0
                       : 0.0) +
             sd_true[k] * rng.normal() + sd_est[k] * rng.normal();
    e.release = Release::from_degrees(u[0], u[1], u[2], u[3], u[4]);
    // Estimation covariance in (V0, theta0, phi0, phidot0, y0) SI: theta0 and alpha0 independent
    // means phi0 = theta0 + alpha0 carries both.
    const double t = deg_to_rad(sd_est[1]), a = deg_to_rad(sd_est[2]);
    e.covariance.setZero();
    e.covariance(0, 0) = sd_est[0] * sd_est[0];
    e.covariance(1, 1) = t * t;
    e.covariance(1, 2) = e.covariance(2, 1) = t * t;
    e.covariance(2, 2) = t * t + a * a;
    e.covariance(3, 3) = sd_est[3] * sd_est[3];
    e.covariance(4, 4) = sd_est[4] * sd_est[4];
  }
  const CampaignScatter cs = scatter_from_estimates(est);
  REQUIRE(cs.n_throws == 4000);
  for (int k = 0; k < 5; ++k) {
    INFO("variable " << k << ": " << cs.scatter.sd[k] << " vs " << sd_true[k]);
    REQUIRE_THAT(cs.scatter.sd[k], WithinRel(sd_true[k], 0.05));
  }
  REQUIRE_THAT(cs.median.theta0_deg, WithinAbs(40.0, 0.2));
  REQUIRE(cs.notes.empty());
  // Estimation noise larger than the spread: that direction is clipped to zero and said so.
  for (auto& e : est) e.covariance(0, 0) = 4.0;  // sd 2 m/s > the 0.54 m/s spread
  const CampaignScatter clipped = scatter_from_estimates(est);
  REQUIRE(clipped.scatter.sd[0] < 0.05);
  REQUIRE(clipped.notes.size() == 1u);
  REQUIRE(clipped.notes[0].find("V0") != std::string::npos);
  REQUIRE_THROWS_AS(scatter_from_estimates(std::vector<ReleaseEstimate>(2)), InvalidInput);
}

TEST_CASE("bad scatter input is refused with the field named", "[unit]") {
  const FlightModel m = vacuum();
  const Environment env;
  ReleaseScatter sc;
  sc.sd[kInTheta0] = -1.0;
  REQUIRE_THROWS_WITH(dispersion(m, env, ReleaseAim{}, sc), Catch::Contains("sd_theta0"));
  sc = ReleaseScatter{};
  sc.sd[kInV0] = 3.0;  // 16 - 7 x 3 < 0
  REQUIRE_THROWS_WITH(dispersion(m, env, ReleaseAim{}, sc), Catch::Contains("V0 - 7 sd > 0"));
  sc = ReleaseScatter{};
  Eigen::Matrix<double, 5, 5> C = Eigen::Matrix<double, 5, 5>::Identity();
  C(0, 1) = C(1, 0) = 2.0;  // indefinite
  sc.covariance = C;
  REQUIRE_THROWS_WITH(dispersion(m, env, ReleaseAim{}, sc), Catch::Contains("semidefinite"));
  C(1, 0) = 0.5;  // asymmetric
  sc.covariance = C;
  REQUIRE_THROWS_WITH(dispersion(m, env, ReleaseAim{}, sc), Catch::Contains("symmetric"));
  DispersionOptions o;
  o.n_samples = 3;
  REQUIRE_THROWS_WITH(dispersion(m, env, ReleaseAim{}, ReleaseScatter{}, o),
                      Catch::Contains("n_samples"));
  REQUIRE_THROWS_AS(robust_stat_from_name("p90"), InvalidInput);

  test::TempDir dir("turbojav_cov");
  {
    std::ofstream(dir / "bad.csv")
        << "# comment\nV0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m\n1,0,0,0,0\n0,x,0,0,0\n";
  }
  REQUIRE_THROWS_WITH(read_covariance_csv(dir / "bad.csv"), Catch::Contains("bad.csv:4"));
  {
    std::ofstream(dir / "ok.csv")
        << "V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m\n0.25,0.5,0,0,0\n"
           "0.5,4,0,0,0\n0,0,9,0,0\n0,0,0,1,0\n0,0,0,0,0.0025\n";
  }
  const auto Cok = read_covariance_csv(dir / "ok.csv");
  REQUIRE(Cok(1, 1) == 4.0);
  const auto L = semidefinite_cholesky(Cok);
  REQUIRE_THAT((L * L.transpose() - Cok).cwiseAbs().maxCoeff(), WithinAbs(0.0, 1e-14));
}

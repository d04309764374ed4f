// The fit's Jacobian from Dopri5 on the variational equations (throw_jacobian(), fit.hpp):
// against central differences of CVODE 1e-12 runs, the landing-distance row against the vacuum
// closed form, the state against Method::kDopri5, and fit() with either Jacobian.
#include <cmath>
#include <numeric>

#include "catch.hpp"
#include "turbojav/fit.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/study.hpp"

using namespace turbojav;

namespace {

// Weighted column error of the fit: rows in residual units (2 cm for x, y; 1 deg for phi;
// 5 cm for the tape distance), |W (J_j - J_ref,j)| / |W J_ref,j|, the worst column.
constexpr double kSigPos_m = 0.02, kSigPhi_rad = kPi / 180.0, kSigTape_m = 0.05;

// A height-dependent wind (shear), not one of effects.hpp's terms: the Jacobian must then
// difference df/dx and df/dy too.
class WindShear : public detail::EffectN<WindShear, 1> {
 public:
  static constexpr const char* kName = "wind_shear_test";
  static std::array<const char*, 1> names() { return {"dwx_dy_per_s"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void add_wind(double, const State& s, double& wx, double&) const override { wx += p_[0] * s[kY]; }
  bool depends_on_position() const override { return true; }  // the contract of effects.hpp
};

// The bundled campaign's first n throws, fitting pitch_damping_quadratic.
FitProblem campaign_problem(int n) {
  const Study s = load_study(test::data_dir() + "/campaign");
  FitProblem p;
  p.base_model = s.nominal;
  p.env = s.env;
  p.noise = s.noise;
  p.throws.assign(s.fit_throws.begin(), s.fit_throws.begin() + n);
  p.effects = {{"pitch_damping_quadratic", {}}};
  return p;
}

FlightModel bundled_model() {
  FlightModel m;
  m.aero = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  return m;
}

std::vector<Release> releases() {
  return {Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21),  // Fig. 3
          Release::from_degrees(20.0, 25.0, 5.0, -2.0, 1.9),     // fast, flat
          Release::from_degrees(11.0, 50.0, -8.0, 3.0, 2.0)};    // slow, steep, nose below
}

// Frame times at 60 Hz from 0 to 3 frames past the landing (those continue below the ground).
std::vector<double> frames(const FlightModel& m, const Environment& env, const Release& r) {
  const SimResult s = simulate(m, env, r);
  std::vector<double> t;
  for (int k = 0; k / 60.0 < s.flight_time_s + 3.0 / 60.0; ++k) t.push_back(k / 60.0);
  return t;
}

// Outputs as fit sees them, from a CVODE simulation (predict_throw's options).
Eigen::VectorXd cvode_outputs(const FlightModel& m, const Environment& env, const Release& r,
                              const std::vector<double>& t, double rtol) {
  Track tr;  // only the times matter
  tr.t_s = t;
  Simulator sim;
  const ThrowPrediction p = predict_throw(sim, m, env, r, tr, rtol);
  const int ns = static_cast<int>(t.size());
  REQUIRE(p.sim.samples.rows() == ns);
  Eigen::VectorXd o(3 * ns + 1);
  for (int k = 0; k < ns; ++k) {
    o[3 * k] = p.sim.samples(k, kColX);
    o[3 * k + 1] = p.sim.samples(k, kColY);
    o[3 * k + 2] = p.sim.samples(k, kColPhi);
  }
  o[3 * ns] = p.distance_m;
  return o;
}

// Model with the fitted effects at flat parameters p (after the release's 5).
FlightModel with_params(const FlightModel& m, const std::vector<int>& fitted,
                        const Eigen::VectorXd& p) {
  FlightModel q = m;
  int c = 5;
  for (int e : fitted) {
    std::vector<double> v = m.effects[e]->params();
    for (double& x : v) x = p[c++];
    q.effects[e] = m.effects[e]->with_params(v);
  }
  return q;
}

Release release_of(const Eigen::VectorXd& p) { return release_from_vector(p); }  // release.hpp

// Reference: 4-point central differences (O(h^4)) of CVODE rtol = atol = 1e-12 runs, the steps
// of benchmarks/jacobian_results.md (where h and 2h agree to ~6e-8 per column).
Eigen::MatrixXd reference_jacobian(const FlightModel& m, const Environment& env, const Release& r,
                                   const std::vector<int>& fitted, const std::vector<double>& t) {
  std::vector<double> p0 = {r.V0_mps, r.theta0_rad, r.phi0_rad, r.phidot0_rad_s, r.y0_m};
  for (int e : fitted)
    for (double x : m.effects[e]->params()) p0.push_back(x);
  const Eigen::VectorXd p =
      Eigen::Map<Eigen::VectorXd>(p0.data(), static_cast<Eigen::Index>(p0.size()));
  Eigen::VectorXd h(p.size());
  h.head(5) << 1e-2, 1e-3, 3e-3, 3e-3, 3e-3;
  for (Eigen::Index j = 5; j < p.size(); ++j) h[j] = 3e-3 * std::max(1.0, std::fabs(p[j]));
  Eigen::MatrixXd J(3 * t.size() + 1, p.size());
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    auto at = [&](double s) {
      Eigen::VectorXd q = p;
      q[j] += s * h[j];
      return cvode_outputs(with_params(m, fitted, q), env, release_of(q), t, 1e-12);
    };
    J.col(j) = (8.0 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12.0 * h[j]);
  }
  return J;
}

Eigen::VectorXd row_weights(int ns) {
  Eigen::VectorXd w(3 * ns + 1);
  for (int k = 0; k < ns; ++k) w.segment(3 * k, 3) << 1 / kSigPos_m, 1 / kSigPos_m, 1 / kSigPhi_rad;
  w[3 * ns] = 1 / kSigTape_m;
  return w;
}

double column_error(const Eigen::MatrixXd& J, const Eigen::MatrixXd& R, const Eigen::VectorXd& w) {
  double e = 0;
  for (Eigen::Index j = 0; j < J.cols(); ++j)
    e = std::max(
        e, (w.asDiagonal() * (J.col(j) - R.col(j))).norm() / (w.asDiagonal() * R.col(j)).norm());
  return e;
}

struct Case {
  std::string name;
  FlightModel model;
  std::vector<int> fitted;
};

std::vector<Case> cases() {
  const FlightModel b = bundled_model();
  std::vector<Case> c;
  FlightModel m = b;
  m.effects = {make_effect("pitch_damping_quadratic", {0.9})};
  c.push_back({"pitch_damping_quadratic k = 0.9", m, {0}});
  m.effects = {make_effect("pitch_damping_quadratic", {0.9}), make_effect("wind", {-2.0})};
  c.push_back({"wind -2 m/s (k = 0.9 fixed)", m, {1}});
  m.effects = {make_effect("moment_scale", {1.15})};
  c.push_back({"moment_scale 1.15", m, {0}});
  m.effects = {make_effect("pitch_damping_linear", {-5.0}), make_effect("drag_scale", {1.08})};
  c.push_back({"pitch_damping_linear -5 + drag_scale 1.08", m, {0, 1}});
  m.effects = {make_effect("pitch_damping_quadratic", {0.9}),
               std::make_shared<WindShear>(std::array<double, 1>{0.3})};
  c.push_back({"wind shear 0.3 /s (position-dependent, not a library term)", m, {0, 1}});
  return c;
}

}  // namespace

TEST_CASE("variational Jacobian agrees with central differences of CVODE 1e-12", "[unit]") {
  // Column errors, measured over these 15 flights. At rtol 1e-9 (the fit's setting): <= 9.0e-6
  // for flights inside the measured alpha range; the forward differences fit used before have
  // 7e-3 (benchmarks/jacobian_results.md). Flights beyond the table edge (|alpha| > 50 deg, where
  // the continuation is only C0, so df/dy jumps): <= 6.8e-5 with the sensitivities in the error
  // test (5.8e-3 with the state alone). At rtol 1e-12: <= 4e-7 inside (the reference's own
  // ~6e-8 per column plus the integration), <= 1.1e-6 beyond.
  constexpr double kColumnTol9 = 1e-4;
  constexpr double kColumnTol9BeyondTable = 3e-4;
  constexpr double kColumnTol12 = 2e-6;
  constexpr double kColumnTol12BeyondTable = 1e-5;
  // Landing-distance row: max_j |dd/dp_j - ref| / max_j |ref_j|; measured <= 6.9e-6 (1e-9).
  constexpr double kDistanceTol9 = 1e-4;
  const Environment env;
  for (const Case& c : cases()) {
    for (const Release& r : releases()) {
      const std::vector<double> t = frames(c.model, env, r);
      const int ns = static_cast<int>(t.size());
      const bool beyond = simulate(c.model, env, r).time_beyond_table_s > 0.0;
      const Eigen::MatrixXd R = reference_jacobian(c.model, env, r, c.fitted, t);
      const ThrowJacobian v9 = throw_jacobian(c.model, env, r, t, c.fitted, 1e-9);
      const ThrowJacobian v12 = throw_jacobian(c.model, env, r, t, c.fitted, 1e-12);
      REQUIRE(v9.jacobian.rows() == R.rows());
      REQUIRE(v9.jacobian.cols() == R.cols());
      const Eigen::VectorXd w = row_weights(ns);
      const double e9 = column_error(v9.jacobian, R, w), e12 = column_error(v12.jacobian, R, w);
      const Eigen::RowVectorXd dd = R.row(3 * ns), dd9 = v9.jacobian.row(3 * ns);
      const double de9 = (dd9 - dd).cwiseAbs().maxCoeff() / dd.cwiseAbs().maxCoeff();
      INFO(c.name << ", V0 " << r.V0_mps << (beyond ? " (beyond the table)" : "")
                  << ": column error " << e9 << " (1e-9), " << e12 << " (1e-12); distance row "
                  << de9 << "; d distance / d p ref " << dd << ", var " << dd9 << "; " << v9.n_steps
                  << " steps, " << v9.n_rhs << " RHS");
      CHECK(e9 < (beyond ? kColumnTol9BeyondTable : kColumnTol9));
      CHECK(e12 < (beyond ? kColumnTol12BeyondTable : kColumnTol12));
      CHECK(de9 < kDistanceTol9);
    }
  }
}

TEST_CASE("variational Jacobian: the landing-distance row equals the vacuum closed form",
          "[unit]") {
  // Aerodynamics off: y = y0 + vy t - g t^2 / 2, x = vx t, phi = phi0 + phidot0 t (exact for
  // Dopri5 up to rounding); d = vx T, T = (vy + D) / g, D = sqrt(vy^2 + 2 g y0).
  constexpr double kClosedFormTol = 1e-9;  // m per unit parameter; measured ~1e-12
  FlightModel m;
  m.aero_off = true;
  const Environment env;
  const double g = env.g_mps2;
  for (const Release& r : releases()) {
    const double V = r.V0_mps, c = std::cos(r.theta0_rad), s = std::sin(r.theta0_rad);
    const double vx = V * c, vy = V * s, D = std::sqrt(vy * vy + 2 * g * r.y0_m), T = (vy + D) / g;
    const double dT_dvy = (1.0 + vy / D) / g;
    const std::vector<double> t = {0.0, 0.5 * T, T + 0.05};  // one sample past the landing
    const ThrowJacobian j = throw_jacobian(m, env, r, t, {}, 1e-9);
    const Eigen::RowVectorXd dd = j.jacobian.row(9);
    INFO("V0 " << V << ": d distance / d p = " << dd);
    REQUIRE_THAT(j.outputs[9], WithinAbs(vx * T, kClosedFormTol));
    CHECK_THAT(dd[0], WithinAbs(c * T + vx * dT_dvy * s, kClosedFormTol));
    CHECK_THAT(dd[1], WithinAbs(-V * s * T + vx * dT_dvy * V * c, kClosedFormTol));
    CHECK_THAT(dd[2], WithinAbs(0.0, kClosedFormTol));
    CHECK_THAT(dd[3], WithinAbs(0.0, kClosedFormTol));
    CHECK_THAT(dd[4], WithinAbs(vx / D, kClosedFormTol));
    for (int k = 0; k < 3; ++k) {  // samples, the last one below the ground
      CHECK_THAT(j.jacobian(3 * k, 0), WithinAbs(c * t[k], kClosedFormTol));
      CHECK_THAT(j.jacobian(3 * k + 1, 1), WithinAbs(V * c * t[k], kClosedFormTol));
      CHECK_THAT(j.jacobian(3 * k + 1, 4), WithinAbs(1.0, kClosedFormTol));
      CHECK_THAT(j.jacobian(3 * k + 2, 3), WithinAbs(t[k], kClosedFormTol));
    }
  }
}

TEST_CASE("variational run: the state agrees with Method::kDopri5", "[unit]") {
  // Same tableau, starting step and state error test; where the sensitivities' own error test
  // changes a step, the state differs by Dopri5's own integration error at 1e-9 (measured
  // <= 2.8e-7 m; test_dopri5.cpp allows 1e-5 m against the reference).
  constexpr double kSameState = 1e-6;  // m, rad
  const Environment env;
  for (const Case& c : cases())
    for (const Release& r : releases()) {
      const std::vector<double> t = frames(c.model, env, r);
      SimOptions o;
      o.method = Method::kDopri5;
      o.sample_times_s = t;
      o.continue_past_ground = true;
      o.include_landing_sample = false;
      const SimResult s = simulate(c.model, env, r, o);
      const ThrowJacobian j = throw_jacobian(c.model, env, r, t, c.fitted, 1e-9);
      REQUIRE(s.samples.rows() == static_cast<Eigen::Index>(t.size()));
      double dmax = 0;
      for (size_t k = 0; k < t.size(); ++k)
        dmax = std::max({dmax, std::fabs(j.outputs[3 * k] - s.samples(k, kColX)),
                         std::fabs(j.outputs[3 * k + 1] - s.samples(k, kColY)),
                         std::fabs(j.outputs[3 * k + 2] - s.samples(k, kColPhi))});
      INFO(c.name << ", V0 " << r.V0_mps << ": max sample difference " << dmax << ", steps "
                  << j.n_steps << " vs " << s.n_steps);
      CHECK(dmax <= kSameState);
      CHECK_THAT(j.outputs[3 * t.size()], WithinAbs(s.distance_m, kSameState));
    }
}

TEST_CASE("throw_jacobian: bad input is an error", "[unit]") {
  FlightModel m = bundled_model();
  m.effects = {make_effect("pitch_damping_quadratic", {0.9})};
  const Environment env;
  const Release r = releases()[0];
  REQUIRE_THROWS_AS(throw_jacobian(m, env, r, {0.1, 0.05}, {0}), InvalidInput);
  REQUIRE_THROWS_AS(throw_jacobian(m, env, r, {0.1}, {1}), InvalidInput);
  REQUIRE_THROWS_AS(throw_jacobian(m, env, r, {0.1}, {0}, -1.0), InvalidInput);
  REQUIRE(fit_jacobian_from_name(fit_jacobian_name(FitJacobian::kForwardDifference)) ==
          FitJacobian::kForwardDifference);
  REQUIRE_THROWS_AS(fit_jacobian_from_name("exact"), InvalidInput);
}

TEST_CASE(
    "fit: variational and forward-difference Jacobians reach the same k; residuals are CVODE's",
    "[unit]") {
  // The two Jacobians differ by ~7e-3 (forward differences' error), so the LM paths differ,
  // but both converge to the same minimum: k within a tenth of its uncertainty, chi^2 within
  // 1e-5 relative (LM's ftol 1e-7 per iteration leaves that much).
  constexpr double kSameK_sigmas = 0.1;
  constexpr double kSameChi2 = 1e-5;
  // k_std from the Gauss-Newton covariance: the forward-difference Jacobian's error moves it
  // (measured 0.16 %).
  constexpr double kSameStd = 0.01;
  FitProblem p = campaign_problem(8);
  FitOptions ov, of;
  ov.jacobian = FitJacobian::kVariational;
  of.jacobian = FitJacobian::kForwardDifference;
  const FitResult v = fit(p, ov), f = fit(p, of);
  INFO("variational: " << v.brief_report() << "\nforward differences: " << f.brief_report());
  REQUIRE(v.converged);
  REQUIRE(f.converged);
  REQUIRE(v.n_variational_runs > 0);
  REQUIRE(v.n_jacobian_fallbacks == 0);
  REQUIRE(f.n_variational_runs == 0);
  CHECK(std::fabs(v.params[0] - f.params[0]) < kSameK_sigmas * f.params_std[0]);
  CHECK_THAT(v.params_std[0], WithinRel(f.params_std[0], kSameStd));
  CHECK_THAT(v.chi2, WithinRel(f.chi2, kSameChi2));
  // The reported residuals are those of CVODE 1e-9 simulations at the fitted point, exactly.
  const FlightModel m = model_with_effects(p.base_model, p.effects, v.params);
  Simulator sim;
  for (size_t i = 0; i < p.throws.size(); ++i) {
    const FitThrow& t = p.throws[i];
    const ThrowPrediction pr = predict_throw(sim, m, p.env, v.releases[i], t.flight, 1e-9);
    const int ns = static_cast<int>(t.flight.size());
    Eigen::VectorXd res(3 * ns + 1);  // as fit() forms it
    for (int k = 0; k < ns; ++k) {
      res[3 * k] = (pr.sim.samples(k, kColX) - t.flight.x_m[k]) / p.noise.pos_m;
      res[3 * k + 1] = (pr.sim.samples(k, kColY) - t.flight.y_m[k]) / p.noise.pos_m;
      res[3 * k + 2] = (pr.sim.samples(k, kColPhi) - t.flight.phi_rad[k]) / p.noise.phi_rad;
    }
    res[3 * ns] = (pr.distance_m - t.tape_m) / p.tape_sigma_m;
    const double c2 = res.squaredNorm();
    CHECK(c2 == v.chi2_per_throw[i]);
  }
}

TEST_CASE("fit: releases held at their priors, both Jacobians agree", "[unit]") {
  // Only the effect column is then computed (VariationalParams::release = false).
  constexpr double kSameK_sigmas = 0.1;
  FitProblem p = campaign_problem(6);
  p.refine_release = false;
  FitOptions ov, of;
  of.jacobian = FitJacobian::kForwardDifference;
  const FitResult v = fit(p, ov), f = fit(p, of);
  INFO("variational: " << v.brief_report() << "\nforward differences: " << f.brief_report());
  REQUIRE(v.n_variational_runs > 0);
  REQUIRE(v.n_jacobian_fallbacks == 0);
  CHECK(std::fabs(v.params[0] - f.params[0]) < kSameK_sigmas * f.params_std[0]);
}

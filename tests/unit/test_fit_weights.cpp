// The tracker's per-frame sigmas as weights of the fit (src/loop/sample_weights.hpp): sigmas equal
// to the pooled noise are the unweighted fit; a sample with a huge sigma along the javelin's axis
// carries nothing of an along-axis glitch there; both Jacobians agree on the weighted problem.
#include <cmath>

#include "catch.hpp"
#include "flight_fixtures.hpp"
#include "turbojav/fit.hpp"

using namespace turbojav;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace fit_weights_test {  // named: the tests are a unity build

constexpr double kRate_hz = 60.0;
constexpr double kNoisePos_m = 0.02, kNoisePhi_deg = 1.0;
constexpr double kTruthK = 0.9;

// A field track of the truth with a smooth deterministic "noise" (so chi^2 is not zero), at
// the field camera's rate.
FitThrow throw_of(const FlightModel& m, const Release& r, int id) {
  const SimResult whole = simulate(m, Environment{}, r);
  SimOptions o;
  for (double t = 0.0; t < whole.flight_time_s; t += 1.0 / kRate_hz) o.sample_times_s.push_back(t);
  const SimResult s = simulate(m, Environment{}, r, o);
  Track f;
  for (size_t k = 0; k < o.sample_times_s.size(); ++k) {
    f.t_s.push_back(o.sample_times_s[k]);
    f.x_m.push_back(s.samples(k, kColX) + 0.01 * std::sin(1.3 * k + id));
    f.y_m.push_back(s.samples(k, kColY) + 0.01 * std::cos(0.7 * k + id));
    f.phi_rad.push_back(s.samples(k, kColPhi) + deg_to_rad(0.5) * std::sin(0.9 * k));
  }
  return test::fit_throw(id, r, f, whole.distance_m);
}

FitProblem problem() {
  FitProblem p;
  p.base_model = test::campaign_model(0.0);
  p.noise.pos_m = kNoisePos_m;
  p.noise.phi_rad = deg_to_rad(kNoisePhi_deg);
  const FlightModel truth = test::campaign_model(kTruthK);
  int id = 0;
  for (const Release& r : {test::fig3(), Release::from_degrees(16.0, 30.0, 5.0, -2.0, 1.9),
                           Release::from_degrees(12.5, 42.0, -4.0, 1.5, 2.1)})
    p.throws.push_back(throw_of(truth, r, ++id));
  p.effects = {{"pitch_damping_quadratic", {0.5}}};
  return p;
}

void set_sigmas(Track& t, double along_m, double cross_m, double phi_rad) {
  t.sigma_along_m.assign(t.size(), along_m);
  t.sigma_cross_m.assign(t.size(), cross_m);
  t.sigma_phi_rad.assign(t.size(), phi_rad);
}

FitResult run(const FitProblem& p, FitJacobian jac = FitJacobian::kVariational) {
  FitOptions o;
  o.threads = 1;
  o.jacobian = jac;
  return fit(p, o);
}

}  // namespace fit_weights_test

using namespace fit_weights_test;

TEST_CASE("fit weights: sigmas equal to the pooled noise are the unweighted fit", "[unit]") {
  const FitProblem plain = problem();
  FitProblem given = plain;
  for (FitThrow& t : given.throws)
    set_sigmas(t.flight, plain.noise.pos_m, plain.noise.pos_m, plain.noise.phi_rad);
  const FitResult a = run(plain), b = run(given);
  INFO(a.brief_report() << "\n" << b.brief_report());
  // Isotropic sigmas: the along/cross rows are a rotation of the x/y rows, chi^2 the same at
  // every point, so both fits reach the same minimum; rounding in the rotation may stop the
  // iterations a step apart, within the fit's own stopping tolerance (measured 3e-7 in k).
  constexpr double kSameParams = 1e-5, kSameChi2 = 1e-7;
  REQUIRE_THAT(b.params[0], WithinRel(a.params[0], kSameParams));
  REQUIRE_THAT(b.params_std[0], WithinRel(a.params_std[0], kSameParams));
  REQUIRE_THAT(b.chi2, WithinRel(a.chi2, kSameChi2));
  REQUIRE_THAT(a.params[0], WithinAbs(kTruthK, 0.05));  // and the fit is a real one
}

TEST_CASE("fit weights: a huge along-axis sigma removes an along-axis glitch; Jacobians agree",
          "[unit]") {
  const FitProblem clean = problem();
  // A glitch of 0.5 m along the javelin's axis on 20 frames of throw 1 (a lost tip, as the
  // tracker's failure mode): k moves when the frames count fully...
  FitProblem glitch = clean;
  Track& f = glitch.throws[0].flight;
  const size_t k0 = f.size() / 3, n = 20;
  for (size_t k = k0; k < k0 + n; ++k) {
    f.x_m[k] -= 0.5 * std::cos(f.phi_rad[k]);
    f.y_m[k] -= 0.5 * std::sin(f.phi_rad[k]);
  }
  // ...and not when the tracker says those frames are uncertain along the axis only.
  FitProblem weighted = glitch;
  for (FitThrow& t : weighted.throws)
    set_sigmas(t.flight, clean.noise.pos_m, clean.noise.pos_m, clean.noise.phi_rad);
  Track& w = weighted.throws[0].flight;
  for (size_t k = k0; k < k0 + n; ++k) w.sigma_along_m[k] = 1e4;  // 0.5 m / 1e4 m: nothing
  const FitResult c = run(clean), g = run(glitch), v = run(weighted);
  INFO(c.brief_report() << "\n" << g.brief_report() << "\n" << v.brief_report());
  const double shift = std::fabs(g.params[0] - c.params[0]);
  REQUIRE(shift > 2.0 * c.params_std[0]);                        // the glitch matters unweighted
  REQUIRE(std::fabs(v.params[0] - c.params[0]) < 0.05 * shift);  // and not weighted
  // The variational Jacobian's rows are whitened like the residuals: finite differences agree.
  const FitResult vf = run(weighted, FitJacobian::kForwardDifference);
  INFO(vf.brief_report());
  REQUIRE_THAT(vf.params[0], WithinAbs(v.params[0], 1e-4));
}

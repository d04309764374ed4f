// The nonparametric correction dC(alpha): the correction term, the fit's penalty rows, and the
// correction found on synthetic campaigns (a localised dCm band; none).
#include <nlohmann/json.hpp>

#include <cmath>
#include <memory>

#include "catch.hpp"
#include "flight_fixtures.hpp"
#include "temp_dir.hpp"
#include "turbojav/discrepancy.hpp"
#include "turbojav/io.hpp"
#include "turbojav/synth.hpp"

using namespace turbojav;
using json = nlohmann::json;

namespace {

constexpr double kExact = 1e-12;  // same spline and continuation: agreement to rounding

// Truth only (not the correction class, so the test is not the model against itself): an odd
// band of less restoring moment at small incidence, smooth (C1) through 0 and its end w,
//   dCm = amp sin(x) (1 + cos(x)) / (2 c),  x = pi alpha / w, for |alpha| < w, 0 beyond,
// c = 0.6495 (its maximum, at x = pi / 3), so the peak is amp at alpha = w / 3: weaker below
// ~w / 2, unchanged above w (the case for w = 30 deg).
class CmBand : public Effect {
 public:
  CmBand(double amp, double width_deg) : p_{amp, width_deg} {}
  std::string name() const override { return "test_cm_band"; }
  std::vector<std::string> param_names() const override { return {"amp", "width_deg"}; }
  std::vector<double> params() const override { return p_; }
  std::vector<double> neutral_params() const override { return {0.0, p_[1]}; }
  EffectPtr with_params(const std::vector<double>& p) const override {
    return std::make_shared<CmBand>(p[0], p[1]);
  }
  bool depends_on_position() const override { return false; }
  double at_deg(double a_deg) const {
    const double c = std::sin(kPi / 3.0) * (1.0 + std::cos(kPi / 3.0)) / 2.0,
                 x = kPi * a_deg / p_[1];
    return std::fabs(a_deg) < p_[1] ? p_[0] * std::sin(x) * (1.0 + std::cos(x)) / (2.0 * c) : 0.0;
  }
  double peak_deg() const { return p_[1] / 3.0; }
  void modify_coefficients(const FlowState& f, AeroCoefficients& c) const override {
    c.cm += at_deg(rad_to_deg(f.alpha_rad));
  }

 private:
  std::vector<double> p_;
};

// An in-memory study: flights of `truth` (nominal table + its terms), field camera 60 Hz with
// 2 cm / 1 deg noise, tape 5 cm, release-camera estimates = truth + Gaussian errors of the size
// the bundled campaign's release estimates report.
Study synthetic_study(const EffectList& truth, int n_throws, std::uint64_t seed) {
  Study s;
  s.nominal = test::campaign_model(0.0);
  s.env.air = make_air(19.5, 101150.0);
  s.noise.pos_m = 0.02;
  s.noise.phi_rad = deg_to_rad(1.0);
  FlightModel tm = s.nominal;
  tm.effects = truth;
  SynthRng rng(seed);
  const ReleaseRanges ranges;
  const std::array<double, 5> prior_std = {0.03, 0.003, 0.004, 0.08, 0.003};
  for (int i = 0; i < n_throws; ++i) {
    FitThrow t;
    t.id = i + 1;
    const Release r = ranges.draw(rng);
    SimResult sim;
    t.flight =
        synthetic_track(tm, s.env, r, 60.0, 0.0, 100.0, s.noise.pos_m, s.noise.phi_rad, rng, &sim);
    t.tape_m = sim.distance_m + 0.05 * rng.normal();
    t.prior = r;
    t.prior.V0_mps += prior_std[0] * rng.normal();
    t.prior.theta0_rad += prior_std[1] * rng.normal();
    t.prior.phi0_rad += prior_std[2] * rng.normal();
    t.prior.phidot0_rad_s += prior_std[3] * rng.normal();
    t.prior.y0_m += prior_std[4] * rng.normal();
    t.prior_std = prior_std;
    s.fit_throws.push_back(t);
  }
  return s;
}

// The library model of the band cases: the nominal model with the paper's damping (analyze's
// finding on such a campaign).
FlightModel with_paper_damping(const Study& s) {
  FlightModel lib = s.nominal;
  lib.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  return lib;
}

FitProblem problem_of(const Study& s, std::vector<EffectSpec> effects) {
  FitProblem p;
  p.base_model = s.nominal;
  p.env = s.env;
  p.throws = s.fit_throws;
  p.noise = s.noise;
  p.effects = std::move(effects);
  return p;
}

}  // namespace

TEST_CASE("discrepancy: the correction is odd (Cl, Cm) or even (Cd), exact at its knots",
          "[unit]") {
  const AeroTable table = test::campaign_model(0.0).aero;
  const auto& knots = table.data().alpha_deg;
  for (int which = 0; which < 3; ++which) {
    const CoefficientCorrection zero(which, knots);
    std::vector<double> v(zero.n_params());
    for (size_t j = 0; j < v.size(); ++j) v[j] = 0.01 * (1.0 + j) * (j % 2 ? -1.0 : 1.0);
    const CoefficientCorrection c(which, knots, v);
    REQUIRE(c.param_names().size() == v.size());
    REQUIRE(zero.n_params() == (which == 0 ? knots.size() : knots.size() - 1));  // dC(0) = 0 if odd
    for (double a = -179.0; a <= 180.0; a += 0.7) {  // beyond the edge too
      const AeroCoefficients p = c.eval(deg_to_rad(a)), m = c.eval(deg_to_rad(-a));
      REQUIRE_THAT(p.cd, WithinAbs(m.cd, kExact));   // Cd even
      REQUIRE_THAT(p.cl, WithinAbs(-m.cl, kExact));  // Cl, Cm odd
      REQUIRE_THAT(p.cm, WithinAbs(-m.cm, kExact));
    }
    for (size_t i = c.skip(); i < knots.size(); ++i) {
      const AeroCoefficients d = c.eval(deg_to_rad(knots[i]));
      const double got = which == 0 ? d.cd : (which == 1 ? d.cl : d.cm);
      REQUIRE_THAT(got, WithinAbs(v[i - c.skip()], kExact));
    }
    REQUIRE(c.eval(0.0).cl == 0.0);
    REQUIRE(c.eval(0.0).cm == 0.0);
    // A neutral correction changes nothing; with_params keeps the knots.
    for (double a : {-60.0, -3.0, 0.0, 7.5, 49.0, 80.0}) {
      const AeroCoefficients d = zero.eval(deg_to_rad(a));
      REQUIRE(d.cd == 0.0);
      REQUIRE(d.cl == 0.0);
      REQUIRE(d.cm == 0.0);
    }
    REQUIRE(c.with_params(v)->params() == v);
  }
  REQUIRE_THROWS_AS(CoefficientCorrection(2, knots, {1.0, 2.0}), InvalidInput);  // wrong count
  REQUIRE_THROWS_AS(CoefficientCorrection(3, knots), InvalidInput);
  REQUIRE_THROWS_AS(CoefficientCorrection(2, {0.0, 10.0, 5.0}), InvalidInput);  // unsorted knots
}

TEST_CASE("discrepancy: a held tail is zero at and beyond its knots and carries no parameter",
          "[unit]") {
  const AeroTable table = test::campaign_model(0.0).aero;
  const auto& knots = table.data().alpha_deg;
  constexpr size_t kTail = 3;
  for (int which = 0; which < 3; ++which) {
    const CoefficientCorrection full(which, knots);
    const CoefficientCorrection held(which, knots, {}, kTail);
    REQUIRE(held.n_params() == full.n_params() - kTail);
    REQUIRE(held.param_names().size() == held.n_params());
    std::vector<double> v(held.n_params(), 0.02);
    const CoefficientCorrection c(which, knots, v, kTail);
    const auto again = std::static_pointer_cast<const CoefficientCorrection>(c.with_params(v));
    REQUIRE(again->fixed_tail() == kTail);
    const double a_free = knots[knots.size() - 1 - kTail];
    for (size_t i = knots.size() - kTail; i < knots.size(); ++i) {  // the held knots
      const AeroCoefficients d = c.eval(deg_to_rad(knots[i]));
      REQUIRE_THAT(which == 0 ? d.cd : (which == 1 ? d.cl : d.cm), WithinAbs(0.0, kExact));
    }
    const AeroCoefficients at_free = c.eval(deg_to_rad(a_free));
    REQUIRE_THAT(which == 0 ? at_free.cd : (which == 1 ? at_free.cl : at_free.cm),
                 WithinAbs(0.02, kExact));
    for (double a = knots.back(); a < 180.0; a += 3.7) {  // the continuation of a zero edge
      const AeroCoefficients d = c.eval(deg_to_rad(a));
      REQUIRE(std::fabs(d.cd) + std::fabs(d.cl) + std::fabs(d.cm) < kExact);
    }
  }
  // At least one knot stays free.
  REQUIRE_THROWS_AS(CoefficientCorrection(2, knots, {}, knots.size() - 1), InvalidInput);
  REQUIRE_THROWS_AS(CoefficientCorrection(0, knots, {}, knots.size()), InvalidInput);
}

TEST_CASE("discrepancy: table + correction is the table shifted at its knots, any alpha and Re",
          "[unit]") {
  const AeroTable table = test::campaign_model(0.0).aero;  // has Reynolds slopes
  REQUIRE(table.has_reynolds());
  const auto& knots = table.data().alpha_deg;
  for (int which = 0; which < 3; ++which) {
    DiscrepancyResult r;
    r.coefficient = coefficient_name(which);
    r.alpha_deg = knots;
    for (size_t i = 0; i < knots.size(); ++i)
      r.delta.push_back(which != 0 && i == 0 ? 0.0 : 0.05 * std::sin(0.3 * i + which));
    r.delta_std.assign(knots.size(), 0.01);
    const EffectPtr corr = discrepancy_effect(r);
    const AeroTable shifted = corrected_table(table, r);
    test::TempDir tmp("turbojav_discrepancy");
    write_file_atomic(tmp / "corrected.csv", corrected_aero_csv(shifted, r));
    const AeroTable back = read_aero_csv(tmp / "corrected.csv");  // what --aero reads
    for (double re : {0.0, 4e5, 8.0e5, 1.2e6})
      for (double a = -180.0; a <= 180.0; a += 0.9) {
        FlowState f;
        f.alpha_rad = deg_to_rad(a);
        AeroCoefficients c = table.eval(f.alpha_rad, re);
        corr->modify_coefficients(f, c);
        for (const AeroTable* t : {&shifted, &back}) {
          const AeroCoefficients e = t->eval(f.alpha_rad, re);
          INFO("coefficient " << r.coefficient << ", alpha " << a << " deg, Re " << re);
          REQUIRE_THAT(c.cd, WithinAbs(e.cd, kExact));
          REQUIRE_THAT(c.cl, WithinAbs(e.cl, kExact));
          REQUIRE_THAT(c.cm, WithinAbs(e.cm, kExact));
        }
      }
    REQUIRE(back.data().cm[0] == table.data().cm[0]);  // alpha = 0 balance offset kept
  }
}

TEST_CASE(
    "discrepancy: penalty rows (lambda 0 = the plain fit; the penalty in chi2 and covariance)",
    "[unit]") {
  const Study s = synthetic_study({make_effect("pitch_damping_quadratic", {0.9})}, 4, 5);
  FitOptions fo;
  fo.rtol = 1e-8;
  fo.threads = 1;
  const FitProblem plain = problem_of(s, {{"pitch_damping_quadratic", {0.8}}});
  FitProblem zero = plain;
  zero.penalties = {{0, Eigen::MatrixXd::Identity(1, 1), 0.0}};
  const FitResult a = fit(plain, fo), b = fit(zero, fo);
  REQUIRE(a.params == b.params);  // bit-identical: the penalty adds exact zeros
  REQUIRE(a.chi2 == b.chi2);
  REQUIRE(a.params_std == b.params_std);
  REQUIRE(b.chi2_penalty == 0.0);
  // A ridge toward 0 with the weight of the data's own information pulls k about half-way.
  FitProblem ridge = plain;
  const double info = 1.0 / (a.params_std[0] * a.params_std[0]);  // reduced chi2 ~ 1 here
  ridge.penalties = {{0, Eigen::MatrixXd::Identity(1, 1), info}};
  const FitResult c = fit(ridge, fo);
  constexpr double kHalfWay = 0.1;  // the problem is near-linear in k: half-way within 10 %
  REQUIRE_THAT(c.params[0], WithinRel(0.5 * a.params[0], kHalfWay));
  REQUIRE_THAT(c.chi2_penalty, WithinRel(info * c.params[0] * c.params[0], 1e-12));
  REQUIRE(c.chi2 > c.chi2_penalty);
  REQUIRE(c.params_std[0] < a.params_std[0]);  // the penalty's curvature is information
  // Bad penalties are named.
  FitProblem bad = plain;
  bad.penalties = {{0, Eigen::MatrixXd::Identity(2, 2), 1.0}};  // 2 columns, 1 parameter
  REQUIRE_THROWS_AS(fit(bad, fo), InvalidInput);
  bad.penalties = {{0, Eigen::MatrixXd::Identity(1, 1), -1.0}};
  REQUIRE_THROWS_AS(fit(bad, fo), InvalidInput);
}

TEST_CASE(
    "discrepancy: a huge roughness weight leaves a straight correction (zero second differences)",
    "[unit]") {
  const Study s = synthetic_study({std::make_shared<CmBand>(0.15, 30.0)}, 4, 6);
  const auto& knots = s.nominal.aero.data().alpha_deg;
  const auto proto = std::make_shared<CoefficientCorrection>(2, knots);
  const int P = static_cast<int>(proto->n_params());
  // Second differences of the mirrored odd sequence (0, d5, d10, ...): rows -2 d5 + d10, ...
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(P - 1, P);
  R(0, 0) = -2.0;
  R(0, 1) = 1.0;
  for (int j = 1; j < P - 1; ++j) {
    R(j, j - 1) = 1.0;
    R(j, j) = -2.0;
    R(j, j + 1) = 1.0;
  }
  FitOptions fo;
  fo.rtol = 1e-8;
  FitProblem pb = problem_of(s, {{"", {}, proto}});
  pb.penalties = {{0, R, 1e10}};
  const FitResult f = fit(pb, fo);
  const Eigen::Map<const Eigen::VectorXd> p(f.params.data(), P);
  INFO(f.brief_report());
  REQUIRE(f.param_names[0] == "cm_correction.dCm_at_5_deg");
  REQUIRE(p.norm() > 1e-3);                         // the data pull the line away from zero...
  REQUIRE((R * p).norm() < 1e-5 * p.norm());        // ...but it stays a line through 0
  REQUIRE_THAT(p[1], WithinRel(2.0 * p[0], 1e-4));  // dC(10) = 2 dC(5)
}

TEST_CASE(
    "discrepancy: a localised dCm band is found where it is, with its size and an honest band",
    "[unit]") {
  // Truth: the paper's damping and a band of less restoring moment around 12 deg (the tunnel
  // cannot see it); the library model is the nominal model with the damping (analyze's finding).
  constexpr double kAmp = 0.15, kWidth_deg = 30.0;
  const auto band = std::make_shared<CmBand>(kAmp, kWidth_deg);
  const Study s = synthetic_study({make_effect("pitch_damping_quadratic", {0.9}), band}, 20, 7);
  const FlightModel lib = with_paper_damping(s);
  DiscrepancyOptions o;
  o.rtol = 1e-8;
  const DiscrepancyResult r = fit_discrepancy(s, lib, o);
  INFO(r.brief_report());
  INFO(discrepancy_json(r));
  REQUIRE(r.status == Status::kConverged);
  REQUIRE(r.wins);
  constexpr double kPeakAlphaTol_deg = 4.0;  // the done-when
  constexpr double kPeakSizeTol = 0.30;
  REQUIRE_THAT(r.peak_alpha_deg, WithinAbs(band->peak_deg(), kPeakAlphaTol_deg));
  REQUIRE_THAT(r.peak_delta, WithinRel(kAmp, kPeakSizeTol));
  // Band: at the knots the flights visit, the truth within 3 sigma everywhere and the rms of
  // (estimate - truth) / sigma at most kHonestRms (an honest band gives 1; measured 1.21 over
  // seeds 21-28, see the [.slow] case; without the smoothing-bias term 12.6).
  constexpr double kHonestRms = 1.5, kMaxSigmas = 3.0;
  REQUIRE(r.alpha_visited_deg > 15.0);
  // The band (0 to 30 deg) lies where the correction is free: >= 3 of 20 throws fly each knot.
  REQUIRE(r.alpha_supported_deg >= kWidth_deg);
  for (size_t i = 0; i < r.alpha_deg.size(); ++i)
    if (r.alpha_deg[i] > r.alpha_supported_deg) {  // held: the tunnel's value, no estimate
      REQUIRE(r.delta[i] == 0.0);
      REQUIRE(r.delta_std[i] == 0.0);
    }
  double z2 = 0.0;
  int n = 0;
  for (size_t i = 1; i < r.alpha_deg.size() && r.alpha_deg[i] <= r.alpha_visited_deg &&
                     r.alpha_deg[i] <= r.alpha_supported_deg;
       ++i) {
    const double z = (r.delta[i] - band->at_deg(r.alpha_deg[i])) / r.delta_std[i];
    INFO("knot " << r.alpha_deg[i] << " deg: " << r.delta[i] << " +- " << r.delta_std[i]
                 << ", truth " << band->at_deg(r.alpha_deg[i]));
    REQUIRE(std::fabs(z) < kMaxSigmas);
    z2 += z * z;
    ++n;
  }
  REQUIRE(std::sqrt(z2 / n) <= kHonestRms);
  // The library term is refitted next to the correction.
  REQUIRE(r.library.size() == 1);
  REQUIRE_THAT(r.library[0].initial[0], WithinRel(0.9, 0.1));
  // Words, JSON keys of the issue.
  const std::string w = discrepancy_words(r);
  REQUIRE(w.find("the in-flight Cm is") != std::string::npos);
  REQUIRE(w.find("less negative") != std::string::npos);
  const json j = json::parse(discrepancy_json(r));
  for (const char* k : {"coefficient", "alpha_deg", "delta", "delta_std", "peak_alpha_deg",
                        "peak_delta", "cv_rmse_m"})
    REQUIRE(j.contains(k));
  REQUIRE(j["alpha_deg"].size() == s.nominal.aero.data().alpha_deg.size());
}

TEST_CASE("discrepancy: on a null campaign the correction is consistent with zero",
          "[unit][.slow]") {
  const Study s = synthetic_study({make_effect("pitch_damping_quadratic", {0.9})}, 20, 8);
  const FlightModel lib = with_paper_damping(s);
  const DiscrepancyResult r = fit_discrepancy(s, lib, {});
  INFO(r.brief_report());
  REQUIRE(r.status != Status::kFailed);
  REQUIRE_FALSE(r.wins);
  constexpr double kZeroSigmas = 3.0;
  for (size_t i = 1; i < r.alpha_deg.size(); ++i) {
    INFO("knot " << r.alpha_deg[i] << " deg: " << r.delta[i] << " +- " << r.delta_std[i]);
    if (r.alpha_deg[i] > r.alpha_supported_deg)
      REQUIRE(r.delta[i] == 0.0);  // held at the tunnel's value
    else
      REQUIRE(std::fabs(r.delta[i]) < kZeroSigmas * r.delta_std[i]);
  }
  REQUIRE(std::fabs(r.peak_delta) < kZeroSigmas * r.peak_delta_std);
}

TEST_CASE("discrepancy: the band is honest over seeds, the peak found in every one",
          "[unit][.slow]") {
  // 8 campaigns of 20 throws (seeds 21-28), the band of the CI case: the rms of
  // (estimate - truth) / sigma over the visited knots of all of them within the issue's
  // [0.7, 1.4] (section 7), the peak within 4 deg and 30 % in each.
  constexpr double kAmp = 0.15, kWidth_deg = 30.0;
  const auto band = std::make_shared<CmBand>(kAmp, kWidth_deg);
  double z2 = 0;
  int n = 0;
  for (std::uint64_t seed = 21; seed < 29; ++seed) {
    const Study s =
        synthetic_study({make_effect("pitch_damping_quadratic", {0.9}), band}, 20, seed);
    const FlightModel lib = with_paper_damping(s);
    const DiscrepancyResult r = fit_discrepancy(s, lib, {});
    INFO("seed " << seed << ": " << r.brief_report());
    REQUIRE(r.wins);
    REQUIRE_THAT(r.peak_alpha_deg, WithinAbs(band->peak_deg(), 4.0));
    REQUIRE_THAT(r.peak_delta, WithinRel(kAmp, 0.30));
    for (size_t i = 1; i < r.alpha_deg.size() && r.alpha_deg[i] <= r.alpha_visited_deg; ++i) {
      const double z = (r.delta[i] - band->at_deg(r.alpha_deg[i])) / r.delta_std[i];
      z2 += z * z;
      ++n;
    }
  }
  const double rms = std::sqrt(z2 / n);
  INFO("rms z over " << n << " knots: " << rms);
  REQUIRE(rms >= 0.7);
  REQUIRE(rms <= 1.4);
}

TEST_CASE(
    "discrepancy: throws the correction cannot explain are left out, the band found without them",
    "[unit]") {
  // 18 throws with the damping and the band; 3 of them (ids 3, 9, 14) also fly with a trim
  // offset dCm = kTrim, which an odd correction cannot express: a few throws far off the rest,
  // as a tumble past the tunnel's range or a tracking failure would be.
  constexpr double kAmp = 0.15, kWidth_deg = 30.0, kTrim = 0.4;
  const auto band = std::make_shared<CmBand>(kAmp, kWidth_deg);
  const EffectList truth = {make_effect("pitch_damping_quadratic", {0.9}), band};
  Study s = synthetic_study(truth, 18, 31);
  EffectList odd = truth;
  odd.push_back(make_effect("moment_offset", {kTrim}));
  const Study other = synthetic_study(odd, 18, 32);
  const std::vector<int> bad_ids = {3, 9, 14};
  for (int id : bad_ids) {
    s.fit_throws[id - 1] = other.fit_throws[id - 1];
    s.fit_throws[id - 1].id = id;
  }
  const FlightModel lib = with_paper_damping(s);
  DiscrepancyOptions o;
  o.rtol = 1e-8;
  const DiscrepancyResult r = fit_discrepancy(s, lib, o);
  INFO(r.brief_report());
  REQUIRE(r.status != Status::kFailed);
  REQUIRE(r.excluded_throws == bad_ids);
  REQUIRE(r.fit.releases.size() == 18 - bad_ids.size());
  REQUIRE(r.wins);
  REQUIRE_THAT(r.peak_alpha_deg, WithinAbs(band->peak_deg(), 4.0));  // the done-when
  REQUIRE_THAT(r.peak_delta, WithinRel(kAmp, 0.30));
  REQUIRE(discrepancy_words(r).find("fitted without throws 3, 9 and 14") != std::string::npos);
  REQUIRE(json::parse(discrepancy_json(r))["excluded_throws"] == json(bad_ids));
  // Off, every throw is fitted.
  o.exclude_outliers = false;
  const DiscrepancyResult all = fit_discrepancy(s, lib, o);
  INFO("with every throw: " << all.brief_report());
  REQUIRE(all.excluded_throws.empty());
  REQUIRE(all.fit.releases.size() == 18);
}

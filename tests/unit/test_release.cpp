// Release estimation on synthetic tracks with known truth (release.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "catch.hpp"
#include "common/stats.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/synth.hpp"

using namespace turbojav;

namespace {

// Targets of the throws issue (median absolute errors at the campaign's noise level).
constexpr double kTargetV0Rel = 0.005;  // 0.5 %
constexpr double kTargetTheta0Deg = 0.3;
constexpr double kTargetAlpha0Deg = 0.5;
constexpr double kTargetPhidot0 = 0.3;  // rad/s
constexpr double kTargetY0 = 0.005;     // m
// Campaign README noise: release camera 2 mm, 0.3 deg.
constexpr double kPosNoise = 0.002;
constexpr double kPhiNoiseDeg = 0.3;

struct Case {
  const char* name;
  double rate_hz, t0_s, duration_s;
  double k;  // quadratic pitch damping in the truth (the estimator uses k = 0)
  ReleaseMethod method;
  const char* effect = nullptr;  // another in-flight term of the truth, with parameter value
  double value = 0.0;
};

struct Errors {
  std::vector<double> V0_rel, theta0_deg, alpha0_deg, phidot0, y0;
  std::vector<double> zV0, ztheta0, zalpha0, zphidot0, zy0;  // error / reported std
};

using turbojav::detail::median;  // src/common/stats.hpp
double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

FlightModel release_nominal() {
  FlightModel m;
  m.javelin = default_javelin();
  m.aero = default_aero_table();
  return m;
}

Environment field_air() {
  Environment e;
  e.air = make_air(19.5, 101150.0);
  return e;
}

Errors run_case(const Case& c, int n_seeds) {
  const FlightModel est_model = release_nominal();
  FlightModel truth_model = est_model;
  if (c.k > 0) truth_model.effects.push_back(make_effect("pitch_damping_quadratic", {c.k}));
  if (c.effect) truth_model.effects.push_back(make_effect(c.effect, {c.value}));
  const Environment env = field_air();
  ReleaseRanges ranges;  // the campaign-like defaults
  ReleaseOptions o;
  o.method = c.method;
  Errors e;
  for (int s = 0; s < n_seeds; ++s) {
    SynthRng rng(derive_seed(20260, static_cast<std::uint64_t>(s)));
    const Release truth = ranges.draw(rng);
    const Track tr = synthetic_track(truth_model, env, truth, c.rate_hz, c.t0_s, c.duration_s,
                                     kPosNoise, deg_to_rad(kPhiNoiseDeg), rng);
    const ReleaseEstimate r = estimate_release(tr, est_model, env, o);
    const double dV = r.release.V0_mps - truth.V0_mps;
    const double dth = r.release.theta0_rad - truth.theta0_rad;
    const double dal = r.release.alpha0_rad() - truth.alpha0_rad();
    const double dpd = r.release.phidot0_rad_s - truth.phidot0_rad_s;
    const double dy = r.release.y0_m - truth.y0_m;
    e.V0_rel.push_back(std::fabs(dV) / truth.V0_mps);
    e.theta0_deg.push_back(rad_to_deg(std::fabs(dth)));
    e.alpha0_deg.push_back(rad_to_deg(std::fabs(dal)));
    e.phidot0.push_back(std::fabs(dpd));
    e.y0.push_back(std::fabs(dy));
    e.zV0.push_back(dV / r.V0_mps_std);
    e.ztheta0.push_back(dth / r.theta0_rad_std);
    e.zalpha0.push_back(dal / r.alpha0_rad_std);
    e.zphidot0.push_back(dpd / r.phidot0_rad_s_std);
    e.zy0.push_back(dy / r.y0_m_std);
  }
  return e;
}

void print_case(const Case& c, const Errors& e) {
  std::printf(
      "%-34s median |err|: V0 %.3f %%  theta0 %.3f deg  alpha0 %.3f deg  phidot0 %.3f rad/s"
      "  y0 %.2f mm | rms z: %.2f %.2f %.2f %.2f %.2f\n",
      c.name, 100 * median(e.V0_rel), median(e.theta0_deg), median(e.alpha0_deg), median(e.phidot0),
      1e3 * median(e.y0), rms(e.zV0), rms(e.ztheta0), rms(e.zalpha0), rms(e.zphidot0), rms(e.zy0));
}

const Case kCampaignNominal{"1000 fps, 0.1 s, truth k = 0", 1000, 0.0, 0.1, 0.0,
                            ReleaseMethod::kEngine};
const Case kCampaignDamped{
    "1000 fps, 0.1 s, truth k = 0.9", 1000, 0.0, 0.1, 0.9, ReleaseMethod::kEngine};
const Case kFootage{
    "500 fps, 0.12 s (footage), k = 0.9", 500, 0.001276, 0.12, 0.9, ReleaseMethod::kEngine};
const Case kPolyDamped{"polynomial, 1000 fps, k = 0.9", 1000, 0.0, 0.1, 0.9,
                       ReleaseMethod::kPolynomial};

void require_targets(const Errors& e) {
  INFO("median V0 error " << 100 * median(e.V0_rel) << " % (target " << 100 * kTargetV0Rel
                          << " %)");
  CHECK(median(e.V0_rel) < kTargetV0Rel);
  INFO("median theta0 error " << median(e.theta0_deg) << " deg");
  CHECK(median(e.theta0_deg) < kTargetTheta0Deg);
  INFO("median alpha0 error " << median(e.alpha0_deg) << " deg");
  CHECK(median(e.alpha0_deg) < kTargetAlpha0Deg);
  INFO("median phidot0 error " << median(e.phidot0) << " rad/s");
  CHECK(median(e.phidot0) < kTargetPhidot0);
  INFO("median y0 error " << 1e3 * median(e.y0) << " mm");
  CHECK(median(e.y0) < kTargetY0);
}

// The reported one-sigma uncertainties are honest if error/std has an RMS near 1. With
// n = 40 trials the RMS of a unit normal has a relative sd of about 1/sqrt(2n) = 11 %, so
// [0.65, 1.5] is a > 3-sigma band for a calibrated estimator.
constexpr double kZLow = 0.65, kZHigh = 1.5;
void require_calibrated(const Errors& e) {
  for (const auto* z : {&e.zV0, &e.ztheta0, &e.zalpha0, &e.zphidot0, &e.zy0}) {
    INFO("rms of error / reported std = " << rms(*z));
    CHECK(rms(*z) > kZLow);
    CHECK(rms(*z) < kZHigh);
  }
}

constexpr int kSeeds = 40;

// 100 samples over 0.1 s (1000 Hz) of the nominal model's flight from truth, at the campaign's
// noise, drawn from seed.
Track campaign_noise_track(const Release& truth, unsigned seed) {
  SynthRng rng(seed);
  return synthetic_track(release_nominal(), field_air(), truth, 1000, 0.0, 0.1, kPosNoise,
                         deg_to_rad(kPhiNoiseDeg), rng);
}

}  // namespace

TEST_CASE("release: engine fit meets the targets at the campaign's noise, nominal truth",
          "[unit]") {
  const Errors e = run_case(kCampaignNominal, kSeeds);
  require_targets(e);
  require_calibrated(e);
}

TEST_CASE("release: engine fit meets the targets when the truth has pitch damping k = 0.9",
          "[unit]") {
  // The estimator's model lacks the damping; the BIC-selected pitch correction absorbs it.
  const Errors e = run_case(kCampaignDamped, kSeeds);
  require_targets(e);
  require_calibrated(e);
}

TEST_CASE("release: 500 fps footage-like tracks starting after t = 0", "[unit]") {
  const Errors e = run_case(kFootage, kSeeds);
  require_targets(e);
  require_calibrated(e);
}

TEST_CASE("release: polynomial method is unbiased within its larger uncertainty", "[unit]") {
  const Errors e = run_case(kPolyDamped, kSeeds);
  require_calibrated(e);
}

// Truths with other library terms, stronger than a campaign would show, that the nominal
// estimator does not know about.
const std::vector<Case> kOtherEffects = {
    {"wind -4 m/s (head wind)", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "wind", -4.0},
    {"wind +4 m/s", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "wind", 4.0},
    {"wind_vertical +2 m/s", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "wind_vertical", 2.0},
    {"pitch_damping_linear Cmq -15", 1000, 0, 0.1, 0, ReleaseMethod::kEngine,
     "pitch_damping_linear", -15.0},
    {"drag_scale 1.4", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "drag_scale", 1.4},
    {"lift_scale 0.6", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "lift_scale", 0.6},
    {"moment_scale 1.5", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "moment_scale", 1.5},
    {"moment_offset dCm 0.1", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "moment_offset", 0.1},
    {"lift_offset dCl 0.2", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "lift_offset", 0.2},
    {"drag_offset dCd 0.3", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "drag_offset", 0.3},
};

TEST_CASE("report: release accuracy table (prints the measured medians)", "[.report]") {
  for (const Case& c : {kCampaignNominal, kCampaignDamped, kFootage, kPolyDamped}) {
    print_case(c, run_case(c, 200));
  }
  for (const Case& c : kOtherEffects) print_case(c, run_case(c, 100));
  // Beyond the library sizes the tests use: the damping moment drifts within the
  // window more than c2 (+ c3 when BIC takes it) follows.
  print_case(
      {"pitch_damping_linear Cmq -30", 1000, 0, 0.1, 0, ReleaseMethod::kEngine,
       "pitch_damping_linear", -30.0},
      run_case({"", 1000, 0, 0.1, 0, ReleaseMethod::kEngine, "pitch_damping_linear", -30.0}, 100));
}

TEST_CASE("release: targets met and uncertainties honest under every other library term",
          "[unit]") {
  // The estimator's model is nominal; the truth has one term it does not know.
  constexpr int kEffectSeeds = 25;  // rms z of 25 trials: relative sd 14 %, band still > 3 sigma
  for (const Case& c : kOtherEffects) {
    INFO(c.name);
    const Errors e = run_case(c, kEffectSeeds);
    require_targets(e);
    for (const auto* z : {&e.zV0, &e.ztheta0, &e.zalpha0, &e.zphidot0, &e.zy0}) {
      INFO("rms of error / reported std = " << rms(*z));
      CHECK(rms(*z) > 0.6);
      CHECK(rms(*z) < 1.6);
    }
  }
}

TEST_CASE("release: noise-free track recovers the release to integration accuracy", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  const Release truth = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  SynthRng rng(1);
  const Track tr = synthetic_track(m, env, truth, 1000, 0.0, 0.1, 0.0, 0.0, rng);
  ReleaseOptions o;
  o.sigma_pos_m = 0.002;  // weights only; the data are exact
  o.sigma_phi_rad = deg_to_rad(0.3);
  const ReleaseEstimate r = estimate_release(tr, m, env, o);
  // Exact data: only the integrator tolerance (1e-10) and the stop criterion limit the fit.
  constexpr double kTol = 1e-6;
  CHECK_THAT(r.release.V0_mps, WithinAbs(truth.V0_mps, kTol));
  CHECK_THAT(r.release.theta0_rad, WithinAbs(truth.theta0_rad, kTol));
  CHECK_THAT(r.release.phi0_rad, WithinAbs(truth.phi0_rad, kTol));
  CHECK_THAT(r.release.phidot0_rad_s, WithinAbs(truth.phidot0_rad_s, kTol));
  CHECK_THAT(r.release.y0_m, WithinAbs(truth.y0_m, kTol));
  CHECK(r.release.x0_m == 0.0);
  CHECK(r.terms == "engine + dx + ax, ay + c2");  // nothing missing: BIC adds no c3
  CHECK(std::fabs(r.pitch_accel_correction_rad_s2) < 1e-3);
  CHECK(r.rms_pos_m < 1e-7);
}

TEST_CASE("release: missing pitch damping shows as a pitch-acceleration correction", "[unit]") {
  // Truth with k = 0.9, phidot0 = -5.35 rad/s: the damping moment 1/2 k rho l^3 d l phidot^2
  // gives + 0.5*0.9*1.2*0.696^3*0.0372*0.696*5.35^2 / 0.0134 ~ 9 rad/s^2 at release.
  FlightModel truth_m = release_nominal();
  truth_m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  const Environment env = field_air();
  const Release truth = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  const JavelinModel& j = truth_m.javelin;
  const double expected = 0.5 * 0.9 * env.air.rho_kgm3 * std::pow(j.length_m, 3) *
                          j.side_area_m2() * 5.35 * 5.35 / j.inertia_kgm2;
  SynthRng rng(2);
  const Track tr = synthetic_track(truth_m, env, truth, 1000, 0.0, 0.1, kPosNoise,
                                   deg_to_rad(kPhiNoiseDeg), rng);
  const ReleaseEstimate r = estimate_release(tr, release_nominal(), env);
  INFO(r.brief_report());
  REQUIRE(r.pitch_accel_correction_rad_s2_std > 0);
  // Within 4 of its sigmas plus the drift of the damping over the window (phidot changes by
  // ~1 rad/s of 5.35, i.e. ~40 % in phidot^2, partly absorbed by c3): 50 % of the value.
  CHECK(std::fabs(r.pitch_accel_correction_rad_s2 - expected) <
        4 * r.pitch_accel_correction_rad_s2_std + 0.5 * expected);
  CHECK(r.pitch_accel_correction_rad_s2 > 0);  // nose-up: it opposes the negative pitch rate
}

TEST_CASE("release: given noise levels are used, estimated ones match the truth", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  const Release truth = Release::from_degrees(16, 35, 5, -2, 2.0);
  const Track tr = campaign_noise_track(truth, 3);
  const ReleaseEstimate est = estimate_release(tr, m, env);
  CHECK(est.noise_estimated);
  // 202 position and 101 attitude residuals: the sample sd has a relative sd of ~5 % / 7 %.
  CHECK_THAT(est.sigma_pos_m, WithinRel(kPosNoise, 0.2));
  CHECK_THAT(est.sigma_phi_rad, WithinRel(deg_to_rad(kPhiNoiseDeg), 0.25));
  ReleaseOptions o;
  o.sigma_pos_m = 0.004;
  o.sigma_phi_rad = deg_to_rad(0.6);
  const ReleaseEstimate giv = estimate_release(tr, m, env, o);
  CHECK_FALSE(giv.noise_estimated);
  CHECK(giv.sigma_pos_m == 0.004);
  CHECK(giv.sigma_phi_rad == deg_to_rad(0.6));
  // Twice the noise given: uncertainties about twice as large (not scaled down below 1).
  CHECK_THAT(giv.V0_mps_std / est.V0_mps_std, WithinRel(2.0, 0.35));
}

TEST_CASE("release: an x-origin offset is absorbed by the nuisance term", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  const Release truth = Release::from_degrees(15, 40, 0, 1, 2.1);
  Track tr = campaign_noise_track(truth, 4);
  constexpr double kShift = 0.01;  // 1 cm, five times the position noise
  for (auto& x : tr.x_m) x += kShift;
  const ReleaseEstimate r = estimate_release(tr, m, env);
  CHECK(std::fabs(r.x_offset_m - kShift) < 4 * r.x_offset_m_std);
  CHECK(std::fabs(r.release.V0_mps - truth.V0_mps) < 4 * r.V0_mps_std);
  CHECK(r.release.x0_m == 0.0);
}

TEST_CASE("release: bad input is an error naming the track", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  Track few;
  few.source = "few.csv";
  for (int i = 0; i < 5; ++i) {
    few.t_s.push_back(i * 1e-3);
    few.x_m.push_back(i * 0.015);
    few.y_m.push_back(2.0);
    few.phi_rad.push_back(0.5);
  }
  CHECK_THROWS_AS(estimate_release(few, m, env), DataError);
  try {
    estimate_release(few, m, env);
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("few.csv") != std::string::npos);
  }
  Track back = few;
  for (int i = 0; i < 10; ++i) {
    back.t_s.push_back(0.01 + i * 1e-3);
    back.x_m.push_back(0);
    back.y_m.push_back(2);
    back.phi_rad.push_back(0.5);
  }
  back.t_s[7] = back.t_s[6];  // non-increasing time
  CHECK_THROWS_AS(estimate_release(back, m, env), DataError);
  Track before = few;  // all before release
  for (auto& t : before.t_s) t -= 1.0;
  CHECK_THROWS_AS(estimate_release(before, m, env), DataError);
  ReleaseOptions o;
  o.sigma_pos_m = -1;
  CHECK_THROWS_AS(estimate_release(few, m, env, o), InvalidInput);
}

TEST_CASE("release: isolated tracking glitches are ignored and reported", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  const Release truth = Release::from_degrees(15, 35, 8, -3, 2.0);
  Track tr = campaign_noise_track(truth, 5);
  const ReleaseEstimate clean = estimate_release(tr, m, env);
  CHECK(clean.n_outliers == 0);
  // Two glitches of 5 cm (25 sigma) and one of 10 deg.
  tr.x_m[30] += 0.05;
  tr.y_m[70] -= 0.05;
  tr.phi_rad[50] += deg_to_rad(10);
  const ReleaseEstimate r = estimate_release(tr, m, env);
  CHECK(r.n_outliers == 3);
  CHECK(r.n_samples == 98);
  CHECK(r.message.find("3 outlier sample(s) ignored") != std::string::npos);
  CHECK(std::fabs(r.release.V0_mps - truth.V0_mps) < 4 * r.V0_mps_std);
  CHECK(std::fabs(r.release.theta0_rad - truth.theta0_rad) < 4 * r.theta0_rad_std);
  CHECK(std::fabs(r.release.phi0_rad - truth.phi0_rad) < 4 * r.phi0_rad_std);
  CHECK(std::fabs(r.release.phidot0_rad_s - truth.phidot0_rad_s) < 4 * r.phidot0_rad_s_std);
  // Switched off, the glitches inflate the noise estimate (the estimate is not silently good).
  ReleaseOptions off;
  off.outlier_threshold = 0;
  const ReleaseEstimate raw = estimate_release(tr, m, env, off);
  CHECK(raw.n_outliers == 0);
  CHECK(raw.sigma_pos_m > 1.5 * clean.sigma_pos_m);
}

TEST_CASE("release: JSON carries every required key with its _std twin", "[unit]") {
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  SynthRng rng(6);
  const Track tr = synthetic_track(m, env, Release::from_degrees(15, 35, 8, -3, 2.0), 1000, 0.0,
                                   0.1, kPosNoise, deg_to_rad(kPhiNoiseDeg), rng);
  const ReleaseEstimate e = estimate_release(tr, m, env);
  const auto j = nlohmann::json::parse(release_estimate_json(e));
  for (const char* k :
       {"V0_mps", "theta0_deg", "phi0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m"}) {
    INFO(k);
    REQUIRE(j.contains(k));
    REQUIRE(j.contains(std::string(k) + "_std"));
    CHECK(j[std::string(k) + "_std"].get<double>() > 0.0);
  }
  // Full precision: the JSON value is the estimate's double exactly.
  CHECK(j["V0_mps"].get<double>() == e.release.V0_mps);
  CHECK(j["alpha0_deg"].get<double>() == rad_to_deg(e.release.alpha0_rad()));
  CHECK(j["phidot0_rad_s_std"].get<double>() == e.phidot0_rad_s_std);
}

TEST_CASE("release: the track's per-sample sigmas weight the fit", "[unit]") {
  // 100 samples over 0.1 s at the campaign's noise (2 mm, 0.3 deg), given as sigmas (2 mm along
  // and across, 0.3 deg); samples 20-34 (15 %, too many to be dropped as glitches) moved 0.15 m
  // forward along the axis, and saying so (sigma_along 0.15 m): a javelin
  // whose tail the tracker lost (alt release evening seed 97: V0 12.38 +- 0.50 m/s for 15.44,
  // unweighted). Weighted, the release is within 4 of its standard errors and the V0 target
  // (0.5 %); the same track without its sigmas misses the target (measured 15.56 +- 0.48 m/s
  // for 15, 3.7 % off) with a standard error 5 x larger at least (weighted: 15.001 +- 0.026).
  const FlightModel m = release_nominal();
  const Environment env = field_air();
  const Release truth = Release::from_degrees(15, 35, 8, -3, 2.0);
  Track tr = campaign_noise_track(truth, 7);
  const size_t n = tr.size();
  tr.sigma_along_m.assign(n, kPosNoise);
  tr.sigma_cross_m.assign(n, kPosNoise);
  tr.sigma_phi_rad.assign(n, deg_to_rad(kPhiNoiseDeg));
  for (size_t i = 20; i < 35; ++i) {
    const double d = 0.15;
    tr.x_m[i] += d * std::cos(tr.phi_rad[i]);
    tr.y_m[i] += d * std::sin(tr.phi_rad[i]);
    tr.sigma_along_m[i] = 0.15;
  }
  const ReleaseEstimate w = estimate_release(tr, m, env);
  Track plain = tr;
  plain.sigma_along_m.clear();
  plain.sigma_cross_m.clear();
  plain.sigma_phi_rad.clear();
  const ReleaseEstimate u = estimate_release(plain, m, env);
  CAPTURE(w.release.V0_mps, w.V0_mps_std, u.release.V0_mps, u.V0_mps_std, w.n_outliers,
          u.n_outliers);
  CHECK(std::fabs(w.release.V0_mps - truth.V0_mps) < 4 * w.V0_mps_std);
  CHECK(std::fabs(w.release.V0_mps - truth.V0_mps) < kTargetV0Rel * truth.V0_mps);
  CHECK(std::fabs(w.release.theta0_rad - truth.theta0_rad) < 4 * w.theta0_rad_std);
  CHECK(std::fabs(w.release.phi0_rad - truth.phi0_rad) < 4 * w.phi0_rad_std);
  CHECK(std::fabs(u.release.V0_mps - truth.V0_mps) > kTargetV0Rel * truth.V0_mps);
  CHECK(u.V0_mps_std > 5 * w.V0_mps_std);
}

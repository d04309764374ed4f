// The field camera's measurement model in the fit (fit.hpp, FieldInstrument): time scale,
// position scale and time offset recovered from noise-free tracks, with either Jacobian; the
// corrected track inverts the model; bad instruments are errors.
#include <cmath>

#include "catch.hpp"
#include "flight_fixtures.hpp"
#include "turbojav/fit.hpp"

using namespace turbojav;

namespace {

constexpr double kRate_hz = 60.0;
constexpr double kNoisePos_m = 0.02, kNoisePhi_deg = 1.0;
// Noise-free data: the fit reaches the truth to the integration error (rtol 1e-9), far below
// this; the two Jacobians converge to the same minimum to the fit's ftol.
constexpr double kRecoverAbs = 1e-5;

std::vector<Release> releases() {
  return {test::fig3(), Release::from_degrees(16.0, 30.0, 5.0, -2.0, 1.9),
          Release::from_degrees(12.5, 42.0, -4.0, 1.5, 2.1)};
}

// A field track as a faulty camera records it: t_file = ts t_true + off, (x, y) x ps.
FitThrow faulty_throw(const FlightModel& m, const Release& r, const FieldInstrument& ins, int id) {
  const SimResult whole = simulate(m, Environment{}, r);
  std::vector<double> t_true;
  Track f;
  for (int k = 0;; ++k) {
    const double tf =
        ins.time_offset_s + k / kRate_hz;  // the camera's stamps start at its own release
    const double tt = ins.true_time_s(tf);
    if (tt > whole.flight_time_s) break;
    if (tt < 0) continue;
    t_true.push_back(tt);
    f.t_s.push_back(tf);
  }
  SimOptions o;
  o.sample_times_s = t_true;
  const SimResult s = simulate(m, Environment{}, r, o);
  for (size_t k = 0; k < t_true.size(); ++k) {
    f.x_m.push_back(ins.pos_scale * s.samples(k, kColX));
    f.y_m.push_back(ins.pos_scale * s.samples(k, kColY));
    f.phi_rad.push_back(s.samples(k, kColPhi));
  }
  return test::fit_throw(id, r, f, whole.distance_m);
}

FitProblem problem(const FieldInstrument& truth) {
  FitProblem p;
  p.base_model = test::campaign_model(0.9);
  p.noise.pos_m = kNoisePos_m;
  p.noise.phi_rad = deg_to_rad(kNoisePhi_deg);
  int id = 0;
  for (const Release& r : releases())
    p.throws.push_back(faulty_throw(p.base_model, r, truth, ++id));
  p.instruments = {{"field_time_scale", {}}, {"field_pos_scale", {}}, {"field_time_offset", {}}};
  return p;
}

}  // namespace

TEST_CASE("fit: field time scale, position scale and offset recovered with either Jacobian",
          "[unit]") {
  FieldInstrument truth;
  truth.time_scale = 1.04;
  truth.pos_scale = 0.985;
  truth.time_offset_s = 0.012;
  const FitProblem p = problem(truth);
  for (FitJacobian jac : {FitJacobian::kVariational, FitJacobian::kForwardDifference}) {
    CAPTURE(fit_jacobian_name(jac));
    FitOptions o;
    o.jacobian = jac;
    o.threads = 1;
    const FitResult r = fit(p, o);
    INFO(r.brief_report());
    REQUIRE(r.param_names == std::vector<std::string>{"field_time_scale.scale",
                                                      "field_pos_scale.scale",
                                                      "field_time_offset.offset_s"});
    REQUIRE_THAT(r.params[0], WithinAbs(truth.time_scale, kRecoverAbs));
    REQUIRE_THAT(r.params[1], WithinAbs(truth.pos_scale, kRecoverAbs));
    REQUIRE_THAT(r.params[2], WithinAbs(truth.time_offset_s, kRecoverAbs));
    REQUIRE(r.rms_normalised < 1e-3);  // noise-free: far below the (assumed) camera noise
    REQUIRE(r.params_std.size() == 3);
  }
}

TEST_CASE("fit: instrument terms next to an effect; neutral instrument = no instrument", "[unit]") {
  FitProblem p = problem(FieldInstrument{});
  p.base_model = test::campaign_model(0.0);
  p.effects = {{"pitch_damping_quadratic", {0.5}}};
  p.instruments = {{"field_pos_scale", {}}};
  FitOptions o;
  o.threads = 1;
  const FitResult r = fit(p, o);
  INFO(r.brief_report());
  REQUIRE(r.param_names ==
          std::vector<std::string>{"pitch_damping_quadratic.k", "field_pos_scale.scale"});
  REQUIRE_THAT(r.params[0], WithinAbs(0.9, kRecoverAbs));
  REQUIRE_THAT(r.params[1], WithinAbs(1.0, kRecoverAbs));
}

TEST_CASE("corrected_track inverts the measurement model", "[unit]") {
  constexpr double kExact = 1e-12;
  FieldInstrument ins;
  ins.time_scale = 1.05;
  ins.pos_scale = 1.02;
  ins.time_offset_s = 0.03;
  const FitThrow t = faulty_throw(test::campaign_model(0.9), test::fig3(), ins, 1);
  const Track c = corrected_track(t.flight, ins);
  REQUIRE(c.size() == t.flight.size());
  for (size_t k = 0; k < c.size(); ++k) {
    REQUIRE_THAT(c.t_s[k],
                 WithinAbs((t.flight.t_s[k] - ins.time_offset_s) / ins.time_scale, kExact));
    REQUIRE_THAT(c.x_m[k] * ins.pos_scale, WithinAbs(t.flight.x_m[k], kExact));
  }
  // Frames stamped before the release instant are dropped.
  FieldInstrument late;
  late.time_offset_s = 0.01;  // the first frame (t = 0) precedes the release
  Track f;
  f.t_s = {0.0, 1.0 / 60, 2.0 / 60};
  f.x_m = f.y_m = f.phi_rad = {0.0, 0.0, 0.0};
  REQUIRE(corrected_track(f, late).size() == 2);
}

TEST_CASE("instrument terms: bad input is an error", "[unit]") {
  REQUIRE_THROWS_AS(field_instrument({"field_time_scale"}, {0.0}), InvalidInput);
  REQUIRE_THROWS_AS(field_instrument({"field_pos_scale"}, {-1.0}), InvalidInput);
  REQUIRE_THROWS_AS(field_instrument({"field_camera_tilt"}, {1.0}), InvalidInput);
  REQUIRE_THROWS_AS(field_instrument({"field_pos_scale"}, {}), InvalidInput);
  FitProblem p = problem(FieldInstrument{});
  p.instruments = {{"field_pos_scale", {}}, {"field_pos_scale", {}}};
  REQUIRE_THROWS_AS(fit(p), InvalidInput);
  p.instruments = {{"field_pos_scale", {1.0, 2.0}}};
  REQUIRE_THROWS_AS(fit(p), InvalidInput);
  REQUIRE(is_instrument_name("field_time_offset"));
  REQUIRE(!is_instrument_name("wind"));
  REQUIRE(instrument_neutral("field_time_offset") == 0.0);
  REQUIRE(instrument_neutral("field_time_scale") == 1.0);
}

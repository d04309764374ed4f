#pragma once
// Options shared by jav_sim optimize and jav_sim map: the flight model (k / --model / --aero),
// the release speed and height, and the integration tolerance.
#include <iostream>
#include <string>

#include "cli.hpp"
#include "flag_value.hpp"
#include "model_options.hpp"
#include "turbojav/optimize.hpp"

namespace turbojav::cli {

inline void add_release_model_options(ArgParser& p) {
  p.option("V0", "M/S", "release speed [m/s]", "16")
      .option("y0", "M", "release height of the centre of mass [m]", "2.0");
  add_model_options(p, true);
  p.option("model", "FILE",
           "effect model from the JSON of 'jav_sim analyze' (its 'selected' list); an explicit\n"
           "                            --k replaces its pitch_damping_quadratic")
      .option("method", "dopri5|adams|bdf",
              "integrator of every flight: Dopri5 (default, measured faster and more accurate\n"
              "                            for sweeps, README Performance) or CVODE Adams / BDF",
              method_name(sweep_sim_defaults().method))
      .option("rtol", "TOL", "relative (and absolute) tolerance of every flight",
              format_double(sweep_sim_defaults().rtol));
}

/// Default k = 0.9 and the default table; --model replaces the effects; explicit --k or
/// --aero override either.
inline FlightModel release_model_from_options(const ArgParser& p, std::string* description) {
  FlightModel m = model_from_options(p, false);
  std::string desc = "aero " + (p.given("aero") ? p.get("aero") : std::string("default table"));
  const double k = p.number("k");
  if (k < 0.0) throw UsageError("--k = " + p.get("k") + ", need k >= 0");
  const std::string model_json = p.given("model") ? p.get("model") : std::string();
  m.effects = release_model_effects(model_json, k, p.given("k"));
  if (!model_json.empty()) desc += ", effects of " + model_json;
  desc += ", effects:" + effects_description(m.effects);
  if (description) *description = desc;
  return m;
}

inline SimOptions sim_options_from(const ArgParser& p) {
  SimOptions o = sweep_sim_defaults();
  o.rtol = o.atol = p.number("rtol");
  o.method = flag_value(p, "method", method_from_name);
  return o;
}

}  // namespace turbojav::cli

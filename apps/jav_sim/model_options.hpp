#pragma once
// Options shared by every command that builds a flight model: --aero, --javelin, --k, air.
#include <string>

#include "cli.hpp"
#include "turbojav/dynamics.hpp"
#include "turbojav/io.hpp"

namespace turbojav::cli {

inline void add_model_options(ArgParser& p, bool with_k = true) {
  if (with_k)
    p.option("k", "K", "quadratic pitch-damping parameter of eq. (6); 0 = simulation A", "0.9");
  p.option("aero", "FILE", "aero table CSV alpha_deg,Cd,Cl,Cm[,dCd_dlnRe,...,Re_ref]",
           "data/aero_coefficients.csv");
  p.option("javelin", "FILE", "javelin properties JSON", "data/javelin.json (Table 1)");
  p.option("temperature", "C", "air temperature [C]", "20");
  p.option("pressure", "PA", "air pressure [Pa]", "101325");
}

inline FlightModel model_from_options(const ArgParser& p, bool with_k = true) {
  FlightModel m;
  m.javelin = p.given("javelin") ? read_javelin_json(p.get("javelin")) : default_javelin();
  m.aero = p.given("aero") ? read_aero_csv(p.get("aero")) : default_aero_table();
  if (with_k) {
    const double k = p.number("k");
    if (k < 0.0) throw UsageError("--k = " + p.get("k") + ", need k >= 0");
    if (k != 0.0) m.effects.push_back(make_effect("pitch_damping_quadratic", {k}));
  }
  return m;
}

inline Environment env_from_options(const ArgParser& p) {
  Environment e;
  e.air = make_air(p.number("temperature"), p.number("pressure"));
  return e;
}

}  // namespace turbojav::cli

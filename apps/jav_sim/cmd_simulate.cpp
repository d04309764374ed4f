// jav_sim simulate: one flight from given release conditions.
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "model_options.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::cli {
namespace {

std::string trajectory_csv(const SimResult& r) {
  std::ostringstream os;
  const auto names = sample_column_names();
  for (size_t i = 0; i < names.size(); ++i) os << (i ? "," : "") << names[i];
  os << "\n";
  for (int i = 0; i < r.samples.rows(); ++i) {
    for (int c = 0; c < kNumCols; ++c) {
      double v = r.samples(i, c);
      if (c == kColPhi || c == kColAlpha) v = rad_to_deg(v);
      os << (c ? "," : "") << format_double(v);
    }
    os << "\n";
  }
  return os.str();
}

int run_simulate(int argc, char** argv) {
  ArgParser p("jav_sim simulate",
              "Simulate one flight from release conditions and print its summary. The flight ends\n"
              "when the centre of mass (or, with --ground tip, the tip) reaches y = 0.");
  p.option("V0", "M/S", "release speed [m/s]", "14.4")
      .option("theta0", "DEG", "release flight-path angle above the horizontal [deg]", "37.2")
      .option("alpha0", "DEG", "release angle of attack phi0 - theta0 [deg]", "13.8")
      .option("phidot0", "RAD/S", "release pitch rate, positive nose-up [rad/s]", "-5.35")
      .option("y0", "M", "release height of the centre of mass [m]", "2.21");
  add_model_options(p);
  p.option("rate", "HZ", "output sample rate of --out [Hz]", "100")
      .option("out", "FILE",
              "write the trajectory t_s,x_m,y_m,vx_mps,vy_mps,phi_deg,phidot_rad_s,alpha_deg")
      .option("rtol", "TOL", "relative tolerance of the integrator", "1e-9")
      .option("atol", "TOL", "absolute tolerance of the integrator", "1e-9")
      .option("method", "adams|bdf|dopri5", "integrator: CVODE Adams or BDF, or Dopri5 5(4)",
              "adams")
      .option("ground", "com|tip", "what ends the flight at y = 0", "com")
      .flag("json", "print the summary as one JSON object on stdout");
  p.epilog(
      "Defaults are the paper's Fig. 3 throw. Example:\n"
      "  jav_sim simulate --V0 14.4 --theta0 37.2 --alpha0 13.8 --phidot0 -5.35 --y0 2.21 --k 0");
  if (!p.parse(argc, argv)) return 0;

  const FlightModel model = model_from_options(p);
  const Environment env = env_from_options(p);
  const Release rel = Release::from_degrees(p.number("V0"), p.number("theta0"), p.number("alpha0"),
                                            p.number("phidot0"), p.number("y0"));
  SimOptions o;
  o.rtol = p.number("rtol");
  o.atol = p.number("atol");
  o.rate_hz = p.given("out") ? p.number("rate") : 0.0;
  const std::string method = p.get("method"), ground = p.get("ground");
  if (method != "adams" && method != "bdf" && method != "dopri5")
    throw UsageError("--method = " + method + ", need adams, bdf or dopri5");
  if (ground != "com" && ground != "tip")
    throw UsageError("--ground = " + ground + ", need com or tip");
  o.method = method_from_name(method);
  o.ground = ground == "tip" ? GroundContact::kTip : GroundContact::kCentreOfMass;

  const SimResult r = simulate(model, env, rel, o);
  if (p.given("out")) write_file_atomic(p.get("out"), trajectory_csv(r));
  if (p.flag_set("json")) {
    std::cout << sim_result_json(r, 2) << "\n";
  } else {
    std::cout << "release: V0 " << rel.V0_mps << " m/s, theta0 " << rad_to_deg(rel.theta0_rad)
              << " deg, alpha0 " << rad_to_deg(rel.alpha0_rad()) << " deg, phidot0 "
              << rel.phidot0_rad_s << " rad/s, y0 " << rel.y0_m << " m; k = " << p.get("k") << "\n"
              << r.brief_report() << "\n";
    if (p.given("out")) std::cout << "trajectory written to " << p.get("out") << "\n";
  }
  return r.status == SimStatus::kLanded ? 0 : 3;
}

const Register reg_simulate("simulate", "simulate one flight from release conditions",
                            run_simulate);

}  // namespace
}  // namespace turbojav::cli

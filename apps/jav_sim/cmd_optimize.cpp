// jav_sim optimize: the release theta0, alpha0, phidot0 maximising the flight distance.
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "optimize_options.hpp"
#include "turbojav/optimize.hpp"

namespace turbojav::cli {
namespace {

int run(int argc, char** argv) {
  ArgParser p("jav_sim optimize",
              "Find the release flight-path angle theta0, angle of attack alpha0 and pitch rate\n"
              "phidot0 that maximise the flight distance at release speed V0 and height y0: a global\n"
              "NLopt search (DIRECT-L) and a local polish (BOBYQA), repeated from further stochastic\n"
              "searches (CRS2, several seeds) to show that the optimum does not depend on the start;\n"
              "then the distance lost per 1 deg of theta0 and alpha0 and per 0.1 rad/s of phidot0.");
  add_release_model_options(p);
  p.option("theta0-min", "DEG", "lower bound of theta0 [deg]", "10")
      .option("theta0-max", "DEG", "upper bound of theta0 [deg]", "70")
      .option("alpha0-min", "DEG", "lower bound of alpha0 [deg]", "-20")
      .option("alpha0-max", "DEG", "upper bound of alpha0 [deg]", "20")
      .option("phidot0-min", "RAD/S", "lower bound of phidot0 [rad/s]", "-10")
      .option("phidot0-max", "RAD/S", "upper bound of phidot0 [rad/s]", "10")
      .option("theta0", "DEG", "hold theta0 fixed at this value [deg]")
      .option("alpha0", "DEG", "hold alpha0 fixed at this value [deg]")
      .option("phidot0", "RAD/S", "hold phidot0 fixed at this value [rad/s]")
      .option("global", "direct-l|crs2|mlsl", "first global algorithm", "direct-l")
      .option("local", "bobyqa|sbplx", "local polish", "bobyqa")
      .option("global-evals", "N", "flights per global search (3 free variables)", "600")
      .option("local-evals", "N", "flights per local polish", "400")
      .option("starts", "N", "further CRS2 searches (seeds seed+1..) for the agreement check", "3")
      .option("seed", "N", "first random seed", "1")
      .option("agree-tol", "M", "the searches agree if their distances differ by less [m]", "0.01")
      .flag("json", "print the result as one JSON object on stdout");
  p.epilog("Example (the paper's section 3.2):\n  jav_sim optimize --V0 16 --y0 2.0 --k 0.9\n"
           "  jav_sim optimize --V0 16 --y0 2.0 --theta0 38      (a thrower's fixed theta0)\n"
           "Exit codes: 0 ok, 1 error, 2 usage, 3 the searches found different optima (best reported).");
  if (!p.parse(argc, argv)) return 0;

  std::string desc;
  const FlightModel model = release_model_from_options(p, &desc);
  const Environment env = env_from_options(p);
  ReleaseBounds b;
  b.theta0_min_deg = p.number("theta0-min");
  b.theta0_max_deg = p.number("theta0-max");
  b.alpha0_min_deg = p.number("alpha0-min");
  b.alpha0_max_deg = p.number("alpha0-max");
  b.phidot0_min_rad_s = p.number("phidot0-min");
  b.phidot0_max_rad_s = p.number("phidot0-max");
  FixedRelease f;
  if (p.given("theta0")) f.theta0_deg = p.number("theta0");
  if (p.given("alpha0")) f.alpha0_deg = p.number("alpha0");
  if (p.given("phidot0")) f.phidot0_rad_s = p.number("phidot0");
  OptimizeOptions o;
  const std::string g = p.get("global"), l = p.get("local");
  if (g == "direct-l") o.global = GlobalAlgorithm::kDirectL;
  else if (g == "crs2") o.global = GlobalAlgorithm::kCrs2;
  else if (g == "mlsl") o.global = GlobalAlgorithm::kMlsl;
  else throw UsageError("--global = " + g + ", need direct-l, crs2 or mlsl");
  if (l == "bobyqa") o.local = LocalAlgorithm::kBobyqa;
  else if (l == "sbplx") o.local = LocalAlgorithm::kSbplx;
  else throw UsageError("--local = " + l + ", need bobyqa or sbplx");
  o.global_max_evals = static_cast<int>(p.integer("global-evals"));
  o.local_max_evals = static_cast<int>(p.integer("local-evals"));
  o.n_starts = static_cast<int>(p.integer("starts"));
  const long seed = p.integer("seed");
  if (seed < 0) throw UsageError("--seed = " + p.get("seed") + ", need >= 0");
  o.seed = static_cast<unsigned>(seed);
  o.agree_tol_m = p.number("agree-tol");
  o.sim = sim_options_from(p);

  const OptimizeResult r = optimize_release(model, env, p.number("V0"), p.number("y0"), b, f, o);
  if (p.flag_set("json")) {
    nlohmann::json j;
    j["status"] = r.status;
    j["message"] = r.message;
    j["V0_mps"] = r.V0_mps;
    j["y0_m"] = r.y0_m;
    j["theta0_deg"] = r.theta0_deg;
    j["alpha0_deg"] = r.alpha0_deg;
    j["phidot0_rad_s"] = r.phidot0_rad_s;
    j["distance_m"] = r.distance_m;
    j["flight_time_s"] = r.flight.flight_time_s;
    j["apex_m"] = r.flight.apex_m;
    j["model"] = desc;
    const char* var[3] = {"theta0", "alpha0", "phidot0"};
    for (int k = 0; k < 3; ++k) {
      j["fixed"][var[k]] = r.fixed[k];
      j["at_bound"][var[k]] = r.at_lower[k] ? "lower" : (r.at_upper[k] ? "upper" : "none");
    }
    // The coach's table: distance lost per typical release error (two-sided mean).
    j["loss_per_1deg_theta0_m"] = r.curvature.loss_m[0];
    j["loss_per_1deg_alpha0_m"] = r.curvature.loss_m[1];
    j["loss_per_0.1rad_s_phidot0_m"] = r.curvature.loss_m[2];
    j["curvature"] = {
        {"theta0", {{"step_deg", 1.0}, {"loss_m", r.curvature.loss_m[0]},
                    {"loss_minus_m", r.curvature.loss_minus_m[0]}, {"loss_plus_m", r.curvature.loss_plus_m[0]},
                    {"d2_distance_m_per_deg2", r.curvature.d2_distance[0]}}},
        {"alpha0", {{"step_deg", 1.0}, {"loss_m", r.curvature.loss_m[1]},
                    {"loss_minus_m", r.curvature.loss_minus_m[1]}, {"loss_plus_m", r.curvature.loss_plus_m[1]},
                    {"d2_distance_m_per_deg2", r.curvature.d2_distance[1]}}},
        {"phidot0", {{"step_rad_s", 0.1}, {"loss_m", r.curvature.loss_m[2]},
                     {"loss_minus_m", r.curvature.loss_minus_m[2]}, {"loss_plus_m", r.curvature.loss_plus_m[2]},
                     {"d2_distance_m_per_rad_s2", r.curvature.d2_distance[2]}}}};
    nlohmann::json starts = nlohmann::json::array();
    for (const auto& s : r.starts)
      starts.push_back({{"method", s.method}, {"theta0_deg", s.x[0]}, {"alpha0_deg", s.x[1]},
                        {"phidot0_rad_s", s.x[2]}, {"distance_m", s.distance_m}, {"n_evals", s.n_evals}});
    j["starts"] = starts;
    j["starts_agree"] = r.starts_agree;
    j["spread_distance_m"] = r.spread_distance_m;
    j["spread_theta0_deg"] = r.spread_x[0];
    j["spread_alpha0_deg"] = r.spread_x[1];
    j["spread_phidot0_rad_s"] = r.spread_x[2];
    j["n_evals"] = r.n_evals;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << desc << "\n" << r.brief_report() << "\n";
  }
  if (!r.starts_agree) std::cerr << "warning: " << r.message << "\n";
  return r.starts_agree ? 0 : 3;
}

const Register reg("optimize", "optimal release theta0, alpha0, phidot0 (NLopt)", run);

}  // namespace
}  // namespace turbojav::cli

// jav_sim optimize: the release theta0, alpha0, phidot0 maximising the flight distance.
#include <iostream>

#include "cli.hpp"
#include "flag_value.hpp"
#include "optimize_options.hpp"
#include "scatter_options.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/optimize.hpp"

namespace turbojav::cli {
namespace {

ReleaseBounds bounds_from_options(const ArgParser& p) {
  ReleaseBounds b;
  b.theta0_min_deg = p.number("theta0-min");
  b.theta0_max_deg = p.number("theta0-max");
  b.alpha0_min_deg = p.number("alpha0-min");
  b.alpha0_max_deg = p.number("alpha0-max");
  b.phidot0_min_rad_s = p.number("phidot0-min");
  b.phidot0_max_rad_s = p.number("phidot0-max");
  return b;
}

FixedRelease fixed_from_options(const ArgParser& p) {
  FixedRelease f;
  if (p.given("theta0")) f.theta0_deg = p.number("theta0");
  if (p.given("alpha0")) f.alpha0_deg = p.number("alpha0");
  if (p.given("phidot0")) f.phidot0_rad_s = p.number("phidot0");
  return f;
}

OptimizeOptions optimize_options_from(const ArgParser& p) {
  OptimizeOptions o;
  o.global = flag_value(p, "global", global_algorithm_from_name);
  o.local = flag_value(p, "local", local_algorithm_from_name);
  o.global_max_evals = static_cast<int>(p.integer("global-evals"));
  o.local_max_evals = static_cast<int>(p.integer("local-evals"));
  o.n_starts = static_cast<int>(p.integer("starts"));
  const long seed = p.integer("seed");
  if (seed < 0) throw UsageError("--seed = " + p.get("seed") + ", need >= 0");
  o.seed = static_cast<unsigned>(seed);
  o.agree_tol_m = p.number("agree-tol");
  o.sim = sim_options_from(p);
  return o;
}

// --robust STAT: the aim maximising that statistic under the scatter (exit 3 if the nominal
// searches disagree or the independent check puts the nominal aim ahead).
int run_robust(const ArgParser& p, const FlightModel& model, const Environment& env,
               const ReleaseBounds& b, const FixedRelease& f, const OptimizeOptions& o,
               std::string desc) {
  RobustOptions ro;
  ro.stat = flag_value(p, "robust", robust_stat_from_name);
  ro.n_samples = static_cast<int>(p.integer("robust-samples"));
  ro.n_check = static_cast<int>(p.integer("check-samples"));
  const long rseed = p.integer("robust-seed");
  if (rseed < 1) throw UsageError("--robust-seed = " + p.get("robust-seed") + ", need >= 1");
  ro.seed = static_cast<std::uint64_t>(rseed);
  ro.n_threads = threads_from_options(p);
  ro.optimize = o;
  const ScatterChoice sc = scatter_from_options(p);
  desc += "; scatter from " + sc.source;
  const RobustResult rr =
      optimize_robust_release(model, env, p.number("V0"), p.number("y0"), sc.scatter, b, f, ro);
  if (p.flag_set("json"))
    std::cout << robust_result_json(rr, desc) << "\n";
  else
    std::cout << desc << "\n" << rr.brief_report() << "\n";
  if (!rr.nominal.starts_agree) std::cerr << "warning: " << rr.nominal.message << "\n";
  if (!rr.check_holds) std::cerr << "warning: " << rr.message << "\n";
  return rr.nominal.starts_agree && rr.check_holds ? 0 : 3;
}

int run_optimize(int argc, char** argv) {
  ArgParser p(
      "jav_sim optimize",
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
      .option("robust", "mean|p10|p50",
              "robust aim: maximise this statistic of the distance under the release scatter\n"
              "                            (--sd-*, --cov, --scatter-from, --wind-sd), common "
              "random numbers")
      .option("robust-samples", "N", "scatter draws per candidate aim (common to all aims)", "256")
      .option("check-samples", "N", "independent draws of the check of robust vs nominal aim",
              "4096")
      .option("robust-seed", "N",
              "seed of the robust draws (the check uses a derived stream), >= 1", "1");
  add_scatter_options(p);
  p.flag("json", "print the result as one JSON object on stdout");
  p.epilog(
      "Example (the paper's section 3.2):\n  jav_sim optimize --V0 16 --y0 2.0 --k 0.9\n"
      "  jav_sim optimize --V0 16 --y0 2.0 --theta0 38      (a thrower's fixed theta0)\n"
      "  jav_sim optimize --V0 16 --robust p10 --sd-theta0 2 --sd-V0 0.5   (robust aim)\n"
      "Exit codes: 0 ok, 1 error, 2 usage, 3 the searches found different optima (best reported)\n"
      "or (--robust) the independent check puts the nominal aim ahead.");
  if (!p.parse(argc, argv)) return 0;

  std::string desc;
  const FlightModel model = release_model_from_options(p, &desc);
  const Environment env = env_from_options(p);
  const ReleaseBounds b = bounds_from_options(p);
  const FixedRelease f = fixed_from_options(p);
  const OptimizeOptions o = optimize_options_from(p);
  if (p.given("robust")) return run_robust(p, model, env, b, f, o, desc);
  const OptimizeResult r = optimize_release(model, env, p.number("V0"), p.number("y0"), b, f, o);
  if (p.flag_set("json")) {
    std::cout << optimize_result_json(r, desc) << "\n";
  } else {
    std::cout << desc << "\n" << r.brief_report() << "\n";
  }
  if (!r.starts_agree) std::cerr << "warning: " << r.message << "\n";
  return r.starts_agree ? 0 : 3;
}

const Register reg_optimize("optimize", "optimal release theta0, alpha0, phidot0 (NLopt)",
                            run_optimize);

}  // namespace
}  // namespace turbojav::cli

// jav_sim dispersion: the distance distribution of a scattered release and what matters most.
#include <iostream>

#include "cli.hpp"
#include "optimize_options.hpp"
#include "scatter_options.hpp"
#include "turbojav/dispersion.hpp"

namespace turbojav::cli {
namespace {

int run_dispersion(int argc, char** argv) {
  ArgParser p(
      "jav_sim dispersion",
      "Distance distribution of an athlete's throws: Gaussian scatter of the release about\n"
      "the aim (and an unknown steady wind), quasi-random draws (shifted Sobol points), one\n"
      "flight each; the mean, sd and percentiles of the distance, the probability of beating\n"
      "each mark, the share of flights leaving the measured alpha range, and the Sobol\n"
      "indices (first order and total, Saltelli/Jansen, bootstrap intervals) of each input.");
  add_release_model_options(p);
  p.option("theta0", "DEG", "aimed flight-path angle [deg]", "42.45")
      .option("alpha0", "DEG", "aimed angle of attack [deg]", "-0.48")
      .option("phidot0", "RAD/S", "aimed pitch rate [rad/s]", "-0.458");
  add_scatter_options(p);
  p.option("samples", "N", "draws of the distribution; the Sobol indices add N (d + 1) flights",
           "4096")
      .option("seed", "N", "seed of the Sobol shift and the bootstrap (>= 1)", "1")
      .option("mark", "M,M,...", "marks whose probability of being beaten is reported [m]")
      .option("bootstrap", "N", "bootstrap resamples of the Sobol intervals", "100")
      .option("conf", "LEVEL", "confidence level of the Sobol intervals", "0.95")
      .flag("no-sobol", "only the distribution (N flights)")
      .option("out", "FILE", "write the N samples as CSV (inputs, distance_m, time_beyond_table_s)")
      .flag("json", "print the result as one JSON object on stdout");
  p.epilog(
      "The default aim is the nominal optimum at V0 16 m/s, y0 2 m (jav_sim optimize); with\n"
      "--scatter-from the campaign's median release unless --V0/--theta0/... are given.\n"
      "Example:\n  jav_sim dispersion --V0 16 --samples 12500 --mark 25,27 --json\n"
      "  jav_sim dispersion --scatter-from data/campaign --samples 2048");
  if (!p.parse(argc, argv)) return 0;

  std::string desc;
  const FlightModel model = release_model_from_options(p, &desc);
  const Environment env = env_from_options(p);
  const ScatterChoice sc = scatter_from_options(p);
  ReleaseAim aim;
  if (sc.campaign) aim = sc.campaign->median;
  if (!sc.campaign || p.given("V0")) aim.V0_mps = p.number("V0");
  if (!sc.campaign || p.given("y0")) aim.y0_m = p.number("y0");
  if (!sc.campaign || p.given("theta0")) aim.theta0_deg = p.number("theta0");
  if (!sc.campaign || p.given("alpha0")) aim.alpha0_deg = p.number("alpha0");
  if (!sc.campaign || p.given("phidot0")) aim.phidot0_rad_s = p.number("phidot0");
  DispersionOptions o;
  o.n_samples = static_cast<int>(p.integer("samples"));
  const long seed = p.integer("seed");
  if (seed < 1) throw UsageError("--seed = " + p.get("seed") + ", need >= 1");
  o.seed = static_cast<std::uint64_t>(seed);
  if (p.given("mark")) o.marks_m = p.numbers("mark");
  o.n_bootstrap = static_cast<int>(p.integer("bootstrap"));
  o.conf_level = p.number("conf");
  o.sobol = !p.flag_set("no-sobol");
  o.n_threads = threads_from_options(p);
  o.sim = sim_options_from(p);
  desc += "; scatter from " + sc.source;

  const DispersionResult r = dispersion(model, env, aim, sc.scatter, o);
  if (p.given("out")) write_file_atomic(p.get("out"), dispersion_samples_csv(r));
  if (p.flag_set("json"))
    std::cout << dispersion_result_json(r, desc) << "\n";
  else
    std::cout << desc << "\n" << r.brief_report() << "\n";
  return 0;
}

const Register reg_dispersion("dispersion",
                              "distance distribution and Sobol indices of the release scatter",
                              run_dispersion);

}  // namespace
}  // namespace turbojav::cli

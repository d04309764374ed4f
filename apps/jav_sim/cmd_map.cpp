// jav_sim map: flight distance over alpha0 x phidot0 at several theta0 (the paper's Fig. 4).
#include <chrono>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "optimize_options.hpp"
#include "turbojav/optimize.hpp"

namespace turbojav::cli {
namespace {

int run_map(int argc, char** argv) {
  ArgParser p(
      "jav_sim map",
      "Flight distance over a grid of release angle of attack alpha0 x pitch rate phidot0 at\n"
      "each given theta0, as CSV theta0_deg,alpha0_deg,phidot0_rad_s,distance_m (theta0\n"
      "slowest, phidot0 fastest) for the heat maps of Fig. 4. Evaluated on --threads threads.");
  add_release_model_options(p);
  p.option("theta0", "LIST", "release flight-path angles [deg], comma-separated", "30,40,50")
      .option("grid", "N", "points per axis", "81")
      .option("alpha0-min", "DEG", "alpha0 range start [deg]", "-20")
      .option("alpha0-max", "DEG", "alpha0 range end [deg]", "20")
      .option("phidot0-min", "RAD/S", "phidot0 range start [rad/s]", "-10")
      .option("phidot0-max", "RAD/S", "phidot0 range end [rad/s]", "10")
      .option("threads", "N", "worker threads (both cores)", "2")
      .option("out", "FILE", "write the CSV there (default: stdout) (-o)");
  p.epilog("Example:\n  jav_sim map --V0 16 --y0 2.0 --theta0 30,40,50 --grid 81 --out map.csv");
  if (!p.parse(argc, argv)) return 0;

  std::string desc;
  const FlightModel model = release_model_from_options(p, &desc);
  const Environment env = env_from_options(p);
  MapOptions o;
  const long grid = p.integer("grid"), threads = p.integer("threads");
  if (grid < 2 || grid > 2001)
    throw UsageError("--grid = " + p.get("grid") + ", need 2 <= N <= 2001");
  if (threads < 1 || threads > 256)
    throw UsageError("--threads = " + p.get("threads") + ", need 1..256");
  o.grid = static_cast<int>(grid);
  o.n_threads = static_cast<int>(threads);
  o.alpha0_min_deg = p.number("alpha0-min");
  o.alpha0_max_deg = p.number("alpha0-max");
  o.phidot0_min_rad_s = p.number("phidot0-min");
  o.phidot0_max_rad_s = p.number("phidot0-max");
  o.sim = sim_options_from(p);
  const auto t0 = std::chrono::steady_clock::now();
  const DistanceMap m =
      distance_map(model, env, p.number("V0"), p.number("y0"), p.numbers("theta0"), o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string csv = distance_map_csv(m);
  if (p.given("out"))
    write_file_atomic(p.get("out"), csv);
  else
    std::cout << csv;
  // Summary on stderr: best point per theta0.
  std::cerr << desc << "\n"
            << m.distance_m.size() << " flights on " << m.n_threads << " threads in " << secs
            << " s\n";
  for (size_t t = 0; t < m.theta0_deg.size(); ++t) {
    size_t bi = 0, bj = 0;
    for (size_t i = 0; i < m.alpha0_deg.size(); ++i)
      for (size_t j = 0; j < m.phidot0_rad_s.size(); ++j)
        if (m.at(t, i, j) > m.at(t, bi, bj)) bi = i, bj = j;
    std::cerr << "theta0 " << m.theta0_deg[t] << " deg: best grid point alpha0 " << m.alpha0_deg[bi]
              << " deg, phidot0 " << m.phidot0_rad_s[bj] << " rad/s, distance " << m.at(t, bi, bj)
              << " m\n";
  }
  if (p.given("out")) std::cerr << "written " << p.get("out") << "\n";
  return 0;
}

const Register reg_map("map", "distance map over alpha0 x phidot0 at given theta0 (Fig. 4)",
                       run_map);

}  // namespace
}  // namespace turbojav::cli

// jav_sim aero: wind-tunnel reduction to the aero table and the numbers of Fig. 2.
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "turbojav/io.hpp"
#include "turbojav/wind_tunnel.hpp"

namespace turbojav::cli {
namespace {

int run_aero(int argc, char** argv) {
  ArgParser p(
      "jav_sim aero",
      "Reduce raw wind-tunnel balance readings to the aerodynamic table (eq. 1): per-alpha\n"
      "mean, std and count of Cd, Cl, Cm, a test of their Reynolds dependence (slope per\n"
      "ln Re with its confidence interval, run-wise balance offsets separated), and the\n"
      "data of Fig. 2.");
  p.positional("WIND_TUNNEL_CSV",
               "run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm");
  p.option("out", "FILE", "write the table alpha_deg,Cd,Cl,Cm,Cd_std,Cl_std,Cm_std,n[,slopes] (-o)")
      .option("reduced", "DIR",
              "write the Fig. 2 CSVs (coefficients_vs_re.csv, coefficients_vs_alpha_points.csv,\n"
              "                            coefficients_vs_alpha_spline.csv, re_slopes.csv) there")
      .option(
          "re-alphas", "LIST",
          "angles of the coefficients-vs-Re panel [deg]; default 0,10,20,30,40 (those measured)")
      .option("spline-step", "DEG", "step of the spline curves [deg]", "0.5")
      .option("javelin", "FILE", "javelin properties JSON (S, l)", "data/javelin.json (Table 1)")
      .option("confidence", "P", "two-sided level of the slope intervals", "0.95")
      .flag("no-run-offsets", "do not estimate a balance offset per run")
      .flag("keep-insignificant-slopes",
            "write every slope as estimated (default: 0 if insignificant)")
      .flag("json", "print the reduction as one JSON object on stdout (summary to stderr)");
  p.epilog(
      "Example:\n  jav_sim aero data/campaign/wind_tunnel.csv -o data/aero_coefficients.csv "
      "--reduced data/reduced");
  if (!p.parse(argc, argv)) return 0;

  const JavelinModel jav =
      p.given("javelin") ? read_javelin_json(p.get("javelin")) : default_javelin();
  ReductionOptions o;
  o.confidence = p.number("confidence");
  if (!(o.confidence > 0.0 && o.confidence < 1.0))
    throw UsageError("--confidence = " + p.get("confidence") + ", need 0 < P < 1");
  o.run_offsets = !p.flag_set("no-run-offsets");
  o.zero_insignificant_slopes = !p.flag_set("keep-insignificant-slopes");

  const WindTunnelData data = read_wind_tunnel_csv(p.arg(0));
  const AeroReduction r = reduce_wind_tunnel(data, jav, o);

  // Build every output first: nothing is written if any of them fails.
  const std::string table = reduction_csv(r);
  std::vector<std::pair<std::string, std::string>> files;
  if (p.given("out")) files.emplace_back(p.get("out"), table);
  if (p.given("reduced")) {
    const std::vector<double> re_alphas =
        p.given("re-alphas") ? p.numbers("re-alphas") : default_re_alphas(r);
    const double step = p.number("spline-step");
    if (!(step > 0.0)) throw UsageError("--spline-step = " + p.get("spline-step") + ", need > 0");
    const std::string dir = p.get("reduced");
    files.emplace_back(dir + "/coefficients_vs_re.csv",
                       coefficients_vs_re_csv(data, jav, re_alphas));
    files.emplace_back(dir + "/coefficients_vs_alpha_points.csv",
                       coefficients_vs_alpha_points_csv(r));
    files.emplace_back(dir + "/coefficients_vs_alpha_spline.csv",
                       coefficients_vs_alpha_spline_csv(r, step));
    files.emplace_back(dir + "/re_slopes.csv", re_slopes_csv(r));
  }
  if (p.given("reduced")) std::filesystem::create_directories(p.get("reduced"));
  for (auto& f : files) write_file_atomic(f.first, f.second);

  std::ostream& text = p.flag_set("json") ? std::cerr : std::cout;
  text << "wind tunnel: " << p.arg(0) << ", " << data.samples.size() << " samples\n"
       << r.brief_report();
  for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
  for (auto& f : files) text << "written " << f.first << "\n";
  if (p.flag_set("json")) std::cout << reduction_json(r) << "\n";
  return 0;
}

const Register reg_aero("aero", "wind-tunnel reduction to the aero table (Fig. 2 data)", run_aero);

}  // namespace
}  // namespace turbojav::cli

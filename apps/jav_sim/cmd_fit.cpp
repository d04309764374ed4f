// jav_sim fit: least-squares pitch damping over a campaign (paper section 3.1).
#include <iostream>

#include "cli.hpp"
#include "turbojav/fit_campaign.hpp"
#include "turbojav/io.hpp"

namespace turbojav::cli {
namespace {

int run_fit(int argc, char** argv) {
  ArgParser p(
      "jav_sim fit",
      "Fit the quadratic pitch-damping parameter k (eq. 6) by least squares over every throw of a\n"
      "campaign folder, and compare simulation A (k = 0) with the fitted simulation B per throw.\n"
      "Objective: weighted squared residuals of x, y (sigma_pos) and phi (sigma_phi) over the "
      "flight\n"
      "tracks plus the tape distances (sigma 5 cm), each throw's release refined within its\n"
      "release-camera uncertainty. k_std: Gauss-Newton, scaled by the reduced chi^2.");
  p.positional("CAMPAIGN_DIR",
               "campaign folder (wind_tunnel.csv, throws.csv, tracks/, field_conditions.json)")
      .option("effect", "NAME", "term whose parameter is fitted", "pitch_damping_quadratic")
      .option("throw", "NN", "also write Fig. 3 data (measured, simulation A, B) of this throw")
      .option("fig3-k", "K", "k of simulation B in Fig. 3 (default: the fitted k)")
      .option("fig3-out", "FILE", "Fig. 3 CSV series,t_s,x_m,y_m,phi_deg,alpha_deg",
              "fig3_throw_NN.csv")
      .option("javelin", "FILE", "javelin JSON (default: the campaign's, else Table 1)")
      .option("threads", "N", "worker threads (0 = all cores)", "0")
      .flag("json", "print the result as one JSON object on stdout");
  if (!p.parse(argc, argv)) return 0;
  FitCampaignOptions o;
  o.effect = p.get("effect");
  o.threads = static_cast<int>(p.integer("threads"));
  o.verbose = true;
  o.javelin_path = p.get("javelin");
  if (p.given("throw")) o.fig3_throw = static_cast<int>(p.integer("throw"));
  if (p.given("fig3-k")) o.fig3_k = p.number("fig3-k");
  const FitCampaignResult r = fit_campaign(p.arg(0), o);
  if (o.fig3_throw > 0) {
    std::string out = p.get("fig3-out");
    if (!p.given("fig3-out")) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "fig3_throw_%02d.csv", o.fig3_throw);
      out = buf;
    }
    write_file_atomic(out, fit_campaign_fig3_csv(r));
    std::cerr << "Fig. 3 data written to " << out << "\n";
  }
  if (p.flag_set("json")) {
    std::cout << fit_campaign_json(r) << "\n";
    std::cerr << fit_campaign_table(r);
  } else {
    std::cout << fit_campaign_table(r);
  }
  return 0;
}

const Register reg_fit("fit", "least-squares pitch damping k over a campaign, A vs B per throw",
                       run_fit);

}  // namespace
}  // namespace turbojav::cli

#pragma once
// Release-scatter options shared by jav_sim dispersion and jav_sim optimize --robust: Gaussian
// sd per release variable (or a covariance file, or a campaign's own spread), unknown wind.
#include <iostream>
#include <optional>
#include <string>

#include "cli.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/study.hpp"

namespace turbojav::cli {

/// The default scatter (illustrative, stated in --help and the README).
inline void add_scatter_options(ArgParser& p) {
  p.option("sd-V0", "M/S", "release-speed scatter, one sigma [m/s]", "0.5")
      .option("sd-theta0", "DEG", "flight-path angle scatter, one sigma [deg]", "2")
      .option("sd-alpha0", "DEG", "angle-of-attack scatter, one sigma [deg]", "3")
      .option("sd-phidot0", "RAD/S", "pitch-rate scatter, one sigma [rad/s]", "1")
      .option("sd-y0", "M", "release-height scatter, one sigma [m]", "0.05")
      .option("cov", "FILE",
              "full covariance CSV, header V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m and\n"
              "                            five rows (replaces the --sd-* values)")
      .option(
          "scatter-from", "CAMPAIGN",
          "the covariance of a campaign's estimated releases less each throw's estimation\n"
          "                            covariance (replaces --sd-*/--cov; its median release is\n"
          "                            the default aim)")
      .option("wind", "M/S", "mean steady wind, + = tail wind [m/s]", "0")
      .option("wind-sd", "M/S", "unknown steady wind, one sigma [m/s]", "0")
      .option("threads", "N", "worker threads (the results do not depend on it)", "2");
}

struct ScatterChoice {
  ReleaseScatter scatter;
  std::optional<CampaignScatter> campaign;  ///< with --scatter-from
  std::string source;                       ///< "options", the --cov file or the campaign
};

inline ScatterChoice scatter_from_options(const ArgParser& p) {
  ScatterChoice c;
  if (p.given("cov") && p.given("scatter-from"))
    throw UsageError("--cov and --scatter-from exclude each other");
  const char* sd[5] = {"sd-V0", "sd-theta0", "sd-alpha0", "sd-phidot0", "sd-y0"};
  for (int k = 0; k < 5; ++k) {
    c.scatter.sd[k] = p.number(sd[k]);
    if (!(c.scatter.sd[k] >= 0.0))
      throw UsageError(std::string("--") + sd[k] + " = " + p.get(sd[k]) + ", need >= 0");
  }
  c.source = "options";
  if (p.given("cov")) {
    c.scatter.covariance = read_covariance_csv(p.get("cov"));
    c.source = p.get("cov");
  } else if (p.given("scatter-from")) {
    const Study s = load_study(p.get("scatter-from"));
    for (const auto& w : s.warnings) std::cerr << "warning: " << w << "\n";
    c.campaign = scatter_from_estimates(s.releases);
    for (const auto& n : c.campaign->notes) std::cerr << "note: " << n << "\n";
    c.scatter = c.campaign->scatter;
    c.source = p.get("scatter-from") + " (" + std::to_string(c.campaign->n_throws) + " throws)";
  }
  c.scatter.wind_mps = p.number("wind");
  c.scatter.wind_sd_mps = p.number("wind-sd");
  return c;
}

inline int threads_from_options(const ArgParser& p) {
  const long t = p.integer("threads");
  if (t < 1 || t > 256) throw UsageError("--threads = " + p.get("threads") + ", need 1..256");
  return static_cast<int>(t);
}

}  // namespace turbojav::cli

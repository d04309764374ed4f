// jav_sim release: release conditions from a release-camera track (or every throw of a campaign).
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "model_options.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/release.hpp"

namespace turbojav::cli {
namespace {

int run_release(int argc, char** argv) {
  ArgParser p(
      "jav_sim release",
      "Estimate the release conditions V0, theta0, phi0, alpha0 = phi0 - theta0, phidot0 and\n"
      "y0 at t = 0 (x0 = 0) with one-sigma uncertainties from a release-camera track\n"
      "t_s,x_m,y_m,phi_deg. The default method fits the engine's own simulation (nominal\n"
      "model: aero table, no extra term) to the samples by Levenberg-Marquardt, with a\n"
      "nuisance x-origin offset and correction accelerations (ax, ay, pitch; see release.hpp)\n"
      "that keep the uncertainties honest when the model lacks a term; the camera noise is\n"
      "estimated from the residuals unless given. Given a campaign folder, every throw is\n"
      "estimated with the campaign's field air and its reduced wind-tunnel table.");
  p.positional("TRACK", "release track CSV, or a campaign folder");
  p.option("method", "engine|poly", "engine fit, or model-free BIC-ordered polynomials", "engine")
      .option("sigma-pos-m", "M", "release-camera position noise [m] (default: estimated)")
      .option("sigma-phi-deg", "DEG", "release-camera attitude noise [deg] (default: estimated)")
      .flag("no-corrections", "never add the correction accelerations (pure engine model)")
      .flag("no-x-offset", "do not fit an x-origin offset (trust x = 0 at t = 0)")
      .flag("skip-bad",
            "campaign: skip unusable throws with a warning instead of failing (exit 3 if any)");
  add_model_options(p, false);
  p.flag("json", "print the estimate as one JSON object on stdout");
  p.epilog(
      "JSON keys: V0_mps, theta0_deg, phi0_deg, alpha0_deg, phidot0_rad_s, y0_m, each with a\n"
      "_std twin, plus fit details; for a campaign {\"throws\": [{\"throw_id\", ...}], "
      "\"warnings\"}.\n"
      "Example:\n  jav_sim release data/campaign/tracks/release/throw_01.csv --json");
  if (!p.parse(argc, argv)) return 0;

  ReleaseOptions o;
  const std::string method = p.get("method");
  if (method != "engine" && method != "poly")
    throw UsageError("--method = " + method + ", need engine or poly");
  o.method = method == "poly" ? ReleaseMethod::kPolynomial : ReleaseMethod::kEngine;
  if (p.given("sigma-pos-m")) {
    o.sigma_pos_m = p.number("sigma-pos-m");
    if (!(o.sigma_pos_m > 0))
      throw UsageError("--sigma-pos-m = " + p.get("sigma-pos-m") + ", need > 0");
  }
  if (p.given("sigma-phi-deg")) {
    o.sigma_phi_rad = deg_to_rad(p.number("sigma-phi-deg"));
    if (!(o.sigma_phi_rad > 0))
      throw UsageError("--sigma-phi-deg = " + p.get("sigma-phi-deg") + ", need > 0");
  }
  if (p.flag_set("no-corrections")) {
    o.select_corrections = false;
    o.always_fit_accel = false;
    o.min_pitch_terms = 0;
  }
  o.fit_x_offset = !p.flag_set("no-x-offset");
  const bool json = p.flag_set("json");
  const std::string path = p.arg(0);

  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) {
    FlightModel model = model_from_options(p, false);
    const Environment env = env_from_options(p);
    const Track track = read_track_csv(path, 2);
    const ReleaseEstimate e = estimate_release(track, model, env, o);
    if (json)
      std::cout << release_estimate_json(e, 2) << "\n";
    else
      std::cout << path << ": " << e.brief_report() << "\n";
    return 0;
  }

  // A campaign: its air and tunnel table unless overridden.
  const Campaign c = read_campaign(path, p.flag_set("skip-bad"));
  for (const auto& w : c.warnings) std::cerr << "warning: " << w << "\n";
  CampaignReleaseOptions co;
  co.release = o;
  co.model.javelin = p.given("javelin") ? read_javelin_json(p.get("javelin")) : default_javelin();
  if (p.given("aero")) {
    co.model.aero = read_aero_csv(p.get("aero"));
    co.aero_given = true;
    co.aero_source = p.get("aero");
  }
  if (p.given("temperature") || p.given("pressure")) co.env = env_from_options(p);
  const CampaignReleases r = estimate_campaign_releases(c, co);
  if (json)
    std::cout << campaign_releases_json(r) << "\n";
  else if (!r.estimates.empty())
    std::cout << r.brief_report() << "\n";
  // --skip-bad: a campaign with skipped throws is a partial result (exit 3).
  return r.status == Status::kPartial ? 3 : 0;
}

const Register reg_release("release",
                           "release conditions (with uncertainties) from release-camera tracks",
                           run_release);

}  // namespace
}  // namespace turbojav::cli

// Every throw of a campaign through the release estimator (`jav_sim release DIR`, Python's
// estimate_release(folder)), and its JSON.
#include <nlohmann/json.hpp>

#include <iomanip>
#include <sstream>

#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/wind_tunnel.hpp"

namespace turbojav {

CampaignReleases estimate_campaign_releases(const Campaign& c, const CampaignReleaseOptions& o) {
  CampaignReleases r;
  r.campaign = c.dir;
  r.warnings = c.warnings;
  FlightModel model;
  model.javelin = o.model.javelin;
  if (o.aero_given) {
    model.aero = o.model.aero;
    r.aero_source = o.aero_source;
  } else {
    const AeroReduction red =
        reduce_wind_tunnel(read_wind_tunnel_csv(c.wind_tunnel_csv), model.javelin);
    model.aero = AeroTable(red.table);
    r.aero_source = c.wind_tunnel_csv + " (reduced)";
  }
  Environment env;
  env.air = c.field_air;
  if (o.env) env = *o.env;
  for (const Throw& t : c.throws) {
    r.throw_id.push_back(t.id);
    r.estimates.push_back(estimate_release(t.release_track, model, env, o.release));
  }
  // read_campaign(skip_bad) says "... skipped" at the end of each warning of a skipped throw.
  int skipped = 0;
  for (const auto& w : c.warnings)
    if (w.size() >= 7 && w.compare(w.size() - 7, 7, "skipped") == 0) ++skipped;
  if (skipped > 0) {
    r.status = Status::kPartial;
    r.message = std::to_string(skipped) + " throw(s) skipped";
  }
  return r;
}

std::string CampaignReleases::brief_report() const {
  std::ostringstream os;
  for (size_t i = 0; i < estimates.size(); ++i)
    os << (i ? "\n" : "") << "throw " << std::setw(2) << throw_id[i] << ": "
       << estimates[i].brief_report();
  return os.str();
}

std::string campaign_releases_json(const CampaignReleases& r, int indent) {
  nlohmann::json all;
  all["campaign"] = r.campaign;
  all["aero"] = r.aero_source;
  all["warnings"] = r.warnings;
  all["throws"] = nlohmann::json::array();
  for (size_t i = 0; i < r.estimates.size(); ++i) {
    nlohmann::json j = nlohmann::json::parse(release_estimate_json(r.estimates[i]));
    j["throw_id"] = r.throw_id[i];
    all["throws"].push_back(j);
  }
  return all.dump(indent);
}

}  // namespace turbojav

// Loading a campaign into a Study: tunnel reduction, javelin, release estimates, noise.
#include "turbojav/study.hpp"

#include <fstream>
#include <iostream>
#include <sstream>

#include "turbojav/io.hpp"
#include "turbojav/parallel.hpp"

namespace turbojav {

Study load_study(const std::string& dir, const std::string& javelin_path, bool verbose,
                 int threads) {
  Study s;
  CampaignReadOptions ro;
  ro.skip_bad = true;
  s.campaign = read_campaign(dir, ro);
  for (auto& w : s.campaign.warnings) s.warnings.push_back(w);
  if (s.campaign.throws.empty()) throw DataError(dir, 0, "no usable throw in the campaign");

  if (!javelin_path.empty()) {
    s.nominal.javelin = read_javelin_json(javelin_path);
    s.javelin_source = javelin_path;
  } else if (std::ifstream(dir + "/javelin.json").good()) {
    s.nominal.javelin = read_javelin_json(dir + "/javelin.json");
    s.javelin_source = dir + "/javelin.json";
  } else if (const auto t = read_javelin_readme(dir + "/README.md")) {  // units read, or throws
    s.nominal.javelin = t->javelin;
    s.javelin_source = dir + "/README.md (Table 1)";
    std::cerr << "warning: " << t->warning() << "\n";
  } else {
    s.nominal.javelin = default_javelin();
    s.javelin_source = "bundled data/javelin.json (Table 1 of the paper)";
  }

  s.reduction =
      reduce_wind_tunnel(read_wind_tunnel_csv(s.campaign.wind_tunnel_csv), s.nominal.javelin);
  for (auto& w : s.reduction.warnings) s.warnings.push_back("wind tunnel: " + w);
  s.nominal.aero = AeroTable(s.reduction.table);
  s.env.air = s.campaign.field_air;
  if (verbose)
    std::cerr << "study: " << s.campaign.throws.size() << " throws, javelin from "
              << s.javelin_source << ", tunnel table "
              << (s.reduction.slopes_in_table ? "with" : "without") << " Reynolds slopes\n";

  // Isolated tracking glitches would dominate a least-squares fit: drop them, say so.
  for (auto& t : s.campaign.throws) {
    for (Track* tr : {&t.release_track, &t.flight_track}) {
      const auto bad = track_outliers(*tr);
      // More than 5 % flagged is not a few glitches: keep the track as it is.
      if (bad.empty() || bad.size() > tr->size() / 20 + 1) continue;
      std::ostringstream w;
      w << "throw " << t.id << ": " << bad.size() << " outlier sample(s) removed from "
        << tr->source << " (t_s =";
      for (size_t b : bad) w << " " << tr->t_s[b];
      w << ")";
      s.warnings.push_back(w.str());
      *tr = remove_samples(*tr, bad);
    }
  }

  // Release-camera estimates (nominal model), in parallel.
  const int n = static_cast<int>(s.campaign.throws.size());
  std::vector<ReleaseEstimate> est(n);
  std::vector<std::string> err(n);
  parallel_for(n, threads, [&](int, int i) {
    try {
      est[i] = estimate_release(s.campaign.throws[i].release_track, s.nominal, s.env);
    } catch (const std::exception& e) {
      err[i] = e.what();
    }
  });
  Campaign kept = s.campaign;
  kept.throws.clear();
  for (int i = 0; i < n; ++i) {
    const Throw& t = s.campaign.throws[i];
    if (!err[i].empty()) {
      s.warnings.push_back("throw " + std::to_string(t.id) +
                           " skipped: release estimate failed: " + err[i]);
      continue;
    }
    kept.throws.push_back(t);
    s.releases.push_back(est[i]);
    s.fit_throws.push_back(make_fit_throw(t.id, est[i], t.flight_track, t.landing_distance_m));
  }
  s.campaign = kept;
  if (s.fit_throws.empty()) throw DataError(dir, 0, "no throw with a usable release estimate");
  std::vector<const Track*> flights;
  for (auto& t : s.campaign.throws) flights.push_back(&t.flight_track);
  s.noise = pooled_track_noise(flights);
  return s;
}

std::vector<ThrowErrors> predict_study(const Study& s, const FlightModel& model, int threads,
                                       std::vector<ThrowPrediction>* preds) {
  const int n = static_cast<int>(s.fit_throws.size());
  std::vector<ThrowErrors> out(n);
  std::vector<ThrowPrediction> p(n);
  const int nw = std::min(resolve_threads(threads), n);
  std::vector<Simulator> sims(nw);
  parallel_for(n, nw, [&](int w, int i) {
    const FitThrow& t = s.fit_throws[i];
    p[i] = predict_throw(sims[w], model, s.env, t.prior, t.flight);
    out[i] = throw_errors(t.id, p[i], t.flight, t.tape_m);
  });
  if (preds) *preds = std::move(p);
  return out;
}

}  // namespace turbojav

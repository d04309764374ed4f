// jav_track: track the turbo-jav in a video of the release or the field camera.
#include <sys/stat.h>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/status.hpp"
#include "turbojav/tracker.hpp"

using namespace turbojav;
using namespace turbojav::cli;

namespace {

Calibration load_calibration(const std::string& video, const std::string& given) {
  std::string path = given;
  if (path.empty()) {
    path = default_calibration_path(video);
    if (path.empty())
      throw UsageError("no calibration: give --calib FILE or put " + video +
                       " -> <stem>.calib.json beside the video");
  }
  return read_calibration_json(path);
}

struct Tracked {
  Calibration cal;
  TrackResult res;
};

Tracked track_one(const std::string& video, const std::string& calib, const std::string& overlay,
                  bool quiet, bool flank_ends) {
  Tracked t;
  {
    struct stat st;
    if (stat(video.c_str(), &st) != 0) throw DataError(video, 0, "no such file");
  }
  t.cal = load_calibration(video, calib);
  TrackOptions o;
  o.javelin = default_javelin();
  o.overlay_path = overlay;
  o.silhouette_fit = !flank_ends;
  auto shown = std::make_shared<bool>(false);
  if (!quiet) {
    o.progress = [video, shown](long done, long total) {
      if (total > 0 && total < 100) return;  // short videos: no progress lines
      *shown = true;
      std::cerr << "\r" << video << ": " << done << (total > 0 ? " / " + std::to_string(total) : "")
                << " frames" << std::flush;
    };
  }
  std::cerr << "calibration " << t.cal.source << ": " << t.cal.points.size()
            << " markers, reprojection rms " << t.cal.reprojection_rms_px << " px, fps "
            << t.cal.fps << ", t0_s " << t.cal.t0_s << "\n";
  t.res = track_video(video, t.cal, o);
  if (*shown) std::cerr << "\r" << std::string(78, ' ') << "\r";
  std::cerr << video << ": " << t.res.brief_report() << "\n";
  return t;
}

nlohmann::json frames_json(const TrackResult& r) {
  nlohmann::json missing = nlohmann::json::array(), partial = nlohmann::json::array(),
                 inconsistent = nlohmann::json::array();
  for (const auto& f : r.frames) {
    if (!(f.quality > 0))
      missing.push_back(f.frame);
    else if (f.partial)
      partial.push_back(f.frame);
    if (f.quality > 0 && f.inconsistent) inconsistent.push_back(f.frame);
  }
  return {{"missing_frames", missing},
          {"partial_frames", partial},
          {"inconsistent_frames", inconsistent}};
}

nlohmann::json release_json(const ReleaseEstimate& e) {
  const auto& r = e.release;
  return {{"V0_mps", r.V0_mps},
          {"theta0_deg", rad_to_deg(r.theta0_rad)},
          {"phi0_deg", rad_to_deg(r.phi0_rad)},
          {"alpha0_deg", rad_to_deg(r.alpha0_rad())},
          {"phidot0_rad_s", r.phidot0_rad_s},
          {"y0_m", r.y0_m},
          {"V0_mps_std", e.V0_mps_std},
          {"theta0_deg_std", rad_to_deg(e.theta0_rad_std)},
          {"phi0_deg_std", rad_to_deg(e.phi0_rad_std)},
          {"alpha0_deg_std", rad_to_deg(e.alpha0_rad_std)},
          {"phidot0_rad_s_std", e.phidot0_rad_s_std},
          {"y0_m_std", e.y0_m_std},
          {"rms_pos_m", e.rms_pos_m},
          {"rms_phi_deg", rad_to_deg(e.rms_phi_rad)},
          {"n_samples", e.n_samples}};
}

// The command line: flags, options and help text (no parsing here).
void define_cli(ArgParser& p) {
  p.positional("VIDEO", "release- or field-camera video");
  p.option("calib", "FILE", "calibration JSON (default: <video stem>.calib.json beside the video)")
      .option("out", "FILE",
              "write the track CSV frame,t_s,x_m,y_m,phi_deg,u_px,v_px,quality,\n"
              "sigma_along_m,sigma_cross_m,sigma_phi_deg")
      .option("overlay", "FILE",
              "write a checking video with the axis, centre of mass and tip drawn")
      .flag("release", "also estimate the release conditions (VIDEO is a release-camera video)")
      .option("field", "VIDEO", "combined form: the field-camera video of the same throw")
      .option("field-calib", "FILE", "calibration of --field (default: beside it)")
      .option("field-out", "FILE", "write the field track CSV")
      .option("campaign-dir", "DIR",
              "combined form: write DIR/tracks/release/throw_NN.csv and "
              "DIR/tracks/flight/throw_NN.csv (t_s,x_m,y_m,phi_deg and the "
              "three sigma columns)")
      .option("throw-id", "N", "throw number NN for --campaign-dir")
      .flag("json", "print one JSON object on stdout (text goes to stderr)")
      .flag("flank-ends",
            "place each end from its own flank instead of the joint silhouette fit (the\n"
            "method before it; for comparison)");
  p.epilog(
      "Frames where the javelin is not found have quality 0: they are left out of the CSV's data\n"
      "rows and listed in place as '# not found: frame,t_s,...' comment lines, never\n"
      "interpolated. Times are t0_s + frame / fps of the calibration (the capture rate), not\n"
      "the file's playback rate; a mismatch is reported.\n"
      "Exit codes: 0 ok, 1 runtime error (unreadable video, bad calibration, javelin never\n"
      "found), 2 usage, 3 partial result (some frames not found or cut by the image border).\n"
      "Example:\n  jav_track data/footage/sample_release.mp4 --release --out release.csv");
}

// Usage checks of the combined form before any tracking; returns the throw number (0: none).
long check_usage(const ArgParser& p) {
  if (p.given("campaign-dir") && (!p.given("field") || !p.given("throw-id")))
    throw UsageError("--campaign-dir needs --field and --throw-id");
  long throw_id = 0;
  if (p.given("throw-id")) {
    throw_id = p.integer("throw-id");
    if (throw_id < 1 || throw_id > 999) throw UsageError("--throw-id must be 1 ... 999");
  }
  // The combined form writes into an existing campaign folder: check it before any tracking.
  const std::string campaign_dir = p.get("campaign-dir");
  if (!campaign_dir.empty()) {
    struct stat st;
    if (stat(campaign_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw DataError(campaign_dir, 0,
                      "--campaign-dir: no such folder (create it, with throws.csv, first)");
  }
  return throw_id;
}

// The track the estimates and campaign files use: the frames with the whole javelin in view
// when there are enough of them (a silhouette cut by the border is placed from one end only).
Track complete_track(const TrackResult& res, const std::string& video) {
  long n_complete = 0;
  for (const auto& f : res.frames) n_complete += f.quality > 0 && !f.partial;
  return n_complete >= 10 ? res.to_track(video, true) : res.to_track(video);
}

// A track that read_campaign would reject (too few samples, a gap of >= 4 lost frames) is an
// error here, not a file there.
void check_campaign_track(const Track& t, const std::string& video, size_t min_samples,
                          const CampaignReadOptions& cro) {
  if (t.size() < min_samples)
    throw DataError(video, 0,
                    std::to_string(t.size()) + " frames tracked, a campaign track needs " +
                        std::to_string(min_samples) + "; nothing written");
  for (const auto& g : find_track_gaps(t, cro.max_gap_factor)) {
    std::ostringstream os;
    os << "no javelin from t = " << g.t_before_s << " to " << g.t_after_s << " s (" << g.ratio
       << " x the frame step): read_campaign would reject the throw; nothing written";
    throw DataError(video, 0, os.str());
  }
}

// The campaign's track folders, created if missing (the campaign folder itself must exist).
void make_campaign_folders(const std::string& campaign_dir) {
  for (const char* sub : {"/tracks", "/tracks/release", "/tracks/flight"}) {
    const std::string d = campaign_dir + sub;
    struct stat st;
    if (stat(d.c_str(), &st) != 0 && ::mkdir(d.c_str(), 0755) != 0)
      throw DataError(d, 0, "cannot create the folder");
  }
}

// The JSON summary of the main video's tracking (formatting only).
nlohmann::json main_json(const std::string& video, const Tracked& t) {
  nlohmann::json out;
  out["video"] = video;
  out["calibration"] = t.cal.source;
  out["status"] = to_string(t.res.status);
  out["message"] = t.res.message;
  out["warnings"] = t.res.warnings;
  out["n_frames"] = t.res.frames.size();
  out["n_found"] = t.res.n_found;
  out["capture_fps"] = t.cal.fps;
  out["container_fps"] = t.res.container_fps;
  out["reprojection_rms_px"] = t.cal.reprojection_rms_px;
  out.update(frames_json(t.res));
  return out;
}

// The JSON summary of the field video's tracking (formatting only).
nlohmann::json field_json(const std::string& video, const Tracked& t) {
  nlohmann::json f = {{"video", video},
                      {"calibration", t.cal.source},
                      {"status", to_string(t.res.status)},
                      {"message", t.res.message},
                      {"warnings", t.res.warnings},
                      {"n_frames", t.res.frames.size()},
                      {"n_found", t.res.n_found}};
  f.update(frames_json(t.res));
  return f;
}

// Pass: the estimates from the release-camera track (timebase check, release conditions).
void estimate_pass(const ArgParser& p, const Track& fit_track, nlohmann::json& out) {
  // Timebase check: vertical acceleration of the first 0.1 s (free flight, small aerodynamics).
  if (fit_track.size() >= 5 && fit_track.t_s[4] - fit_track.t_s[0] < 0.1) {
    const auto g = fit_gravity(fit_track, 0.1);
    out["timebase_g_mps2"] = g[0];
    out["timebase_g_mps2_std"] = g[1];
    std::cerr << "timebase check: vertical acceleration over the first 0.1 s = " << -g[0] << " +- "
              << g[1] << " m/s^2 (expect about -9.8 if fps and t0_s are right)\n";
  }
  if (p.flag_set("release") || p.given("campaign-dir")) {
    const ReleaseEstimate est = estimate_release(fit_track);
    out["release"] = release_json(est);
    std::cerr << est.brief_report() << "\n";
  }
}

// Pass: track the field video and queue its files (the field CSV, the campaign tracks).
// Returns whether the field track is partial.
bool field_pass(const ArgParser& p, long throw_id, bool json, const Track& fit_track,
                nlohmann::json& out, std::vector<std::pair<std::string, std::string>>& files) {
  const Tracked field =
      track_one(p.get("field"), p.get("field-calib"), "", json, p.flag_set("flank-ends"));
  out["field"] = field_json(p.get("field"), field);
  if (field.res.status == TrackStatus::kNotFound)
    throw DataError(p.get("field"), 0, field.res.message);
  const bool partial = field.res.status == TrackStatus::kPartial;
  if (p.given("field-out")) files.push_back({p.get("field-out"), field.res.csv()});
  const std::string campaign_dir = p.get("campaign-dir");
  if (campaign_dir.empty()) return partial;
  // The campaign tracks hold the frames with the whole javelin in view (what the release
  // estimate used) when there are enough of them.
  const Track flight = complete_track(field.res, p.get("field"));
  const CampaignReadOptions cro;
  check_campaign_track(fit_track, p.arg(0), cro.min_release_samples, cro);
  check_campaign_track(flight, p.get("field"), cro.min_flight_samples, cro);
  const int id = static_cast<int>(throw_id);
  const std::string rp = campaign_track_path(campaign_dir, "release", id),
                    fp = campaign_track_path(campaign_dir, "flight", id);
  make_campaign_folders(campaign_dir);
  files.push_back({rp, track_csv(fit_track)});
  files.push_back({fp, track_csv(flight)});
  out["campaign_files"] = {rp, fp};
  out["campaign_note"] = "add throw " + std::to_string(id) + " with its tape distance to " +
                         campaign_dir + "/throws.csv";
  return partial;
}

// Pass: the closing messages on stderr, or the JSON on stdout.
void report_pass(const ArgParser& p, bool json, const nlohmann::json& out) {
  if (out.contains("campaign_files"))
    std::cerr << "wrote " << out["campaign_files"][0].get<std::string>() << " and "
              << out["campaign_files"][1].get<std::string>() << " ("
              << out["campaign_note"].get<std::string>() << " if it is not there)\n";
  if (json)
    std::cout << out.dump(2) << "\n";
  else if (p.given("out"))
    std::cerr << "track written to " << p.get("out") << "\n";
}

int run(int argc, char** argv) {
  ArgParser p(
      "jav_track",
      "Track the turbo-jav in a video: per frame the centre of mass (placed by geometry at\n"
      "com_from_tip_m from the tip along the axis) and the attitude, in the world frame of\n"
      "the calibration's plane homography.");
  define_cli(p);
  if (!p.parse(argc, argv)) return 0;
  const bool json = p.flag_set("json");
  const long throw_id = check_usage(p);
  const Tracked main =
      track_one(p.arg(0), p.get("calib"), p.get("overlay"), json, p.flag_set("flank-ends"));
  nlohmann::json out = main_json(p.arg(0), main);
  if (main.res.status == TrackStatus::kNotFound) {
    if (json) std::cout << out.dump(2) << "\n";
    throw DataError(p.arg(0), 0, main.res.message);
  }
  // Estimates (timebase, release) use the frames with the whole javelin in view when there are
  // enough of them.
  const Track fit_track = complete_track(main.res, p.arg(0));
  bool partial = main.res.status == TrackStatus::kPartial;
  estimate_pass(p, fit_track, out);
  // Files are written only once everything is tracked: a failure leaves none behind.
  std::vector<std::pair<std::string, std::string>> files;
  if (p.given("out")) files.push_back({p.get("out"), main.res.csv()});
  if (p.given("field") && field_pass(p, throw_id, json, fit_track, out, files)) partial = true;
  for (const auto& [path, text] : files) write_file_atomic(path, text);
  report_pass(p, json, out);
  return partial ? 3 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  return guarded([&] { return run(argc, argv); });
}

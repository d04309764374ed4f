// Tracker tests: calibration, rendered footage of several looks (seeded, small), the bundled
// sample footage, the timebase check, release conditions from a rendered video, bad input, CLI.
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <string>
#include <vector>

#include "catch.hpp"
#include "footage_render.hpp"
#include "run_check.hpp"
#include "silhouette_fit.hpp"
#include "synthetic_release.hpp"
#include "track_passes.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/tracker.hpp"

using namespace turbojav;

namespace {

std::string tmp_dir() {
  static std::string d = [] {
    char tmpl[] = "/tmp/turbojav_tracker_XXXXXX";
    const char* p = mkdtemp(tmpl);
    REQUIRE(p != nullptr);
    return std::string(p);
  }();
  return d;
}

struct Errors {
  double com_med_mm = 0, com_p95_mm = 0, phi_med_deg = 0, phi_p95_deg = 0;
  double along_mean_mm = 0;  // mean CoM error along the body axis (+ = toward the tip)
  long found = 0, frames = 0;
  // error / sigma of each found frame: along, across, attitude (for the sigma calibration)
  std::vector<double> z_along, z_cross, z_phi;
};

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

double quantile(std::vector<double> v, double q) {
  REQUIRE(!v.empty());
  std::sort(v.begin(), v.end());
  const double k = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(k);
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (v[j] - v[i]) * (k - static_cast<double>(i));
}

// Compare a result with a truth CSV (t_s,x_m,y_m,phi_deg,u_px,v_px,frame,in_view). Frames with
// the javelin partly out of view are left out of the statistics when complete_only.
Errors compare(const TrackResult& r, const std::string& truth_csv, bool complete_only = false) {
  const CsvTable t = read_csv(truth_csv, {"frame", "x_m", "y_m", "phi_deg", "in_view"});
  Errors e;
  std::vector<double> dp, da;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const long f = static_cast<long>(t.rows[i][static_cast<size_t>(t.column("frame"))]);
    REQUIRE(f < static_cast<long>(r.frames.size()));
    const auto& fr = r.frames[static_cast<size_t>(f)];
    if (complete_only && (t.rows[i][static_cast<size_t>(t.column("in_view"))] < 1.0 || fr.partial))
      continue;
    ++e.frames;
    if (!(fr.quality > 0)) continue;
    ++e.found;
    REQUIRE(std::isfinite(fr.x_m));  // NaN check first
    REQUIRE(std::isfinite(fr.y_m));
    REQUIRE(std::isfinite(fr.phi_rad));
    const double ex = fr.x_m - t.rows[i][static_cast<size_t>(t.column("x_m"))],
                 ey = fr.y_m - t.rows[i][static_cast<size_t>(t.column("y_m"))];
    const double ephi =
        wrap_pi(fr.phi_rad - deg_to_rad(t.rows[i][static_cast<size_t>(t.column("phi_deg"))]));
    dp.push_back(1000.0 * std::hypot(ex, ey));
    da.push_back(std::fabs(rad_to_deg(ephi)));
    const double along = ex * std::cos(fr.phi_rad) + ey * std::sin(fr.phi_rad),
                 cross = -ex * std::sin(fr.phi_rad) + ey * std::cos(fr.phi_rad);
    e.along_mean_mm += 1000.0 * along;
    REQUIRE(fr.sigma_along_m > 0);  // every found frame carries its 1-sigma
    REQUIRE(fr.sigma_cross_m > 0);
    REQUIRE(fr.sigma_phi_rad > 0);
    e.z_along.push_back(along / fr.sigma_along_m);
    e.z_cross.push_back(cross / fr.sigma_cross_m);
    e.z_phi.push_back(ephi / fr.sigma_phi_rad);
  }
  if (e.found > 0) e.along_mean_mm /= static_cast<double>(e.found);
  e.com_med_mm = quantile(dp, 0.5);
  e.com_p95_mm = quantile(dp, 0.95);
  e.phi_med_deg = quantile(da, 0.5);
  e.phi_p95_deg = quantile(da, 0.95);
  return e;
}

void report(const std::string& what, const Errors& e) {
  std::printf(
      "%-34s found %ld/%ld  CoM median %.2f mm p95 %.2f mm along mean %+.2f mm  phi median %.3f "
      "deg "
      "p95 %.3f deg  z rms along %.2f cross %.2f phi %.2f\n",
      what.c_str(), e.found, e.frames, e.com_med_mm, e.com_p95_mm, e.along_mean_mm, e.phi_med_deg,
      e.phi_p95_deg, rms(e.z_along), rms(e.z_cross), rms(e.z_phi));
}

// The issue's targets on the median, per camera.
constexpr double kReleaseComMedian_mm = 3.0, kReleasePhiMedian_deg = 0.5;
constexpr double kFieldComMedian_mm = 30.0, kFieldPhiMedian_deg = 1.5;
// 95th percentiles: four times the median targets (the frames just inside the border and those
// where a distractor crosses the javelin are allowed to be worse, not wild).
constexpr double kP95Factor = 4.0;
// At least 90 % of the frames with the whole javelin in view must be found.
constexpr double kMinFoundFraction = 0.9;

struct Rendered {
  std::string video, calib, truth;
};

// The release-camera clip: the preset's 640 x 512 px (the targets are for a javelin of about
// 150 px), 60 frames at 500 fps (the javelin must move two of its lengths for the median
// background).
render::Camera small_release() { return render::preset_camera("release", 1.0); }
// A small field-camera clip: 480 x 300 px at the preset's 45 px/m (javelin about 31 px), the
// first half second of the flight.
render::Camera small_field() {
  render::Camera c = render::preset_camera("field", 1.0);
  c.width_px = 480;
  c.height_px = 300;
  c.centre_x_m = 3.5;
  c.centre_y_m = 4.0;
  c.distance_m = 40;
  return c;
}

Rendered render_clip(const std::string& name, const render::Camera& cam, const render::Look& look,
                     long frames, uint64_t seed, const render::PoseAt& pose, bool javelin = true) {
  Rendered r{tmp_dir() + "/" + name + ".mp4", tmp_dir() + "/" + name + ".calib.json",
             tmp_dir() + "/" + name + ".truth.csv"};
  render::RenderOptions o;
  o.javelin = default_javelin();
  o.n_frames = frames;
  o.seed = seed;
  o.with_javelin = javelin;
  render::render_footage(cam, look, pose, o, r.video, r.calib, r.truth);
  return r;
}

const render::PoseAt& paper_throw() {
  static const render::PoseAt p = render::pose_from_simulation(14.4, 37.2, 13.8, -5.35, 2.21);
  return p;
}

TrackOptions opts() {
  TrackOptions o;
  o.javelin = default_javelin();
  return o;
}

std::string sample(const std::string& f) { return test::data_dir() + "/footage/" + f; }

// A file in the test folder with this text; its path.
std::string write(const std::string& name, const std::string& text) {
  const std::string p = tmp_dir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

// The error read_calibration_json gives for a file ("no error" if none).
std::string msg(const std::string& p) {
  try {
    read_calibration_json(p);
  } catch (const DataError& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

int run_cli(const std::string& args) {
  const std::string cmd = std::string(TURBOJAV_JAV_TRACK) + " " + args + " > /dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace

TEST_CASE("homography: exact points are reproduced; too few or collinear points are rejected",
          "[tracker][unit]") {
  render::Camera cam = render::preset_camera("release");
  cam.roll_deg = 3;
  cam.pitch_deg = 6;
  cam.yaw_deg = -5;
  const Homography H = cam.homography();
  std::vector<CalibPoint> pts;
  for (double x : {-0.4, 0.9, 2.2})
    for (double y : {1.5, 3.2}) {
      const auto q = H.to_pixel(x, y);
      pts.push_back({q[0], q[1], x, y});
    }
  const Homography G = Homography::fit(pts);
  constexpr double kExact_px = 1e-7;  // exact data: round-off only
  for (double x : {0.0, 1.3, 2.0})
    for (double y : {1.8, 2.9}) {
      const auto a = H.to_pixel(x, y), b = G.to_pixel(x, y);
      REQUIRE_THAT(b[0], WithinAbs(a[0], kExact_px));
      REQUIRE_THAT(b[1], WithinAbs(a[1], kExact_px));
      const auto w = G.to_world(b[0], b[1]);
      REQUIRE_THAT(w[0], WithinAbs(x, 1e-9));
      REQUIRE_THAT(w[1], WithinAbs(y, 1e-9));
    }
  std::vector<CalibPoint> three(pts.begin(), pts.begin() + 3);
  REQUIRE_THROWS_AS(Homography::fit(three), InvalidInput);
  std::vector<CalibPoint> line;
  for (double x : {0.0, 1.0, 2.0, 3.0}) line.push_back({100 * x, 200.0, x, 2.0});
  REQUIRE_THROWS_AS(Homography::fit(line), InvalidInput);
  // Four points with three on one line leave the homography undetermined.
  std::vector<CalibPoint> deg{{0, 0, 0, 0}, {100, 0, 1, 0}, {200, 0, 2, 0}, {0, 100, 0, 1}};
  REQUIRE_THROWS_AS(Homography::fit(deg), InvalidInput);
}

TEST_CASE("calibration JSON: the sample files read; bad files name the problem",
          "[tracker][unit]") {
  const Calibration c = read_calibration_json(sample("sample_release.calib.json"));
  REQUIRE(c.fps == 500.0);
  REQUIRE_THAT(c.t0_s, WithinAbs(0.001276, 1e-12));
  REQUIRE(c.points.size() == 5);
  constexpr double kMarkerRms_px = 0.5;  // markers are measured to a fraction of a pixel
  REQUIRE(c.reprojection_rms_px < kMarkerRms_px);
  REQUIRE_THAT(c.frame_time_s(10), WithinAbs(0.001276 + 10 / 500.0, 1e-15));
  const std::string pts3 =
      R"("points": [{"pixel": [0, 0], "world": [0, 0]}, {"pixel": [10, 0], "world": [1, 0]},
      {"pixel": [0, 10], "world": [0, 1]}])";
  const std::string col =
      R"("points": [{"pixel": [0, 0], "world": [0, 0]}, {"pixel": [10, 0], "world": [1, 0]},
      {"pixel": [20, 0], "world": [2, 0]}, {"pixel": [30, 0], "world": [3, 0]}])";
  REQUIRE(msg(write("c3.json", "{\"fps\": 100, " + pts3 + "}")).find("at least 4") !=
          std::string::npos);
  REQUIRE(msg(write("cc.json", "{\"fps\": 100, " + col + "}")).find("collinear") !=
          std::string::npos);
  REQUIRE(msg(write("cf.json", "{" + col + "}")).find("fps") != std::string::npos);
  REQUIRE(msg(write("cn.json", "{\"fps\": -5, " + col + "}")).find("fps > 0") != std::string::npos);
  REQUIRE(msg(write("cj.json", "{\"fps\": 100,")).find("JSON") != std::string::npos);
  REQUIRE(msg(tmp_dir() + "/missing.json").find("cannot open") != std::string::npos);
}

TEST_CASE("rendered release-camera footage of several looks meets the release targets",
          "[tracker][render]") {
  for (const char* name : {"clean", "lowcontrast", "distractors", "harsh"}) {
    const auto look = render::Look::named(name);
    const Rendered r =
        render_clip(std::string("rel_") + name, small_release(), look, 60, 11, paper_throw());
    const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
    const Errors e = compare(res, r.truth, true);
    report(std::string("render release ") + name, e);
    INFO("look " << name);
    REQUIRE(e.found >= kMinFoundFraction * e.frames);
    CHECK(e.com_med_mm <= kReleaseComMedian_mm);
    CHECK(e.phi_med_deg <= kReleasePhiMedian_deg);
    CHECK(e.com_p95_mm <= kP95Factor * kReleaseComMedian_mm);
    CHECK(e.phi_p95_deg <= kP95Factor * kReleasePhiMedian_deg);
  }
}

TEST_CASE("rendered field-camera footage (javelin ~31 px) meets the field targets",
          "[tracker][render]") {
  for (const char* name : {"clean", "textured", "lowcontrast", "distractors"}) {
    auto look = render::Look::named(name);
    const Rendered r =
        render_clip(std::string("fld_") + name, small_field(), look, 30, 5, paper_throw());
    const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
    const Errors e = compare(res, r.truth, true);
    report(std::string("render field ") + name, e);
    INFO("look " << name);
    REQUIRE(e.found >= kMinFoundFraction * e.frames);
    CHECK(e.com_med_mm <= kFieldComMedian_mm);
    CHECK(e.phi_med_deg <= kFieldPhiMedian_deg);
    CHECK(e.com_p95_mm <= kP95Factor * kFieldComMedian_mm);
    CHECK(e.phi_p95_deg <= kP95Factor * kFieldPhiMedian_deg);
  }
}

namespace {

// The clip `r` rewritten with the javelin's tube (0.12 l to 0.74 l from the tip, within 3 px of
// the axis) replaced by the background `bg` in frames first..last: only the tip and the fins
// show there, as alt_render's white javelin against a pale sky. Returns the new clip.
Rendered hide_tube(const Rendered& r, const Rendered& bg, long first, long last,
                   const std::string& name) {
  const Calibration cal = read_calibration_json(r.calib);
  const CsvTable t = read_csv(r.truth, {"frame", "x_m", "y_m", "phi_deg"});
  const JavelinModel jm = default_javelin();
  cv::VideoCapture in(r.video, cv::CAP_FFMPEG), in_bg(bg.video, cv::CAP_FFMPEG);
  REQUIRE(in.isOpened());
  REQUIRE(in_bg.isOpened());
  Rendered out{tmp_dir() + "/" + name + ".mp4", r.calib, r.truth};
  cv::VideoWriter wr(out.video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                     cal.fps, cv::Size(static_cast<int>(in.get(cv::CAP_PROP_FRAME_WIDTH)),
                                       static_cast<int>(in.get(cv::CAP_PROP_FRAME_HEIGHT))));
  REQUIRE(wr.isOpened());
  cv::Mat f, b;
  for (long k = 0; in.read(f) && in_bg.read(b); ++k) {
    if (k >= first && k <= last) {
      const auto& row = t.rows[static_cast<size_t>(k)];
      const double x = row[static_cast<size_t>(t.column("x_m"))],
                   y = row[static_cast<size_t>(t.column("y_m"))],
                   phi = deg_to_rad(row[static_cast<size_t>(t.column("phi_deg"))]);
      const double a = jm.com_from_tip_m;
      const auto tip = cal.to_pixel(x + a * std::cos(phi), y + a * std::sin(phi));
      const auto tail = cal.to_pixel(x - (jm.length_m - a) * std::cos(phi),
                                     y - (jm.length_m - a) * std::sin(phi));
      const double dx = tail[0] - tip[0], dy = tail[1] - tip[1], len = std::hypot(dx, dy);
      for (int v = 0; v < f.rows; ++v)
        for (int u = 0; u < f.cols; ++u) {
          const double s = ((u - tip[0]) * dx + (v - tip[1]) * dy) / (len * len),
                       c = std::fabs((u - tip[0]) * dy - (v - tip[1]) * dx) / len;
          if (s > 0.12 && s < 0.74 && c < 3.0) f.at<cv::Vec3b>(v, u) = b.at<cv::Vec3b>(v, u);
        }
    }
    wr.write(f);
  }
  return out;
}

}  // namespace

TEST_CASE("field clip: frames where only the tip and the fins show are found and placed",
          "[tracker][render]") {
  // Frames 12-14 of a 30-frame field clip (javelin ~31 px) show no tube. Each end alone is too
  // short for a candidate; the guided search takes the regions on the predicted axis together,
  // measures them on their extent, and keeps a frame only where the silhouette fit confirms
  // it. Without that (before), the three frames were not found. Targets: the field camera's.
  const auto look = render::Look::named("clean");
  const Rendered full = render_clip("fld_tube", small_field(), look, 30, 23, paper_throw());
  const Rendered bg = render_clip("fld_tube_bg", small_field(), look, 30, 23, paper_throw(), false);
  const Rendered r = hide_tube(full, bg, 12, 14, "fld_tube_hidden");
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const Errors e = compare(res, r.truth, true);
  report("render field, tube hidden in 3 frames", e);
  for (long k = 12; k <= 14; ++k) {
    INFO("frame " << k);
    CHECK(res.frames[static_cast<size_t>(k)].quality > 0);
  }
  CHECK(e.found == e.frames);
  CHECK(e.com_med_mm <= kFieldComMedian_mm);
  CHECK(e.com_p95_mm <= kP95Factor * kFieldComMedian_mm);
  CHECK(e.phi_med_deg <= kFieldPhiMedian_deg);
  CHECK(std::fabs(e.along_mean_mm) <= 15.0);
}

TEST_CASE("a javelin flying right to left keeps its tip in front (tip/tail resolved)",
          "[tracker][render]") {
  // Mirror of a straight ballistic flight: x decreasing, attitude about 140 deg.
  const render::PoseAt pose = [](double t) {
    return render::Pose{2.6 - 11.0 * t, 2.1 + 8.0 * t - 4.9 * t * t, deg_to_rad(140.0 + 20.0 * t)};
  };
  const Rendered r =
      render_clip("mirror", small_release(), render::Look::named("clean"), 60, 3, pose);
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const Errors e = compare(res, r.truth, true);
  report("render release mirrored", e);
  REQUIRE(e.found >= kMinFoundFraction * e.frames);
  REQUIRE(e.phi_p95_deg <= kP95Factor * kReleasePhiMedian_deg);  // a flipped frame would be 180
  REQUIRE(e.com_med_mm <= kReleaseComMedian_mm);
}

TEST_CASE("sample footage: both cameras meet their targets", "[tracker][sample]") {
  struct Case {
    const char* cam;
    double com_mm, phi_deg;
  };
  for (const Case c : {Case{"release", kReleaseComMedian_mm, kReleasePhiMedian_deg},
                       Case{"field", kFieldComMedian_mm, kFieldPhiMedian_deg}}) {
    const std::string base = sample(std::string("sample_") + c.cam);
    const TrackResult res =
        track_video(base + ".mp4", read_calibration_json(base + ".calib.json"), opts());
    const Errors e = compare(res, base + ".truth.csv");
    report(std::string("sample ") + c.cam, e);
    INFO("camera " << c.cam);
    REQUIRE(e.found >= kMinFoundFraction * e.frames);
    CHECK(e.com_med_mm <= c.com_mm);
    CHECK(e.phi_med_deg <= c.phi_deg);
    CHECK(e.com_p95_mm <= kP95Factor * c.com_mm);
    CHECK(e.phi_p95_deg <= kP95Factor * c.phi_deg);
  }
}

TEST_CASE("timebase check: g from the early release frames of the sample footage",
          "[tracker][sample]") {
  const std::string base = sample("sample_release");
  const TrackResult res =
      track_video(base + ".mp4", read_calibration_json(base + ".calib.json"), opts());
  const Track tr = res.to_track(base + ".mp4", true);
  const auto g = fit_gravity(tr, 0.1);
  std::printf("timebase: g = %.3f +- %.3f m/s^2 from %zu samples\n", g[0], g[1], tr.size());
  // Tolerance 0.6 m/s^2: aerodynamic vertical force in the first 0.1 s is worth about 0.3 m/s^2
  // (the same fit on the truth gives 10.08), plus twice the fit's standard error (~0.15).
  constexpr double kTimebaseTol_mps2 = 0.6;
  REQUIRE_THAT(g[0], WithinAbs(kStandardGravity_mps2, kTimebaseTol_mps2));
  // A wrong capture rate (fps half the truth) scales g by 4 and fails the check clearly.
  Track slow = tr;
  for (auto& t : slow.t_s) t *= 2.0;
  const auto g2 = fit_gravity(slow, 0.2);
  REQUIRE(std::fabs(g2[0] - kStandardGravity_mps2) > 10 * kTimebaseTol_mps2);
}

TEST_CASE("release conditions from a rendered release video", "[tracker][render]") {
  // Release camera (javelin ~150 px), 60 frames at 500 fps, clean look.
  const Rendered r = render_clip("rel_full", render::preset_camera("release"),
                                 render::Look::named("clean"), 60, 21, paper_throw());
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const ReleaseEstimate est = estimate_release(res.to_track(r.video, true));
  const Release& rel = est.release;
  std::printf("release from render: %s\n", est.brief_report().c_str());
  // Tolerances of the throws issue (median errors on synthetic tracks).
  CHECK_THAT(rel.V0_mps, WithinRel(14.4, 0.005));
  CHECK_THAT(rad_to_deg(rel.theta0_rad), WithinAbs(37.2, 0.3));
  CHECK_THAT(rad_to_deg(rel.alpha0_rad()), WithinAbs(13.8, 0.5));
  CHECK_THAT(rel.phidot0_rad_s, WithinAbs(-5.35, 0.3));
  CHECK_THAT(rel.y0_m, WithinAbs(2.21, 0.005));
}

TEST_CASE("bad input: not a video, no frames, no javelin, size mismatch", "[tracker][unit]") {
  const Calibration cal = read_calibration_json(sample("sample_release.calib.json"));
  const std::string txt = tmp_dir() + "/not_a_video.mp4";
  std::ofstream(txt) << "this is not a video\n";
  REQUIRE_THROWS_AS(track_video(txt, cal, opts()), DataError);
  const std::string empty = tmp_dir() + "/empty.mp4";
  std::ofstream(empty).close();
  REQUIRE_THROWS_AS(track_video(empty, cal, opts()), DataError);
  REQUIRE_THROWS_AS(track_video(tmp_dir() + "/does_not_exist.mp4", cal, opts()), DataError);
  // Zero frames: a clip rendered with n_frames = 0.
  const Rendered z =
      render_clip("zero", small_release(), render::Look::named("clean"), 0, 1, paper_throw());
  REQUIRE_THROWS_AS(track_video(z.video, read_calibration_json(z.calib), opts()), DataError);
  // A javelin that never appears: background and distractors only.
  const Rendered n = render_clip("none", small_release(), render::Look::named("distractors"), 20, 2,
                                 paper_throw(), false);
  const TrackResult res = track_video(n.video, read_calibration_json(n.calib), opts());
  REQUIRE(res.status == TrackStatus::kNotFound);
  REQUIRE(res.n_found == 0);
  for (const auto& f : res.frames) REQUIRE(f.quality == 0.0);
  // Video size different from the calibration's image_size.
  REQUIRE_THROWS_AS(
      track_video(n.video, read_calibration_json(sample("sample_field.calib.json")), opts()),
      DataError);
  // Bad options.
  TrackOptions bad = opts();
  bad.threshold_sigma = -1;
  REQUIRE_THROWS_AS(track_video(n.video, read_calibration_json(n.calib), bad), InvalidInput);
}

TEST_CASE("jav_track CLI: exit codes, CSV, container-rate warning", "[tracker][cli]") {
  REQUIRE(run_cli("") == 2);
  REQUIRE(run_cli("--no-such-option x") == 2);
  const std::string txt = tmp_dir() + "/cli_not_video.mp4";
  std::ofstream(txt) << "garbage\n";
  REQUIRE(run_cli(txt + " --calib " + sample("sample_release.calib.json")) == 1);
  REQUIRE(run_cli(txt) == 2);  // no calibration beside it
  // A clip stored at 30 frames/s playback, captured at 500: times follow the calibration.
  render::Camera cam = small_release();
  render::RenderOptions o;
  o.n_frames = 20;
  o.container_fps = 30;
  const std::string v = tmp_dir() + "/cli_clip.mp4";
  render::render_footage(cam, render::Look::named("clean"), paper_throw(), o, v,
                         tmp_dir() + "/cli_clip.calib.json", tmp_dir() + "/cli_clip.truth.csv");
  const std::string out = tmp_dir() + "/cli_clip.track.csv", js = tmp_dir() + "/cli_clip.json";
  const std::string cmd = std::string(TURBOJAV_JAV_TRACK) + " " + v + " --out " + out +
                          " --json > " + js + " 2>/dev/null";
  const int st = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(st));
  REQUIRE((WEXITSTATUS(st) == 0 || WEXITSTATUS(st) == 3));
  std::ifstream jf(js);
  const std::string jtext((std::istreambuf_iterator<char>(jf)), std::istreambuf_iterator<char>());
  REQUIRE(jtext.find("playback rate of 30") != std::string::npos);
  const CsvTable t =
      read_csv(out, {"frame", "t_s", "x_m", "y_m", "phi_deg", "u_px", "v_px", "quality"});
  REQUIRE(t.rows.size() >= 18);
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const double frame = t.rows[i][0], ts = t.rows[i][1];
    REQUIRE_THAT(ts, WithinAbs(cam.t0_s + frame / cam.fps, 1e-12));
  }
  const Track tr = read_track_csv(out);  // drops straight into the campaign readers
  REQUIRE(tr.size() == t.rows.size());
  // ... with the per-frame 1-sigma columns.
  REQUIRE(tr.sigma_along_m.size() == tr.size());
  REQUIRE(tr.sigma_cross_m.size() == tr.size());
  REQUIRE(tr.sigma_phi_rad.size() == tr.size());
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
int run_cmd(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST_CASE("jav_track combined form: release + field video of one throw -> a campaign throw",
          "[tracker][cli][campaign]") {
  // One simulated throw seen by both cameras: the release camera (640 x 512, 500 fps, 60 frames)
  // and the small field camera (480 x 300 at 45 px/m, 60 fps, the first 0.5 s).
  const Rendered rel = render_clip("camp_rel", render::preset_camera("release"),
                                   render::Look::named("textured"), 60, 31, paper_throw());
  const Rendered fld = render_clip("camp_fld", small_field(), render::Look::named("textured"), 30,
                                   32, paper_throw());
  // A campaign folder with the files the tracker does not write (tunnel data, air, the tape).
  const std::string dir = tmp_dir() + "/campaign";
  REQUIRE(run_cmd("mkdir -p " + dir) == 0);
  for (const char* f : {"wind_tunnel.csv", "field_conditions.json"})
    REQUIRE(run_cmd("cp " + test::data_dir() + "/campaign/" + f + " " + dir + "/") == 0);
  std::ofstream(dir + "/throws.csv") << "throw_id,landing_distance_m\n7,25.0\n";
  const std::string js = tmp_dir() + "/camp.json";
  const std::string base =
      std::string(TURBOJAV_JAV_TRACK) + " " + rel.video + " --field " + fld.video;
  const int rc =
      run_cmd(base + " --campaign-dir " + dir + " --throw-id 7 --json > " + js + " 2>/dev/null");
  REQUIRE((rc == 0 || rc == 3));
  const std::string jtext = slurp(js);
  REQUIRE(jtext.find("campaign_files") != std::string::npos);

  // The campaign reader takes the folder as it is (no skipped throw, no gap warning).
  const Campaign c = read_campaign(dir);
  REQUIRE(c.throws.size() == 1);
  REQUIRE(c.throws[0].id == 7);
  for (const auto& w : c.warnings) INFO("campaign warning: " << w);
  REQUIRE(c.warnings.empty());
  const Track& rt = c.throws[0].release_track;
  const Track& ft = c.throws[0].flight_track;
  // The campaign tracks carry the tracker's sigmas as optional columns.
  REQUIRE(rt.sigma_along_m.size() == rt.size());
  REQUIRE(ft.sigma_along_m.size() == ft.size());
  REQUIRE(ft.sigma_phi_rad.size() == ft.size());
  // Every frame with the whole javelin in view is in the campaign tracks (>= 90 %).
  REQUIRE(rt.size() >= static_cast<size_t>(kMinFoundFraction * 55));
  REQUIRE(ft.size() >= static_cast<size_t>(kMinFoundFraction * 25));
  // The tracks agree with the truth within the camera targets (median of the CoM error).
  auto median_com_error_mm = [](const Track& t, const std::string& truth) {
    const CsvTable tr = read_csv(truth, {"t_s", "x_m", "y_m"});
    std::vector<double> err;
    for (size_t i = 0; i < t.size(); ++i)
      for (const auto& row : tr.rows)
        if (std::fabs(row[static_cast<size_t>(tr.column("t_s"))] - t.t_s[i]) <
            1e-6)  // truth: 6 decimals
          err.push_back(1000.0 * std::hypot(t.x_m[i] - row[static_cast<size_t>(tr.column("x_m"))],
                                            t.y_m[i] - row[static_cast<size_t>(tr.column("y_m"))]));
    REQUIRE(err.size() == t.size());  // every sample is at a frame time of the truth
    return quantile(err, 0.5);
  };
  const double rel_med = median_com_error_mm(rt, rel.truth),
               fld_med = median_com_error_mm(ft, fld.truth);
  std::printf(
      "campaign throw: release track %zu samples (median CoM error %.2f mm), flight track %zu "
      "samples (%.2f mm)\n",
      rt.size(), rel_med, ft.size(), fld_med);
  CHECK(rel_med <= kReleaseComMedian_mm);
  CHECK(fld_med <= kFieldComMedian_mm);
  // Release conditions from the campaign's release track, within the throws issue's tolerances.
  const ReleaseEstimate est = estimate_release(rt);
  std::printf("release from the campaign throw: %s\n", est.brief_report().c_str());
  CHECK_THAT(est.release.V0_mps, WithinRel(14.4, 0.005));
  CHECK_THAT(rad_to_deg(est.release.theta0_rad), WithinAbs(37.2, 0.3));
  CHECK_THAT(rad_to_deg(est.release.alpha0_rad()), WithinAbs(13.8, 0.5));
  CHECK_THAT(est.release.phidot0_rad_s, WithinAbs(-5.35, 0.3));
  CHECK_THAT(est.release.y0_m, WithinAbs(2.21, 0.005));
  // The campaign tool reads the throw: jav_sim release DIR (tunnel-reduced table, field air).
  const std::string sj = tmp_dir() + "/camp_release.json";
  REQUIRE(run_cmd(std::string(TURBOJAV_JAV_SIM) + " release " + dir + " --json > " + sj +
                  " 2>/dev/null") == 0);
  REQUIRE(slurp(sj).find("\"throw_id\": 7") != std::string::npos);

  // Bad use: nothing is written. No --throw-id (usage, 2); a field video that is not a video
  // (runtime, 1): neither the release nor the flight file of throw 8 may appear.
  REQUIRE(run_cmd(base + " --campaign-dir " + dir + " > /dev/null 2>&1") == 2);
  const std::string bad = tmp_dir() + "/camp_bad.mp4";
  std::ofstream(bad) << "not a video\n";
  REQUIRE(run_cmd(std::string(TURBOJAV_JAV_TRACK) + " " + rel.video + " --field " + bad +
                  " --field-calib " + fld.calib + " --campaign-dir " + dir +
                  " --throw-id 8 > /dev/null 2>&1") == 1);
  REQUIRE(!std::ifstream(dir + "/tracks/release/throw_08.csv").good());
  REQUIRE(!std::ifstream(dir + "/tracks/flight/throw_08.csv").good());
  // A campaign folder that does not exist: a clear error before any tracking, nothing written.
  REQUIRE(run_cmd(base + " --campaign-dir " + tmp_dir() +
                  "/no/such/dir --throw-id 9 > /dev/null 2>&1") == 1);
}

TEST_CASE("a frame inconsistent with the smooth motion is flagged, not smoothed away",
          "[tracker][render]") {
  // The clean release clip with the javelin displaced by 5 cm along x in one frame only (a
  // glitch no flight makes): the tracker must flag that frame, keep its measured position (it
  // is what the camera saw) and leave its neighbours alone.
  constexpr long kGlitch = 30;
  constexpr double kJump_m = 0.05;
  const render::Camera cam = small_release();
  const double t_glitch = cam.frame_time(kGlitch);
  const render::PoseAt& base = paper_throw();
  const render::PoseAt pose = [base, t_glitch, &cam](double t) {
    render::Pose p = base(t);
    if (std::fabs(t - t_glitch) < 0.5 / cam.fps) p.x_m += kJump_m;  // the whole exposure
    return p;
  };
  const Rendered r = render_clip("glitch", cam, render::Look::named("textured"), 60, 13, pose);
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const Errors e = compare(res, r.truth, true);
  report("render release with a glitch", e);
  const auto& g = res.frames[static_cast<size_t>(kGlitch)];
  REQUIRE(g.quality > 0);
  CHECK(g.inconsistent);
  const CsvTable t = read_csv(r.truth, {"frame", "x_m", "y_m"});
  const auto& row = t.rows[static_cast<size_t>(kGlitch)];
  REQUIRE(static_cast<long>(row[static_cast<size_t>(t.column("frame"))]) == kGlitch);
  const double err_mm = 1000.0 * std::hypot(g.x_m - row[static_cast<size_t>(t.column("x_m"))],
                                            g.y_m - row[static_cast<size_t>(t.column("y_m"))]);
  CHECK(err_mm <= kReleaseComMedian_mm);  // measured as seen, not pulled to the prediction
  long flagged = 0;
  for (const auto& f : res.frames) flagged += f.quality > 0 && f.inconsistent;
  // Besides the glitch, at most its two neighbours (whose prediction it disturbs) and 5 % of
  // the rest may be flagged.
  CHECK(flagged <= 3 + static_cast<long>(0.05 * static_cast<double>(res.frames.size())));
  CHECK(e.com_med_mm <= kReleaseComMedian_mm);
  // The reliable track leaves the flagged frame out.
  const Track tr = res.to_track(r.video, true);
  for (double ts : tr.t_s) REQUIRE(std::fabs(ts - g.t_s) > 1e-9);
}

TEST_CASE("a short release clip (javelin moves about one length) still meets the release targets",
          "[tracker][render]") {
  // 30 frames at 500 fps: the javelin moves ~1.2 of its lengths, so some pixels are covered in
  // every background sample. The tracker fills those from the background around them (and
  // warns) instead of keeping a ghost of the javelin in the median.
  for (const char* name : {"clean", "textured", "harsh"}) {
    const Rendered r = render_clip(std::string("short_") + name, small_release(),
                                   render::Look::named(name), 30, 17, paper_throw());
    const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
    const Errors e = compare(res, r.truth, true);
    report(std::string("render release short ") + name, e);
    INFO("look " << name);
    bool filled = false;
    for (const auto& w : res.warnings) filled = filled || w.find("filled in") != std::string::npos;
    CHECK(filled);
    REQUIRE(e.found >= kMinFoundFraction * e.frames);
    CHECK(e.com_med_mm <= kReleaseComMedian_mm);
    CHECK(e.phi_med_deg <= kReleasePhiMedian_deg);
    CHECK(e.com_p95_mm <= kP95Factor * kReleaseComMedian_mm);
    CHECK(e.phi_p95_deg <= kP95Factor * kReleasePhiMedian_deg);
  }
}

TEST_CASE("release conditions from the sample release video agree with those of its truth track",
          "[tracker][sample]") {
  const std::string base = sample("sample_release");
  const TrackResult res =
      track_video(base + ".mp4", read_calibration_json(base + ".calib.json"), opts());
  const Release got = estimate_release(res.to_track(base + ".mp4", true)).release;
  const Release want = estimate_release(read_track_csv(base + ".truth.csv")).release;
  std::printf(
      "sample release: V0 %.4f (truth track %.4f) m/s, theta0 %.3f (%.3f), alpha0 %.3f (%.3f) deg, "
      "phidot0 %.3f (%.3f) rad/s, y0 %.4f (%.4f) m\n",
      got.V0_mps, want.V0_mps, rad_to_deg(got.theta0_rad), rad_to_deg(want.theta0_rad),
      rad_to_deg(got.alpha0_rad()), rad_to_deg(want.alpha0_rad()), got.phidot0_rad_s,
      want.phidot0_rad_s, got.y0_m, want.y0_m);
  // Tolerances of the throws issue.
  CHECK_THAT(got.V0_mps, WithinRel(want.V0_mps, 0.005));
  CHECK_THAT(rad_to_deg(got.theta0_rad), WithinAbs(rad_to_deg(want.theta0_rad), 0.3));
  CHECK_THAT(rad_to_deg(got.alpha0_rad()), WithinAbs(rad_to_deg(want.alpha0_rad()), 0.5));
  CHECK_THAT(got.phidot0_rad_s, WithinAbs(want.phidot0_rad_s, 0.3));
  CHECK_THAT(got.y0_m, WithinAbs(want.y0_m, 0.005));
}

TEST_CASE("track CSV: optional sigma columns are written, read back and validated",
          "[tracker][unit]") {
  Track t;
  t.source = "sigmas";
  for (int i = 0; i < 6; ++i) {
    t.t_s.push_back(0.002 * i);
    t.x_m.push_back(0.01 * i);
    t.y_m.push_back(2.0 + 0.005 * i);
    t.phi_rad.push_back(deg_to_rad(40.0 - i));
    t.sigma_along_m.push_back(0.001 * (1 + i));
    t.sigma_cross_m.push_back(0.0005);
    t.sigma_phi_rad.push_back(deg_to_rad(0.05 * (1 + i)));
  }
  const std::string p = tmp_dir() + "/sigmas.csv";
  std::ofstream(p) << track_csv(t);
  const Track r = read_track_csv(p);
  REQUIRE(r.size() == t.size());
  REQUIRE(r.sigma_along_m.size() == t.size());
  REQUIRE(r.sigma_cross_m.size() == t.size());
  REQUIRE(r.sigma_phi_rad.size() == t.size());
  constexpr double kRoundTrip = 1e-15;  // full-precision text; degrees and back for phi
  for (size_t i = 0; i < t.size(); ++i) {
    REQUIRE(r.sigma_along_m[i] == t.sigma_along_m[i]);
    REQUIRE(r.sigma_cross_m[i] == t.sigma_cross_m[i]);
    REQUIRE_THAT(r.sigma_phi_rad[i], WithinRel(t.sigma_phi_rad[i], kRoundTrip));
  }
  validate_track(r);
  // Without the columns: empty sigmas, and track_csv writes the four columns only.
  Track plain = t;
  plain.sigma_along_m.clear();
  plain.sigma_cross_m.clear();
  plain.sigma_phi_rad.clear();
  REQUIRE(track_csv(plain).rfind("t_s,x_m,y_m,phi_deg\n", 0) == 0);
  std::ofstream(p) << track_csv(plain);
  REQUIRE(read_track_csv(p).sigma_along_m.empty());
  // A sigma <= 0 is an error naming the column and the line.
  std::ofstream(p) << "t_s,x_m,y_m,phi_deg,sigma_along_m\n0,0,2,40,0.001\n0.002,0.01,2,40,0\n"
                   << "0.004,0.02,2,40,0.001\n0.006,0.03,2,40,0.001\n0.008,0.04,2,40,0.001\n";
  try {
    read_track_csv(p);
    FAIL("a zero sigma was accepted");
  } catch (const DataError& e) {
    const std::string m = e.what();
    CHECK(m.find("sigma_along_m") != std::string::npos);
    CHECK(m.find(":3") != std::string::npos);  // the line of the bad row
  }
  // A sigma vector of another length breaks the invariant.
  Track bad = t;
  bad.sigma_cross_m.pop_back();
  REQUIRE_THROWS_AS(validate_track(bad), DataError);
}

TEST_CASE("calibration JSON with a lens model: undistortion, round trip, errors name the field",
          "[tracker][unit]") {
  render::Camera cam = render::preset_camera("release");
  render::Look look = render::Look::named("barrel");
  const LensDistortion lens = render::lens_for(cam, look);
  REQUIRE(lens.enabled);
  // distort and undistort are inverses over the whole image (OpenCV iterated to 1e-12).
  constexpr double kRoundTrip_px = 1e-6;
  for (double u : {0.0, 200.0, 639.0})
    for (double v : {0.0, 300.0, 511.0}) {
      const auto d = lens.distort(u, v);
      const auto b = lens.undistort(d[0], d[1]);
      REQUIRE_THAT(b[0], WithinAbs(u, kRoundTrip_px));
      REQUIRE_THAT(b[1], WithinAbs(v, kRoundTrip_px));
    }
  // Barrel: a corner moves toward the centre by a few pixels (3 % at the half-width).
  const auto corner = lens.distort(0.0, 0.0);
  REQUIRE(corner[0] > 5.0);
  REQUIRE(corner[1] > 5.0);
  const std::string base = tmp_dir() + "/lens";
  const Rendered r = render_clip("lens_cal", cam, look, 0, 3, paper_throw());
  const Calibration c = read_calibration_json(r.calib);
  REQUIRE(c.lens.enabled);
  constexpr double kMarkerRms_px = 1e-6;  // exact markers through the same lens model
  REQUIRE(c.reprojection_rms_px < kMarkerRms_px);
  // World -> recorded pixel -> world.
  const auto px = c.to_pixel(1.0, 2.5);
  const auto w = c.to_world(px[0], px[1]);
  REQUIRE_THAT(w[0], WithinAbs(1.0, 1e-9));
  REQUIRE_THAT(w[1], WithinAbs(2.5, 1e-9));
  // Bad lens fields: each error names its field.
  const std::string pts =
      R"("fps": 100, "points": [{"pixel": [0, 0], "world": [0, 0]}, {"pixel": [100, 0], "world": [1, 0]},
      {"pixel": [0, 100], "world": [0, 1]}, {"pixel": [100, 100], "world": [1, 1]}])";
  const std::string K = R"("camera_matrix": [[500, 0, 50], [0, 500, 50], [0, 0, 1]])";
  const std::string D = R"("dist_coeffs": [-0.1, 0.01, 0, 0, 0])";
  REQUIRE(msg(write("l_ok.json", "{" + pts + ", " + K + ", " + D + "}")) == "no error");
  REQUIRE(msg(write("l_k.json", "{" + pts + ", " + K + "}")).find("dist_coeffs") !=
          std::string::npos);
  REQUIRE(msg(write("l_d.json", "{" + pts + ", " + D + "}")).find("camera_matrix") !=
          std::string::npos);
  REQUIRE(msg(write("l_d3.json", "{" + pts + ", " + K + R"(, "dist_coeffs": [0.1, 0, 0]})"))
              .find("\"dist_coeffs\"") != std::string::npos);
  REQUIRE(msg(write("l_ds.json", "{" + pts + ", " + K + R"(, "dist_coeffs": [0.1, 0, 0, "x", 0]})"))
              .find("\"dist_coeffs\"[3]") != std::string::npos);
  REQUIRE(msg(write("l_k2.json",
                    "{" + pts + R"(, "camera_matrix": [[500, 0, 50], [0, 500, 50]], )" + D + "}"))
              .find("\"camera_matrix\"") != std::string::npos);
  REQUIRE(msg(write("l_kf.json",
                    "{" + pts + R"(, "camera_matrix": [[-5, 0, 50], [0, 500, 50], [0, 0, 1]], )" +
                        D + "}"))
              .find("fx") != std::string::npos);
  REQUIRE(
      msg(write("l_kn.json",
                "{" + pts + R"(, "camera_matrix": [[500, 0, 1e999], [0, 500, 50], [0, 0, 1]], )" +
                    D + "}"))
          .find("JSON") != std::string::npos);  // 1e999 is not a JSON number nlohmann accepts
}

TEST_CASE("a release clip through a barrel lens meets the release targets with its calibration",
          "[tracker][render]") {
  // 3 % barrel distortion at the half-width (about 10 px at the image edge) with the lens
  // written to the calibration; the same clip tracked with the lens fields removed is worse.
  const Rendered r = render_clip("rel_barrel", small_release(),
                                 render::Look::named("textured+barrel"), 60, 41, paper_throw());
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const Errors e = compare(res, r.truth, true);
  report("render release textured+barrel", e);
  REQUIRE(e.found >= kMinFoundFraction * e.frames);
  CHECK(e.com_med_mm <= kReleaseComMedian_mm);
  CHECK(e.phi_med_deg <= kReleasePhiMedian_deg);
  CHECK(e.com_p95_mm <= kP95Factor * kReleaseComMedian_mm);
  // Without the lens model the homography alone is off by millimetres at the image edges.
  std::ifstream in(r.calib);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json j = nlohmann::json::parse(text);
  j.erase("camera_matrix");
  j.erase("dist_coeffs");
  const std::string plain = tmp_dir() + "/rel_barrel_nolens.calib.json";
  std::ofstream(plain) << j.dump(1);
  const Errors e0 =
      compare(track_video(r.video, read_calibration_json(plain), opts()), r.truth, true);
  report("  ... without the lens model", e0);
  CHECK(e0.com_med_mm > e.com_med_mm);
}

TEST_CASE("new looks (tree line, Bayer sensor) meet the camera targets; sigmas are calibrated",
          "[tracker][render]") {
  // The looks the tests use: treeline and bayer (each camera). The others (dusk, bright, glare,
  // combinations, other seeds) are held out for the README's measurements.
  std::vector<double> za, zc, zp;
  struct Clip {
    const char* look;
    bool field;
  };
  for (const Clip c : {Clip{"treeline", false}, Clip{"bayer", false}, Clip{"treeline", true},
                       Clip{"bayer", true}}) {
    const Rendered r = render_clip(
        std::string(c.field ? "fld_" : "rel_") + c.look, c.field ? small_field() : small_release(),
        render::Look::named(c.look), c.field ? 30 : 60, 23, paper_throw());
    const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
    const Errors e = compare(res, r.truth, true);
    report(std::string(c.field ? "render field " : "render release ") + c.look, e);
    INFO("look " << c.look << (c.field ? " field" : " release"));
    const double med = c.field ? kFieldComMedian_mm : kReleaseComMedian_mm,
                 phi = c.field ? kFieldPhiMedian_deg : kReleasePhiMedian_deg;
    REQUIRE(e.found >= kMinFoundFraction * e.frames);
    CHECK(e.com_med_mm <= med);
    CHECK(e.phi_med_deg <= phi);
    // The issue's along-axis bound on the mean (release 5 mm, field 15 mm).
    CHECK(std::fabs(e.along_mean_mm) <= (c.field ? 15.0 : 5.0));
    // The release tree line clip's first frames, where the fins are lost in front of the trees,
    // used to be a known miss (p95 21 mm: the tapered tip taken for the sharp end and moved in);
    // with the blur width capped by the neighbours' it is 3.1 mm and asserted like the others.
    CHECK(e.com_p95_mm <= kP95Factor * med);
    CHECK(e.phi_p95_deg <= kP95Factor * phi);
    za.insert(za.end(), e.z_along.begin(), e.z_along.end());
    zc.insert(zc.end(), e.z_cross.begin(), e.z_cross.end());
    zp.insert(zp.end(), e.z_phi.begin(), e.z_phi.end());
  }
  // Pooled error / sigma: the sigmas are not overconfident (rms <= the issue's 1.5; measured
  // 0.45 / 1.19 / 0.62 with the tree line release clip pooled). On these test looks they are
  // cautious; the issue's band [0.7, 1.5] is measured on held-out looks in the README.
  constexpr double kZRmsMax = 1.5;
  std::printf(
      "sigma calibration (pooled): rms z along %.2f, cross %.2f, phi %.2f over %zu frames\n",
      rms(za), rms(zc), rms(zp), za.size());
  REQUIRE(!za.empty());
  CHECK(rms(za) <= kZRmsMax);
  CHECK(rms(zc) <= kZRmsMax);
  CHECK(rms(zp) <= kZRmsMax);
}

TEST_CASE(
    "a look combination no other test uses (bright sky + sun glare, seed 31) meets #15's "
    "release targets, along-axis mean included, with sigmas that are not overconfident",
    "[tracker][render]") {
  // The issue's "Done when" for the release camera, not the looser 4 x p95 of the other
  // render tests: CoM median <= 3 mm, p95 <= 8 mm, phi median <= 0.5 deg, |along-axis mean| <=
  // 5 mm, coverage >= 95 % of the frames in view; rms of error / sigma <= 1.5 along, across and
  // in attitude. The bright look is where the tip used to be found inside (along-axis mean
  // -6.9 mm before #15); measured 0.63 mm median, 1.36 mm p95, +0.14 mm along, z rms 0.51 /
  // 0.26 / 0.13.
  constexpr double kIssueReleaseP95_mm = 8.0, kIssueAlongMean_mm = 5.0, kIssueCoverage = 0.95;
  constexpr double kZRmsMax = 1.5;
  const Rendered r = render_clip("rel_bright_glare", small_release(),
                                 render::Look::named("bright+glare"), 60, 31, paper_throw());
  const TrackResult res = track_video(r.video, read_calibration_json(r.calib), opts());
  const Errors e = compare(res, r.truth, true);
  report("render release bright+glare", e);
  REQUIRE(e.found >= kIssueCoverage * e.frames);
  CHECK(e.com_med_mm <= kReleaseComMedian_mm);
  CHECK(e.com_p95_mm <= kIssueReleaseP95_mm);
  CHECK(e.phi_med_deg <= kReleasePhiMedian_deg);
  CHECK(std::fabs(e.along_mean_mm) <= kIssueAlongMean_mm);
  CHECK(rms(e.z_along) <= kZRmsMax);
  CHECK(rms(e.z_cross) <= kZRmsMax);
  CHECK(rms(e.z_phi) <= kZRmsMax);
}

namespace {

// A synthetic along-axis profile of the turbo-jav outline, blurred by a box of blur_px and a
// box of psf_px, integrated numerically on a fine grid (not through the fit's closed form), with
// noise drawn per pixel and interpolated linearly to the half-pixel samples (the correlation of
// the tracker's bilinear strip). Tip at s_tip_px, toward +s when tip_high. The fins' flare (their
// width beyond the tube's) has fin_rel times the body's contrast (another javelin's fins have
// their own colour).
struct SyntheticProfile {
  double s_tip_px, len_px, blur_px, psf_px, amp_tip, amp_body, offset, noise_sd;
  bool tip_high;
  double fin_rel = 1.0;
};
std::vector<double> synthetic_profile(const SyntheticProfile& sp,
                                      const track_detail::JavelinOutline& ol, long n,
                                      uint64_t seed) {
  const double k = sp.len_px / ol.length_m, sg = sp.tip_high ? 1.0 : -1.0;
  auto width = [&](double a, bool tip) {
    const double R = ol.tube_half_width_m, c = ol.tip_length_m;
    if (a < 0 || a > ol.length_m) return 0.0;
    if (a < c) return tip ? 2 * R * (1 - (1 - a / c) * (1 - a / c)) : 0.0;
    if (tip) return 0.0;
    if (a < ol.fin_root_m) return 2 * R;
    return 2 * (R + sp.fin_rel * (ol.fin_half_span_m - R) * (a - ol.fin_root_m) /
                        (ol.length_m - ol.fin_root_m));
  };
  constexpr int kB = 240, kP = 24;  // sub-samples of the blur and of the point spread
  std::vector<double> p(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i) {
    const double s = 0.5 * static_cast<double>(i);
    double acc = 0;
    for (int b = 0; b < kB; ++b)
      for (int q = 0; q < kP; ++q) {
        const double u =
            s + sp.blur_px * ((b + 0.5) / kB - 0.5) + sp.psf_px * ((q + 0.5) / kP - 0.5);
        const double a = (sp.s_tip_px - u) * sg / k;
        acc += sp.amp_tip * width(a, true) + sp.amp_body * width(a, false);
      }
    p[static_cast<size_t>(i)] = sp.offset + acc / (kB * kP);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0.0, sp.noise_sd);
  std::vector<double> px(static_cast<size_t>(n / 2 + 2));
  for (double& v : px) v = N(rng);
  for (long i = 0; i < n; ++i) {
    const long j = i / 2;
    p[static_cast<size_t>(i)] +=
        (i % 2 == 0) ? px[static_cast<size_t>(j)]
                     : 0.5 * (px[static_cast<size_t>(j)] + px[static_cast<size_t>(j + 1)]);
  }
  return p;
}

}  // namespace

TEST_CASE("silhouette fit: both ends and the blur of a synthetic blurred profile are recovered",
          "[tracker][unit]") {
  using track_detail::JavelinOutline;
  const JavelinOutline ol = JavelinOutline::turbo_jav(default_javelin());
  const double com = default_javelin().com_from_tip_m;
  // Three cases: the field camera with heavy blur (31 px javelin smeared over 9 px, the dusk
  // look's exposure), the release camera (150 px, 1 px of blur, tip toward -s), and a field
  // javelin whose fins have a fifth of the body's contrast and whose tip is the body's colour
  // (sharp, 0.5 px of blur): with one contrast for the tube and the fins the fit took the
  // missing flare for blur (alt_render field tree line seed 71: 15-22 px fitted, < 0.3 px true).
  struct Case {
    const char* name;
    SyntheticProfile sp;
    long n;
  };
  const Case cases[] = {
      {"field, heavy blur", {60.3, 31.2, 9.0, 1.5, 900.0, 2600.0, 0.4, 5.0, true}, 200},
      {"release, sharp", {40.7, 150.0, 1.0, 1.5, 4000.0, 9000.0, -0.3, 3.0, false}, 480},
      {"field, faint fins", {58.9, 33.0, 0.5, 1.5, 2600.0, 2600.0, 0.2, 5.0, false, 0.2}, 200}};
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const double sg = c.sp.tip_high ? 1.0 : -1.0;
    const double tail_true = c.sp.s_tip_px - sg * c.sp.len_px;
    auto input = [&](const std::vector<double>& prof) {
      track_detail::SilhouetteFitInput in;
      in.profile = prof;
      in.valid.assign(prof.size(), 1);
      in.s0_px = 0;
      in.step_px = 0.5;
      in.tip_at_high_s = c.sp.tip_high;
      in.s_tip0_px = c.sp.s_tip_px + 1.5 * sg;  // start 1.5 px off, as a blurred flank puts it
      in.blur0_px = 0.5 * c.sp.blur_px + 0.5;
      in.length_prior_px = c.sp.len_px;
      in.sigma_length_px = 0.01 * c.sp.len_px + 0.2;
      in.psf_px = c.sp.psf_px;
      in.window_margin_px = in.blur0_px + 0.1 * c.sp.len_px + 4.0;
      return in;
    };
    // Noise-free: the closed form against the numerical integration.
    {
      SyntheticProfile sp = c.sp;
      sp.noise_sd = 0;
      const auto f =
          track_detail::fit_silhouette(input(synthetic_profile(sp, ol, c.n, 1)), ol, com);
      REQUIRE(f.ok);
      constexpr double kExactTol_px = 0.02;  // numerical integration error of the synthetic side
      CHECK_THAT(f.s_tip_px, Catch::Matchers::WithinAbs(c.sp.s_tip_px, kExactTol_px));
      CHECK_THAT(f.s_tip_px - sg * f.length_px,
                 Catch::Matchers::WithinAbs(tail_true, kExactTol_px));
      CHECK_THAT(f.blur_px, Catch::Matchers::WithinAbs(c.sp.blur_px, 0.05));
    }
    // With noise, 60 draws: unbiased ends within 0.1 px on average, and the curvature's sd of
    // the centre of mass calibrated: rms of error / sd in [0.7, 1.5] (the issue's band).
    constexpr int kDraws = 60;
    constexpr double kBiasTol_px = 0.1;
    double sum_tip = 0, sum_tail = 0;
    std::vector<double> z;
    for (int d = 0; d < kDraws; ++d) {
      const auto f = track_detail::fit_silhouette(
          input(synthetic_profile(c.sp, ol, c.n, 100 + static_cast<uint64_t>(d))), ol, com);
      REQUIRE(f.ok);
      sum_tip += f.s_tip_px - c.sp.s_tip_px;
      sum_tail += f.s_tip_px - sg * f.length_px - tail_true;
      const double com_fit = f.s_tip_px - sg * com / ol.length_m * f.length_px,
                   com_true = c.sp.s_tip_px - sg * com / ol.length_m * c.sp.len_px;
      z.push_back((com_fit - com_true) / f.sd_com_px);
    }
    std::printf("silhouette fit %-18s mean tip error %+.3f px, tail %+.3f px, z rms %.2f\n", c.name,
                sum_tip / kDraws, sum_tail / kDraws, rms(z));
    CHECK(std::fabs(sum_tip / kDraws) <= kBiasTol_px);
    CHECK(std::fabs(sum_tail / kDraws) <= kBiasTol_px);
    CHECK(rms(z) >= 0.7);
    CHECK(rms(z) <= 1.5);
  }
}

TEST_CASE("run check: a run of 5 frames off in attitude and across the axis is flagged",
          "[tracker][unit]") {
  // A smooth synthetic release track (500 fps, 60 frames, ballistic CoM, phi rate -5 rad/s) with
  // position noise 0.1 mm and attitude noise 0.02 deg; frames 20-24 turned by 1 deg and moved
  // 1.7 mm across the axis (release tree line seed 31, frames 9-13). Flagged: exactly those 5.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  TrackResult res;
  constexpr long kFrames = 60, kRun0 = 20, kRun1 = 24;
  for (long i = 0; i < kFrames; ++i) {
    TrackedFrame f;
    f.frame = i;
    f.t_s = 0.001 + i / 500.0;
    const double t = f.t_s;
    f.phi_rad = deg_to_rad(51.0) - 5.0 * t + deg_to_rad(0.02) * N(rng);
    f.x_m = 11.5 * t + 1e-4 * N(rng);
    f.y_m = 2.2 + 8.7 * t - 4.905 * t * t + 1e-4 * N(rng);
    if (i >= kRun0 && i <= kRun1) {
      f.phi_rad += deg_to_rad(1.0);
      f.x_m += -1.7e-3 * std::sin(f.phi_rad);
      f.y_m += 1.7e-3 * std::cos(f.phi_rad);
    }
    f.quality = 1.0;
    res.frames.push_back(f);
  }
  const auto rc = track_detail::flag_runs(res, nullptr);
  long n_flagged = 0;
  for (long i = 0; i < kFrames; ++i) {
    CAPTURE(i);
    const bool in_run = i >= kRun0 && i <= kRun1;
    CHECK(res.frames[static_cast<size_t>(i)].inconsistent == in_run);
    n_flagged += res.frames[static_cast<size_t>(i)].inconsistent;
  }
  CHECK(n_flagged == kRun1 - kRun0 + 1);
  CHECK(rc.n_flagged == kRun1 - kRun0 + 1);
}

TEST_CASE("static candidates are dropped before linking, a moving javelin is kept",
          "[tracker][unit]") {
  // Synthetic candidates in the world at the field (60 frames/s) and release (500 frames/s)
  // rates: a pole-like one at the same place in every frame, one that is there only in frames
  // 10-20 (a key-frame block pattern), and the javelin flying at 12 m/s (the slowest release
  // speed of the campaign's throws is above that; the filter assumes >= 5 m/s). The candidate
  // that stays in every frame goes wherever it has a match 0.045 s before and after (or on the
  // one side that exists), the brief one only inside its run, the javelin never.
  for (const double fps : {60.0, 500.0}) {
    CAPTURE(fps);
    Calibration cal;
    cal.fps = fps;
    constexpr long kFrames = 60;
    std::vector<track_detail::FrameData> fr(kFrames);
    for (long k = 0; k < kFrames; ++k) {
      auto add = [&](double x, double y, double score) {
        track_detail::Candidate c;
        c.c_w = {x, y};
        c.score = score;
        fr[static_cast<size_t>(k)].cands.push_back(c);
      };
      add(5.0, 2.0, 20.0);                                        // static, every frame
      if (k >= 10 && k <= 20) add(8.0, 1.0, 15.0);                // static within frames 10-20
      add(0.5 + 12.0 * static_cast<double>(k) / fps, 2.5, 10.0);  // the javelin
    }
    const long m = std::max(2L, static_cast<long>(std::ceil(0.045 * fps)));
    const long dropped = track_detail::drop_static_candidates(fr, cal, 0.696);
    long expect = kFrames;  // the pole: every frame has a match on its existing sides
    for (long k = 10; k <= 20; ++k) {
      const bool before = k - m >= 10, after = k + m <= 20;
      const bool sides_ok = (k - m < 0 || before) && (k + m >= kFrames || after);
      expect += sides_ok ? 1 : 0;
    }
    CHECK(dropped == expect);
    for (long k = 0; k < kFrames; ++k) {
      CAPTURE(k);
      bool javelin = false, pole = false;
      for (const auto& c : fr[static_cast<size_t>(k)].cands) {
        javelin = javelin || std::fabs(c.c_w.y - 2.5) < 1e-12;
        pole = pole || std::fabs(c.c_w.x - 5.0) < 1e-12;
      }
      CHECK(javelin);
      CHECK_FALSE(pole);
    }
  }
}

TEST_CASE("sigmas: a frame's measured systematic parts replace the floors only where larger",
          "[tracker][unit]") {
  // assign_sigmas() adds the systematic part in quadrature to the random part (the scatter
  // about the neighbours' quadratic, the same for both runs below, as are the outlier terms),
  // at the frame's own image scale m = L / (its length in pixels): for a frame whose measured
  // part S exceeds the floor F, sigma^2 - sigma_floor^2 = (S^2 - F^2) m^2 exactly; a measured
  // part below the floor, NaN or absent (no entry) leaves the floor.
  // Floors 0.15 / 0.05 / 0.2 px (along / across / attitude over the length).
  constexpr double kFloorAlong_px = 0.15, kFloorCross_px = 0.05, kFloorPhi_px = 0.2;
  constexpr double kRelTol = 1e-9;  // the same arithmetic twice, up to rounding
  const Calibration cal = test::sample_release_calibration();
  constexpr double L = 0.696;
  TrackResult floors = test::synthetic_release_track(cal, 11);
  TrackResult measured = floors;
  constexpr long kBig = 30, kSmall = 31, kNan = 32;
  std::vector<track_detail::SystematicPx> sys(40);  // frames 40-59: no entry
  sys[kBig] = {1.0, 0.4, 0.8};
  sys[kSmall] = {0.1, 0.01, 0.1};
  sys[kNan] = {std::nan(""), std::nan(""), std::nan("")};
  const track_detail::RunCheck none;
  track_detail::assign_sigmas(floors, cal, L, 0.0, none);
  track_detail::assign_sigmas(measured, cal, L, 0.0, none, sys);
  for (long i = 0; i < 60; ++i) {
    CAPTURE(i);
    const TrackedFrame &a = floors.frames[static_cast<size_t>(i)],
                       &b = measured.frames[static_cast<size_t>(i)];
    REQUIRE(std::isfinite(b.sigma_along_m));
    REQUIRE(std::isfinite(b.sigma_cross_m));
    REQUIRE(std::isfinite(b.sigma_phi_rad));
    if (i != kBig) {
      CHECK_THAT(b.sigma_along_m, WithinRel(a.sigma_along_m, kRelTol));
      CHECK_THAT(b.sigma_cross_m, WithinRel(a.sigma_cross_m, kRelTol));
      CHECK_THAT(b.sigma_phi_rad, WithinRel(a.sigma_phi_rad, kRelTol));
      continue;
    }
    const track_detail::Vec2 p{b.x_m, b.y_m}, e{std::cos(b.phi_rad), std::sin(b.phi_rad)};
    const double l_px = track_detail::norm(track_detail::to_pixel(cal, p + (0.5 * L) * e) -
                                           track_detail::to_pixel(cal, p - (0.5 * L) * e));
    const double m = L / l_px;
    auto diff = [](double s1, double s0) { return s1 * s1 - s0 * s0; };
    CHECK_THAT(diff(b.sigma_along_m, a.sigma_along_m),
               WithinRel((1.0 - kFloorAlong_px * kFloorAlong_px) * m * m, kRelTol));
    CHECK_THAT(diff(b.sigma_cross_m, a.sigma_cross_m),
               WithinRel((0.16 - kFloorCross_px * kFloorCross_px) * m * m, kRelTol));
    CHECK_THAT(diff(b.sigma_phi_rad, a.sigma_phi_rad),
               WithinRel((0.64 - kFloorPhi_px * kFloorPhi_px) / (l_px * l_px), kRelTol));
  }
}

TEST_CASE("refit ends: an end whose edge runs off the image is cut, the other end fitted",
          "[tracker][unit]") {
  // One release-scale frame (the sample release calibration, ~150 px javelin along +x, tip at
  // +s, 1 px of blur) through refit_ends(): with every sample in view both fitted ends are within
  // kTol_px of the truth and neither is cut; with the samples up to 1 px inside the tail's edge
  // outside the image (the javelin entering at the border) the tail is cut, i.e. not measured,
  // and the tip is still fitted within kTol_px (session 8: such a tail was fitted 5-7 px outside
  // the image, the centre 21-30 mm off).
  using track_detail::Vec2;
  constexpr double kTol_px = 0.15, kTail_s = 20.0;
  const Calibration cal = read_calibration_json(sample("sample_release.calib.json"));
  const JavelinModel jm = default_javelin();
  const track_detail::JavelinOutline ol = track_detail::JavelinOutline::turbo_jav(jm);
  const Vec2 origin{100.0, 256.0}, d{1.0, 0.0};
  const Vec2 tail_px = origin + kTail_s * d;
  const Vec2 tail_w = track_detail::to_world(cal, tail_px);
  const Vec2 e_w = track_detail::to_world(cal, tail_px + 10.0 * d) - tail_w;
  const double len_px =
      norm(track_detail::to_pixel(cal, tail_w + (jm.length_m / norm(e_w)) * e_w) - tail_px);
  const double s_tip = kTail_s + len_px;
  SyntheticProfile sp{s_tip, len_px, 1.0, 1.5, 4000.0, 9000.0, 0.0, 3.0, true};
  const long n = static_cast<long>(2 * (s_tip + 20));
  const std::vector<double> prof = synthetic_profile(sp, ol, n, 5);
  for (const bool border : {false, true}) {
    CAPTURE(border);
    track_detail::Raw r;
    r.ok = true;
    auto& m = r.m;
    m.profile = prof;
    m.prof_valid.assign(prof.size(), 1);
    if (border)
      for (long i = 0; i < n; ++i)
        if (0.5 * static_cast<double>(i) < kTail_s + 1.0) m.prof_valid[static_cast<size_t>(i)] = 0;
    m.prof_s0 = 0;
    m.prof_origin = origin;
    m.d_px = d;
    m.end_a = origin + (kTail_s + 1.0) * d;  // flank ends, 1 px inside each
    m.end_b = origin + (s_tip - 1.0) * d;
    m.flank_a_px = m.flank_b_px = 2.5;
    m.snr = 50;
    r.wa = track_detail::to_world(cal, m.end_a);
    r.wb = track_detail::to_world(cal, m.end_b);
    std::vector<track_detail::Raw> raw{r};
    track_detail::refit_ends(raw, cal, jm);
    REQUIRE(raw[0].ok);
    CHECK(raw[0].m.cut_a == border);
    CHECK_FALSE(raw[0].m.cut_b);
    CHECK(raw[0].m.fitted);
    CHECK_THAT(raw[0].m.end_b.x, Catch::Matchers::WithinAbs(origin.x + s_tip, kTol_px));
    if (!border)
      CHECK_THAT(raw[0].m.end_a.x, Catch::Matchers::WithinAbs(origin.x + kTail_s, kTol_px));
  }
}

TEST_CASE("guided search: a frame only it found is kept where the silhouette fit confirms it",
          "[tracker][unit]") {
  // Four measured frames: found by the full search (fitted or not), found only by the guided
  // search and fitted, found only by it and not fitted. Only the last is dropped.
  std::vector<track_detail::Raw> raw(4);
  for (auto& r : raw) r.ok = true;
  raw[0].m.fitted = true;
  raw[2].guided = raw[2].m.fitted = true;
  raw[3].guided = true;
  CHECK(track_detail::drop_unconfirmed(raw) == 1);
  CHECK(raw[0].ok);
  CHECK(raw[1].ok);
  CHECK(raw[2].ok);
  CHECK_FALSE(raw[3].ok);
}

// jav_render: synthetic two-camera footage of a turbo-jav flight, with its calibration and truth,
// to test jav_track (see src/tracker/footage_render.hpp for what is drawn).
#include <cmath>
#include <iostream>

#include "cli.hpp"
#include "footage_render.hpp"
#include "turbojav/io.hpp"
#include "turbojav/track.hpp"

using namespace turbojav;
using namespace turbojav::cli;

static std::string stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  return dot != std::string::npos && (slash == std::string::npos || dot > slash)
             ? path.substr(0, dot)
             : path;
}

static int run(int argc, char** argv) {
  ArgParser p(
      "jav_render",
      "Render a video of the turbo-jav along a simulated trajectory (or a track CSV) as seen\n"
      "by the release or field camera, and write VIDEO, VIDEO-stem.calib.json and\n"
      "VIDEO-stem.truth.csv (t_s,x_m,y_m,phi_deg,u_px,v_px,frame,in_view at mid-exposure).");
  p.positional("VIDEO", "output video (.mp4, mp4v codec)")
      .option("camera", "release|field", "camera preset", "release")
      .option("scale", "S", "resolution scale of the preset (0.5 = half width and height)", "1")
      .option("look", "NAME",
              "clean|textured|lowcontrast|distractors|harsh|dusk|bayer|treeline|bright|\n"
              "glare|barrel, combined with '+' (e.g. dusk+bayer)",
              "clean")
      .option("frames", "N", "number of frames (default: 60 release; whole flight field)")
      .option("fps", "HZ", "capture rate (default: the preset's)")
      .option("container-fps", "HZ", "playback rate stored in the file (default: capture rate)")
      .option("t0", "S", "time since release of frame 0's mid-exposure (default: the preset's)")
      .option("exposure", "S", "exposure time (motion blur) [s] (default: the look's)")
      .option("noise", "SIGMA", "sensor noise per channel [grey levels] (default: the look's)")
      .option("jpeg", "Q", "JPEG quality of each frame, 0 = none (default: the look's)")
      .option("distractors", "N", "number of birds/leaves (default: the look's)")
      .option("roll", "DEG", "camera roll [deg] (default: the preset's)")
      .option("barrel", "F",
              "barrel distortion: radial shrink at the half-width, e.g. 0.03 (default: the look's)")
      .option("seed", "N", "random seed", "1")
      .option("V0", "M/S", "release speed [m/s]", "14.4")
      .option("theta0", "DEG", "release flight-path angle [deg]", "37.2")
      .option("alpha0", "DEG", "release angle of attack [deg]", "13.8")
      .option("phidot0", "RAD/S", "release pitch rate [rad/s]", "-5.35")
      .option("y0", "M", "release height of the centre of mass [m]", "2.21")
      .option("track", "CSV", "draw this track (t_s,x_m,y_m,phi_deg) instead of a simulation")
      .flag("no-javelin", "draw the background and distractors only");
  p.epilog(
      "Example:\n  jav_render /tmp/r.mp4 --camera release --look harsh --seed 3\n"
      "  jav_track /tmp/r.mp4 --out /tmp/r.track.csv");
  if (!p.parse(argc, argv)) return 0;
  render::Camera cam = render::preset_camera(p.get("camera"), p.number("scale"));
  render::Look look = render::Look::named(p.get("look"));
  if (p.given("fps")) cam.fps = p.number("fps");
  if (!(cam.fps > 0)) throw UsageError("--fps must be > 0");
  if (p.given("t0")) cam.t0_s = p.number("t0");
  if (p.given("roll")) cam.roll_deg = p.number("roll");
  if (p.given("exposure")) {
    look.exposure_s = p.number("exposure");
    look.exposure_frames = 0;
  }
  if (p.given("barrel")) look.barrel = p.number("barrel");
  if (!(look.barrel >= 0 && look.barrel < 0.2)) throw UsageError("--barrel must be in [0, 0.2)");
  if (p.given("noise")) look.noise_sigma = p.number("noise");
  if (p.given("jpeg")) look.jpeg_quality = static_cast<int>(p.integer("jpeg"));
  if (p.given("distractors")) look.distractors = static_cast<int>(p.integer("distractors"));
  if (look.exposure_frames > 0) look.exposure_s = look.exposure_frames / cam.fps;
  if (look.exposure_s < 0 || look.exposure_s > 1.0 / cam.fps)
    throw UsageError("--exposure must be between 0 and one frame period");
  render::RenderOptions ro;
  ro.javelin = default_javelin();
  ro.seed = static_cast<uint64_t>(p.integer("seed"));
  ro.with_javelin = !p.flag_set("no-javelin");
  if (p.given("container-fps")) ro.container_fps = p.number("container-fps");
  render::PoseAt pose;
  double flight_s = 0;
  if (p.given("track")) {
    const Track t = read_track_csv(p.get("track"));
    pose = render::pose_from_track(t);
    flight_s = t.t_s.back();
  } else {
    pose = render::pose_from_simulation(p.number("V0"), p.number("theta0"), p.number("alpha0"),
                                        p.number("phidot0"), p.number("y0"));
    // Whole flight for the field camera: until the centre of mass is 0.3 m above the ground.
    for (double t = 0; t < 30; t += 0.005) {
      flight_s = t;
      if (t > 0.1 && pose(t).y_m < 0.3) break;
    }
  }
  if (p.given("frames")) {
    ro.n_frames = p.integer("frames");
    if (ro.n_frames < 0) throw UsageError("--frames must be >= 0");
  } else {
    ro.n_frames = cam.name == "field" ? static_cast<long>((flight_s - cam.t0_s) * cam.fps) + 1 : 60;
  }
  const std::string video = p.arg(0), base = stem(video);
  render::render_footage(cam, look, pose, ro, video, base + ".calib.json", base + ".truth.csv");
  std::cerr << "wrote " << video << " (" << ro.n_frames << " frames, " << cam.width_px << " x "
            << cam.height_px << " px, " << cam.fps << " fps, look " << look.name << "), " << base
            << ".calib.json" << (ro.with_javelin ? ", " + base + ".truth.csv" : "") << "\n";
  return 0;
}

int main(int argc, char** argv) {
  return guarded([&] { return run(argc, argv); });
}

// Footage renderer: see footage_render.hpp.
#include "footage_render.hpp"

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "javelin_outline.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::render {
namespace {

Eigen::Matrix3d rot_x(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
Eigen::Matrix3d rot_y(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
Eigen::Matrix3d rot_z(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

// Smooth random field in [-1, 1]-ish of the given size, from a coarse grid of `cell` pixels.
cv::Mat smooth_noise(cv::Size size, double cell, std::mt19937_64& rng) {
  std::normal_distribution<float> nd(0.f, 1.f);
  const int gw = std::max(2, static_cast<int>(size.width / cell) + 2),
            gh = std::max(2, static_cast<int>(size.height / cell) + 2);
  cv::Mat g(gh, gw, CV_32F);
  for (int r = 0; r < gh; ++r)
    for (int c = 0; c < gw; ++c) g.at<float>(r, c) = nd(rng);
  cv::Mat out;
  cv::resize(g, out, size, 0, 0, cv::INTER_CUBIC);
  return out;
}

// Outline of the side view in body coordinates (a = distance from the tip toward the tail,
// r = lateral offset), split in the tip part and the body+fins part.
struct Outline {
  std::vector<std::array<double, 2>> tip, body;
};
// The geometry is the one the tracker's silhouette fit uses (javelin_outline.hpp).
Outline outline(const JavelinModel& jm, double fin_span_m) {
  const track_detail::JavelinOutline jo = track_detail::JavelinOutline::turbo_jav(jm, fin_span_m);
  const double L = jo.length_m, R = jo.tube_half_width_m;
  const double c = jo.tip_length_m;  // tip length
  const double fin_root = jo.fin_root_m, fin_half = jo.fin_half_span_m;
  Outline o;
  constexpr int kN = 12;
  // Tip (ogive): r = R (1 - (1 - a/c)^2), closed along a = c.
  for (int i = 0; i <= kN; ++i) {
    const double a = c * i / kN;
    o.tip.push_back({a, R * (1 - std::pow(1 - a / c, 2))});
  }
  for (int i = kN; i >= 0; --i) {
    const double a = c * i / kN;
    o.tip.push_back({a, -R * (1 - std::pow(1 - a / c, 2))});
  }
  // Body tube with the two fins flaring to the trailing edge at a = L.
  o.body = {{c, R}, {fin_root, R}, {L, fin_half}, {L, -fin_half}, {fin_root, -R}, {c, -R}};
  return o;
}

}  // namespace

Homography Camera::homography() const {
  // Camera at C = (cx, cy, -D) looking along +z at the plane z = 0, image v down (world y up).
  const double f = px_per_m * distance_m;
  Eigen::Matrix3d K;
  K << f, 0, 0.5 * (width_px - 1), 0, f, 0.5 * (height_px - 1), 0, 0, 1;
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, 1).asDiagonal();
  const Eigen::Matrix3d R = rot_z(deg_to_rad(roll_deg)) * rot_x(deg_to_rad(pitch_deg)) *
                            rot_y(deg_to_rad(yaw_deg)) * flip;
  const Eigen::Vector3d C(centre_x_m, centre_y_m, -distance_m);
  Eigen::Matrix3d M;
  M.col(0) = R * Eigen::Vector3d(1, 0, 0);
  M.col(1) = R * Eigen::Vector3d(0, 1, 0);
  M.col(2) = -R * C;
  Eigen::Matrix3d H = K * M;
  H /= H(2, 2);
  std::array<double, 9> h;
  for (int i = 0; i < 9; ++i) h[static_cast<size_t>(i)] = H(i / 3, i % 3);
  return Homography(h);
}

namespace {

void set3(double* dst, std::initializer_list<double> v) { std::copy(v.begin(), v.end(), dst); }

// Apply one named look to l (the first name of a combination starts from the defaults).
bool apply_look(const std::string& name, Look& l) {
  if (name == "clean") {
    l.noise_sigma = 1.5;
  } else if (name == "textured") {
    l.cloud_amp = 18;
    l.clutter_amp = 35;
    l.noise_sigma = 3;
    l.jpeg_quality = 80;
  } else if (name == "lowcontrast") {  // grey javelin on a grey sky
    set3(l.sky_top, {170, 170, 168});
    set3(l.sky_bottom, {182, 182, 180});
    set3(l.body, {128, 128, 130});
    set3(l.tip, {120, 128, 150});
    l.cloud_amp = 8;
    l.noise_sigma = 4;
    l.jpeg_quality = 75;
  } else if (name == "distractors") {
    l.distractors = 8;
    l.cloud_amp = 10;
    l.noise_sigma = 3;
  } else if (name == "harsh") {  // everything at once, long exposure
    l.cloud_amp = 15;
    l.clutter_amp = 25;
    l.noise_sigma = 5;
    l.jpeg_quality = 65;
    l.distractors = 6;
    l.exposure_s = 0.002;
    set3(l.body, {70, 60, 60});
  } else if (name == "dusk") {  // low light: dark sky, long exposure (heavy blur), high gain noise
    set3(l.sky_top, {62, 50, 48});
    set3(l.sky_bottom, {88, 80, 86});
    set3(l.ground, {22, 40, 26});
    set3(l.body, {22, 18, 18});
    set3(l.tip, {26, 26, 70});
    l.cloud_amp = 5;
    l.noise_sigma = 6;
    l.jpeg_quality = 70;
    l.exposure_frames = 0.9;
  } else if (name == "bayer") {  // raw Bayer sensor, demosaiced
    l.bayer = true;
    l.noise_sigma = std::max(l.noise_sigma, 3.0);
  } else if (name == "treeline") {  // a tree line the javelin flies across
    l.treeline_v = 0.45;
    l.cloud_amp = std::max(l.cloud_amp, 10.0);
    l.noise_sigma = std::max(l.noise_sigma, 3.0);
  } else if (name == "bright") {  // overexposed sky, brighter than the (light) tip
    set3(l.sky_top, {246, 240, 236});
    set3(l.sky_bottom, {252, 250, 248});
    set3(l.body, {96, 88, 88});
    set3(l.tip, {175, 175, 225});
    l.cloud_amp = 4;
    l.noise_sigma = 3;
    l.jpeg_quality = 80;
  } else if (name == "glare") {  // sun glare over part of the path, clipping at 255
    l.glare_amp = 170;
    l.noise_sigma = std::max(l.noise_sigma, 3.0);
  } else if (name == "barrel") {  // wide-angle lens, calibrated
    l.barrel = 0.03;
  } else {
    return false;
  }
  return true;
}

}  // namespace

Look Look::named(const std::string& name) {
  Look l;
  l.name = name;
  size_t start = 0;
  while (true) {
    const size_t plus = name.find('+', start);
    const std::string part =
        name.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    if (!apply_look(part, l))
      throw InvalidInput(
          "look = '" + name + "': '" + part +
          "' is not one of clean, textured, lowcontrast, distractors, harsh, dusk, bayer, "
          "treeline, bright, glare, barrel (combine with '+')");
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return l;
}

LensDistortion lens_for(const Camera& cam, const Look& look) {
  LensDistortion d;
  if (!(look.barrel > 0)) return d;
  const double f = cam.px_per_m * cam.distance_m, cx = 0.5 * (cam.width_px - 1),
               cy = 0.5 * (cam.height_px - 1);
  d.enabled = true;
  d.camera_matrix = {f, 0, cx, 0, f, cy, 0, 0, 1};
  const double r_edge = cx / f;  // normalised radius at the half-width
  const double k1 = -look.barrel / (r_edge * r_edge);
  // A little decentring (tangential) distortion as real lenses have, so p1, p2 are exercised.
  d.dist_coeffs = {k1, 0.0, 2e-4, -1e-4, 0.0};
  return d;
}

Camera preset_camera(const std::string& name, double scale) {
  detail::require(std::isfinite(scale) && scale > 0.05 && scale <= 4, "scale", scale,
                  "0.05 < scale <= 4");
  Camera c;
  c.name = name;
  if (name == "release") {
    c.width_px = 640;
    c.height_px = 512;
    c.fps = 500;
    c.t0_s = 0.001;
    c.centre_x_m = 1.2;
    c.centre_y_m = 2.5;
    c.px_per_m = 215;
    c.distance_m = 12;
    c.roll_deg = 0.8;
    c.pitch_deg = 1.5;
    c.yaw_deg = -0.5;
  } else if (name == "field") {
    c.width_px = 1920;
    c.height_px = 1080;
    c.fps = 60;
    c.t0_s = 0.008;
    c.centre_x_m = 17.5;
    c.centre_y_m = 8.5;
    c.px_per_m = 45;
    c.distance_m = 60;
    c.roll_deg = -0.6;
    c.pitch_deg = 2.0;
    c.yaw_deg = 3.0;
  } else {
    throw InvalidInput("camera = '" + name + "', need release or field");
  }
  c.width_px = std::max(16, static_cast<int>(std::lround(c.width_px * scale)));
  c.height_px = std::max(16, static_cast<int>(std::lround(c.height_px * scale)));
  c.px_per_m *= scale;
  return c;
}

PoseAt pose_from_simulation(double V0_mps, double theta0_deg, double alpha0_deg,
                            double phidot0_rad_s, double y0_m) {
  FlightModel model;
  model.javelin = default_javelin();
  model.aero = default_aero_table();
  model.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  SimOptions o;
  o.rate_hz = 5000;
  o.continue_past_ground = false;
  const Release rel = Release::from_degrees(V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m);
  const SimResult r = simulate(model, Environment{}, rel, o);
  Track t;
  t.source = "simulation";
  for (int i = 0; i < r.samples.rows(); ++i) {
    if (i > 0 && !(r.samples(i, kColT) > t.t_s.back())) continue;
    t.t_s.push_back(r.samples(i, kColT));
    t.x_m.push_back(r.samples(i, kColX));
    t.y_m.push_back(r.samples(i, kColY));
    t.phi_rad.push_back(r.samples(i, kColPhi));
  }
  return pose_from_track(t);
}

PoseAt pose_from_track(const Track& track) {
  auto t = std::make_shared<Track>(track);
  if (t->size() < 2) throw InvalidInput("pose_from_track: need at least 2 samples");
  return [t](double ts) {
    const auto& T = t->t_s;
    // Beyond the ends: hold a linear extrapolation from the end segment.
    size_t i = static_cast<size_t>(std::upper_bound(T.begin(), T.end(), ts) - T.begin());
    i = std::clamp<size_t>(i, 1, T.size() - 1);
    const double w = (ts - T[i - 1]) / (T[i] - T[i - 1]);
    auto lerp = [&](const std::vector<double>& v) { return v[i - 1] + w * (v[i] - v[i - 1]); };
    return Pose{lerp(t->x_m), lerp(t->y_m), lerp(t->phi_rad)};
  };
}

namespace {

// Static background: sky gradient with clouds, ground below the world's y = 0, fine clutter,
// an optional tree line. The draws from rng are those of the original looks (same seed, same
// image); the tree line has a generator of its own.
cv::Mat static_background(const Camera& cam, const Look& look, const Homography& H,
                          std::mt19937_64& rng, uint64_t seed) {
  const int W = cam.width_px, Hh = cam.height_px;
  cv::Mat bg(Hh, W, CV_32FC3);
  const cv::Mat clouds = smooth_noise({W, Hh}, std::max(8.0, W / 6.0), rng) * 0.7 +
                         smooth_noise({W, Hh}, std::max(4.0, W / 24.0), rng) * 0.3;
  const cv::Mat clutter =
      smooth_noise({W, Hh}, 3.0, rng) * 0.6 + smooth_noise({W, Hh}, 12.0, rng) * 0.4;
  for (int r = 0; r < Hh; ++r) {
    for (int c = 0; c < W; ++c) {
      const auto w = H.to_world(c, r);
      const double f = static_cast<double>(r) / std::max(1, Hh - 1);
      cv::Vec3f px;
      const bool ground = w[1] < 0;
      for (int k = 0; k < 3; ++k) {
        const double base =
            ground ? look.ground[k] : (1 - f) * look.sky_top[k] + f * look.sky_bottom[k];
        px[k] = static_cast<float>(
            base + look.cloud_amp * clouds.at<float>(r, c) +
            (f > 0.5 || ground ? look.clutter_amp * clutter.at<float>(r, c) : 0.0));
      }
      bg.at<cv::Vec3f>(r, c) = px;
    }
  }
  if (look.treeline_v > 0) {
    std::mt19937_64 trng(seed * 7919 + 17);
    // Canopy top: an irregular edge (crowns of a few scales), foliage texture below it.
    const cv::Mat crowns = smooth_noise({W, 1}, std::max(4.0, W / 40.0), trng) * 0.6 +
                           smooth_noise({W, 1}, std::max(8.0, W / 8.0), trng) * 0.4;
    const cv::Mat leaves =
        smooth_noise({W, Hh}, 2.5, trng) * 0.6 + smooth_noise({W, Hh}, 9.0, trng) * 0.4;
    for (int c = 0; c < W; ++c) {
      const double top = (look.treeline_v + 0.08 * crowns.at<float>(0, c)) * Hh;
      for (int r = std::max(0, static_cast<int>(std::floor(top))); r < Hh; ++r) {
        const double a = std::clamp(r + 1.0 - top, 0.0, 1.0);  // anti-aliased top edge
        cv::Vec3f& px = bg.at<cv::Vec3f>(r, c);
        for (int k = 0; k < 3; ++k)
          px[k] = static_cast<float>(
              (1 - a) * px[k] +
              a * (look.treeline[k] + look.treeline_amp * leaves.at<float>(r, c)));
      }
    }
  }
  if (look.glare_amp > 0) {
    const double gu = look.glare_u * (W - 1), gv = look.glare_v * (Hh - 1),
                 rad = look.glare_radius * W;
    for (int r = 0; r < Hh; ++r)
      for (int c = 0; c < W; ++c) {
        const double d2 = ((c - gu) * (c - gu) + (r - gv) * (r - gv)) / (rad * rad);
        // Halo plus a faint horizontal streak (flare) through the sun.
        const double g =
            look.glare_amp *
            (std::exp(-0.5 * d2) + 0.3 * std::exp(-0.5 * (r - gv) * (r - gv) / (0.01 * rad * rad)) *
                                       std::exp(-std::fabs(c - gu) / (2 * rad)));
        cv::Vec3f& px = bg.at<cv::Vec3f>(r, c);
        for (int k = 0; k < 3; ++k) px[k] = static_cast<float>(px[k] + g);
      }
  }
  return bg;
}

// Calibration markers: a 3 x 2 grid inside the view (rounded world positions); pixels as
// recorded through the lens.
std::vector<CalibPoint> place_markers(const Camera& cam, const Homography& H,
                                      const LensDistortion& lens) {
  const int W = cam.width_px, Hh = cam.height_px;
  std::vector<CalibPoint> markers;
  for (double fy : {0.82, 0.2})
    for (double fx : {0.06, 0.5, 0.94}) {
      const auto w = H.to_world(fx * (W - 1), fy * (Hh - 1));
      CalibPoint p;
      p.x_m = std::round(w[0] * 20) / 20;
      p.y_m = std::round(w[1] * 20) / 20;
      const auto q = H.to_pixel(p.x_m, p.y_m);
      const auto d = lens.distort(q[0], q[1]);
      p.u_px = d[0];
      p.v_px = d[1];
      markers.push_back(p);
    }
  return markers;
}

// Poles with black-and-white quadrant targets, drawn in the ideal image (at the ideal pixels).
void draw_markers(cv::Mat& bg, const Camera& cam, const Homography& H,
                  const std::vector<CalibPoint>& markers) {
  const double half = std::max(2.0, 0.06 * cam.px_per_m);
  for (const auto& m : markers) {
    const auto c = H.to_pixel(m.x_m, m.y_m);
    const auto foot = H.to_pixel(m.x_m, std::min(0.0, m.y_m));
    const double u = c[0], v = c[1];
    cv::line(bg, cv::Point2d(u, v), cv::Point2d(foot[0], foot[1]), {230, 230, 230},
             std::max(1, static_cast<int>(0.03 * cam.px_per_m)), cv::LINE_AA);
    cv::rectangle(bg, cv::Point2d(u - half, v - half), cv::Point2d(u + half, v + half),
                  {255, 255, 255}, cv::FILLED);
    cv::rectangle(bg, cv::Point2d(u - half, v - half), cv::Point2d(u, v), {0, 0, 0}, cv::FILLED);
    cv::rectangle(bg, cv::Point2d(u, v), cv::Point2d(u + half, v + half), {0, 0, 0}, cv::FILLED);
  }
}

// Distractors: small dark or leafy blobs on straight paths, flapping in size.
struct Distractor {
  double u, v, du, dv, size, phase;
  cv::Scalar colour;
};
std::vector<Distractor> make_distractors(const Camera& cam, const Look& look,
                                         std::mt19937_64& rng) {
  const int W = cam.width_px, Hh = cam.height_px;
  std::vector<Distractor> ds;
  std::uniform_real_distribution<double> U(0, 1);
  for (int i = 0; i < look.distractors; ++i) {
    Distractor d;
    d.u = U(rng) * W;
    d.v = U(rng) * Hh * 0.8;
    const double sp = (0.5 + 3 * U(rng)) * W / 640.0, a = U(rng) * 2 * kPi;
    d.du = sp * std::cos(a);
    d.dv = sp * std::sin(a) * 0.5;
    d.size = (1.5 + 3 * U(rng)) * std::max(0.5, W / 640.0);
    d.phase = U(rng) * 6.28;
    d.colour = i % 2 ? cv::Scalar(40, 40, 40) : cv::Scalar(40, 110, 90);
    ds.push_back(d);
  }
  return ds;
}
void draw_distractors(cv::Mat& img, const std::vector<Distractor>& ds, long n) {
  for (auto& d : ds) {
    const double u = d.u + d.du * n, v = d.v + d.dv * n;
    const double s = d.size * (0.7 + 0.3 * std::sin(d.phase + 0.9 * n));
    cv::ellipse(img, cv::Point2d(u, v), cv::Size2d(s * 1.8, s * 0.6),
                20.0 * std::sin(0.5 * n + d.phase), 0, 360, d.colour, cv::FILLED, cv::LINE_AA);
  }
}

// The javelin over the exposure: each sub-exposure pose's tip and body+fins polygons rasterised
// 4x4 supersampled into coverage maps, averaged, and composited over img.
void draw_javelin(cv::Mat& img, const std::vector<Pose>& poses, const Homography& H,
                  const Outline& ol, const Look& look, const JavelinModel& jm) {
  constexpr int kSS = 4;  // supersampling per axis (anti-aliasing)
  const int W = img.cols, Hh = img.rows;
  const double L = jm.length_m, a0 = jm.com_from_tip_m;
  // Region of interest: the javelin's extent over the exposure, plus a margin.
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  for (const auto& p : poses)
    for (double a : {0.0, L})
      for (double r : {-0.1, 0.1}) {
        const double ex = std::cos(p.phi_rad), ey = std::sin(p.phi_rad);
        const auto q = H.to_pixel(p.x_m + (a0 - a) * ex - r * ey, p.y_m + (a0 - a) * ey + r * ex);
        u0 = std::min(u0, q[0]);
        u1 = std::max(u1, q[0]);
        v0 = std::min(v0, q[1]);
        v1 = std::max(v1, q[1]);
      }
  cv::Rect roi(static_cast<int>(std::floor(u0)) - 3, static_cast<int>(std::floor(v0)) - 3,
               static_cast<int>(u1 - u0) + 8, static_cast<int>(v1 - v0) + 8);
  roi &= cv::Rect(0, 0, W, Hh);
  if (roi.width <= 0 || roi.height <= 0) return;
  cv::Mat cov_body = cv::Mat::zeros(roi.height * kSS, roi.width * kSS, CV_32F),
          cov_tip = cov_body.clone();
  cv::Mat mask(cov_body.size(), CV_8U);
  for (const auto& p : poses) {
    const double ex = std::cos(p.phi_rad), ey = std::sin(p.phi_rad);
    auto poly = [&](const std::vector<std::array<double, 2>>& pts) {
      std::vector<cv::Point> out;
      for (const auto& ar : pts) {
        const double x = p.x_m + (a0 - ar[0]) * ex - ar[1] * ey,
                     y = p.y_m + (a0 - ar[0]) * ey + ar[1] * ex;
        const auto q = H.to_pixel(x, y);
        // pixel u -> supersampled (u - x0 + 0.5) * kSS - 0.5, 8 fractional bits
        const double su = (q[0] - roi.x + 0.5) * kSS - 0.5, sv = (q[1] - roi.y + 0.5) * kSS - 0.5;
        out.emplace_back(static_cast<int>(std::lround(su * 256)),
                         static_cast<int>(std::lround(sv * 256)));
      }
      return out;
    };
    for (int part = 0; part < 2; ++part) {
      mask.setTo(0);
      const std::vector<std::vector<cv::Point>> pp{poly(part ? ol.tip : ol.body)};
      cv::fillPoly(mask, pp, cv::Scalar(1), cv::LINE_8, 8);
      cv::Mat mf;
      mask.convertTo(mf, CV_32F, 1.0 / static_cast<double>(poses.size()));
      (part ? cov_tip : cov_body) += mf;
    }
  }
  cv::Mat ab, at;
  cv::resize(cov_body, ab, roi.size(), 0, 0, cv::INTER_AREA);
  cv::resize(cov_tip, at, roi.size(), 0, 0, cv::INTER_AREA);
  cv::Mat sub = img(roi);
  for (int r = 0; r < roi.height; ++r)
    for (int c = 0; c < roi.width; ++c) {
      float b = ab.at<float>(r, c), tt = at.at<float>(r, c);
      const float s = b + tt;
      if (s > 1.f) {
        b /= s;
        tt /= s;
      }
      cv::Vec3f& px = sub.at<cv::Vec3f>(r, c);
      for (int k = 0; k < 3; ++k)
        px[k] = (1.f - b - tt) * px[k] + b * static_cast<float>(look.body[k]) +
                tt * static_cast<float>(look.tip[k]);
    }
}

// Truth at mid-exposure: centre of mass in the world and in recorded pixels, the fraction of
// the axis inside the image.
struct TruthRow {
  double t_s, x_m, y_m, phi_rad, u_px, v_px, in_view;
  long frame;
};
TruthRow truth_at(const Pose& p, double t, long n, const Homography& H, const LensDistortion& lens,
                  int W, int Hh, const JavelinModel& jm) {
  const auto q = lens.distort(H.to_pixel(p.x_m, p.y_m)[0], H.to_pixel(p.x_m, p.y_m)[1]);
  int inside = 0;
  constexpr int kAxis = 101;
  for (int i = 0; i < kAxis; ++i) {
    const double a = jm.length_m * i / (kAxis - 1), a0 = jm.com_from_tip_m;
    const auto zi =
        H.to_pixel(p.x_m + (a0 - a) * std::cos(p.phi_rad), p.y_m + (a0 - a) * std::sin(p.phi_rad));
    const auto z = lens.distort(zi[0], zi[1]);
    if (z[0] >= -0.5 && z[0] <= W - 0.5 && z[1] >= -0.5 && z[1] <= Hh - 0.5) ++inside;
  }
  return {t, p.x_m, p.y_m, p.phi_rad, q[0], q[1], inside / static_cast<double>(kAxis), n};
}

std::string truth_line(const TruthRow& r) {
  char line[256];
  std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%ld,%.3f\n", r.t_s, r.x_m, r.y_m,
                rad_to_deg(r.phi_rad), r.u_px, r.v_px, r.frame, r.in_view);
  return line;
}

// The sensor: the lens (ideal image -> recorded through the remap maps, if any), noise per
// channel or per Bayer photosite with demosaicing, 8-bit quantisation and clipping, JPEG.
cv::Mat sensor(const cv::Mat& ideal, const Look& look, const cv::Mat& map_u, const cv::Mat& map_v,
               std::mt19937_64& rng, std::normal_distribution<float>& noise) {
  cv::Mat img;
  if (!map_u.empty())
    cv::remap(ideal, img, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  else
    img = ideal;
  cv::Mat out8;
  if (look.bayer) {
    // BGGR mosaic: B at (even, even), R at (odd, odd), G elsewhere.
    cv::Mat raw(img.size(), CV_32F);
    for (int r = 0; r < img.rows; ++r)
      for (int c = 0; c < img.cols; ++c) {
        const int ch = (r % 2 == 0 && c % 2 == 0) ? 0 : (r % 2 == 1 && c % 2 == 1) ? 2 : 1;
        raw.at<float>(r, c) =
            img.at<cv::Vec3f>(r, c)[ch] + static_cast<float>(look.noise_sigma) * noise(rng);
      }
    cv::Mat raw8;
    raw.convertTo(raw8, CV_8U);
    // OpenCV names a Bayer pattern by the second row's second and third pixels: BGGR is "RG".
    cv::cvtColor(raw8, out8, cv::COLOR_BayerRG2BGR);
  } else {
    cv::Mat noisy = img.clone();
    if (look.noise_sigma > 0) {
      cv::Mat nz(img.size(), CV_32FC3);
      float* pn = nz.ptr<float>(0);
      for (size_t i = 0; i < nz.total() * 3; ++i)
        pn[i] = static_cast<float>(look.noise_sigma) * noise(rng);
      noisy += nz;
    }
    noisy.convertTo(out8, CV_8UC3);
  }
  if (look.jpeg_quality > 0) {
    std::vector<uchar> buf;
    cv::imencode(".jpg", out8, buf, {cv::IMWRITE_JPEG_QUALITY, look.jpeg_quality});
    out8 = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
  return out8;
}

std::string calibration_json(const Camera& cam, const Look& look, const RenderOptions& opt,
                             const std::vector<CalibPoint>& markers, const LensDistortion& lens,
                             double exposure_s) {
  nlohmann::json j;
  j["camera"] = cam.name;
  j["fps"] = cam.fps;
  j["t0_s"] = cam.t0_s;
  j["image_size"] = {cam.width_px, cam.height_px};
  j["pixel_origin"] = "center_of_top_left_pixel";
  for (const auto& m : markers)
    j["points"].push_back({{"pixel", {m.u_px, m.v_px}}, {"world", {m.x_m, m.y_m}}});
  if (lens.enabled) {
    const auto& K = lens.camera_matrix;
    j["camera_matrix"] = {{K[0], K[1], K[2]}, {K[3], K[4], K[5]}, {K[6], K[7], K[8]}};
    j["dist_coeffs"] = lens.dist_coeffs;
  }
  j["rendered"] = {{"look", look.name},
                   {"seed", opt.seed},
                   {"exposure_s", exposure_s},
                   {"noise_sigma", look.noise_sigma},
                   {"jpeg_quality", look.jpeg_quality},
                   {"distractors", look.distractors},
                   {"roll_deg", cam.roll_deg},
                   {"pitch_deg", cam.pitch_deg},
                   {"yaw_deg", cam.yaw_deg}};
  return j.dump(1) + "\n";
}

}  // namespace

void render_footage(const Camera& cam, const Look& look, const PoseAt& pose,
                    const RenderOptions& opt, const std::string& video_path,
                    const std::string& calib_path, const std::string& truth_path) {
  opt.javelin.validate();
  detail::require(opt.n_frames >= 0, "RenderOptions::n_frames", static_cast<double>(opt.n_frames),
                  ">= 0");
  const Homography H = cam.homography();
  const LensDistortion lens = lens_for(cam, look);
  const int W = cam.width_px, Hh = cam.height_px;
  const double exposure_s =
      look.exposure_frames > 0 ? look.exposure_frames / cam.fps : look.exposure_s;
  std::mt19937_64 rng(opt.seed);
  cv::Mat bg = static_background(cam, look, H, rng, opt.seed);
  const std::vector<CalibPoint> markers = place_markers(cam, H, lens);
  if (look.poles) draw_markers(bg, cam, H, markers);
  const std::vector<Distractor> ds = make_distractors(cam, look, rng);
  // The lens: for every recorded pixel, where it is in the ideal image.
  cv::Mat map_u, map_v;
  if (lens.enabled) {
    const cv::Matx33d K(lens.camera_matrix.data());
    const cv::Matx<double, 1, 5> D(lens.dist_coeffs.data());
    cv::initInverseRectificationMap(K, D, cv::noArray(), K, cv::Size(W, Hh), CV_32FC1, map_u,
                                    map_v);
  }
  const Outline ol = outline(opt.javelin, look.fin_span_m);
  const int n_sub = exposure_s > 0 ? 8 : 1;  // sub-exposures (motion blur)
  const double cfps = opt.container_fps > 0 ? opt.container_fps : cam.fps;
  const std::string tmp_video = video_path + ".tmp.mp4";
  cv::VideoWriter wr(tmp_video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), cfps,
                     cv::Size(W, Hh));
  if (!wr.isOpened()) throw DataError(video_path, 0, "cannot open the video writer (mp4v)");
  std::ostringstream truth;
  truth << "t_s,x_m,y_m,phi_deg,u_px,v_px,frame,in_view\n";
  std::normal_distribution<float> noise(0.f, 1.f);
  for (long n = 0; n < opt.n_frames; ++n) {
    const double t = cam.frame_time(n);
    cv::Mat img = bg.clone();
    draw_distractors(img, ds, n);
    if (opt.with_javelin) {
      std::vector<Pose> poses;
      for (int j = 0; j < n_sub; ++j)
        poses.push_back(pose(n_sub == 1 ? t : t + exposure_s * ((j + 0.5) / n_sub - 0.5)));
      draw_javelin(img, poses, H, ol, look, opt.javelin);
      truth << truth_line(truth_at(pose(t), t, n, H, lens, W, Hh, opt.javelin));
    }
    wr.write(sensor(img, look, map_u, map_v, rng, noise));
  }
  wr.release();
  write_file_atomic(calib_path, calibration_json(cam, look, opt, markers, lens, exposure_s));
  if (opt.with_javelin) write_file_atomic(truth_path, truth.str());
  if (std::rename(tmp_video.c_str(), video_path.c_str()) != 0)
    throw DataError(video_path, 0, "cannot move the rendered video into place");
}

}  // namespace turbojav::render

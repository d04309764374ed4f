// alt_render: a second, independent footage renderer for trials of jav_track (#15: "it will be
// judged on footage from another renderer"). A trial tool, not part of the library.
//
// It shares NO code with src/tracker/ or apps/jav_render/ (only OpenCV and the C++ library):
//  * its own javelin, drawn from the physical description: length 0.696 m, tube diameter
//    0.0372 m (full width, shaded as a lit cylinder with a specular stripe), a blunted tangent
//    ogive nose of its own length and colour, four trapezoidal fins (root chord 0.125 m, tip chord
//    0.055 m, 0.045 m high) at a roll angle that spins during the flight, so the side view shows
//    their projections (span between 0.71 and 1 x the fin height) and their own shades;
//  * its own camera: a pinhole at a camera height and distance, aimed at a point of the plane
//    (pitch/yaw from the geometry plus a random roll), optional Brown-Conrady lens distortion
//    rendered by ray casting every sample through the distortion (no remap of an ideal image);
//  * its own rasteriser: every sample of a pixel (S x S) is a ray intersected with the throwing
//    plane and tested against the outline in body coordinates;
//  * its own imaging model, in linear light: temporal supersampling of the exposure (sub-frames,
//    as many as the motion needs, <= 0.35 px each), Gaussian optics, vignetting, Poisson-Gaussian
//    sensor noise (full-well and read noise per scene), an in-camera unsharp mask, a gamma tone
//    curve with a soft shoulder, 8-bit quantisation, a JPEG re-encode per frame and then the
//    container codec (H.264 where the OpenCV build offers it, else MJPG);
//  * its own scenes (elevation/azimuth of each pixel's ray): a sky by elevation with a sun and a
//    cloud layer in perspective (own value noise), grass with mowing stripes, a tree line or a
//    wood at a distance with an irregular crown line, a fence, standing and walking people,
//    flapping birds, marker poles with quadrant targets;
//  * its own trajectory: a point-mass with quadratic drag and a little lift, and a pitching
//    attitude from a weathercock moment with damping (RK4, 0.1 ms), release drawn per seed.
//
// Writes VIDEO, <stem>.calib.json (the format of data/footage/README.md) and <stem>.truth.csv
// (t_s,x_m,y_m,phi_deg,u_px,v_px,frame,in_view), which benchmarks/tracker_looks.py compares.
//
//   alt_render OUT.mp4 --camera release|field --scene NAME[+NAME] --seed N [--frames N]
// Scenes: overcast, bluesky, evening, backlit, woods, crowd; modifier: lens (barrel distortion).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }

struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t s) : g(s) {}
  double u() { return std::uniform_real_distribution<double>(0, 1)(g); }
  double u(double a, double b) { return a + (b - a) * u(); }
  double n() { return std::normal_distribution<double>(0, 1)(g); }
};

// ---- value noise (fractal sum of smoothly interpolated lattice values) ----
struct ValueNoise {
  std::vector<float> lat;
  static constexpr int kN = 256;
  explicit ValueNoise(Rng& r) : lat(kN * kN) {
    for (auto& v : lat) v = static_cast<float>(r.u(-1, 1));
  }
  double at(int i, int j) const {
    return lat[static_cast<size_t>((j & (kN - 1)) * kN + (i & (kN - 1)))];
  }
  double smooth(double x, double y) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    double tx = x - fx, ty = y - fy;
    tx = tx * tx * tx * (tx * (tx * 6 - 15) + 10);
    ty = ty * ty * ty * (ty * (ty * 6 - 15) + 10);
    const double a = at(i, j) + tx * (at(i + 1, j) - at(i, j));
    const double b = at(i, j + 1) + tx * (at(i + 1, j + 1) - at(i, j + 1));
    return a + ty * (b - a);
  }
  double fbm(double x, double y, int oct) const {
    double s = 0, amp = 0.5, f = 1;
    for (int o = 0; o < oct; ++o, amp *= 0.5, f *= 2.03)
      s += amp * smooth(x * f + 17 * o, y * f - 11 * o);
    return s;
  }
};

// ---- colours: sRGB 8-bit <-> linear ----
double lin(double s) { return std::pow(std::clamp(s / 255.0, 0.0, 1.0), 2.2); }
struct Rgb {
  double r = 0, g = 0, b = 0;
};
Rgb srgb(double r, double g, double b) { return {lin(r), lin(g), lin(b)}; }
Rgb mix(const Rgb& a, const Rgb& b, double t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}
Rgb scale(const Rgb& a, double s) { return {a.r * s, a.g * s, a.b * s}; }

// ---- the javelin from its physical description ----
struct Javelin {
  double L = 0.696, R = 0.0372 / 2, com = 0.376;
  double nose_len = 0.118;    // tangent ogive
  double nose_blunt = 0.004;  // spherical nose radius
  double tipcol_len = 0.085;  // the coloured (rubber) tip
  double fin_root_le = 0.696 - 0.125, fin_tip_le = 0.696 - 0.06, fin_tip_te = 0.696 - 0.005;
  double fin_h = 0.045, fin_thick = 0.002;
  Rgb body, tip, fin;
  double spin_rad_s = 10, roll0 = 0.3;

  double radius(double a) const {  // tube radius at distance a from the tip
    if (a < 0 || a > L) return -1;
    if (a >= nose_len) return R;
    const double rho = (R * R + nose_len * nose_len) / (2 * R);
    const double x = nose_len - a;
    const double og = std::sqrt(std::max(0.0, rho * rho - x * x)) + R - rho;
    const double cap = a < 2 * nose_blunt
                           ? std::sqrt(std::max(0.0, nose_blunt * nose_blunt -
                                                         (nose_blunt - a) * (nose_blunt - a)))
                           : 0.0;
    return std::max(og, std::min(cap, R));
  }
  // Colour (linear) of body point (a, r) at roll psi, light from lateral direction light_lat
  // (+1 = from the +r side, the javelin's "up" side); returns false if outside.
  // sin and cos of the four fins' roll angles psi + k pi / 2.
  struct Roll {
    double s[4], c[4];
    explicit Roll(double psi) {
      for (int k = 0; k < 4; ++k) {
        s[k] = std::sin(psi + k * kPi / 2);
        c[k] = std::cos(psi + k * kPi / 2);
      }
    }
  };
  bool shade(double a, double r, const Roll& roll, double light_lat, Rgb& out) const {
    if (a < 0 || a > L) return false;
    const double rad = radius(a);
    if (std::fabs(r) <= rad) {
      const double nl = r / std::max(rad, 1e-9);                // lateral component of the normal
      const double nz = std::sqrt(std::max(0.0, 1 - nl * nl));  // toward the camera
      const double lx = 0.6 * light_lat, lz = 0.8;
      const double diff = std::max(0.0, nl * lx + nz * lz);
      // Half vector between light and view (0, 1): specular stripe.
      double hx = lx, hz = lz + 1;
      const double hn = std::hypot(hx, hz);
      hx /= hn;
      hz /= hn;
      const double spec = std::pow(std::max(0.0, nl * hx + nz * hz), 40);
      const Rgb& base = a < tipcol_len ? tip : body;
      const double k = 0.25 + 0.75 * diff;
      out = {base.r * k + 0.35 * spec, base.g * k + 0.35 * spec, base.b * k + 0.35 * spec};
      return true;
    }
    for (int k = 0; k < 4; ++k) {
      const double s = roll.s[k], c = roll.c[k];
      if (std::fabs(s) < 0.03 || r * s <= 0) continue;
      const double rr = std::fabs(r), as = std::fabs(s);
      const double half_t = 0.5 * fin_thick * std::fabs(c);
      const double eta = (rr - half_t) / as - R;  // height on the fin above the tube
      if (eta < -1e-9 || rr > (R + fin_h) * as + half_t) continue;
      const double f = std::clamp(eta / fin_h, 0.0, 1.0);
      const double le = fin_root_le + f * (fin_tip_le - fin_root_le), te = L + f * (fin_tip_te - L);
      if (a < le || a > te) continue;
      const double lit = 0.45 + 0.55 * std::fabs(c * std::cos(0.6) + s * std::sin(0.6));
      out = scale(fin, lit);
      return true;
    }
    return false;
  }
};

// ---- camera: pinhole + Brown-Conrady distortion ----
struct Camera {
  int W = 640, H = 512;
  double fps = 500, t0 = 0.001;
  double f = 2580, cx = 319.5, cy = 255.5;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  double C[3] = {1.2, 1.5, -12};  // centre in the world (x downrange, y up, z away from camera)
  double Rm[9];                   // world -> camera (x right, y down, z forward)
  double height_m() const { return C[1]; }
  void aim(double tx, double ty, double roll) {  // look at (tx, ty, 0)
    double fz[3] = {tx - C[0], ty - C[1], -C[2]};
    const double n = std::sqrt(fz[0] * fz[0] + fz[1] * fz[1] + fz[2] * fz[2]);
    for (auto& v : fz) v /= n;
    // right = up x forward normalised (world up = +y), then down = forward x right
    double rx[3] = {fz[2], 0, -fz[0]};
    const double rn = std::hypot(rx[0], rx[2]);
    for (auto& v : rx) v /= rn;
    double dy[3] = {rx[1] * fz[2] - rx[2] * fz[1], rx[2] * fz[0] - rx[0] * fz[2],
                    rx[0] * fz[1] - rx[1] * fz[0]};  // right x forward = down
    // roll about the forward axis
    const double cr = std::cos(roll), sr = std::sin(roll);
    double x2[3], y2[3];
    for (int i = 0; i < 3; ++i) {
      x2[i] = cr * rx[i] + sr * dy[i];
      y2[i] = -sr * rx[i] + cr * dy[i];
    }
    for (int i = 0; i < 3; ++i) {
      Rm[i] = x2[i];
      Rm[3 + i] = y2[i];
      Rm[6 + i] = fz[i];
    }
  }
  void distort(double x, double y, double& xd, double& yd) const {
    const double r2 = x * x + y * y, rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  }
  void undistort(double xd, double yd, double& x, double& y) const {
    x = xd;
    y = yd;
    if (k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0) return;
    for (int i = 0; i < 50; ++i) {  // fixed point, converges for moderate distortion
      double ex, ey;
      distort(x, y, ex, ey);
      x -= ex - xd;
      y -= ey - yd;
      if (std::fabs(ex - xd) + std::fabs(ey - yd) < 1e-13) break;
    }
  }
  bool project(double X, double Y, double Z, double& u, double& v) const {
    const double p[3] = {X - C[0], Y - C[1], Z - C[2]};
    const double xc = Rm[0] * p[0] + Rm[1] * p[1] + Rm[2] * p[2];
    const double yc = Rm[3] * p[0] + Rm[4] * p[1] + Rm[5] * p[2];
    const double zc = Rm[6] * p[0] + Rm[7] * p[1] + Rm[8] * p[2];
    if (zc <= 1e-6) return false;
    double xd, yd;
    distort(xc / zc, yc / zc, xd, yd);
    u = f * xd + cx;
    v = f * yd + cy;
    return true;
  }
  // World direction of the ray through recorded pixel (u, v).
  void ray(double u, double v, double d[3]) const {
    double x, y;
    undistort((u - cx) / f, (v - cy) / f, x, y);
    for (int i = 0; i < 3; ++i) d[i] = Rm[i] * x + Rm[3 + i] * y + Rm[6 + i];
  }
  // Where the ray meets the throwing plane z = 0.
  bool on_plane(const double d[3], double& X, double& Y) const {
    if (d[2] <= 1e-9) return false;
    const double s = -C[2] / d[2];
    X = C[0] + s * d[0];
    Y = C[1] + s * d[1];
    return true;
  }
};

// ---- flight: point mass with drag and lift, pitching attitude ----
struct Flight {
  std::vector<double> t, x, y, phi;
  void pose(double ts, double& X, double& Y, double& P) const {
    const double dt = t[1] - t[0];
    double k = std::clamp((ts - t[0]) / dt, 0.0, static_cast<double>(t.size() - 2));
    const size_t i = static_cast<size_t>(k);
    const double w = k - static_cast<double>(i);
    X = x[i] + w * (x[i + 1] - x[i]);
    Y = y[i] + w * (y[i + 1] - y[i]);
    P = phi[i] + w * (phi[i + 1] - phi[i]);
  }
};
Flight fly(double V0, double theta0, double alpha0, double phidot0, double y0, double t_end) {
  const double m = 0.307, A = 0.00109, rho = 1.2, Iy = 0.0134, Lref = 0.696, g = 9.81;
  const double cd0 = 0.55, cd2 = 3.0, cla = 2.2, cma = 0.55, cmq = 1.6;
  // state: x y vx vy phi q
  std::array<double, 6> s = {
      0, y0, V0 * std::cos(theta0), V0 * std::sin(theta0), theta0 + alpha0, phidot0};
  auto rhs = [&](const std::array<double, 6>& z) {
    const double V = std::hypot(z[2], z[3]), th = std::atan2(z[3], z[2]);
    const double al = std::remainder(z[4] - th, 2 * kPi);
    const double qd = 0.5 * rho * V * V * A;
    const double D = qd * (cd0 + cd2 * std::sin(al) * std::sin(al)),
                 Lf = qd * cla * std::sin(al) * std::cos(al);
    const double ax = (-D * std::cos(th) - Lf * std::sin(th)) / m,
                 ay = (-D * std::sin(th) + Lf * std::cos(th)) / m - g;
    const double M = -qd * Lref * cma * std::sin(al) - 0.5 * rho * V * A * Lref * Lref * cmq * z[5];
    return std::array<double, 6>{z[2], z[3], ax, ay, z[5], M / Iy};
  };
  Flight fl;
  const double h = 1e-4;
  for (double t = 0; t <= t_end + 1e-9; t += h) {
    fl.t.push_back(t);
    fl.x.push_back(s[0]);
    fl.y.push_back(s[1]);
    fl.phi.push_back(s[4]);
    auto k1 = rhs(s);
    std::array<double, 6> z;
    for (int i = 0; i < 6; ++i) z[i] = s[i] + 0.5 * h * k1[i];
    auto k2 = rhs(z);
    for (int i = 0; i < 6; ++i) z[i] = s[i] + 0.5 * h * k2[i];
    auto k3 = rhs(z);
    for (int i = 0; i < 6; ++i) z[i] = s[i] + h * k3[i];
    auto k4 = rhs(z);
    for (int i = 0; i < 6; ++i) s[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  return fl;
}

// ---- scene ----
struct Scene {
  Rgb zenith = srgb(95, 140, 215), horizon = srgb(200, 215, 235);
  double sun_az = 0.3, sun_el = 0.6, sun_amp = 0.0, sun_size = 0.02;
  double cloud_cover = 0.4, cloud_amp = 0.5;
  Rgb cloud = srgb(245, 245, 248), cloud_base = srgb(170, 175, 185);
  Rgb grass = srgb(70, 120, 50);
  double tree_dist = 0, tree_h = 14, tree_var = 4;  // 0 = none
  Rgb tree = srgb(40, 70, 35);
  double fence_dist = 0;
  int people = 0, birds = 0;
  double exposure_frames = 0, exposure_s = 1.0 / 1500;
  double full_well = 6000, read_e = 6;  // electrons at white, read noise
  double gain = 1.0;                    // linear exposure multiplier
  double psf_sigma = 0.6, vignette = 0.25, sharpen = 0.4;
  int jpeg = 88;
  double lens_k1 = 0;
  double light_lat = 1.0, jav_light = 1.0;  // javelin lit from above; backlit: dimmer
};

Scene make_scene(const std::string& spec, Rng& r, bool field) {
  Scene s;
  size_t start = 0;
  while (true) {
    const size_t plus = spec.find('+', start);
    const std::string part =
        spec.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    if (part == "overcast") {
      s.zenith = srgb(178, 182, 190);
      s.horizon = srgb(215, 217, 220);
      s.cloud_cover = 0.9;
      s.cloud_amp = 0.15;
      s.cloud = srgb(222, 222, 225);
      s.cloud_base = srgb(165, 168, 175);
      s.tree_dist = field ? 180 : 70;
      s.jav_light = 0.8;
      s.light_lat = 0.3;
      s.exposure_s = 1.0 / 1000;
    } else if (part == "bluesky") {
      s.zenith = srgb(60, 110, 200);
      s.horizon = srgb(175, 200, 230);
      s.sun_amp = 0;
      s.cloud_cover = 0.35;
      s.cloud_amp = 0.8;
      s.fence_dist = field ? 90 : 25;
      s.exposure_s = 1.0 / 2000;
    } else if (part == "evening") {
      s.zenith = srgb(45, 55, 90);
      s.horizon = srgb(150, 105, 80);
      s.cloud_cover = 0.5;
      s.cloud = srgb(120, 90, 85);
      s.cloud_base = srgb(60, 55, 70);
      s.grass = srgb(25, 40, 22);
      s.tree = srgb(15, 22, 15);
      s.tree_dist = field ? 150 : 60;
      s.gain = 0.55;
      s.exposure_frames = 0.85;
      s.full_well = 700;
      s.read_e = 5;
      s.jpeg = 75;
      s.jav_light = 0.55;
      s.sharpen = 0.2;
    } else if (part == "backlit") {
      s.zenith = srgb(150, 185, 235);
      s.horizon = srgb(235, 238, 240);
      s.sun_amp = 3.0;
      s.sun_size = 0.02;
      s.sun_el = field ? 0.16 : 0.10;
      s.sun_az = field ? -0.05 : 0.04;
      s.cloud_cover = 0.25;
      s.jav_light = 0.35;
      s.light_lat = -0.5;
      s.gain = 1.15;
      s.exposure_s = 1.0 / 3000;
    } else if (part == "woods") {
      s.tree_dist = field ? 110 : 32;
      s.tree_h = field ? 22 : 12;
      s.tree_var = field ? 5 : 3;
      s.tree = srgb(55, 85, 45);
      s.birds = 3;
    } else if (part == "crowd") {
      s.people = field ? 14 : 6;
      s.birds = 5;
      s.fence_dist = field ? 70 : 18;
    } else if (part == "lens") {
      s.lens_k1 = -r.u(0.025, 0.045);  // barrel: radial shrink at the half-width
    } else {
      throw std::invalid_argument(
          "--scene '" + spec + "': '" + part +
          "' is not one of overcast, bluesky, evening, backlit, woods, crowd, lens");
    }
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  s.psf_sigma = r.u(0.45, 0.9);
  s.vignette = r.u(0.1, 0.35);
  s.jpeg = std::min(s.jpeg, static_cast<int>(r.u(70, 92)));
  return s;
}

struct Person {
  double x, z, h, speed, phase;
  Rgb shirt, legs;
};

// Background radiance (linear) of the ray through one pixel, without the plane's poles.
Rgb sky_or_ground(const Scene& s, const Camera& cam, const ValueNoise& vn, const double d[3],
                  double u_px) {
  const double hor = std::hypot(d[0], d[2]);
  const double el = std::atan2(d[1], hor), az = std::atan2(d[0], d[2]);
  const double hc = cam.height_m();
  // Tree line (a band of crowns at tree_dist) and fence before the sky/ground.
  if (s.tree_dist > 0) {
    const double top = s.tree_h + s.tree_var * (vn.fbm(az * s.tree_dist / 9.0, 3.1, 4) +
                                                0.5 * vn.fbm(az * s.tree_dist / 2.0, 7.7, 3));
    const double el_top = std::atan2(top - hc, s.tree_dist), el_foot = std::atan2(-hc, s.tree_dist);
    if (el < el_top && el > el_foot) {
      const double hy = hc + std::tan(el) * s.tree_dist;  // height on the tree line
      const double leaf = vn.fbm(az * s.tree_dist / 0.35, hy / 0.35, 4);
      const double gap = vn.fbm(az * s.tree_dist / 1.3 + 40, hy / 1.3, 3);
      const double near_top = std::clamp((top - hy) / 2.5, 0.0, 1.0);
      if (gap * 2.5 + near_top > 0.1) {
        const double k = 0.7 + 0.9 * leaf + 0.15 * std::sin(u_px * 0.05);
        return scale(s.tree, std::max(0.2, k));
      }
    }
  }
  if (s.fence_dist > 0) {
    const double el_top = std::atan2(1.2 - hc, s.fence_dist),
                 el_foot = std::atan2(-hc, s.fence_dist);
    if (el < el_top && el > el_foot) {
      const double xf = cam.C[0] + std::tan(az) * s.fence_dist;
      const double hy = hc + std::tan(el) * s.fence_dist;
      const bool post = std::fabs(std::remainder(xf, 2.5)) < 0.04;
      const bool rail = std::fabs(hy - 1.15) < 0.04;
      if (post || rail) return srgb(90, 92, 95);
    }
  }
  if (el <= 0) {
    const double dist = hc / std::max(1e-4, std::tan(-el));
    const double gx = cam.C[0] + d[0] / hor * dist, gz = cam.C[2] + d[2] / hor * dist;
    const double stripe = std::fmod(std::fabs(gx) / 5.0, 2.0) < 1.0 ? 1.0 : 0.85;
    const double fade = std::clamp(8.0 / dist, 0.05, 1.0);
    const double tex = vn.fbm(gx / 0.4, gz / 0.4, 3) * fade + 0.3 * vn.fbm(gx / 6, gz / 6, 2);
    Rgb g = scale(s.grass, stripe * (1 + 0.6 * tex));
    const double haze = std::clamp(dist / 600.0, 0.0, 0.6);
    return mix(g, s.horizon, haze);
  }
  const double t = std::pow(std::clamp(el / deg(50), 0.0, 1.0), 0.6);
  Rgb sky = mix(s.horizon, s.zenith, t);
  // Cloud layer at 1500 m in perspective.
  const double cl = 1500.0 / std::max(0.02, std::tan(el));
  const double cxw = d[0] / hor * cl, czw = d[2] / hor * cl;
  const double c = vn.fbm(cxw / 900.0 + 5, czw / 900.0 - 3, 5) + 0.5 * (s.cloud_cover - 0.5);
  if (c > 0) {
    const double a = std::clamp(c * 4, 0.0, 1.0) * s.cloud_amp + (1 - s.cloud_amp) * 0.0;
    const double body = std::clamp(0.5 + vn.fbm(cxw / 300.0, czw / 300.0, 3) * 1.5, 0.0, 1.0);
    sky = mix(sky, mix(s.cloud_base, s.cloud, body), std::min(1.0, a));
  }
  if (s.sun_amp > 0) {
    const double dsun = std::hypot(el - s.sun_el, (az - s.sun_az) * std::cos(el));
    const double glow = s.sun_amp * (std::exp(-0.5 * dsun * dsun / (s.sun_size * s.sun_size)) +
                                     0.15 * std::exp(-dsun / (4 * s.sun_size)));
    sky = {sky.r + glow, sky.g + glow * 0.97, sky.b + glow * 0.9};
  }
  return sky;
}

struct Marker {
  double x, y, u, v;
};

std::string json_num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

void write_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("cannot write " + tmp);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot move " + tmp);
}

std::string stem_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  return dot != std::string::npos && (slash == std::string::npos || dot > slash)
             ? path.substr(0, dot)
             : path;
}

int usage() {
  std::cerr
      << "usage: alt_render OUT.mp4 [--camera release|field] [--scene NAME[+NAME]] [--seed N]\n"
         "                  [--frames N]\n"
         "scenes: overcast bluesky evening backlit woods crowd, modifier: lens\n";
  return 2;
}

int run(int argc, char** argv) {
  if (argc < 2) return usage();
  std::string out = argv[1], camera = "release", scene_name = "bluesky";
  uint64_t seed = 1;
  long frames = -1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage();
    const std::string v = argv[++i];
    if (a == "--camera")
      camera = v;
    else if (a == "--scene")
      scene_name = v;
    else if (a == "--seed")
      seed = std::stoull(v);
    else if (a == "--frames")
      frames = std::stol(v);
    else
      return usage();
  }
  if (camera != "release" && camera != "field") return usage();
  const bool field = camera == "field";
  Rng rng(seed * 1000003ULL + (field ? 7 : 3));
  Scene sc = make_scene(scene_name, rng, field);
  ValueNoise vn(rng);

  // The throw.
  const double V0 = rng.u(13.0, 17.0), th0 = deg(rng.u(32, 42)), al0 = deg(rng.u(-4, 12)),
               q0 = rng.u(-6, 1), y0 = rng.u(1.9, 2.3);
  Javelin jv;
  const Rgb palette_body[] = {srgb(235, 200, 30), srgb(240, 120, 30), srgb(40, 90, 200),
                              srgb(235, 235, 230), srgb(60, 170, 70)};
  const Rgb palette_tip[] = {srgb(200, 30, 30), srgb(30, 30, 30), srgb(240, 240, 240)};
  jv.body = palette_body[rng.g() % 5];
  jv.tip = palette_tip[rng.g() % 3];
  jv.fin = rng.u() < 0.6 ? jv.body : (rng.u() < 0.5 ? srgb(30, 30, 35) : srgb(230, 230, 230));
  jv.spin_rad_s = rng.u(-15, 15);
  jv.roll0 = rng.u(0, kPi);
  const Flight fl = fly(V0, th0, al0, q0, y0, 4.0);

  // The camera.
  Camera cam;
  if (field) {
    cam.W = 1920;
    cam.H = 1080;
    cam.fps = rng.u() < 0.5 ? 50 : 60;
    cam.t0 = rng.u(0.002, 0.015);
    const double D = rng.u(50, 65), ppm = rng.u(46, 52);
    cam.f = ppm * D;
    cam.C[0] = rng.u(14, 20);
    cam.C[1] = rng.u(1.3, 1.8);
    cam.C[2] = -D;
    cam.aim(cam.C[0] + rng.u(-1.5, 1.5), rng.u(7.5, 9.0), deg(rng.u(-1, 1)));
  } else {
    cam.W = 640;
    cam.H = 512;
    cam.fps = rng.u() < 0.5 ? 400 : 500;
    cam.t0 = rng.u(0.0005, 0.004);
    const double D = rng.u(10, 13), ppm = rng.u(200, 230);
    cam.f = ppm * D;
    cam.C[0] = rng.u(0.6, 1.6);
    cam.C[1] = rng.u(1.4, 1.8);
    cam.C[2] = -D;
    cam.aim(rng.u(1.0, 1.3), rng.u(2.35, 2.6), deg(rng.u(-1.5, 1.5)));
  }
  cam.cx = 0.5 * (cam.W - 1) + rng.u(-6, 6);
  cam.cy = 0.5 * (cam.H - 1) + rng.u(-6, 6);
  if (sc.lens_k1 != 0) {
    // The shrink at the half-width from k1 r^2 + k2 r^4 there (k2 a tenth of the k1 term).
    const double r_edge = 0.5 * cam.W / cam.f, r2 = r_edge * r_edge;
    cam.k1 = sc.lens_k1 / r2 / 1.1;
    cam.k2 = 0.1 * cam.k1 / r2;
    cam.p1 = rng.u(-3e-4, 3e-4);
    cam.p2 = rng.u(-3e-4, 3e-4);
  }
  const double exposure = sc.exposure_frames > 0 ? sc.exposure_frames / cam.fps : sc.exposure_s;

  // Frames: release 60 (the README's release clips), field until the CoM is 0.3 m up.
  long n_frames = frames;
  if (n_frames < 0) {
    if (!field) {
      n_frames = 60;
    } else {
      double tl = fl.t.back();
      for (size_t i = 0; i < fl.t.size(); ++i)
        if (fl.y[i] < 0.3 && fl.t[i] > 0.1) {
          tl = fl.t[i];
          break;
        }
      n_frames = static_cast<long>((tl - cam.t0) * cam.fps) + 1;
    }
  }

  // Markers on poles in the plane: a 3 x 2 grid at rounded world positions inside the view.
  std::vector<Marker> markers;
  for (double fy : {0.8, 0.22})
    for (double fx : {0.07, 0.5, 0.93}) {
      double d[3], X, Y;
      cam.ray(fx * (cam.W - 1), fy * (cam.H - 1), d);
      if (!cam.on_plane(d, X, Y)) continue;
      Marker m{std::round(X * 10) / 10, std::round(Y * 10) / 10, 0, 0};
      cam.project(m.x, m.y, 0, m.u, m.v);
      markers.push_back(m);
    }
  const double pole_r = field ? 0.05 : 0.025, target_half = field ? 0.15 : 0.05;

  // Static background (linear), with poles and targets in the plane and a fence mesh.
  const int W = cam.W, H = cam.H;
  cv::Mat bg(H, W, CV_32FC3);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      double d[3];
      cam.ray(c, r, d);
      Rgb px = sky_or_ground(sc, cam, vn, d, c);
      double X, Y;
      if (cam.on_plane(d, X, Y)) {
        for (const auto& m : markers) {
          if (std::fabs(X - m.x) < target_half && std::fabs(Y - m.y) < target_half) {
            const bool black = (X < m.x) == (Y > m.y);
            px = black ? srgb(15, 15, 15) : srgb(245, 245, 245);
          } else if (std::fabs(X - m.x) < pole_r && Y < m.y && Y > 0) {
            px = srgb(225, 225, 220);
          }
        }
      }
      bg.at<cv::Vec3f>(r, c) =
          cv::Vec3f(static_cast<float>(px.b), static_cast<float>(px.g), static_cast<float>(px.r));
    }

  // People (standing/walking behind the plane) and birds.
  std::vector<Person> people;
  for (int i = 0; i < sc.people; ++i) {
    Person p;
    p.z = rng.u(field ? 20 : 8, field ? 80 : 25);
    p.x = cam.C[0] + rng.u(-0.45, 0.45) * (p.z - cam.C[2]) * W / cam.f;
    p.h = rng.u(1.55, 1.9);
    p.speed = rng.u() < 0.5 ? 0 : rng.u(-1.5, 1.5);
    p.phase = rng.u(0, 6.28);
    const Rgb shirts[] = {srgb(200, 40, 40), srgb(30, 60, 150), srgb(240, 240, 240),
                          srgb(30, 30, 30), srgb(230, 200, 40)};
    p.shirt = shirts[rng.g() % 5];
    p.legs = srgb(40, 45, 60);
    people.push_back(p);
  }
  struct Bird {
    double u, v, du, dv, span, phase;
  };
  std::vector<Bird> birds;
  for (int i = 0; i < sc.birds; ++i)
    birds.push_back({rng.u(0, W), rng.u(0.1, 0.7) * H, rng.u(-1, 1) * W / (field ? 80.0 : 120.0),
                     rng.u(-0.3, 0.3) * H / 200.0, rng.u(4, 9) * W / 1280.0, rng.u(0, 6.28)});

  // Vignetting map.
  cv::Mat vig(H, W, CV_32F);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const double rr = std::hypot(c - cam.cx, r - cam.cy) / std::hypot(0.5 * W, 0.5 * H);
      vig.at<float>(r, c) = static_cast<float>(std::pow(1 - sc.vignette * rr * rr, 2));
    }

  // Writer: H.264 if the build has it, else MJPG.
  const double cfps = cam.fps;
  cv::VideoWriter wr;
  for (const char* cc : {"avc1", "H264", "MJPG"}) {
    wr.open(out + ".tmp.mp4", cv::CAP_FFMPEG, cv::VideoWriter::fourcc(cc[0], cc[1], cc[2], cc[3]),
            cfps, cv::Size(W, H));
    if (wr.isOpened()) {
      std::cerr << "alt_render: codec " << cc << "\n";
      break;
    }
  }
  if (!wr.isOpened()) throw std::runtime_error("cannot open a video writer for " + out);

  const int S = field ? 4 : 3;                          // samples per pixel axis
  const char* png_env = std::getenv("ALT_RENDER_PNG");  // frame to also write as PNG
  const long png_frame = png_env ? std::atol(png_env) : -1;
  std::ostringstream truth;
  truth << "t_s,x_m,y_m,phi_deg,u_px,v_px,frame,in_view\n";
  constexpr int kTone = 8192;
  std::vector<float> tone(kTone);
  for (int k = 0; k < kTone; ++k) {
    const double y = std::pow(k / (kTone - 1.0), 1 / 2.2);
    tone[static_cast<size_t>(k)] =
        static_cast<float>(255 * (y < 0.85 ? y : 0.85 + 0.15 * std::tanh((y - 0.85) / 0.15)));
  }
  // Standard normal draws: a table of 2^20 read from a random start and stride per frame.
  std::mt19937_64 noise_rng(seed * 7777 + 1);
  std::vector<float> gauss(1u << 20);
  {
    std::normal_distribution<float> nd(0.f, 1.f);
    for (auto& g : gauss) g = nd(noise_rng);
  }
  for (long n = 0; n < n_frames; ++n) {
    const double t = cam.t0 + n / cam.fps;
    cv::Mat img = bg.clone();
    // People: a rectangle torso, legs and a round head, in linear colour.
    for (const auto& p : people) {
      const double px = p.x + p.speed * t;
      double u0, v0, u1, v1;
      if (!cam.project(px, 0, p.z, u0, v0) || !cam.project(px, p.h, p.z, u1, v1)) continue;
      const double hp = v0 - v1, wd = 0.28 * hp;
      auto col = [](const Rgb& c) { return cv::Scalar(c.b, c.g, c.r); };
      cv::rectangle(img, cv::Point2d(u0 - 0.5 * wd, v0 - 0.47 * hp),
                    cv::Point2d(u0 + 0.5 * wd, v0 - 0.82 * hp), col(p.shirt), cv::FILLED,
                    cv::LINE_AA);
      const double swing = p.speed != 0 ? 0.12 * hp * std::sin(p.phase + 6 * t) : 0.05 * hp;
      cv::line(img, cv::Point2d(u0, v0 - 0.47 * hp), cv::Point2d(u0 - swing, v0), col(p.legs),
               std::max(1, static_cast<int>(0.09 * hp)), cv::LINE_AA);
      cv::line(img, cv::Point2d(u0, v0 - 0.47 * hp), cv::Point2d(u0 + swing, v0), col(p.legs),
               std::max(1, static_cast<int>(0.09 * hp)), cv::LINE_AA);
      cv::circle(img, cv::Point2d(u0, v0 - 0.9 * hp), std::max(1, static_cast<int>(0.07 * hp)),
                 col(srgb(200, 160, 130)), cv::FILLED, cv::LINE_AA);
    }
    for (const auto& b : birds) {
      const double u = b.u + b.du * n, v = b.v + b.dv * n + 3 * std::sin(0.2 * n + b.phase);
      const double flap = b.span * 0.5 * std::sin(b.phase + 1.3 * n);
      const cv::Scalar c(lin(35), lin(35), lin(40));
      const int th = std::max(1, static_cast<int>(b.span / 4));
      cv::line(img, cv::Point2d(u - b.span, v - flap), cv::Point2d(u, v), c, th, cv::LINE_AA);
      cv::line(img, cv::Point2d(u + b.span, v - flap), cv::Point2d(u, v), c, th, cv::LINE_AA);
    }
    // The javelin: region of interest over the exposure.
    double X0, Y0, P0;
    fl.pose(t, X0, Y0, P0);
    const int n_sub_pose = 9;
    double umin = 1e9, vmin = 1e9, umax = -1e9, vmax = -1e9;
    for (int j = 0; j < n_sub_pose; ++j) {
      double X, Y, P;
      fl.pose(t + exposure * (j / (n_sub_pose - 1.0) - 0.5), X, Y, P);
      for (double a : {0.0, jv.L})
        for (double rr : {-0.08, 0.08}) {
          const double xa = X + (jv.com - a) * std::cos(P) - rr * std::sin(P),
                       ya = Y + (jv.com - a) * std::sin(P) + rr * std::cos(P);
          double u, v;
          if (!cam.project(xa, ya, 0, u, v)) continue;
          umin = std::min(umin, u);
          umax = std::max(umax, u);
          vmin = std::min(vmin, v);
          vmax = std::max(vmax, v);
        }
    }
    // Sub-frames: the tip's motion over the exposure, <= 0.35 px per step, at least 4.
    double ut0 = 0, vt0 = 0, ut1 = 0, vt1 = 0, Xa, Ya, Pa, Xb, Yb, Pb;
    fl.pose(t - 0.5 * exposure, Xa, Ya, Pa);
    fl.pose(t + 0.5 * exposure, Xb, Yb, Pb);
    cam.project(Xa + jv.com * std::cos(Pa), Ya + jv.com * std::sin(Pa), 0, ut0, vt0);
    cam.project(Xb + jv.com * std::cos(Pb), Yb + jv.com * std::sin(Pb), 0, ut1, vt1);
    const int n_sub =
        std::clamp(static_cast<int>(std::ceil(std::hypot(ut1 - ut0, vt1 - vt0) / 0.35)), 4, 96);
    const cv::Rect roi =
        cv::Rect(static_cast<int>(std::floor(umin)) - 2, static_cast<int>(std::floor(vmin)) - 2,
                 static_cast<int>(umax - umin) + 6, static_cast<int>(vmax - vmin) + 6) &
        cv::Rect(0, 0, W, H);
    if (roi.area() > 0) {
      // World points of every sample, once per frame.
      const int sw = roi.width * S, sh = roi.height * S;
      std::vector<double> wx(static_cast<size_t>(sw * sh)), wy(wx.size());
      std::vector<char> ok(wx.size());
      for (int r = 0; r < sh; ++r)
        for (int c = 0; c < sw; ++c) {
          const double u = roi.x + (c + 0.5) / S - 0.5, v = roi.y + (r + 0.5) / S - 0.5;
          double d[3];
          cam.ray(u, v, d);
          const size_t k = static_cast<size_t>(r * sw + c);
          ok[k] = cam.on_plane(d, wx[k], wy[k]);
        }
      std::vector<float> cov(wx.size(), 0.f), cr(wx.size(), 0.f), cg(wx.size(), 0.f),
          cb(wx.size(), 0.f);
      for (int j = 0; j < n_sub; ++j) {
        double X, Y, P;
        const double tj = t + exposure * ((j + 0.5) / n_sub - 0.5);
        fl.pose(tj, X, Y, P);
        const double ex = std::cos(P), ey = std::sin(P);
        const Javelin::Roll roll(jv.roll0 + jv.spin_rad_s * tj);
        // Light from world up: its lateral component on the +r side is cos(P).
        const double light_lat = sc.light_lat * std::cos(P);
        for (size_t k = 0; k < wx.size(); ++k) {
          if (!ok[k]) continue;
          const double dx = wx[k] - X, dy = wy[k] - Y;
          const double a = jv.com - (dx * ex + dy * ey), rr = -dx * ey + dy * ex;
          if (a < -0.01 || a > jv.L + 0.01 || std::fabs(rr) > 0.08) continue;
          Rgb c;
          if (!jv.shade(a, rr, roll, light_lat, c)) continue;
          cov[k] += 1.f;
          cr[k] += static_cast<float>(c.r * sc.jav_light);
          cg[k] += static_cast<float>(c.g * sc.jav_light);
          cb[k] += static_cast<float>(c.b * sc.jav_light);
        }
      }
      const float norm = 1.f / static_cast<float>(n_sub * S * S);
      for (int r = 0; r < roi.height; ++r)
        for (int c = 0; c < roi.width; ++c) {
          float sc_ = 0, sr = 0, sg = 0, sb = 0;
          for (int i = 0; i < S; ++i)
            for (int jj = 0; jj < S; ++jj) {
              const size_t k = static_cast<size_t>((r * S + i) * sw + c * S + jj);
              sc_ += cov[k];
              sr += cr[k];
              sg += cg[k];
              sb += cb[k];
            }
          cv::Vec3f& px = img.at<cv::Vec3f>(roi.y + r, roi.x + c);
          const float a = sc_ * norm;
          px = cv::Vec3f(px[0] * (1 - a) + sb * norm, px[1] * (1 - a) + sg * norm,
                         px[2] * (1 - a) + sr * norm);
        }
    }
    // Truth at mid-exposure.
    {
      double u = -1e9, v = -1e9;
      cam.project(X0, Y0, 0, u, v);
      int inside = 0;
      for (int i = 0; i <= 100; ++i) {
        const double a = jv.L * i / 100.0;
        double ua, va;
        if (cam.project(X0 + (jv.com - a) * std::cos(P0), Y0 + (jv.com - a) * std::sin(P0), 0, ua,
                        va) &&
            ua >= -0.5 && ua <= W - 0.5 && va >= -0.5 && va <= H - 0.5)
          ++inside;
      }
      char line[256];
      std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%ld,%.3f\n", t, X0, Y0,
                    P0 * 180 / kPi, u, v, n, inside / 101.0);
      truth << line;
    }
    // Optics, vignetting, exposure.
    cv::GaussianBlur(img, img, cv::Size(0, 0), sc.psf_sigma);
    std::vector<cv::Mat> ch;
    cv::split(img, ch);
    for (auto& m : ch) m = m.mul(vig) * sc.gain;
    cv::merge(ch, img);
    // Sensor: Poisson (Gaussian approximation) + read noise, in electrons.
    float* p = img.ptr<float>(0);
    const float fw = static_cast<float>(sc.full_well), rd = static_cast<float>(sc.read_e);
    size_t gi = noise_rng() & (gauss.size() - 1);
    const size_t stride = (noise_rng() % 997) * 2 + 1;
    for (size_t i = 0; i < img.total() * 3; ++i) {
      const float e = std::max(0.f, p[i]) * fw;
      gi = (gi + stride) & (gauss.size() - 1);
      const float noisy = e + std::sqrt(e + rd * rd) * gauss[gi];
      p[i] = std::clamp(noisy / fw, 0.f, 1.f);
    }
    // Tone curve: gamma 1/2.2 with a soft shoulder (a table over [0, 1], linearly
    // interpolated), then in-camera sharpening and 8 bits.
    for (size_t i = 0; i < img.total() * 3; ++i) {
      const float x = p[i] * static_cast<float>(kTone - 1);
      const int k = std::min(static_cast<int>(x), kTone - 2);
      p[i] = tone[static_cast<size_t>(k)] +
             (x - static_cast<float>(k)) *
                 (tone[static_cast<size_t>(k) + 1] - tone[static_cast<size_t>(k)]);
    }
    if (sc.sharpen > 0) {
      cv::Mat blurred;
      cv::GaussianBlur(img, blurred, cv::Size(0, 0), 1.2);
      img = img * (1 + sc.sharpen) - blurred * sc.sharpen;
    }
    cv::Mat out8;
    img.convertTo(out8, CV_8UC3);
    std::vector<uchar> buf;
    cv::imencode(".jpg", out8, buf, {cv::IMWRITE_JPEG_QUALITY, sc.jpeg});
    const cv::Mat decoded = cv::imdecode(buf, cv::IMREAD_COLOR);
    if (png_frame == n) cv::imwrite(stem_of(out) + ".frame.png", decoded);  // developer aid
    wr.write(decoded);
  }
  wr.release();

  // Calibration JSON and truth CSV.
  std::ostringstream js;
  js << "{\n \"camera\": \"" << camera << "\",\n \"fps\": " << json_num(cam.fps)
     << ",\n \"t0_s\": " << json_num(cam.t0) << ",\n \"image_size\": [" << W << ", " << H
     << "],\n \"pixel_origin\": \"center_of_top_left_pixel\",\n \"points\": [";
  for (size_t i = 0; i < markers.size(); ++i)
    js << (i ? ",\n  " : "\n  ") << "{\"pixel\": [" << json_num(markers[i].u) << ", "
       << json_num(markers[i].v) << "], \"world\": [" << json_num(markers[i].x) << ", "
       << json_num(markers[i].y) << "]}";
  js << "\n ]";
  if (cam.k1 != 0) {
    js << ",\n \"camera_matrix\": [[" << json_num(cam.f) << ", 0, " << json_num(cam.cx) << "], [0, "
       << json_num(cam.f) << ", " << json_num(cam.cy) << "], [0, 0, 1]],\n \"dist_coeffs\": ["
       << cam.k1 << ", " << cam.k2 << ", " << cam.p1 << ", " << cam.p2 << ", " << cam.k3 << "]";
  }
  js << ",\n \"rendered_by\": \"alt_render\", \"scene\": \"" << scene_name
     << "\", \"seed\": " << seed << ", \"exposure_s\": " << json_num(exposure) << "\n}\n";
  const std::string st = stem_of(out);
  write_text(st + ".calib.json", js.str());
  write_text(st + ".truth.csv", truth.str());
  if (std::rename((out + ".tmp.mp4").c_str(), out.c_str()) != 0)
    throw std::runtime_error("cannot move the video to " + out);
  std::cerr << "alt_render: wrote " << out << " (" << n_frames << " frames, " << W << " x " << H
            << ", V0 " << V0 << " m/s, exposure " << exposure * 1e3 << " ms)\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

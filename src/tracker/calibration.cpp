// Camera calibration: the plane homography from marker points, and the calibration JSON.
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <sys/stat.h>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/json_file.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/tracker.hpp"

namespace turbojav {
namespace {

using Mat3 = Eigen::Matrix3d;

Mat3 to_mat(const std::array<double, 9>& h) {
  Mat3 m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = h[i];
  return m;
}
std::array<double, 9> from_mat(const Mat3& m) {
  std::array<double, 9> h;
  for (int i = 0; i < 9; ++i) h[i] = m(i / 3, i % 3);
  return h;
}

// Hartley normalisation: centroid to the origin, mean distance sqrt(2).
Mat3 normaliser(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (auto& q : p) c += q;
  c /= static_cast<double>(p.size());
  double d = 0;
  for (auto& q : p) d += (q - c).norm();
  d /= static_cast<double>(p.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Mat3 T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

// Ratio of the smaller to the larger principal spread: 0 for collinear points.
double collinearity(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (auto& q : p) c += q;
  c /= static_cast<double>(p.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (auto& q : p) S += (q - c) * (q - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  const double lmax = es.eigenvalues()(1), lmin = std::max(0.0, es.eigenvalues()(0));
  return lmax > 0 ? std::sqrt(lmin / lmax) : 0.0;
}

Eigen::Vector2d apply(const Mat3& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  return q.head<2>() / q.z();
}

}  // namespace

Homography Homography::fit(const std::vector<CalibPoint>& points) {
  const size_t n = points.size();
  if (n < 4)
    throw InvalidInput("calibration points: " + std::to_string(n) +
                       " given, need at least 4 markers of known position");
  std::vector<Eigen::Vector2d> w(n), im(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& p = points[i];
    if (!std::isfinite(p.u_px) || !std::isfinite(p.v_px) || !std::isfinite(p.x_m) ||
        !std::isfinite(p.y_m))
      throw InvalidInput("calibration point " + std::to_string(i) + ": non-finite coordinate");
    w[i] = {p.x_m, p.y_m};
    im[i] = {p.u_px, p.v_px};
  }
  // 1e-3: a spread ratio below 1 in 1000 leaves the homography's off-line scale unmeasured.
  constexpr double kMinSpreadRatio = 1e-3;
  if (collinearity(w) < kMinSpreadRatio)
    throw InvalidInput(
        "calibration points: the world points are collinear, need at least 4 "
        "markers not all on one line");
  if (collinearity(im) < kMinSpreadRatio)
    throw InvalidInput(
        "calibration points: the pixel points are collinear, need at least 4 "
        "markers not all on one line");
  const Mat3 Tw = normaliser(w), Ti = normaliser(im);
  Eigen::MatrixXd A(2 * n, 9);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = apply(Tw, w[i]), b = apply(Ti, im[i]);
    const double x = a.x(), y = a.y(), u = b.x(), v = b.y();
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y, -v;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  // The null space must be one-dimensional: the second-smallest singular value well above 0.
  constexpr double kDegenerate = 1e-7;
  if (sv(7) < kDegenerate * sv(0))
    throw InvalidInput(
        "calibration points: degenerate configuration (three or more of only "
        "four points on one line?), need 4 markers in general position");
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Mat3 H = Ti.inverse() * Hn * Tw;
  // Gauss-Newton on the image residuals (the DLT minimises an algebraic error).
  auto residuals = [&](const Mat3& Hc, Eigen::VectorXd& r) {
    r.resize(2 * n);
    for (size_t i = 0; i < n; ++i) r.segment<2>(2 * i) = apply(Hc, w[i]) - im[i];
  };
  if (std::fabs(H(2, 2)) > 1e-12) H /= H(2, 2);
  Eigen::VectorXd r;
  residuals(H, r);
  for (int it = 0; it < 10 && n > 4; ++it) {
    Eigen::MatrixXd J(2 * n, 8);
    for (size_t i = 0; i < n; ++i) {
      const double x = w[i].x(), y = w[i].y();
      const Eigen::Vector3d q = H * Eigen::Vector3d(x, y, 1);
      const double u = q.x() / q.z(), v = q.y() / q.z(), iz = 1.0 / q.z();
      J.row(2 * i) << x * iz, y * iz, iz, 0, 0, 0, -u * x * iz, -u * y * iz;
      J.row(2 * i + 1) << 0, 0, 0, x * iz, y * iz, iz, -v * x * iz, -v * y * iz;
    }
    const Eigen::VectorXd dh = J.colPivHouseholderQr().solve(-r);
    Mat3 Hc = H;
    for (int k = 0; k < 8; ++k) Hc(k / 3, k % 3) += dh(k);
    Eigen::VectorXd rc;
    residuals(Hc, rc);
    if (!(rc.squaredNorm() < r.squaredNorm())) break;
    H = Hc;
    r = rc;
    if (dh.norm() < 1e-14) break;
  }
  if (!H.allFinite()) throw InvalidInput("calibration points: homography fit failed (non-finite)");
  return Homography(from_mat(H));
}

std::array<double, 2> Homography::to_pixel(double x_m, double y_m) const {
  const double X = h_[0] * x_m + h_[1] * y_m + h_[2], Y = h_[3] * x_m + h_[4] * y_m + h_[5],
               Z = h_[6] * x_m + h_[7] * y_m + h_[8];
  if (!(std::fabs(Z) > 1e-300))
    throw InvalidInput("Homography::to_pixel: world point maps to infinity");
  return {X / Z, Y / Z};
}

std::array<double, 2> Homography::to_world(double u_px, double v_px) const {
  const Eigen::Vector3d q = to_mat(h_).inverse() * Eigen::Vector3d(u_px, v_px, 1.0);
  return {q.x() / q.z(), q.y() / q.z()};
}

double Homography::px_per_m(double x_m, double y_m, double a_rad) const {
  constexpr double kStep_m = 0.05;
  const double dx = 0.5 * kStep_m * std::cos(a_rad), dy = 0.5 * kStep_m * std::sin(a_rad);
  const auto p = to_pixel(x_m - dx, y_m - dy), q = to_pixel(x_m + dx, y_m + dy);
  return std::hypot(q[0] - p[0], q[1] - p[1]) / kStep_m;
}

std::array<double, 2> LensDistortion::distort(double u_px, double v_px) const {
  if (!enabled) return {u_px, v_px};
  const auto& K = camera_matrix;
  const auto& d = dist_coeffs;
  const double x = (u_px - K[2]) / K[0], y = (v_px - K[5]) / K[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {K[0] * xd + K[2], K[4] * yd + K[5]};
}

std::array<double, 2> LensDistortion::undistort(double u_px, double v_px) const {
  if (!enabled) return {u_px, v_px};
  const cv::Matx33d K(camera_matrix.data());
  const cv::Matx<double, 1, 5> D(dist_coeffs.data());
  std::vector<cv::Point2d> src{{u_px, v_px}}, dst;
  // OpenCV's default is 5 fixed-point iterations, too few at a wide-angle lens's edge: iterate to
  // 1e-12 in the normalised coordinates (about 1e-9 px).
  cv::undistortPoints(
      src, dst, K, D, cv::noArray(), K,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  return {dst[0].x, dst[0].y};
}

std::array<double, 2> Calibration::to_world(double u_px, double v_px) const {
  const auto p = lens.undistort(u_px, v_px);
  return H.to_world(p[0], p[1]);
}

std::array<double, 2> Calibration::to_pixel(double x_m, double y_m) const {
  const auto p = H.to_pixel(x_m, y_m);
  return lens.distort(p[0], p[1]);
}

Calibration read_calibration_json(const std::string& path) {
  // The project's one JSON-file reader: "cannot open file for reading", "invalid JSON: ...",
  // "expected a JSON object", each a DataError naming the file.
  const nlohmann::json j = detail::read_json_file(path);
  Calibration c;
  c.source = path;
  auto num = [&](const nlohmann::json& v, const std::string& what) {
    if (!v.is_number()) throw DataError(path, 0, what + ": need a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw DataError(path, 0, what + ": need a finite number");
    return d;
  };
  if (j.contains("camera") && j["camera"].is_string()) c.camera = j["camera"].get<std::string>();
  if (!j.contains("fps"))
    throw DataError(path, 0, "missing \"fps\" (capture rate, frames per second)");
  c.fps = num(j["fps"], "\"fps\"");
  if (!(c.fps > 0)) throw DataError(path, 0, "\"fps\" = " + j["fps"].dump() + ", need fps > 0");
  if (j.contains("t0_s")) c.t0_s = num(j["t0_s"], "\"t0_s\"");
  if (j.contains("image_size")) {
    const auto& s = j["image_size"];
    if (!s.is_array() || s.size() != 2)
      throw DataError(path, 0, "\"image_size\": need [width, height]");
    const double wv = num(s[0], "\"image_size\"[0]"), hv = num(s[1], "\"image_size\"[1]");
    if (!(wv >= 1 && hv >= 1 && wv <= 1e5 && hv <= 1e5 && wv == std::floor(wv) &&
          hv == std::floor(hv)))
      throw DataError(path, 0, "\"image_size\": need whole numbers of pixels, 1 .. 100000");
    c.width_px = static_cast<int>(wv);
    c.height_px = static_cast<int>(hv);
  }
  if (!j.contains("points") || !j["points"].is_array())
    throw DataError(
        path, 0, "missing \"points\": need a list of {\"pixel\": [u, v], \"world\": [x_m, y_m]}");
  const auto& pts = j["points"];
  for (size_t i = 0; i < pts.size(); ++i) {
    const std::string where = "\"points\"[" + std::to_string(i) + "]";
    const auto& p = pts[i];
    if (!p.is_object() || !p.contains("pixel") || !p.contains("world"))
      throw DataError(path, 0, where + ": need {\"pixel\": [u, v], \"world\": [x_m, y_m]}");
    const auto &px = p["pixel"], &wd = p["world"];
    if (!px.is_array() || px.size() != 2) throw DataError(path, 0, where + ".pixel: need [u, v]");
    if (!wd.is_array() || wd.size() != 2)
      throw DataError(path, 0, where + ".world: need [x_m, y_m]");
    CalibPoint cp;
    cp.u_px = num(px[0], where + ".pixel[0]");
    cp.v_px = num(px[1], where + ".pixel[1]");
    cp.x_m = num(wd[0], where + ".world[0]");
    cp.y_m = num(wd[1], where + ".world[1]");
    c.points.push_back(cp);
  }
  // Lens distortion (optional): OpenCV's camera_matrix and dist_coeffs, both or neither.
  const bool has_k = j.contains("camera_matrix"), has_d = j.contains("dist_coeffs");
  if (has_k != has_d)
    throw DataError(path, 0,
                    std::string(has_k ? "\"camera_matrix\" given without \"dist_coeffs\""
                                      : "\"dist_coeffs\" given without \"camera_matrix\"") +
                        ": the lens model needs both (OpenCV's calibrateCamera output)");
  if (has_k) {
    const auto& K = j["camera_matrix"];
    if (!K.is_array() || K.size() != 3)
      throw DataError(path, 0,
                      "\"camera_matrix\": need 3 rows [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
    for (size_t r = 0; r < 3; ++r) {
      if (!K[r].is_array() || K[r].size() != 3)
        throw DataError(path, 0, "\"camera_matrix\"[" + std::to_string(r) + "]: need 3 numbers");
      for (size_t q = 0; q < 3; ++q)
        c.lens.camera_matrix[3 * r + q] =
            num(K[r][q], "\"camera_matrix\"[" + std::to_string(r) + "][" + std::to_string(q) + "]");
    }
    const auto& m = c.lens.camera_matrix;
    if (!(m[0] > 0 && m[4] > 0))
      throw DataError(path, 0, "\"camera_matrix\": need fx = [0][0] > 0 and fy = [1][1] > 0");
    if (m[3] != 0 || m[6] != 0 || m[7] != 0 || m[8] != 1)
      throw DataError(path, 0,
                      "\"camera_matrix\": need the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
    const auto& D = j["dist_coeffs"];
    if (!D.is_array() || (D.size() != 4 && D.size() != 5))
      throw DataError(path, 0,
                      "\"dist_coeffs\": need [k1, k2, p1, p2, k3] (5 numbers; 4 = k3 of 0)");
    for (size_t q = 0; q < D.size(); ++q)
      c.lens.dist_coeffs[q] = num(D[q], "\"dist_coeffs\"[" + std::to_string(q) + "]");
    c.lens.enabled = true;
  }
  std::vector<CalibPoint> ideal = c.points;  // the markers in the ideal (undistorted) image
  for (auto& p : ideal) {
    const auto q = c.lens.undistort(p.u_px, p.v_px);
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]))
      throw DataError(
          path, 0, "\"dist_coeffs\": a marker pixel cannot be undistorted (lens model diverges)");
    p.u_px = q[0];
    p.v_px = q[1];
  }
  try {
    c.H = Homography::fit(ideal);
  } catch (const InvalidInput& e) {
    throw DataError(path, 0, e.what());
  }
  double ss = 0;
  for (const auto& p : c.points) {
    const auto q = c.to_pixel(p.x_m, p.y_m);
    ss += (q[0] - p.u_px) * (q[0] - p.u_px) + (q[1] - p.v_px) * (q[1] - p.v_px);
  }
  c.reprojection_rms_px = std::sqrt(ss / static_cast<double>(c.points.size()));
  return c;
}

std::string default_calibration_path(const std::string& video_path) {
  std::string base = video_path;
  const auto slash = base.find_last_of('/');
  const auto dot = base.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash))
    base = base.substr(0, dot);
  const std::string p = base + ".calib.json";
  struct stat st;
  return stat(p.c_str(), &st) == 0 ? p : std::string();
}

}  // namespace turbojav

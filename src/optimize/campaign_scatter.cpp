// An athlete's release scatter from their campaign: the spread of the estimated releases less
// each throw's own estimation uncertainty (dispersion.hpp, scatter_from_estimates).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "turbojav/dispersion.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {

CampaignScatter scatter_from_estimates(const std::vector<ReleaseEstimate>& est) {
  detail::require(est.size() >= 3, "release estimates", static_cast<double>(est.size()),
                  ">= 3 throws for a spread");
  const int n = static_cast<int>(est.size());
  // (V0, theta0, phi0, phidot0, y0) in SI -> (V0, theta0 [deg], alpha0 = phi0 - theta0 [deg], phidot0, y0).
  Eigen::Matrix<double, 5, 5> J = Eigen::Matrix<double, 5, 5>::Zero();
  J(0, 0) = 1.0;
  J(1, 1) = rad_to_deg(1.0);
  J(2, 1) = -rad_to_deg(1.0);
  J(2, 2) = rad_to_deg(1.0);
  J(3, 3) = 1.0;
  J(4, 4) = 1.0;
  Eigen::MatrixXd X(n, 5);
  Eigen::Matrix<double, 5, 5> E = Eigen::Matrix<double, 5, 5>::Zero();
  for (int i = 0; i < n; ++i) {
    const Release& r = est[static_cast<size_t>(i)].release;
    X.row(i) << r.V0_mps, rad_to_deg(r.theta0_rad), rad_to_deg(r.alpha0_rad()), r.phidot0_rad_s,
        r.y0_m;
    E += J * est[static_cast<size_t>(i)].covariance * J.transpose();
  }
  E /= static_cast<double>(n);
  const Eigen::RowVectorXd mean = X.colwise().mean();
  const Eigen::MatrixXd D = X.rowwise() - mean;
  CampaignScatter out;
  out.n_throws = n;
  out.sample_covariance = (D.transpose() * D) / static_cast<double>(n - 1);
  out.estimation_covariance = E;
  std::array<double, 5> med{};
  for (int k = 0; k < 5; ++k) {
    std::vector<double> c(X.col(k).data(), X.col(k).data() + n);
    std::sort(c.begin(), c.end());
    med[k] = sorted_quantile(c, 0.5);
  }
  out.median.V0_mps = med[0];
  out.median.theta0_deg = med[1];
  out.median.alpha0_deg = med[2];
  out.median.phidot0_rad_s = med[3];
  out.median.y0_m = med[4];
  // Projection onto the positive semidefinite cone: negative eigenvalues (directions in which
  // the estimation noise explains all the spread) become zero.
  const Eigen::Matrix<double, 5, 5> diff = out.sample_covariance - E;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(0.5 * (diff + diff.transpose()));
  Eigen::Matrix<double, 5, 1> lam = es.eigenvalues();
  static const char* name[5] = {"V0", "theta0", "alpha0", "phidot0", "y0"};
  for (int k = 0; k < 5; ++k) {
    if (lam(k) >= 0.0) continue;
    int dom = 0;
    es.eigenvectors().col(k).cwiseAbs().maxCoeff(&dom);
    std::ostringstream os;
    os << "the estimation uncertainty explains all the spread along a direction dominated by "
       << name[dom] << " (eigenvalue " << format_double(lam(k)) << " set to 0)";
    out.notes.push_back(os.str());
    lam(k) = 0.0;
  }
  Eigen::Matrix<double, 5, 5> C =
      es.eigenvectors() * lam.asDiagonal() * es.eigenvectors().transpose();
  C = 0.5 * (C + C.transpose());
  out.scatter.covariance = C;
  for (int k = 0; k < 5; ++k) out.scatter.sd[k] = std::sqrt(std::max(0.0, C(k, k)));
  return out;
}

}  // namespace turbojav

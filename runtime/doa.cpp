// Least-squares direction of arrival and attitude rotation (see doa.h).
#include "runtime/doa.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace skyear {

namespace {

// Relative singular value below which G is treated as lacking that dimension.
constexpr double kRankTolerance = 1e-3;

Eigen::Vector3d Offset(const ArrayConfig& array, int m) {
  const auto& r = array.mics[m];
  const auto& r0 = array.mics[0];
  return {r[0] - r0[0], r[1] - r0[1], r[2] - r0[2]};
}

// argmin over unit u of |W^(1/2) (G u + V)|^2 = u^T A u + 2 b^T u + const, with A = G^T W G
// (eigenvalues lambda ascending, eigenvectors e) and b = G^T W V (gtv). Normalising the
// free solution instead is not the same: on a nearly planar array (circular7's centre mic
// 2 cm above a 10 cm ring) the free solution's normal part comes from the short baselines
// alone, and noise there tilts the direction by degrees, where |u| = 1 pins it from the
// well-measured in-plane part. The constrained minimum solves (A + mu I) u = -b with
// mu > -lambda_0 and |u| = 1 (the trust-region subproblem): in the eigenbasis
// u_i = -beta_i / (lambda_i + mu), and sum_i beta_i^2 / (lambda_i + mu)^2 = 1 has one root
// there, found by bisection on s = lambda_0 + mu (log scale).
Eigen::Vector3d UnitLeastSquares(const Eigen::Vector3d& lambda, const Eigen::Matrix3d& e, const Eigen::Vector3d& b) {
  const Eigen::Vector3d beta = e.transpose() * b;
  const double scale = beta.norm();
  auto squared_norm = [&](double s) {
    double n = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double d = lambda(i) - lambda(0) + s;
      n += beta(i) * beta(i) / (d * d);
    }
    return n;
  };
  auto at = [&](double s) {
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) u -= beta(i) / (lambda(i) - lambda(0) + s) * e.col(i);
    return u;
  };
  // |u(s)| <= scale / s, so s = scale is past the root; s = 1e-12 scale is before it unless
  // beta_0 is (numerically) 0: the "hard case", where u's part along e_0 is free.
  double lo = 1e-12 * scale, hi = scale;
  if (squared_norm(lo) < 1.0) {
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int i = 1; i < 3; ++i) u -= beta(i) / (lambda(i) - lambda(0)) * e.col(i);
    Eigen::Vector3d normal = e.col(0);
    if (normal.z() > 0) normal = -normal;  // as the planar rule: the ground side
    return u + std::sqrt(std::max(0.0, 1.0 - u.squaredNorm())) * normal;
  }
  for (int iteration = 0; iteration < 100 && hi > lo * (1 + 1e-15); ++iteration) {
    const double mid = std::sqrt(lo * hi);
    (squared_norm(mid) > 1.0 ? lo : hi) = mid;
  }
  return at(hi);
}

}  // namespace

DoaEstimate EstimateDoa(const ArrayConfig& array, const std::vector<double>& tdoas) {
  return EstimateDoa(array, tdoas, {});
}

DoaEstimate EstimateDoa(const ArrayConfig& array, const std::vector<double>& tdoas,
                        const std::vector<double>& weights, PlaneSide side) {
  array.Validate();
  const int num_mics = array.num_mics();
  if (static_cast<int>(tdoas.size()) != num_mics)
    throw InputError("doa: tdoas: expected " + std::to_string(num_mics) + " values (one per mic, tdoas[0] = 0), got " +
                     std::to_string(tdoas.size()));
  for (int m = 0; m < num_mics; ++m)
    if (!std::isfinite(tdoas[m])) throw InputError("doa: tdoas[" + std::to_string(m) + "] is not finite");
  if (!weights.empty() && static_cast<int>(weights.size()) != num_mics)
    throw InputError("doa: weights: expected " + std::to_string(num_mics) + " values (one per mic) or none, got " +
                     std::to_string(weights.size()));
  for (size_t m = 0; m < weights.size(); ++m)
    if (!(weights[m] >= 0) || !std::isfinite(weights[m]))
      throw InputError("doa: weights[" + std::to_string(m) + "]: expected a finite number >= 0, got " +
                       std::to_string(weights[m]));

  // The normal equations are 3 x 3, so everything below stays fixed-size: an eigen
  // decomposition of G^T G gives G's singular directions (singular values squared).
  std::vector<Eigen::Vector3d> offsets(num_mics);
  for (int m = 1; m < num_mics; ++m) offsets[m] = Offset(array, m);
  auto decompose = [&](const std::vector<double>& w) {
    Eigen::Matrix3d gtg = Eigen::Matrix3d::Zero();
    for (int m = 1; m < num_mics; ++m) gtg += (w.empty() ? 1.0 : w[m]) * offsets[m] * offsets[m].transpose();
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(gtg);
  };
  // Ascending eigenvalues: dimension i is observable when sqrt(lambda_i / lambda_max) >= tolerance.
  auto observable = [](const Eigen::Vector3d& lambda, int i) {
    return lambda(2) > 0 && lambda(i) >= kRankTolerance * kRankTolerance * lambda(2);
  };
  const Eigen::Vector3d geometry = decompose({}).eigenvalues();
  if (!observable(geometry, 1))
    throw ConfigError("array.mics: the microphones of array '" + array.name +
                      "' are collinear, so no direction of arrival is observable");
  const auto eig = decompose(weights);
  const Eigen::Vector3d lambda = eig.eigenvalues();
  if (!observable(lambda, 1))
    throw InputError("doa: weights: the microphones with weight > 0 are fewer than 3 or collinear");

  const double c = array.speed_of_sound;
  std::vector<double> path(num_mics, 0.0);  // V_m = c (t_m - t_0)
  Eigen::Vector3d gtv = Eigen::Vector3d::Zero();
  for (int m = 1; m < num_mics; ++m) {
    path[m] = c * (tdoas[m] - tdoas[0]);
    gtv += (weights.empty() ? 1.0 : weights[m]) * path[m] * offsets[m];
  }

  DoaEstimate est;
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.z() > 0) normal = -normal;  // the ground side of the array plane
  // u = -(G^T G)^+ G^T V over the observable directions (all three unless planar).
  auto solve = [&](bool planar) {
    est.planar = planar;
    Eigen::Vector3d solution = Eigen::Vector3d::Zero();
    for (int i = planar ? 1 : 0; i < 3; ++i)
      solution -= (eig.eigenvectors().col(i).dot(gtv) / lambda(i)) * eig.eigenvectors().col(i);
    est.solution_norm = solution.norm();
    if (planar) {
      if (est.solution_norm <= 1.0)
        est.u = solution + std::sqrt(1.0 - est.solution_norm * est.solution_norm) * normal;
      else
        est.u = solution / est.solution_norm;
    } else if (est.solution_norm > 0) {
      est.u = UnitLeastSquares(lambda, eig.eigenvectors(), gtv);
    }
    est.u.normalize();
  };
  solve(!observable(lambda, 0));
  const bool flat = geometry(0) < kFlatArrayRatio * kFlatArrayRatio * geometry(2);
  if (side == PlaneSide::kGround && !est.planar && flat && est.u.dot(normal) < 0) {
    solve(true);
    est.ground_side_forced = true;
  }

  double misfit = 0.0, weight_sum = 0.0;
  for (int m = 1; m < num_mics; ++m) {
    const double w = weights.empty() ? 1.0 : weights[m];
    const double e = path[m] + offsets[m].dot(est.u);
    misfit += w * e * e;
    weight_sum += w;
  }
  est.residual = std::sqrt(misfit / weight_sum);
  const double sample_path = c / array.sample_rate;
  est.quality = std::exp(-0.5 * (est.residual / sample_path) * (est.residual / sample_path));
  est.azimuth = std::atan2(est.u.y(), est.u.x());
  est.elevation = std::asin(std::clamp(est.u.z(), -1.0, 1.0));
  return est;
}

Eigen::Vector3d DirectionFromAngles(double azimuth, double elevation) {
  return {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation)};
}

Eigen::Matrix3d BodyToWorld(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RotateBodyToWorld(const Eigen::Vector3d& body, double roll, double pitch, double yaw) {
  return BodyToWorld(roll, pitch, yaw) * body;
}

}  // namespace skyear

// Robust least-squares intersection of rays (see localizer.h).
#include "runtime/localizer.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void LocalizerOptions::Validate() const {
  RequirePositive(huber_delta, "localizer.huber_delta");
  if (irls_iterations < 0)
    throw ConfigError("localizer.irls_iterations: expected >= 0, got " + std::to_string(irls_iterations));
  RequirePositive(convergence_tol, "localizer.convergence_tol");
  if (!(max_condition > 1) || !std::isfinite(max_condition))
    throw ConfigError("localizer.max_condition: expected a finite number > 1, got " + std::to_string(max_condition));
  if (!(max_relative_uncertainty >= 0) || !std::isfinite(max_relative_uncertainty))
    throw ConfigError("localizer.max_relative_uncertainty: expected a finite number >= 0 (0: no test), got " +
                      std::to_string(max_relative_uncertainty));
  if (!(doa_sigma_deg > 0 && doa_sigma_deg < 90))
    throw ConfigError("localizer.doa_sigma_deg: expected 0 < degrees < 90, got " + std::to_string(doa_sigma_deg));
  if (!std::isfinite(ground_z)) throw ConfigError("localizer.ground_z: expected a finite number");
  RequirePositive(ground_sigma, "localizer.ground_sigma");
}

namespace {

double ConditionNumber(const Eigen::Matrix3d& symmetric) {
  const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(symmetric, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(eig(0) > 1e-15 * eig(2))) return std::numeric_limits<double>::infinity();
  return eig(2) / eig(0);
}

}  // namespace

void CheckRay(const Ray& ray, const std::string& name) {
  if (!ray.origin.allFinite()) throw InputError(name + ".origin is not finite");
  if (!ray.direction.allFinite()) throw InputError(name + ".direction is not finite");
  if (!(ray.direction.norm() > 1e-12)) throw InputError(name + ".direction is zero");
  if (!(ray.weight >= 0) || !std::isfinite(ray.weight))
    throw InputError(name + ".weight: expected a finite number >= 0, got " + std::to_string(ray.weight));
}

LocalizationResult IntersectRays(const std::vector<Ray>& rays, const LocalizerOptions& options) {
  options.Validate();
  std::vector<Eigen::Vector3d> directions(rays.size());
  LocalizationResult result;
  for (size_t k = 0; k < rays.size(); ++k) {
    const Ray& ray = rays[k];
    CheckRay(ray, "localizer: rays[" + std::to_string(k) + "]");
    directions[k] = ray.direction / ray.direction.norm();
    result.rays_used += ray.weight > 0;
  }
  if (result.rays_used < 2) {
    result.reason = "need at least 2 rays with weight > 0, got " + std::to_string(result.rays_used);
    return result;
  }

  const double prior_weight = options.use_ground_prior ? 1.0 / (options.ground_sigma * options.ground_sigma) : 0.0;
  std::vector<double> huber(rays.size(), 1.0);
  // angular_weights: (r_ref / r_k)^2 from the previous estimate, r_ref the nearest ray's range.
  std::vector<double> range_factor(rays.size(), 1.0);
  Eigen::Matrix3d normal_rays;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // Solves with the current Huber weights; false (with the reason set) when ill-conditioned.
  auto solve = [&](int iteration) {
    normal_rays.setZero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < rays.size(); ++k) {
      const double w = rays[k].weight * huber[k] * range_factor[k];
      if (w <= 0) continue;
      const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - directions[k] * directions[k].transpose();
      normal_rays += w * projector;
      rhs += w * projector * rays[k].origin;
    }
    result.condition = ConditionNumber(normal_rays);
    if (!(result.condition <= options.max_condition)) {
      std::ostringstream why;
      why << "rays are near-parallel: the condition number of sum w P is " << result.condition << " > max_condition "
          << options.max_condition;
      if (iteration > 0) why << " after down-weighting outliers (IRLS iteration " << iteration << ")";
      result.reason = why.str();
      return false;
    }
    Eigen::Matrix3d normal = normal_rays;
    normal(2, 2) += prior_weight;
    rhs.z() += prior_weight * options.ground_z;
    position = normal.ldlt().solve(rhs);
    return true;
  };
  auto miss = [&](size_t k) -> Eigen::Vector3d {
    const Eigen::Vector3d offset = position - rays[k].origin;
    return offset - directions[k] * directions[k].dot(offset);
  };

  if (!solve(0)) return result;
  for (int iteration = 1; iteration <= options.irls_iterations; ++iteration) {
    double r_ref = std::numeric_limits<double>::infinity();
    std::vector<double> ranges(rays.size(), 1.0);
    if (options.angular_weights) {
      for (size_t k = 0; k < rays.size(); ++k) {
        ranges[k] = std::max(1.0, (position - rays[k].origin).norm());
        if (rays[k].weight > 0) r_ref = std::min(r_ref, ranges[k]);
      }
    }
    for (size_t k = 0; k < rays.size(); ++k) {
      // The miss as seen from the nearest ray's range: an angle, when angular_weights.
      const double scale = options.angular_weights ? r_ref / ranges[k] : 1.0;
      const double distance = miss(k).norm() * scale;
      huber[k] = distance <= options.huber_delta ? 1.0 : options.huber_delta / distance;
      range_factor[k] = scale * scale;
    }
    const Eigen::Vector3d previous = position;
    if (!solve(iteration)) return result;
    result.iterations = iteration;
    if ((position - previous).norm() < options.convergence_tol) break;
  }

  double weighted_sq = 0.0, sq = 0.0;
  for (size_t k = 0; k < rays.size(); ++k) {
    if (rays[k].weight <= 0) continue;
    const double d2 = miss(k).squaredNorm();
    weighted_sq += rays[k].weight * huber[k] * range_factor[k] * d2;
    sq += d2;
    result.downweighted += huber[k] < 1.0;
    result.rays_behind += directions[k].dot(position - rays[k].origin) < 0;
  }
  int dof = 2 * result.rays_used - 3;
  Eigen::Matrix3d normal = normal_rays;
  if (options.use_ground_prior) {
    const double dz = position.z() - options.ground_z;
    weighted_sq += prior_weight * dz * dz;
    normal(2, 2) += prior_weight;
    ++dof;
  }
  const double unit_variance = weighted_sq / dof;
  result.covariance = unit_variance * normal.inverse();
  result.covariance = 0.5 * (result.covariance + result.covariance.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(result.covariance);
  for (int i = 0; i < 3; ++i) {
    // Eigen sorts ascending; the result lists the largest axis first.
    result.ellipsoid_semi_axes(i) = std::sqrt(kChiSquare3Dof95 * std::max(0.0, eig.eigenvalues()(2 - i)));
    result.ellipsoid_axes.col(i) = eig.eigenvectors().col(2 - i);
  }
  result.rms_distance = std::sqrt(sq / result.rays_used);
  result.huber_weights = huber;
  for (size_t k = 0; k < rays.size(); ++k)
    if (rays[k].weight <= 0) result.huber_weights[k] = 0.0;
  result.position = position;
  double range = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < rays.size(); ++k)
    if (rays[k].weight > 0) range = std::min(range, (position - rays[k].origin).norm());
  result.range = range;
  const double sigma = options.doa_sigma_deg * M_PI / 180.0;
  Eigen::Matrix3d angular_information = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < rays.size(); ++k) {
    if (rays[k].weight <= 0) continue;
    const double r = std::max(1e-3, (position - rays[k].origin).norm());
    angular_information += (Eigen::Matrix3d::Identity() - directions[k] * directions[k].transpose()) / (r * r * sigma * sigma);
  }
  const double smallest_information = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(angular_information).eigenvalues()(0);
  result.angular_semi_axis = smallest_information > 0 ? std::sqrt(kChiSquare3Dof95 / smallest_information)
                                                      : std::numeric_limits<double>::infinity();
  const double semi_axis = std::max(result.ellipsoid_semi_axes(0), result.angular_semi_axis);
  if (options.max_relative_uncertainty > 0 && !(semi_axis <= options.max_relative_uncertainty * range)) {
    std::ostringstream why;
    why << "the range is not determined: the longest 95% semi-axis (" << semi_axis << " m; from the misses "
        << result.ellipsoid_semi_axes(0) << " m, from " << options.doa_sigma_deg << " deg per ray " << result.angular_semi_axis
        << " m) exceeds max_relative_uncertainty " << options.max_relative_uncertainty
        << " x the distance to the nearest observation (" << range << " m)";
    result.reason = why.str();
    return result;
  }
  result.ok = true;
  return result;
}

}  // namespace skyear

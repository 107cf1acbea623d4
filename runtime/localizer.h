// Continuous localisation (Theorem 2 of the paper): the point nearest, in weighted least
// squares, to the rays (UAV position p_k, world-frame DoA d_k) of K observations,
// s* = (sum w_k P_k)^-1 sum w_k P_k p_k with P_k = I - d_k d_k^T. A few wrong DoAs (an
// echo, a rotor harmonic) must not drag the estimate, so it is refined by iteratively
// reweighted least squares with Huber weights on each ray's perpendicular miss distance.
// Rays are treated as full lines: a point behind an observer is reported, not excluded.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace skyear {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      // p_k, world frame, metres
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  // d_k, world frame; normalised on use
  // Inverse variance (1/m^2) of the ray's perpendicular miss distance at the source; only
  // ratios matter for the position, the scale matters beside the ground prior.
  double weight = 1.0;
};

struct LocalizerOptions {
  // Perpendicular distance (m) up to which a ray keeps its full weight; beyond it the
  // weight falls as huber_delta / distance, so a ray's pull is bounded.
  double huber_delta = 2.0;
  int irls_iterations = 20;      // 0: plain weighted least squares
  // Weigh each ray by (r_ref / r_k)^2, its range r_k from the previous IRLS estimate against
  // the nearest ray's r_ref, and apply huber_delta to the miss scaled the same way: the fit
  // then minimises angular misses. A DoA's error is an angle, so its miss distance grows with
  // range, and without this the far rays (up to the consensus' max_range_m) pull hardest.
  // Needs irls_iterations > 0.
  bool angular_weights = true;
  double convergence_tol = 1e-6;  // m; stop when the estimate moves less
  // Largest condition number of sum w_k P_k accepted; near-parallel rays meet far away
  // and badly. Two rays at angle theta give about 4 / theta^2 (1e5: about 0.36 degrees).
  double max_condition = 1e5;
  // Largest accepted ratio of the longest 95% semi-axis to the fix's distance from the
  // nearest ray origin. Rays that are not parallel but nearly so, or all from about one
  // place, pass the condition test and still leave the range unknown: a fix less sure than
  // its own range says nothing, and is refused with the reason. 0: no such test. The
  // semi-axis tested is the larger of the residual ellipsoid's (below) and that of rays each
  // off by doa_sigma_deg, because with few rays the residual misses can be small by chance
  // (two rays always nearly meet somewhere).
  double max_relative_uncertainty = 1.0;
  double doa_sigma_deg = 2.0;  // a ray's a-priori angular error, for the test above only
  // Known ground height: adds the pseudo-observation z = ground_z with standard deviation
  // ground_sigma (m), i.e. (1 / ground_sigma^2) e_z e_z^T to the normal matrix. It does
  // not rescue a degenerate ray geometry: the rays alone must pass the condition test.
  bool use_ground_prior = false;
  double ground_z = 0.0;
  double ground_sigma = 1.0;

  template <class V>
  void Visit(V& v) {
    v("huber_delta", huber_delta);
    v("irls_iterations", irls_iterations);
    v("angular_weights", angular_weights);
    v("convergence_tol", convergence_tol);
    v("max_condition", max_condition);
    v("max_relative_uncertainty", max_relative_uncertainty);
    v("doa_sigma_deg", doa_sigma_deg);
    v("use_ground_prior", use_ground_prior);
    v("ground_z", ground_z);
    v("ground_sigma", ground_sigma);
  }
  void Validate() const;
};

struct LocalizationResult {
  bool ok = false;
  std::string reason;  // why not ok
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // sigma0^2 (sum w'_k P_k + prior)^-1, w'_k = w_k x final Huber weight, with the variance
  // of unit weight sigma0^2 = (sum w'_k |e_k|^2 + prior term) / (2 K + [1] - 3) estimated
  // from the perpendicular misses e_k (two per ray, three unknowns): the covariance of a
  // linearised least squares whose weights are right up to one common scale.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  // 95% error ellipsoid (chi-square, 3 dof: 7.815): semi-axis lengths in metres, largest
  // first, and their unit directions as the matching columns of ellipsoid_axes.
  Eigen::Vector3d ellipsoid_semi_axes = Eigen::Vector3d::Zero();
  Eigen::Matrix3d ellipsoid_axes = Eigen::Matrix3d::Identity();
  int rays_used = 0;    // rays with weight > 0
  // Final Huber weight of each ray, in input order (1: full weight; 0 for unused rays).
  std::vector<double> huber_weights;
  int downweighted = 0;  // rays whose final Huber weight is below 1 (likely outliers)
  double range = 0.0;    // distance from the position to the nearest ray origin (m)
  // Longest 95% semi-axis (m) if every ray were off by doa_sigma_deg: (sum P_k / (r_k sigma)^2)^-1.
  double angular_semi_axis = 0.0;
  int rays_behind = 0;   // rays whose origin sees the position behind it (d_k . (s - p_k) < 0)
  double rms_distance = 0.0;  // RMS perpendicular miss distance over the rays used, metres
  double condition = 0.0;     // condition number of the final sum w'_k P_k
  int iterations = 0;         // IRLS iterations run
};

// Throws InputError, `name` + ".origin" (".direction", ".weight") and what is wrong, for a
// ray IntersectRays cannot use: a non-finite origin or direction, a zero direction, or a
// negative or non-finite weight. name: e.g. "localizer: rays[3]".
void CheckRay(const Ray& ray, const std::string& name);

// Throws InputError naming the ray for a non-finite origin or direction, a zero
// direction or a negative or non-finite weight, and ConfigError for invalid options;
// too few or near-parallel rays give ok = false with the reason.
LocalizationResult IntersectRays(const std::vector<Ray>& rays, const LocalizerOptions& options = {});

// 95% quantile of the chi-square distribution with 3 degrees of freedom.
constexpr double kChiSquare3Dof95 = 7.815;

}  // namespace skyear

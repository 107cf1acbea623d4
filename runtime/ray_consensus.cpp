// Hypotheses of mutually consistent rays, and the position of the best-supported one (see
// ray_consensus.h).
#include "runtime/ray_consensus.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

namespace {

constexpr double kDegree = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegree;
}

// Largest distance between two of the points, by the farthest-point heuristic (two passes):
// never above the true diameter, and equal to it for points along a route.
template <class Distance>
double Diameter(const std::vector<Eigen::Vector3d>& points, Distance distance) {
  if (points.size() < 2) return 0.0;
  size_t far = 0;
  double best = -1;
  for (size_t i = 1; i < points.size(); ++i)
    if (const double d = distance(points[0], points[i]); d > best) best = d, far = i;
  best = 0;
  for (size_t i = 0; i < points.size(); ++i) best = std::max(best, distance(points[far], points[i]));
  return best;
}

}  // namespace

void RayConsensusOptions::Validate() const {
  if (!(max_elevation_deg >= -90 && max_elevation_deg <= 90))
    throw ConfigError("consensus.max_elevation_deg: expected -90 to 90 degrees, got " + std::to_string(max_elevation_deg));
  if (!(consistency_deg > 0 && consistency_deg < 90))
    throw ConfigError("consensus.consistency_deg: expected 0 < degrees < 90, got " + std::to_string(consistency_deg));
  if (min_rays < 2) throw ConfigError("consensus.min_rays: expected >= 2, got " + std::to_string(min_rays));
  if (!(min_spread_deg >= 0 && min_spread_deg < 180))
    throw ConfigError("consensus.min_spread_deg: expected 0 <= degrees < 180, got " + std::to_string(min_spread_deg));
  RequirePositive(max_range_m, "consensus.max_range_m");
  if (!(min_pair_angle_deg > 0 && min_pair_angle_deg < 90))
    throw ConfigError("consensus.min_pair_angle_deg: expected 0 < degrees < 90, got " + std::to_string(min_pair_angle_deg));
  if (pair_with_last < 0) throw ConfigError("consensus.pair_with_last: expected >= 0 (0: all), got " + std::to_string(pair_with_last));
  if (max_hypotheses < 2)
    throw ConfigError("consensus.max_hypotheses: expected >= 2, got " + std::to_string(max_hypotheses));
  if (refine_top < 1) throw ConfigError("consensus.refine_top: expected >= 1, got " + std::to_string(refine_top));
}

std::string SkySideReason(const Eigen::Vector3d& world_direction, const RayConsensusOptions& options) {
  const double norm = world_direction.norm();
  if (!(norm > 0)) return "no direction";
  const double elevation = std::asin(std::clamp(world_direction.z() / norm, -1.0, 1.0)) / kDegree;
  if (elevation <= options.max_elevation_deg) return {};
  std::ostringstream why;
  why.precision(3);
  why << "sky-side: world elevation " << elevation << " deg is above max_elevation_deg " << options.max_elevation_deg
      << " (a ground victim is below the horizon)";
  return why.str();
}

RayConsensus::RayConsensus(const RayConsensusOptions& options)
    : options_(options),
      cos_consistency_(std::cos(options.consistency_deg * kDegree)),
      cos_pair_(std::cos(options.min_pair_angle_deg * kDegree)) {
  options_.Validate();
}

bool RayConsensus::Agrees(const Ray& ray, const Eigen::Vector3d& unit_direction, const Eigen::Vector3d& point) const {
  if (!(ray.weight > 0)) return false;
  const Eigen::Vector3d offset = point - ray.origin;
  const double distance = offset.norm();
  if (!(distance > 0) || distance > options_.max_range_m) return false;
  return unit_direction.dot(offset) >= cos_consistency_ * distance;
}

std::vector<int> RayConsensus::AgreeingRays(const Eigen::Vector3d& point) const {
  std::vector<int> agreeing;
  for (size_t k = 0; k < rays_.size(); ++k)
    if (Agrees(rays_[k], directions_[k], point)) agreeing.push_back(static_cast<int>(k));
  return agreeing;
}

void RayConsensus::Add(const Ray& ray) {
  const size_t k = rays_.size();
  CheckRay(ray, "consensus: rays[" + std::to_string(k) + "]");
  rays_.push_back(ray);
  directions_.push_back(ray.direction.normalized());
  if (!options_.enabled || !(ray.weight > 0)) return;
  const Eigen::Vector3d& d = directions_[k];

  for (Hypothesis& h : hypotheses_)
    if (Agrees(ray, d, h.point)) ++h.support, h.weight += ray.weight;

  // The new ray with each earlier one: the midpoint of their closest approach, if it lies
  // ahead of both and both point at it.
  const size_t first = options_.pair_with_last > 0 && weighted_.size() > static_cast<size_t>(options_.pair_with_last)
                           ? weighted_.size() - options_.pair_with_last
                           : 0;
  for (size_t p = first; p < weighted_.size(); ++p) {
    const size_t j = weighted_[p];
    const Eigen::Vector3d& e = directions_[j];
    const double b = d.dot(e);
    if (b > cos_pair_) continue;  // near-parallel (or one ray twice)
    const Eigen::Vector3d w = ray.origin - rays_[j].origin;
    if (w.norm() > 2 * options_.max_range_m) continue;
    const double denominator = 1 - b * b;
    const double t_new = (b * e.dot(w) - d.dot(w)) / denominator;
    const double t_old = (e.dot(w) - b * d.dot(w)) / denominator;
    if (!(t_new > 0 && t_old > 0)) continue;
    const Eigen::Vector3d point = 0.5 * (ray.origin + t_new * d + rays_[j].origin + t_old * e);
    if (!Agrees(ray, d, point) || !Agrees(rays_[j], e, point)) continue;
    Hypothesis h;
    h.point = point;
    for (size_t i = 0; i <= k; ++i)
      if (Agrees(rays_[i], directions_[i], point)) ++h.support, h.weight += rays_[i].weight;
    hypotheses_.push_back(h);
  }
  weighted_.push_back(static_cast<int>(k));
  if (static_cast<int>(hypotheses_.size()) > options_.max_hypotheses) Prune();
}

void RayConsensus::Prune() {
  // Keep the better-supported half; stable, so equal support keeps the older proposal.
  std::stable_sort(hypotheses_.begin(), hypotheses_.end(),
                   [](const Hypothesis& a, const Hypothesis& b) { return a.support > b.support; });
  hypotheses_.resize(hypotheses_.size() / 2);
}

ConsensusFix RayConsensus::Locate(const LocalizerOptions& localizer) const {
  ConsensusFix out;
  out.hypotheses = static_cast<int>(hypotheses_.size());
  if (!options_.enabled) {
    out.fix = IntersectRays(rays_, localizer);
    for (size_t k = 0; k < rays_.size(); ++k)
      if (rays_[k].weight > 0) out.agreeing.push_back(static_cast<int>(k));
    out.support = out.fix.rays_used;
    return out;
  }
  const int weighted = static_cast<int>(weighted_.size());
  if (hypotheses_.empty()) {
    out.fix.rays_used = 0;
    out.fix.reason = "no two of the " + std::to_string(weighted) + " rays meet ahead of both within max_range_m " +
                     std::to_string(options_.max_range_m) + " m at an angle of at least min_pair_angle_deg";
    out.outliers = weighted;
    return out;
  }

  // Every proposal, best-supported first (index order breaks ties): the first refine_top
  // are refined, and the runner-up is looked for down the same order.
  std::vector<int> order(hypotheses_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const Hypothesis &x = hypotheses_[a], &y = hypotheses_[b];
    if (x.support != y.support) return x.support > y.support;
    if (x.weight != y.weight) return x.weight > y.weight;
    return a < b;
  });

  struct Refined {
    LocalizationResult fix;
    std::vector<int> agreeing;
    double spread_deg = 0, baseline_m = 0;
  };
  auto refine = [&](const Hypothesis& h) {
    Refined r;
    r.agreeing = AgreeingRays(h.point);
    // Fit, re-select the agreeing rays at the fit, and fit again while they change: three
    // re-selections at most, the last set always fitted.
    for (int pass = 0;; ++pass) {
      std::vector<Ray> subset;
      for (int k : r.agreeing) subset.push_back(rays_[k]);
      r.fix = IntersectRays(subset, localizer);
      if (!r.fix.ok || pass == 3) break;
      std::vector<int> again = AgreeingRays(r.fix.position);
      if (again == r.agreeing) break;
      if (static_cast<int>(again.size()) < 2) break;  // keep the last fit and its set
      r.agreeing = std::move(again);
    }
    const Eigen::Vector3d at = r.fix.ok ? r.fix.position : h.point;
    std::vector<Eigen::Vector3d> origins, bearings;
    for (int k : r.agreeing) {
      origins.push_back(rays_[k].origin);
      bearings.push_back((rays_[k].origin - at).normalized());
    }
    r.baseline_m = Diameter(origins, [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); });
    r.spread_deg = Diameter(bearings, [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return AngleDeg(a, b); });
    // Why this hypothesis makes no position (empty: it does).
    std::ostringstream why;
    why.precision(4);
    const int support = static_cast<int>(r.agreeing.size());
    double range = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& o : origins) range = std::min(range, (o - at).norm());
    if (support < options_.min_rays)
      why << "the best-supported hypothesis has " << support << " agreeing rays, fewer than min_rays " << options_.min_rays;
    else if (range > options_.max_range_m)
      why << "the best-supported hypothesis is " << range << " m from its nearest observation, beyond max_range_m "
          << options_.max_range_m;
    else if (r.spread_deg < options_.min_spread_deg)
      why << "the best-supported hypothesis (" << support << " rays, baseline " << r.baseline_m << " m) is seen over "
          << r.spread_deg << " deg, less than min_spread_deg " << options_.min_spread_deg << ": its range is not determined";
    else if (!r.fix.ok)
      why << "the best-supported hypothesis (" << support << " rays): " << r.fix.reason;
    r.fix.ok = why.str().empty();
    if (!r.fix.ok) r.fix.reason = why.str();
    return r;
  };

  Refined chosen;
  bool found = false;
  Refined first;
  const int tries = std::min(static_cast<int>(order.size()), options_.refine_top);
  for (int i = 0; i < tries && !found; ++i) {
    Refined r = refine(hypotheses_[order[i]]);
    if (i == 0) first = r;
    if (r.fix.ok) chosen = std::move(r), found = true;
  }
  if (!found) chosen = std::move(first);

  out.fix = chosen.fix;
  out.support = static_cast<int>(chosen.agreeing.size());
  out.outliers = weighted - out.support;
  out.spread_deg = chosen.spread_deg;
  out.baseline_m = chosen.baseline_m;
  out.agreeing = chosen.agreeing;
  out.fix.rays_used = out.support;
  // The runner-up: the best-supported proposal outside the reported one's agreement cone at
  // its nearest observation (so not the same source proposed by other pairs).
  const Eigen::Vector3d at = chosen.fix.ok ? chosen.fix.position : hypotheses_[order[0]].point;
  double nearest = std::numeric_limits<double>::infinity();
  for (int k : chosen.agreeing) nearest = std::min(nearest, (rays_[k].origin - at).norm());
  if (!std::isfinite(nearest)) nearest = 0;
  const double apart = std::max(1.0, nearest * std::tan(options_.consistency_deg * kDegree));
  // ...and made mostly of other rays than the reported one's agreeing rays. Best first; the
  // shared-ray count costs a pass over those rays, so at most kRunnerUpChecks proposals are
  // checked.
  constexpr int kRunnerUpChecks = 2000;
  int runner_up = -1, checks = 0;
  for (int i : order) {
    const Hypothesis& h = hypotheses_[i];
    if ((h.point - at).norm() <= apart) continue;
    if (++checks > kRunnerUpChecks) break;
    int shared = 0;
    for (int k : chosen.agreeing) shared += Agrees(rays_[k], directions_[k], h.point);
    if (2 * shared < h.support) {
      runner_up = i;
      break;
    }
  }
  if (runner_up >= 0) {
    out.runner_up_support = hypotheses_[runner_up].support;
    out.runner_up = hypotheses_[runner_up].point;
  }
  return out;
}

ConsensusFix LocateByConsensus(const std::vector<Ray>& rays, const RayConsensusOptions& options,
                               const LocalizerOptions& localizer) {
  RayConsensus consensus(options);
  for (const Ray& r : rays) consensus.Add(r);
  return consensus.Locate(localizer);
}

}  // namespace skyear

// Positions only from consistent evidence. The rays of a flight do not all point at the
// victim: a Sentinel false alarm gives rays at a rotor, an echo or nothing, and a window of
// poor DoA gives a ray anywhere. Intersecting them all (IntersectRays alone) averages a
// victim with whatever else was heard, and rays of false alarms from one stretch of the
// route can meet far away in a fix whose residuals look fine. So the rays are grouped into
// hypotheses: every pair of rays from well-separated viewpoints proposes the point where
// they meet, each proposal collects the rays that point at it within consistency_deg, and
// the best-supported proposal that passes the evidence tests (enough agreeing rays, seen
// from viewpoints that subtend a stated angle at it, within hearing range) is refined by
// IntersectRays over its agreeing rays alone. Rays that disagree with it are outliers of
// that fix, not evidence; rays pointing above the horizon are refused before they get here
// (a victim is on the ground, below the UAV).
//
// RayConsensus is incremental (Add one ray at a time, Locate whenever), so a flight's cost
// is about one pass over the pairs, not one per ray; the result depends only on the rays
// and their order.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "runtime/localizer.h"

namespace skyear {

struct RayConsensusOptions {
  // false: every ray into one IntersectRays (the behaviour before hypotheses, for comparison).
  bool enabled = true;
  // A ray whose world-frame elevation is above this is sky-side and refused: a ground
  // victim seen from a UAV above the ground is below the horizon.
  double max_elevation_deg = 0.0;
  // A ray agrees with a position when it points within this angle of it. Several times the
  // Responder's DoA error on usable rays (a few degrees), well below the angle between a
  // victim and a rotor or an echo.
  double consistency_deg = 10.0;
  // A position needs this many agreeing rays...
  int min_rays = 4;
  // ...whose origins, seen from the position, span at least this angle: the triangulation
  // angle, the baseline relative to the range. Below it the range along the rays is a guess
  // (rays from one stretch of the route meet anywhere along their common direction).
  double min_spread_deg = 10.0;
  // No position farther than this from the nearest agreeing ray's origin: a voice is not
  // detected from there (the Sentinel's detection falls to nothing within tens of metres,
  // docs/results), so such a meeting point is made of rays of something else.
  double max_range_m = 100.0;
  // A pair of rays proposes a point only when their directions differ by at least this
  // angle (nearly parallel rays meet at an arbitrary range).
  double min_pair_angle_deg = 1.0;
  // A new ray proposes with this many of the latest rays of weight > 0 before it (0: all).
  // The rays of one pass by a victim come within a minute of each other, and every proposal
  // still counts the support of all rays, old and new; the bound keeps a long flight's cost
  // per ray flat.
  int pair_with_last = 64;
  // Proposals kept at most; beyond, the least supported half is dropped (a long flight).
  int max_hypotheses = 50000;
  // Proposals refined, best-supported first, until one passes the tests.
  int refine_top = 8;

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("max_elevation_deg", max_elevation_deg);
    v("consistency_deg", consistency_deg);
    v("min_rays", min_rays);
    v("min_spread_deg", min_spread_deg);
    v("max_range_m", max_range_m);
    v("min_pair_angle_deg", min_pair_angle_deg);
    v("pair_with_last", pair_with_last);
    v("max_hypotheses", max_hypotheses);
    v("refine_top", refine_top);
  }
  void Validate() const;
};

// Empty if a ray with this world direction may be used, else why not ("sky-side: ...").
std::string SkySideReason(const Eigen::Vector3d& world_direction, const RayConsensusOptions& options);

struct ConsensusFix {
  // The refined position over the agreeing rays (ok = false with the reason when no
  // hypothesis passes the tests; reason then names the best one's failure).
  LocalizationResult fix;
  int support = 0;          // agreeing rays of the reported hypothesis
  int outliers = 0;         // rays with weight > 0 that disagree with it
  double spread_deg = 0;    // angle its agreeing origins span at the position
  double baseline_m = 0;    // largest distance between two agreeing origins
  std::vector<int> agreeing;  // indices (in Add order) of the agreeing rays
  int hypotheses = 0;       // proposals held
  // The best-supported proposal outside the reported one's agreement cone (consistency_deg
  // at its nearest observation, at least 1 m) and sharing less than half its rays with it:
  // another source, or the false alarms'. Its support (0: none) and its point, unrefined.
  int runner_up_support = 0;
  Eigen::Vector3d runner_up = Eigen::Vector3d::Zero();
};

class RayConsensus {
 public:
  explicit RayConsensus(const RayConsensusOptions& options = {});

  // Throws InputError naming the ray as IntersectRays does. Rays of weight 0 are kept (their
  // indices count) but never agree with anything.
  void Add(const Ray& ray);
  ConsensusFix Locate(const LocalizerOptions& localizer) const;
  int rays() const { return static_cast<int>(rays_.size()); }
  int hypotheses() const { return static_cast<int>(hypotheses_.size()); }

 private:
  struct Hypothesis {
    Eigen::Vector3d point;
    int support = 0;
    double weight = 0;  // sum of the agreeing rays' weights (ties)
  };
  bool Agrees(const Ray& ray, const Eigen::Vector3d& unit_direction, const Eigen::Vector3d& point) const;
  std::vector<int> AgreeingRays(const Eigen::Vector3d& point) const;
  void Prune();

  RayConsensusOptions options_;
  double cos_consistency_, cos_pair_;
  std::vector<Ray> rays_;
  std::vector<Eigen::Vector3d> directions_;  // unit
  std::vector<int> weighted_;                // indices of the rays with weight > 0
  std::vector<Hypothesis> hypotheses_;
};

// All rays at once (tests, offline use).
ConsensusFix LocateByConsensus(const std::vector<Ray>& rays, const RayConsensusOptions& options,
                               const LocalizerOptions& localizer = {});

}  // namespace skyear

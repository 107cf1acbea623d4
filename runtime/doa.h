// Direction of arrival from the TDoAs of one observation (Theorem 1 of the paper, with
// the sign DESIGN.md fixes): with TDoA_m = t_m - t_0 and u the unit vector from the array
// towards the source, a plane wave gives c TDoA_m = -(r_m - r_0)^T u, so
// u minimises |G u + V| over unit vectors (weighted), G_m = (r_m - r_0)^T, V_m = c TDoA_m:
// for a consistent plane wave the free least-squares solution -(G^T G)^-1 G^T V, which
// has unit length; with noisy TDoAs the constrained minimum, which for a nearly planar
// array is far better than normalising the free solution (doa.cpp says why).
// A planar array cannot tell the two sides of its plane apart (G^T G has rank 2): the
// in-plane part is solved by least squares and the normal part follows from |u| = 1, on
// the side towards the ground (body -z on a UAV). Also the attitude rotation that turns
// a body-frame direction into the world frame.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "audio/array.h"

namespace skyear {

struct DoaEstimate {
  // Body frame (x forward, y left, z up), unit length, from the array towards the source.
  Eigen::Vector3d u = -Eigen::Vector3d::UnitZ();
  // atan2(u_y, u_x), in (-pi, pi]: 0 straight ahead (+x), +pi/2 to the left (+y),
  // counter-clockwise seen from above.
  double azimuth = 0.0;
  // asin(u_z), in [-pi/2, pi/2]: 0 in the x-y plane, -pi/2 straight down (-z).
  double elevation = 0.0;
  // RMS over the mics used (weighted, when weights are given) of c TDoA_m + (r_m - r_0)^T u
  // for the returned unit u: the path-length misfit in metres.
  double residual = 0.0;
  // exp(-(residual / (c / sample_rate))^2 / 2): 1 when the TDoAs fit one plane wave to
  // well below one sample, 0.61 at a misfit of one sample of path, 0.01 at three.
  double quality = 0.0;
  // |free least-squares solution| (the in-plane part for a planar array);
  // 1 for a consistent plane wave. Above 1 on a planar array the in-plane part alone is
  // too long, and u is put in the array plane.
  double solution_norm = 0.0;
  bool planar = false;  // solved with the planar-array rule
  // PlaneSide::kGround moved a sky-side solution of a flat array to the ground side (planar
  // is then true as well).
  bool ground_side_forced = false;
};

// Which side of the array plane a flat array's solution may lie on. kFree: where the TDoAs
// put it (a planar array, which cannot tell, still takes the ground side). kGround: a
// solution on the sky side of the plane (body +z side) of an array flatter than
// kFlatArrayRatio is replaced by the planar rule's ground-side one. On such an array the
// normal component comes from the short out-of-plane baselines alone (circular7: a centre
// mic 2 cm above a 10 cm ring), so at low SNR its sign is noise, and a ground victim is
// below a flying UAV. A truly 3-D array is left alone: its sky-side rays are refused later.
enum class PlaneSide { kFree, kGround };
// The array counts as flat when its smallest singular direction's singular value (of the
// mic offsets from mic 0) is below this fraction of the largest.
constexpr double kFlatArrayRatio = 0.5;

// tdoas[m] = t_m - t_0 in seconds for every mic (tdoas[0] = 0; a common offset cancels).
// weights (optional, one per mic, >= 0; weights[0] is unused) weight each mic's equation,
// e.g. by its GCC-PHAT peak; weight 0 drops the mic. The array is planar when the smallest
// singular value of G is below 1e-3 of the largest.
// Throws InputError naming the field for a wrong count or a non-finite or negative value,
// and ConfigError for an invalid or collinear array (no direction is observable).
DoaEstimate EstimateDoa(const ArrayConfig& array, const std::vector<double>& tdoas);
DoaEstimate EstimateDoa(const ArrayConfig& array, const std::vector<double>& tdoas,
                        const std::vector<double>& weights, PlaneSide side = PlaneSide::kFree);

// Unit vector of an azimuth and elevation as DoaEstimate defines them.
Eigen::Vector3d DirectionFromAngles(double azimuth, double elevation);

// Body to world rotation for roll, pitch, yaw in radians, ZYX (yaw, then pitch, then roll
// about the turned axes): R = Rz(yaw) Ry(pitch) Rx(roll), world = R body. Both frames are
// right-handed with z up (body x forward, y left; world e.g. x east, y north), and each
// angle turns counter-clockwise about its axis seen from the axis' positive end. So
// positive yaw turns the nose to the left, positive roll lowers the right side (-y), and,
// because y points left, positive pitch lowers the nose.
Eigen::Matrix3d BodyToWorld(double roll, double pitch, double yaw);
Eigen::Vector3d RotateBodyToWorld(const Eigen::Vector3d& body, double roll, double pitch, double yaw);

}  // namespace skyear

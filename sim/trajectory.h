#pragma once
// Smooth flight trajectories for the simulator.
//
// A plan is a piecewise-linear reference in time: position keys (t, p_world) and yaw keys
// (t, yaw, unwrapped). The trajectory is the uniform quintic B-spline whose control points
// are the reference sampled at their Greville abscissae (the centres of their basis
// functions), for position and yaw alike. The spline is C4, reproduces straight legs at
// constant speed and hovers exactly, and rounds corners over about 3 knot spacings.
//
// The attitude follows the quadrotor model (Mellinger and Kumar, ICRA 2011): body z is
// the thrust direction a_world - g_world, body x is the yaw heading projected onto the
// plane normal to body z. Angular velocity and acceleration are exact: the attitude is
// evaluated on second-order dual numbers carrying (jerk, snap) and (yaw rate, yaw
// acceleration), giving R, dR/dt and d2R/dt2 without finite differences.
//
// Time t_ns is relative to the start of the flight. Outside the reference's time span the
// reference is held constant, so the trajectory comes to rest there.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/se3.h"
#include "sim/flight_config.h"

namespace perch::sim {

constexpr double kGravity = 9.81;  // m/s^2, along -z of the world

struct PositionKey {
  double t_s = 0.0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
};

struct YawKey {
  double t_s = 0.0;
  double yaw = 0.0;  // rad, unwrapped (consecutive keys may differ by more than pi)
};

class FlightTrajectory {
 public:
  struct State {
    int64_t t_ns = 0;
    Eigen::Matrix3d R_world_body = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
    Eigen::Vector3d a_world = Eigen::Vector3d::Zero();
    Eigen::Vector3d omega_body = Eigen::Vector3d::Zero();  // angular velocity, body frame
    Eigen::Vector3d alpha_body = Eigen::Vector3d::Zero();  // angular acceleration, body frame

    core::SE3d T_world_body() const { return core::SE3d(R_world_body, p_world); }
    // What an ideal accelerometer in the body frame reads: R^T (a - g).
    Eigen::Vector3d SpecificForceBody() const;
  };

  // Keys must be sorted by time (equal times allowed) and non-empty; duration_s > 0 and
  // knot_spacing_s > 0. Throws DegenerateInputError when they are not.
  FlightTrajectory(std::vector<PositionKey> position_keys, std::vector<YawKey> yaw_keys,
                   double knot_spacing_s, double duration_s);

  State At(int64_t t_ns) const;
  int64_t duration_ns() const { return duration_ns_; }
  double knot_spacing_s() const { return knot_spacing_s_; }

  // The piecewise-linear reference itself (the plan the spline smooths).
  Eigen::Vector3d ReferencePosition(double t_s) const;
  double ReferenceYaw(double t_s) const;

 private:
  // Control point index range [first, first + 6) and the local parameter u in [0, 1).
  void Segment(double t_s, int* first, double* u) const;

  std::vector<PositionKey> position_keys_;
  std::vector<YawKey> yaw_keys_;
  double knot_spacing_s_;
  int64_t duration_ns_;
  double origin_s_;  // time of knot 0
  std::vector<Eigen::Vector3d> position_control_;
  std::vector<double> yaw_control_;
};

// The flight plan of `config` (hover, climb, survey pattern, transit, descent, hover) as a
// trajectory, from start_offset_s into the plan on (see FlightConfig). Throws
// DegenerateInputError when the fixed parts of the plan do not fit in start_offset_s +
// duration_s or the result would tilt more than kMaxTiltDeg.
FlightTrajectory PlanFlight(const FlightConfig& config);

constexpr double kMaxTiltDeg = 45.0;

}  // namespace perch::sim

#include "sim/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/lie.h"
#include "core/time.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

FlightConfig SurveyConfig() {
  FlightConfig config;
  config.duration_s = 60.0;
  config.start_altitude = 1.0;  // take off
  config.lawnmower.lanes = 3;
  return config;
}

int64_t Ns(double t_s) { return core::SecondsToNs(t_s); }

double YawOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

TEST(FlightTrajectoryTest, StraightLegsAndHoversAreReproducedExactly) {
  // Hover 10 s at the origin, then 3 m/s along +y for 20 s, then hover.
  const Eigen::Vector3d p0(0.0, 0.0, 5.0);
  const Eigen::Vector3d p1(0.0, 60.0, 5.0);
  FlightTrajectory trajectory({{0.0, p0}, {10.0, p0}, {30.0, p1}, {40.0, p1}}, {{0.0, kPi / 2}},
                              0.5, 40.0);
  // Farther than 3 knot spacings from a corner, the spline equals the plan.
  for (const double t_s : {0.0, 4.0, 8.4}) {
    const auto state = trajectory.At(Ns(t_s));
    EXPECT_NEAR((state.p_world - p0).norm(), 0.0, 1e-12) << t_s;
    EXPECT_NEAR(state.v_world.norm(), 0.0, 1e-12) << t_s;
    EXPECT_NEAR(state.omega_body.norm(), 0.0, 1e-12) << t_s;
    EXPECT_NEAR(YawOf(state.R_world_body), kPi / 2, 1e-12);
  }
  for (const double t_s : {11.6, 20.0, 28.4}) {
    const auto state = trajectory.At(Ns(t_s));
    EXPECT_NEAR((state.p_world - trajectory.ReferencePosition(t_s)).norm(), 0.0, 1e-9) << t_s;
    EXPECT_NEAR((state.v_world - Eigen::Vector3d(0, 3, 0)).norm(), 0.0, 1e-9) << t_s;
    EXPECT_NEAR(state.a_world.norm(), 0.0, 1e-9) << t_s;
    EXPECT_NEAR(
        (state.R_world_body - Eigen::Matrix3d(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ())))
            .norm(),
        0.0, 1e-9);
    EXPECT_NEAR((state.SpecificForceBody() - Eigen::Vector3d(0, 0, kGravity)).norm(), 0.0, 1e-9);
  }
  // Accelerating along +y pitches the body so that its z axis leans towards +y.
  const auto accelerating = trajectory.At(Ns(10.0));
  EXPECT_GT(accelerating.a_world.y(), 0.5);
  EXPECT_GT(accelerating.R_world_body.col(2).y(), 0.05);
  EXPECT_NEAR(accelerating.R_world_body.col(2).x(), 0.0, 1e-12);
}

TEST(FlightTrajectoryTest, DerivativesMatchFiniteDifferences) {
  const FlightTrajectory trajectory = PlanFlight(SurveyConfig());
  constexpr double kH = 1e-4;
  for (double t_s = 0.37; t_s < 60.0; t_s += 2.9) {
    const auto before = trajectory.At(Ns(t_s - kH));
    const auto state = trajectory.At(Ns(t_s));
    const auto after = trajectory.At(Ns(t_s + kH));
    EXPECT_NEAR((state.v_world - (after.p_world - before.p_world) / (2 * kH)).norm(), 0.0, 1e-6);
    EXPECT_NEAR((state.a_world - (after.v_world - before.v_world) / (2 * kH)).norm(), 0.0, 1e-6);
    const Eigen::Vector3d omega =
        core::LogSO3(Eigen::Matrix3d(before.R_world_body.transpose() * after.R_world_body)) /
        (2 * kH);
    EXPECT_NEAR((state.omega_body - omega).norm(), 0.0, 1e-6) << t_s;
    EXPECT_NEAR((state.alpha_body - (after.omega_body - before.omega_body) / (2 * kH)).norm(), 0.0,
                1e-5)
        << t_s;
    EXPECT_NEAR(
        (state.R_world_body.transpose() * state.R_world_body - Eigen::Matrix3d::Identity()).norm(),
        0.0, 1e-12);
  }
}

TEST(FlightTrajectoryTest, AccelerationAndAngularVelocityAreContinuousAtKnots) {
  const FlightConfig config = SurveyConfig();
  const FlightTrajectory trajectory = PlanFlight(config);
  double largest_omega = 0.0;
  for (double t_s = config.knot_spacing_s; t_s < config.duration_s; t_s += config.knot_spacing_s) {
    // Knots lie on multiples of the knot spacing; compare the two segments 1 ns apart.
    const auto left = trajectory.At(Ns(t_s) - 1);
    const auto right = trajectory.At(Ns(t_s));
    EXPECT_NEAR((left.a_world - right.a_world).norm(), 0.0, 1e-7) << t_s;
    EXPECT_NEAR((left.omega_body - right.omega_body).norm(), 0.0, 1e-7) << t_s;
    EXPECT_NEAR((left.alpha_body - right.alpha_body).norm(), 0.0, 1e-7) << t_s;
    largest_omega = std::max(largest_omega, right.omega_body.norm());
  }
  EXPECT_GT(largest_omega, 0.1);  // the check covers real turns, not only straight legs
}

TEST(PlanFlightTest, FollowsThePlanFromTakeOffToDescent) {
  FlightConfig config = SurveyConfig();
  config.landing_target = {5.0, -3.0};
  const FlightTrajectory trajectory = PlanFlight(config);
  EXPECT_EQ(trajectory.duration_ns(), Ns(60.0));

  const auto start = trajectory.At(0);
  EXPECT_NEAR((start.p_world - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(start.v_world.norm(), 0.0, 1e-9);
  const auto end = trajectory.At(trajectory.duration_ns());
  EXPECT_NEAR((end.p_world - Eigen::Vector3d(5, -3, config.descent_altitude)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(end.v_world.norm(), 0.0, 1e-6);

  // Mid-lane (lanes along +-x, 40 m long), farther from the lane ends than the yaw ramp
  // (1 s) plus the spline's reach (3 s) at 2.5 m/s: at survey altitude and speed, facing
  // along the track. Lane 0 ends at about 36 s; lane 1 is cut for the transit.
  int lane_samples = 0;
  for (double t_s = 0.0; t_s < 38.0; t_s += 0.5) {
    const auto state = trajectory.At(Ns(t_s));
    if (std::abs(state.v_world.x()) < config.speed - 1e-6 || std::abs(state.p_world.x()) > 9.0) {
      continue;
    }
    ++lane_samples;
    EXPECT_NEAR(state.p_world.z(), config.altitude, 1e-6);
    const Eigen::Vector3d body_x = state.R_world_body.col(0);
    EXPECT_NEAR(body_x.dot(state.v_world.normalized()), 1.0, 1e-6) << t_s;
  }
  EXPECT_GT(lane_samples, 10);
}

TEST(PlanFlightTest, FixedYawKeepsTheHeading) {
  FlightConfig config = SurveyConfig();
  config.yaw_mode = YawMode::kFixed;
  config.yaw_deg = 30.0;
  const FlightTrajectory trajectory = PlanFlight(config);
  for (double t_s = 0.0; t_s <= 60.0; t_s += 1.3) {
    const auto state = trajectory.At(Ns(t_s));
    // Z-X-Y Euler yaw: body y stays perpendicular to the heading, whatever the tilt.
    const Eigen::Vector3d body_y = state.R_world_body.col(1);
    EXPECT_NEAR(std::atan2(-body_y.x(), body_y.y()), 30.0 * kPi / 180.0, 1e-9) << t_s;
  }
}

TEST(PlanFlightTest, SpiralStaysInItsAnnulus) {
  FlightConfig config;
  config.duration_s = 120.0;
  config.pattern = SurveyPattern::kSpiral;
  config.center = {3.0, -2.0};
  config.start = {5.0, -2.0};  // on the start radius
  const FlightTrajectory trajectory = PlanFlight(config);
  double largest_radius = 0.0;
  for (double t_s = 0.0; t_s <= 120.0; t_s += 0.25) {
    const auto state = trajectory.At(Ns(t_s));
    largest_radius =
        std::max(largest_radius, (state.p_world.head<2>() - Eigen::Vector2d(3, -2)).norm());
  }
  EXPECT_LT(largest_radius, config.spiral.max_radius);
  EXPECT_GT(largest_radius, config.spiral.max_radius - 1.0);  // 120 s reach the outer turn
}

TEST(PlanFlightTest, InFlightStartRecordsTheLaterPartOfThePlan) {
  FlightConfig config = SurveyConfig();
  config.start_altitude = config.altitude;
  config.initial_hover_s = 0.0;
  config.start = {-20.0, -4.0};  // the start of the first lane
  FlightConfig whole = config;
  whole.duration_s = 65.0;
  config.start_offset_s = 5.0;  // a multiple of the knot spacing: the same spline control points
  const FlightTrajectory recorded = PlanFlight(config);
  const FlightTrajectory planned = PlanFlight(whole);
  EXPECT_EQ(recorded.duration_ns(), Ns(60.0));
  for (double t_s = 0.0; t_s <= 60.0; t_s += 0.7) {
    const auto a = recorded.At(Ns(t_s));
    const auto b = planned.At(Ns(t_s + 5.0));
    EXPECT_NEAR((a.p_world - b.p_world).norm(), 0.0, 1e-9) << t_s;
    EXPECT_NEAR((a.R_world_body - b.R_world_body).norm(), 0.0, 1e-9) << t_s;
    EXPECT_NEAR((a.omega_body - b.omega_body).norm(), 0.0, 1e-9) << t_s;
  }
  // Already at speed along the lane at t = 0, 12.5 m into it; the end stays the plan's end.
  const auto start = recorded.At(0);
  EXPECT_NEAR((start.v_world - Eigen::Vector3d(config.speed, 0, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((start.p_world - Eigen::Vector3d(-7.5, -4.0, 5.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(start.a_world.norm(), 0.0, 1e-9);
  const auto end = recorded.At(recorded.duration_ns());
  EXPECT_NEAR(end.p_world.z(), config.descent_altitude, 1e-6);
  EXPECT_NEAR(end.v_world.norm(), 0.0, 1e-6);
}

TEST(PlanFlightTest, RejectsPlansThatDoNotFitOrTiltTooMuch) {
  FlightConfig config = SurveyConfig();
  config.altitude = 10.0;
  config.duration_s = 12.0;  // hovers 5 s + climb 9 s
  EXPECT_THROW(PlanFlight(config), core::DegenerateInputError);
  config.duration_s = 9.0;
  config.start_offset_s = 5.0;
  try {
    PlanFlight(config);
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_STREQ(e.what(),
                 "flight.start_offset_s + duration_s = 14.0 s leaves no time for the survey: "
                 "hovers, climb, descent and transit take 21.0 s");
  }

  config = SurveyConfig();
  config.speed = 12.0;
  config.knot_spacing_s = 0.2;
  try {
    PlanFlight(config);
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_NE(std::string(e.what()).find("lower flight.speed"), std::string::npos) << e.what();
  }
}

// A flight of 1e6 s would exhaust memory (the IMU and ground truth are held in memory).
TEST(FlightConfigTest, DurationAndStartOffsetHaveAnUpperBound) {
  FlightConfig config = SurveyConfig();
  config.duration_s = 3600.0;
  EXPECT_NO_THROW(config.Validate());
  for (double* value : {&config.duration_s, &config.start_offset_s}) {
    const double kept = *value;
    *value = 1e6;
    try {
      config.Validate();
      FAIL() << "expected ConfigValueError";
    } catch (const core::ConfigValueError& e) {
      EXPECT_STREQ(e.what(), "must be at most 3600 s (got 1e+06)");
    }
    *value = kept;
  }
}

}  // namespace
}  // namespace perch::sim

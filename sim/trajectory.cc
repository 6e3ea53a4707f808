#include "sim/trajectory.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "core/lie.h"
#include "core/time.h"
#include "sim/uniform_bspline.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Forward-mode dual number; Dual<Dual<double>> carries a value with its first and second
// derivative along one direction (time).
template <class T>
struct Dual {
  T v{};
  T d{};
};
template <class T>
Dual<T> operator+(const Dual<T>& a, const Dual<T>& b) {
  return {a.v + b.v, a.d + b.d};
}
template <class T>
Dual<T> operator-(const Dual<T>& a, const Dual<T>& b) {
  return {a.v - b.v, a.d - b.d};
}
template <class T>
Dual<T> operator*(const Dual<T>& a, const Dual<T>& b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d};
}
template <class T>
Dual<T> operator/(const Dual<T>& a, const Dual<T>& b) {
  return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)};
}
template <class T>
Dual<T> sqrt(const Dual<T>& a) {
  using std::sqrt;
  const T s = sqrt(a.v);
  return {s, a.d / (s + s)};
}
template <class T>
Dual<T> sin(const Dual<T>& a) {
  using std::cos;
  using std::sin;
  return {sin(a.v), a.d * cos(a.v)};
}
template <class T>
Dual<T> cos(const Dual<T>& a) {
  using std::cos;
  using std::sin;
  return {cos(a.v), T{} - a.d * sin(a.v)};
}

using Jet2 = Dual<Dual<double>>;
using Vec3 = std::array<Jet2, 3>;

Jet2 MakeJet2(double value, double first, double second) {
  return {{value, first}, {first, second}};
}

Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3 Normalized(const Vec3& a) {
  const Jet2 norm = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / norm, a[1] / norm, a[2] / norm};
}

// R, dR/dt and d2R/dt2 of the quadrotor attitude: body z along the thrust, body x the yaw
// heading projected onto the plane normal to it.
void Attitude(const Vec3& thrust, const Jet2& yaw, Eigen::Matrix3d* R, Eigen::Matrix3d* R_dot,
              Eigen::Matrix3d* R_ddot) {
  const Vec3 z = Normalized(thrust);
  const Vec3 heading = {cos(yaw), sin(yaw), Jet2{}};
  const Vec3 y = Normalized(Cross(z, heading));
  const Vec3 x = Cross(y, z);
  const std::array<const Vec3*, 3> columns = {&x, &y, &z};
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      const Jet2& e = (*columns[c])[r];
      (*R)(r, c) = e.v.v;
      (*R_dot)(r, c) = e.v.d;
      (*R_ddot)(r, c) = e.d.d;
    }
  }
}

Eigen::Vector3d SkewPartVee(const Eigen::Matrix3d& M) {
  return core::Vee(Eigen::Matrix3d(0.5 * (M - M.transpose())));
}

template <class Key, class Value, class Get>
Value Interpolate(const std::vector<Key>& keys, double t_s, Get get) {
  if (t_s <= keys.front().t_s) return get(keys.front());
  if (t_s >= keys.back().t_s) return get(keys.back());
  const auto after = std::upper_bound(keys.begin(), keys.end(), t_s,
                                      [](double t, const Key& key) { return t < key.t_s; });
  const Key& k0 = *(after - 1);
  const Key& k1 = *after;
  const double alpha = (t_s - k0.t_s) / (k1.t_s - k0.t_s);
  return get(k0) + alpha * (get(k1) - get(k0));
}

std::string Fixed(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", value);
  return text;
}

}  // namespace

Eigen::Vector3d FlightTrajectory::State::SpecificForceBody() const {
  return R_world_body.transpose() * (a_world + Eigen::Vector3d(0.0, 0.0, kGravity));
}

FlightTrajectory::FlightTrajectory(std::vector<PositionKey> position_keys,
                                   std::vector<YawKey> yaw_keys, double knot_spacing_s,
                                   double duration_s)
    : position_keys_(std::move(position_keys)),
      yaw_keys_(std::move(yaw_keys)),
      knot_spacing_s_(knot_spacing_s),
      duration_ns_(core::SecondsToNs(duration_s)),
      origin_s_(-6.0 * knot_spacing_s) {
  const auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  if (position_keys_.empty() || yaw_keys_.empty() ||
      !std::is_sorted(position_keys_.begin(), position_keys_.end(), by_time) ||
      !std::is_sorted(yaw_keys_.begin(), yaw_keys_.end(), by_time)) {
    throw core::DegenerateInputError("trajectory keys must be non-empty and sorted by time");
  }
  if (!(knot_spacing_s > 0.0) || !(duration_s > 0.0)) {
    throw core::DegenerateInputError("trajectory needs a positive knot spacing and duration");
  }
  // Control point i belongs to the basis function centred on origin + (i + 3) dt; the
  // first lies before t = 0 and the last after the end, where the reference is constant,
  // so clamping indices outside the stored range gives the same control points.
  const int count =
      static_cast<int>(std::ceil((duration_s + 6.0 * knot_spacing_s) / knot_spacing_s)) + 1;
  position_control_.reserve(count);
  yaw_control_.reserve(count);
  for (int i = 0; i < count; ++i) {
    const double t_s = origin_s_ + (i + 3) * knot_spacing_s;
    position_control_.push_back(ReferencePosition(t_s));
    yaw_control_.push_back(ReferenceYaw(t_s));
  }
}

Eigen::Vector3d FlightTrajectory::ReferencePosition(double t_s) const {
  return Interpolate<PositionKey, Eigen::Vector3d>(
      position_keys_, t_s, [](const PositionKey& key) { return key.p_world; });
}

double FlightTrajectory::ReferenceYaw(double t_s) const {
  return Interpolate<YawKey, double>(yaw_keys_, t_s, [](const YawKey& key) { return key.yaw; });
}

void FlightTrajectory::Segment(double t_s, int* first, double* u) const {
  const double s = (t_s - origin_s_) / knot_spacing_s_;
  const double j = std::floor(s);
  *u = s - j;
  *first = static_cast<int>(j) - (kQuinticOrder - 1);
}

FlightTrajectory::State FlightTrajectory::At(int64_t t_ns) const {
  int first = 0;
  double u = 0.0;
  Segment(core::NsToSeconds(t_ns), &first, &u);
  const int last_index = static_cast<int>(position_control_.size()) - 1;
  std::array<Eigen::Vector3d, 5> p;  // position and its derivatives up to snap
  std::array<double, 3> yaw;         // yaw and its first two derivatives
  for (int n = 0; n < 5; ++n) {
    const auto weights = QuinticBasisWeights(u, n, knot_spacing_s_);
    p[n].setZero();
    if (n < 3) yaw[n] = 0.0;
    for (int i = 0; i < kQuinticOrder; ++i) {
      const int index = std::clamp(first + i, 0, last_index);
      p[n] += weights[i] * position_control_[index];
      if (n < 3) yaw[n] += weights[i] * yaw_control_[index];
    }
  }

  State state;
  state.t_ns = t_ns;
  state.p_world = p[0];
  state.v_world = p[1];
  state.a_world = p[2];
  const Vec3 thrust = {MakeJet2(p[2].x(), p[3].x(), p[4].x()),
                       MakeJet2(p[2].y(), p[3].y(), p[4].y()),
                       MakeJet2(p[2].z() + kGravity, p[3].z(), p[4].z())};
  Eigen::Matrix3d R_dot, R_ddot;
  Attitude(thrust, MakeJet2(yaw[0], yaw[1], yaw[2]), &state.R_world_body, &R_dot, &R_ddot);
  const Eigen::Matrix3d& R = state.R_world_body;
  // Omega = R^T dR/dt; R^T d2R/dt2 = dOmega/dt + Omega^2, whose skew part is dOmega/dt.
  state.omega_body = SkewPartVee(R.transpose() * R_dot);
  state.alpha_body = SkewPartVee(R.transpose() * R_ddot);
  return state;
}

namespace {

struct Leg {
  double t0_s, t1_s;
  Eigen::Vector3d p0, p1;
};

// Builds the piecewise-linear plan leg by leg.
class PlanBuilder {
 public:
  explicit PlanBuilder(const Eigen::Vector3d& start) : p_(start) {}

  double t_s() const { return t_s_; }
  const Eigen::Vector3d& p() const { return p_; }
  const std::vector<Leg>& legs() const { return legs_; }

  void Hover(double duration_s) { Add(p_, duration_s); }
  void FlyTo(const Eigen::Vector3d& target, double speed) {
    Add(target, (target - p_).norm() / speed);
  }

 private:
  void Add(const Eigen::Vector3d& target, double duration_s) {
    if (duration_s <= 0.0) return;
    legs_.push_back({t_s_, t_s_ + duration_s, p_, target});
    t_s_ += duration_s;
    p_ = target;
  }

  double t_s_ = 0.0;
  Eigen::Vector3d p_;
  std::vector<Leg> legs_;
};

double HorizontalDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).head<2>().norm();
}

// Corner points of the lawn-mower pattern, flown forward, backward, forward, ... until the
// path is at least `length` long.
std::vector<Eigen::Vector2d> LawnmowerPath(const FlightConfig& config, double length) {
  const LawnmowerConfig& lm = config.lawnmower;
  const double heading = config.heading_deg * kPi / 180.0;
  const Eigen::Vector2d along(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d across(-along.y(), along.x());
  const Eigen::Vector2d center(config.center[0], config.center[1]);
  std::vector<Eigen::Vector2d> sweep;
  for (int lane = 0; lane < lm.lanes; ++lane) {
    const Eigen::Vector2d offset = (lane - 0.5 * (lm.lanes - 1)) * lm.lane_spacing * across;
    const double sign = lane % 2 == 0 ? 1.0 : -1.0;
    sweep.push_back(center + offset - sign * 0.5 * lm.lane_length * along);
    sweep.push_back(center + offset + sign * 0.5 * lm.lane_length * along);
  }
  std::vector<Eigen::Vector2d> path = {sweep.front()};
  double total = 0.0;
  bool forward = true;
  while (total < length) {
    for (size_t k = 1; k < sweep.size() && total < length; ++k) {
      const Eigen::Vector2d& next = forward ? sweep[k] : sweep[sweep.size() - 1 - k];
      total += (next - path.back()).norm();
      path.push_back(next);
    }
    forward = !forward;
  }
  return path;
}

// Points about 0.5 m apart on a spiral around the center, alternately outwards and inwards
// while turning the same way, until the path is at least `length` long.
std::vector<Eigen::Vector2d> SpiralPath(const FlightConfig& config, double length) {
  constexpr double kStep = 0.5;
  const SpiralConfig& sp = config.spiral;
  const Eigen::Vector2d center(config.center[0], config.center[1]);
  const double growth = sp.pitch / (2.0 * kPi);  // dr / dtheta
  double theta = config.heading_deg * kPi / 180.0;
  double radius = sp.start_radius;
  double direction = 1.0;  // +1 outwards, -1 inwards
  std::vector<Eigen::Vector2d> path = {center +
                                       radius * Eigen::Vector2d(std::cos(theta), std::sin(theta))};
  double total = 0.0;
  while (total < length) {
    const double d_theta = kStep / std::hypot(radius, growth);
    theta += d_theta;
    radius += direction * growth * d_theta;
    if (radius >= sp.max_radius) direction = -1.0;
    if (radius <= sp.start_radius) direction = 1.0;
    radius = std::clamp(radius, sp.start_radius, sp.max_radius);
    const Eigen::Vector2d next =
        center + radius * Eigen::Vector2d(std::cos(theta), std::sin(theta));
    total += (next - path.back()).norm();
    path.push_back(next);
  }
  return path;
}

// Flies the pattern points while the time left (`budget_s`, pattern plus the transit to
// `target` if there is one) allows; the last leg is cut where the rest of the budget is
// exactly the transit.
void FlyPattern(const std::vector<Eigen::Vector2d>& points, double altitude, double speed,
                const Eigen::Vector3d* target, double budget_s, PlanBuilder* plan) {
  const double end_s = plan->t_s() + budget_s;
  for (size_t k = 1; k < points.size(); ++k) {
    const Eigen::Vector3d from = plan->p();
    const Eigen::Vector3d to(points[k].x(), points[k].y(), altitude);
    const auto time_needed = [&](double s) {
      const Eigen::Vector3d p = from + s * (to - from);
      const double transit = target != nullptr ? HorizontalDistance(p, *target) : 0.0;
      return (s * (to - from).norm() + transit) / speed;
    };
    const double left_s = end_s - plan->t_s();
    if (time_needed(1.0) <= left_s) {
      plan->FlyTo(to, speed);
      continue;
    }
    // time_needed grows with s (the triangle inequality), so bisection finds the cut.
    double lo = 0.0, hi = 1.0;
    for (int iteration = 0; iteration < 60; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      (time_needed(mid) <= left_s ? lo : hi) = mid;
    }
    plan->FlyTo(from + lo * (to - from), speed);
    return;
  }
}

double WrapAngle(double angle) { return std::remainder(angle, 2.0 * kPi); }

// Along-track yaw: each horizontal leg faces its direction; the turn between two adjacent
// legs is a ramp at the yaw rate limit centred on the corner (shortened to half of either
// leg); across hovers and vertical legs the yaw turns linearly from one leg to the next.
std::vector<YawKey> AlongTrackYaw(const std::vector<Leg>& legs, double max_yaw_rate,
                                  double fallback_yaw, double duration_s) {
  constexpr double kMinHorizontal = 1e-6;
  struct Headed {
    size_t leg;
    double yaw;
  };
  std::vector<Headed> headed;
  for (size_t k = 0; k < legs.size(); ++k) {
    const Eigen::Vector2d d = (legs[k].p1 - legs[k].p0).head<2>();
    if (d.norm() < kMinHorizontal) continue;
    const double heading = std::atan2(d.y(), d.x());
    const double yaw =
        headed.empty() ? heading : headed.back().yaw + WrapAngle(heading - headed.back().yaw);
    headed.push_back({k, yaw});
  }
  if (headed.empty()) return {{0.0, fallback_yaw}};

  const auto ramp_half = [&](size_t a, size_t b) {  // between headed[a] and headed[b]
    const Leg& la = legs[headed[a].leg];
    const Leg& lb = legs[headed[b].leg];
    if (headed[b].leg != headed[a].leg + 1) return 0.0;
    const double half = 0.5 * std::abs(headed[b].yaw - headed[a].yaw) / max_yaw_rate;
    return std::min({half, 0.5 * (la.t1_s - la.t0_s), 0.5 * (lb.t1_s - lb.t0_s)});
  };
  std::vector<YawKey> keys = {{0.0, headed.front().yaw}};
  for (size_t h = 0; h < headed.size(); ++h) {
    const Leg& leg = legs[headed[h].leg];
    const double r_in = h > 0 ? ramp_half(h - 1, h) : 0.0;
    const double r_out = h + 1 < headed.size() ? ramp_half(h, h + 1) : 0.0;
    keys.push_back({leg.t0_s + r_in, headed[h].yaw});
    keys.push_back({leg.t1_s - r_out, headed[h].yaw});
  }
  keys.push_back({duration_s, headed.back().yaw});
  return keys;
}

void CheckTilt(const FlightTrajectory& trajectory) {
  constexpr int64_t kStepNs = 50'000'000;
  for (int64_t t_ns = 0; t_ns <= trajectory.duration_ns(); t_ns += kStepNs) {
    const FlightTrajectory::State state = trajectory.At(t_ns);
    const Eigen::Vector3d thrust = state.a_world + Eigen::Vector3d(0.0, 0.0, kGravity);
    const double tilt_deg = std::atan2(thrust.head<2>().norm(), thrust.z()) * 180.0 / kPi;
    if (tilt_deg > kMaxTiltDeg) {
      throw core::DegenerateInputError("flight: the planned trajectory tilts " + Fixed(tilt_deg) +
                                       " deg at t = " + Fixed(core::NsToSeconds(t_ns)) +
                                       " s (at most " + Fixed(kMaxTiltDeg) +
                                       "); lower flight.speed or raise flight.knot_spacing_s");
    }
  }
}

}  // namespace

FlightTrajectory PlanFlight(const FlightConfig& config) {
  // The plan includes the part an in-flight start skips; its keys are shifted below so that
  // the recording's t = 0 lies start_offset_s into it.
  const double plan_s = config.start_offset_s + config.duration_s;
  const double climb_s = std::abs(config.altitude - config.start_altitude) / config.vertical_speed;
  const double descent_s =
      std::abs(config.altitude - config.descent_altitude) / config.vertical_speed;
  const double budget_s =
      plan_s - config.initial_hover_s - climb_s - descent_s - config.final_hover_s;

  // Generous path length: the pattern cannot use more than speed * budget.
  const double path_length = config.speed * std::max(budget_s, 0.0) + 1.0;
  std::vector<Eigen::Vector2d> points = {Eigen::Vector2d(config.start[0], config.start[1])};
  const std::vector<Eigen::Vector2d> pattern = config.pattern == SurveyPattern::kLawnmower
                                                   ? LawnmowerPath(config, path_length)
                                                   : SpiralPath(config, path_length);
  points.insert(points.end(), pattern.begin(), pattern.end());
  const Eigen::Vector3d start(config.start[0], config.start[1], config.start_altitude);
  const bool lands_elsewhere = config.landing_target.size() == 2;
  const Eigen::Vector3d target =
      lands_elsewhere
          ? Eigen::Vector3d(config.landing_target[0], config.landing_target[1], config.altitude)
          : start;
  const double first_transit_s = HorizontalDistance(start, target) / config.speed;
  if (budget_s <= first_transit_s) {
    const std::string planned = config.start_offset_s > 0.0
                                    ? "flight.start_offset_s + duration_s = " + Fixed(plan_s)
                                    : "flight.duration_s = " + Fixed(config.duration_s);
    throw core::DegenerateInputError(
        planned + " s leaves no time for the survey: hovers, climb, descent and transit take " +
        Fixed(plan_s - budget_s + first_transit_s) + " s");
  }

  PlanBuilder plan(start);
  plan.Hover(config.initial_hover_s);
  plan.FlyTo(Eigen::Vector3d(start.x(), start.y(), config.altitude), config.vertical_speed);
  FlyPattern(points, config.altitude, config.speed, lands_elsewhere ? &target : nullptr, budget_s,
             &plan);
  if (lands_elsewhere) plan.FlyTo(target, config.speed);
  const Eigen::Vector3d over_target = plan.p();
  plan.FlyTo(Eigen::Vector3d(over_target.x(), over_target.y(), config.descent_altitude),
             config.vertical_speed);
  // Rounding in the pattern cut lands here, so the plan ends exactly at plan_s.
  plan.Hover(plan_s - plan.t_s());

  std::vector<PositionKey> position_keys = {{0.0, start}};
  for (const Leg& leg : plan.legs()) position_keys.push_back({leg.t1_s, leg.p1});
  const double fixed_yaw = config.yaw_deg * kPi / 180.0;
  std::vector<YawKey> yaw_keys =
      config.yaw_mode == YawMode::kFixed
          ? std::vector<YawKey>{{0.0, fixed_yaw}}
          : AlongTrackYaw(plan.legs(), config.max_yaw_rate_deg_s * kPi / 180.0, fixed_yaw, plan_s);
  for (PositionKey& key : position_keys) key.t_s -= config.start_offset_s;
  for (YawKey& key : yaw_keys) key.t_s -= config.start_offset_s;
  FlightTrajectory trajectory(std::move(position_keys), std::move(yaw_keys), config.knot_spacing_s,
                              config.duration_s);
  CheckTilt(trajectory);
  return trajectory;
}

}  // namespace perch::sim

#pragma once

#include <cstdint>

#include "safety/kinematics.h"
#include "safety/limits.h"

namespace ddpgfd::safety {

// The gate's command pipeline (DESIGN.md "Safety"): pure functions over the
// limit table, run once per 1 kHz tick in this order by Step():
//   u = k_a u_agent + k_f f(tau_ext) -> velocity clamp -> soft joint limits
//   -> jerk-limited rate limiting -> finiteness.
//   -> Cartesian box and speed cap for the tool point.
// No allocation, no locks, no exceptions: safe inside the real-time loop.

constexpr double kTickS = 0.001;  // 1 kHz

enum class PipelineFault : uint8_t {
  kNone = 0,
  kNonFiniteState,   // q not finite: nothing can be trusted, the output decelerates
  kHardLimit,        // a joint past its hard margin: only inward motion is let through
  kNonFiniteOutput,  // cannot happen by construction; checked last anyway
};

// The paper's form u = k_a u_agent + k_f f, f from the external joint
// torques: a dead band (sensor noise), then a first-order low-pass.
struct ForceTermConfig {
  double k_a = 1.0;
  double k_f = 0.0;            // rad/s per N m (0: the force term is off)
  double deadband = 1.0;       // N m
  double lowpass_alpha = 0.1;  // new = alpha * x + (1 - alpha) * old, per tick
};

bool AllFinite(const JointArray& x);

// Dead band then low-pass of tau_ext into `filter` (the filter's state);
// returns the filtered torques. A non-finite tau_ext leaves the filter as it was.
JointArray FilterForce(const JointArray& tau_ext, const ForceTermConfig& c, JointArray& filter);
// k_a u_agent + k_f f; a non-finite u_agent component counts as 0.
JointArray Blend(const JointArray& u_agent, const JointArray& f, const ForceTermConfig& c);

// Each joint clamped to +-v_max; NaN becomes 0.
JointArray ClampVelocity(const JointArray& u, const JointLimits& l);

// The highest speed from which a stop within `distance` is still possible
// under |a| <= a_max and |jerk| <= j_max, starting one tick late and with the
// acceleration possibly still pointing the wrong way (worst case): the stop
// covers v (2 a_max / j_max + dt) + v^2 / (2 a_max).
double StoppingSpeed(double distance, double a_max, double j_max, double dt = kTickS);

// Approaching a soft limit, velocity towards it is bounded by StoppingSpeed
// of the distance left; past it only inward motion passes. kHardLimit when
// a joint is past its hard margin (u is still limited the same way).
PipelineFault SoftJointLimits(const JointArray& q, JointArray& u, const JointLimits& l);

// The last output and its acceleration (the rate limiter's state).
struct Motion {
  JointArray v{}, a{};
};

// Jerk-limited rate limiting (libfranka's limitRate idea): the output
// velocity moves towards u with |a| <= a_max and |a - a_prev| <= j_max dt,
// and brakes in time (|a| <= what can still ramp to 0 over the velocity
// left), so a target change never becomes a jump; ticks round the braking
// curve, so u may be overshot by up to 2 j_max dt^2 before settling, and
// v_max is planned with that margin so that it is never crossed.
Motion LimitRate(const JointArray& u, const Motion& previous, const JointLimits& l, double dt = kTickS);

struct PipelineInput {
  JointArray q{};           // measured joint positions (rad)
  JointArray tau_ext{};     // external joint torques (N m)
  JointArray u_agent{};     // the agent's velocity command (rad/s)
  bool agent_active = false;  // false: no fresh command (the arm is brought to rest)
};

struct PipelineState {
  Motion motion;
  JointArray force_filter{};
};

struct PipelineOutput {
  JointArray v{};  // the velocity command to send
  PipelineFault fault = PipelineFault::kNone;
};

// The tool point stays in a box (the cell's safe workspace, in the arm's base
// frame) at no more than speed_cap (ISO 10218-1's reduced speed): the joint
// command is scaled (its direction kept) so that the tool speed is within
// the cap and the predicted stopping point of the motion the rate limiter
// makes of it -- one tick, then every joint braking on its own, each joint's
// travel anywhere between 0 and its full stop, through the Jacobian -- stays
// inside. Outside the box, only motion that does not go further out
// passes.
struct CartesianLimits {
  Vector3 box_min{0.20, -0.60, -0.10};  // m: set per cell
  Vector3 box_max{1.00, 0.60, 0.70};
  Vector3 tool_offset{0.0, 0.0, 0.0};   // the tool point in the flange frame (m)
  double speed_cap = 0.25;              // m/s
  // The stopping region is aimed this far inside the walls: it is first
  // order in the Jacobian. Measured (pipeline_test, 300,000 hostile ticks,
  // 2026-12-15): with no margin the tool never left the box (closest 0.0 mm);
  // an endpoint-only prediction through the kinematics had left it by 12.8 mm,
  // which is why every joint's independent progress is bounded instead.
  double prediction_margin = 0.005;     // m
};

// The scale in [0, 1] for the command u at the tool point p with Jacobian J,
// given the rate limiter's state `previous`: the largest at which the next
// tick's motion keeps the target within the speed cap and the stopping point
// inside the box (0 when even braking cannot: brake).
double CartesianScale(const Vector3& p, const Jacobian& J, const JointArray& u,
                      const Motion& previous, const JointLimits& l, const CartesianLimits& c);

// One tick of the pipeline.
PipelineOutput Step(const PipelineInput& in, const JointLimits& l, const ForceTermConfig& c,
                    const CartesianLimits& box, PipelineState& s);

}  // namespace ddpgfd::safety

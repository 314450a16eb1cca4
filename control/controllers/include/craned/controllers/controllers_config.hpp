// The settings of every controller, as read (strictly) from the sections
// braking_mpc, paper_braking_mpc, positioning_mpc, fast_positioning and uniform_acceleration of
// the configuration (config/crane.yaml documents each key). Plain data, SI
// units. The defaults equal config/crane.yaml. Built at start-up by read_controllers_config()
// (factory.hpp); never touched in the real-time cycle.
#pragma once

#include <cstdint>
#include <vector>

namespace craned {

/// BrakingMpc ("optimal"): shortest payload stop within the force/swing limits.
struct BrakingMpcConfig {
  /// How fast the trolley may go after the braking decision.
  enum class SpeedBound : std::uint8_t {
    kVmax,     ///< |v| <= max(v_max, |v0|): it may speed up again (the shortest stop)
    kInitial,  ///< |v| <= |v0|, the speed at the decision (drive-side SS1 / SBR
               ///< ramp monitoring accepts it), with a monitored ramp (braking_mpc.hpp)
  };
  /// Input blocking: move j is held for block_lengths[j] periods; the horizon
  /// is their sum. Rest (v, theta, theta_dot = 0) is required at its end.
  /// Empty: derived from the crane (BrakingMpc::block_lengths()): the
  /// horizon follows its swing period and stopping time.
  std::vector<int> block_lengths{1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2,
                                 2, 2, 4, 4, 4, 4, 4, 8, 8, 8, 8, 8};
  SpeedBound speed_bound = SpeedBound::kVmax;
  /// speed_bound initial: the monitored ramp lies this far above the speed
  /// the controller holds itself to (the monitor's tolerance), m/s ...
  double ramp_speed_tolerance_mps = 0.005;
  /// ... and ends this long after the planned stop, s.
  double ramp_time_margin_s = 0.3;
  /// speed_bound initial: exact-penalty weight on the speed slack (the speed
  /// rows are soft, so that a swing that cannot be taken out below |v0| is
  /// still taken out, as slowly as it can be).
  double speed_penalty_per_mps = 1.0e6;
  double swing_margin_rad = 0.0003;      ///< sampled swing bound is theta_max - margin
  double swing_penalty_per_rad = 1.0e7;  ///< exact-penalty weight on the swing slack
  double reach_weight_per_m = 1.0e4;     ///< linear cost on the predicted payload reach
  double energy_weight_per_j = 1.0;      ///< cost per joule of predicted energy, per step
  double input_weight_per_n2 = 1.0e-4;   ///< quadratic regularisation of the force
  double rest_velocity_mps = 0.001;      ///< at rest below this speed ...
  double rest_swing_rad = 0.001;         ///< ... and this swing amplitude
};

/// PaperBrakingMpc ("paper"): section 3 of the paper.
struct PaperBrakingMpcConfig {
  double lambda_per_s = 0.6;  ///< reference (12) convergence coefficient
  int horizon_steps = 40;     ///< Np
  int control_moves = 10;     ///< Nc <= Np; moves after Nc are zero (eq. 10)
  double weight_theta = 100.0;
  double weight_velocity = 100.0;
  double weight_theta_dot = 10.0;
  double input_weight_per_n2 = 1.0e-4;  ///< not in the paper; keeps the Hessian regular
  double rest_velocity_mps = 0.001;
  double rest_swing_rad = 0.001;
};

/// PositioningMpc ("mpc"): section 5.1.1, softened reference (22)/(23).
struct PositioningMpcConfig {
  double c0 = 0.97;           ///< initial soften factor, in [0, 1)
  double beta_per_s2 = 0.05;  ///< c = c0 exp(-beta (kT)^2)
  int horizon_steps = 40;     ///< Np
  int control_moves = 10;     ///< Nc <= Np; the last move is held to Np
  double weight_position_per_m2 = 10.0;
  double weight_velocity = 1.0;
  double weight_theta = 100.0;
  double weight_theta_dot = 10.0;
  double input_weight_per_n2 = 1.0e-3;
  double swing_margin_rad = 0.001;
  double swing_penalty_per_rad = 1.0e4;
  double velocity_penalty_per_mps = 1.0e4;
  double arrive_tolerance_m = 0.005;
  double rest_velocity_mps = 0.001;
  double rest_swing_rad = 0.002;
};

/// UniformAcceleration ("ua"): shaped trapezoidal velocity profile.
struct UniformAccelerationConfig {
  double accel_mps2 = 0.2;
  double ramp_swing_periods = 1.0;  ///< acceleration ramps last this many 2 pi / omega
  double velocity_gain_n_per_mps = 20.0;
  double position_gain_per_s = 0.5;
  double arrive_tolerance_m = 0.005;
  double rest_velocity_mps = 0.001;
  double rest_swing_rad = 0.002;
};

/// FastPositioningMpc ("fast"): brings the payload to rest at the target as
/// early as the force, speed and swing limits allow (issue 17).
struct FastPositioningConfig {
  /// The horizon is horizon_swing_periods swing periods 2 pi / omega plus the
  /// quasi-static stopping time v_max / min(F_max / (M + m), g theta_max),
  /// so it follows the crane (a longer rope, a weaker drive: a longer horizon).
  double horizon_swing_periods = 1.5;
  int control_moves = 24;                 ///< free moves over the horizon (input blocking)
  int fine_moves = 12;                    ///< the first fine_moves moves last one period each
  double swing_margin_rad = 0.0003;       ///< sampled swing bound is theta_max - margin
  double swing_penalty_per_rad = 1.0e7;   ///< exact penalty on the swing slack
  double position_penalty_per_m = 1.0e6;  ///< exact penalty on overshoot / travel slack
  double progress_weight_per_m = 100.0;   ///< linear cost per m of distance to go, per step
  /// Quadratic regularisation per period on (F / F_max)^2 (dimensionless, so
  /// it weighs the same against the progress term on every crane; much
  /// smaller makes the QP LP-like and the active set cycles at cruise).
  double input_weight_per_fmax2 = 1.0;
  double arrive_tolerance_m = 0.002;  ///< at rest: within this of the target ...
  double rest_velocity_mps = 0.001;   ///< ... |v| below this ...
  double rest_swing_rad = 0.001;      ///< ... and swing amplitude below this
  double hold_time_s = 1.0;           ///< at rest: position/velocity hold time constant
};

struct ControllersConfig {
  BrakingMpcConfig braking_mpc;
  PaperBrakingMpcConfig paper_braking_mpc;
  PositioningMpcConfig positioning_mpc;
  FastPositioningConfig fast_positioning;
  UniformAccelerationConfig uniform_acceleration;
};

}  // namespace craned

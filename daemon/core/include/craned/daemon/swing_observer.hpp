// Estimates the swing rate theta_dot from the encoder's angle samples: a
// steady-state Kalman filter (a Luenberger observer with the optimal gain)
// on the pendulum part [theta, theta_dot] of the linear model, driven by the
// force applied to the trolley. Linearised about rest the swing does not
// depend on x or v, only on the force (paper-notes.md):
//
//   theta_dd = -((M + m) g / (l M)) theta - F / (l M)
//
// discretised by zero-order hold. With a speed-controlled drive
// (crane.drive.mode velocity) the input is the trolley's acceleration a
// instead (theta_dd = -(g / l) theta - a / l): the swing then depends on the
// setpoint's lead over the trolley speed, and input_for() turns the drive's
// command into that input.
//
// The control loop's StateEstimator (state_estimator.hpp) predicts to each
// fresh sample's own stamp (predict() over each constant-force piece, every
// piece at most 1 s) and corrects with it (correct()), so the estimate is
// the swing at the encoder's stamp whatever the sample's age; the
// DelayCompensator carries it on to the actuation time. A stale sample is
// not used, so a few missing samples do not make theta_dot jump.
//
// update() is one whole control period on the period's discrete model
// (predict with the force of the period that ended, correct when the sample
// is fresh): the loop does not call it; the tests use it as the reference
// that predict() over pieces of a period must agree with.
//
// Threads: constructed at start-up (computes the gain); reset(), predict()
// and correct() run in the real-time cycle (allocation-free, fixed-size
// Eigen types).
#pragma once

#include <Eigen/Core>

#include "craned/model/crane_params.hpp"
#include "craned/model/linear_model.hpp"

namespace craned::daemon {

struct SwingObserverConfig {
  double angle_noise_rad = 2e-4;           ///< standard deviation of the encoder reading
  double swing_accel_noise_radps2 = 0.02;  ///< std of unmodelled angular acceleration
};

class SwingObserver {
 public:
  using Vector2 = Eigen::Matrix<double, 2, 1>;
  using Matrix2 = Eigen::Matrix<double, 2, 2>;

  SwingObserver(const CraneParams& crane, const SwingObserverConfig& config);

  /// Starts from a known state (e.g. the first encoder sample, at rest).
  void reset(double theta_rad, double theta_dot_radps = 0.0);
  /// One whole control period on the discrete model (the tests' reference;
  /// the loop uses predict()/correct()). `force_n`: the force applied over the
  /// period that just ended; `fresh`: whether `theta_measured_rad` is a new
  /// valid sample.
  void update(double force_n, bool fresh, double theta_measured_rad);
  /// Prediction only, over `dt_s` at a constant force (RT). Returns false and
  /// leaves the estimate as it is when `dt_s` is not in (0, 1] s (zoh_step's
  /// range: a longer step would make it NaN); dt_s == 0 is a no-op (true).
  bool predict(double dt_s, double force_n);
  /// The observer's input over a piece of `dt_s` for the drive's command:
  /// the force itself (force mode), or with a speed-controlled drive the
  /// mean acceleration its speed loop gives over the piece from the trolley
  /// speed `v_mps`, (u - v)(1 - exp(-dt / tau)) / dt within +-accel_limit.
  /// RT.
  double input_for(double command, double v_mps, double dt_s) const;
  /// Correction with a fresh sample taken at the estimate's time.
  void correct(double theta_measured_rad);

  double theta_rad() const { return x_(0); }
  double theta_dot_radps() const { return x_(1); }
  /// The correction gain [l_theta, l_theta_dot] (per rad of innovation).
  const Vector2& gain() const { return gain_; }
  /// The discrete pendulum model used for prediction.
  const Matrix2& a() const { return a_; }
  const Vector2& b() const { return b_; }

 private:
  LinearModel continuous_;
  DriveParams drive_;
  Matrix2 a_;
  Vector2 b_;
  Vector2 gain_;
  Vector2 x_ = Vector2::Zero();
};

}  // namespace craned::daemon

# A long-rope crane for the controller tests (issue 17): the paper's crane
# with l = 10 m (swing period 5.7 s); the controller sections are those of
# config/crane.yaml.
crane:
  trolley_mass_kg: 20.0
  payload_mass_kg: 5.0
  rope_length_m: 10.0
  gravity_mps2: 9.8
  period_s: 0.05
  theta_max_rad: 0.02
  force_max_n: 10.0
  v_max_mps: 0.3

# BrakingMpc ("optimal"): stops the payload as short as the force and swing
# limits allow (docs/control.md). The QP minimises the predicted payload reach
# (plus a small weight on the energy left, so that it comes to rest early)
# subject to |theta| <= theta_max - swing_margin_rad at every predicted step
# (soft, exact penalty), |F| <= F_max, no reversing and rest at the end of
# the horizon.
braking_mpc:
  # No block_lengths: the horizon and its blocking are derived from the crane
  # (1.25 x (one swing period + the stopping time)); the lab crane's 4 s is
  # refused for this one.
  swing_margin_rad: 0.0003      # sampled swing bound = theta_max - margin
  swing_penalty_per_rad: 1.0e7  # exact-penalty weight on the swing slack
  reach_weight_per_m: 1.0e4     # linear cost on the predicted payload reach
  energy_weight_per_j: 1.0      # cost per joule of energy left, per predicted step
  input_weight_per_n2: 1.0e-4   # quadratic regularisation of the force
  rest_velocity_mps: 0.001      # at rest: |v| below this ...
  rest_swing_rad: 0.001         # ... and swing amplitude below this

# PaperBrakingMpc ("paper"): the paper's section 3 as written: tanh reference
# (12) from the braking state, cost (14)/(15), constraints (17)/(18) on the
# first move only.
paper_braking_mpc:
  lambda_per_s: 0.6          # convergence coefficient of reference (12)
  horizon_steps: 40          # Np
  control_moves: 10          # Nc (moves after Nc are zero, eq. 10)
  weight_theta: 100.0        # Q on theta (1/rad^2)
  weight_velocity: 100.0     # Q on v (s^2/m^2)
  weight_theta_dot: 10.0     # Q on theta_dot (s^2/rad^2)
  input_weight_per_n2: 1.0e-4  # not in the paper: makes the Hessian regular
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.001

# PositioningMpc ("mpc"): the nominal MPC of section 5.1.1 with the softened
# reference (22)/(23), r(k) = c r(k-1) + (1-c) y_f, c = c0 exp(-beta (kT)^2).
positioning_mpc:
  c0: 0.97                    # initial soften factor
  beta_per_s2: 0.05           # exponential convergence factor
  horizon_steps: 40           # Np
  control_moves: 10           # Nc (the last move is held to the horizon end)
  weight_position_per_m2: 10.0
  weight_velocity: 1.0
  weight_theta: 100.0
  weight_theta_dot: 10.0
  input_weight_per_n2: 1.0e-3
  swing_margin_rad: 0.001
  swing_penalty_per_rad: 1.0e4
  velocity_penalty_per_mps: 1.0e4
  arrive_tolerance_m: 0.005   # at rest: within this of the target ...
  rest_velocity_mps: 0.001    # ... |v| below this ...
  rest_swing_rad: 0.002       # ... and swing amplitude below this

# FastPositioningMpc ("fast"): brings the payload to rest at the target as
# early as the force, speed and swing limits allow (docs/control.md). Each
# period a QP maximises the progress towards the target (sum of predicted
# positions) subject to |F| <= F_max, |v| <= v_max, |theta| <= theta_max -
# swing_margin_rad (soft, exact penalty) and no overshoot of the target / the
# travel limits (soft, exact penalty) at every predicted step; far away the
# plan must be able to stop within the horizon, near the target it must be at
# rest at the target from the earliest block end that allows it (searched
# each period: the shrinking-horizon minimum-time problem).
fast_positioning:
  # Horizon = horizon_swing_periods x the swing period 2 pi / omega plus the
  # stopping time v_max / min(F_max / (M + m), g theta_max): it follows the
  # crane (here 1.5 x 2.27 s + 1.53 s = 4.95 s = 99 periods). Too short a
  # horizon for the crane is refused (it must stop from v_max within the
  # swing limit from every swing state of the envelope).
  horizon_swing_periods: 1.5
  control_moves: 24               # free moves over the horizon (input blocking)
  fine_moves: 12                  # the first 12 last one period each, the rest grow
  swing_margin_rad: 0.0003        # sampled swing bound = theta_max - margin
  swing_penalty_per_rad: 1.0e7    # exact-penalty weight on the swing slack
  position_penalty_per_m: 1.0e6   # exact-penalty weight on the overshoot / travel slack
  progress_weight_per_m: 100.0    # linear cost per m of distance to go, per predicted step
  input_weight_per_fmax2: 1.0     # quadratic regularisation on (F / F_max)^2 per period (1e-2: LP-like, the solver cycles at cruise)
  arrive_tolerance_m: 0.002       # at rest: within this of the target ...
  rest_velocity_mps: 0.001        # ... |v| below this ...
  rest_swing_rad: 0.001           # ... and swing amplitude below this
  hold_time_s: 1.0                # at rest: time constant of the position hold

# UniformAcceleration ("ua"): trapezoidal velocity profile at accel_mps2 up to
# v_max, each change of acceleration ramped over ramp_swing_periods swing
# periods 2 pi / omega (no residual swing), tracked by a velocity loop with
# force feed-forward (M + m) a_ref.
uniform_acceleration:
  accel_mps2: 0.2
  ramp_swing_periods: 1.0
  velocity_gain_n_per_mps: 20.0   # feedback on the centre-of-mass velocity
  position_gain_per_s: 0.5        # nominal only: position error -> velocity
  arrive_tolerance_m: 0.005
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.002

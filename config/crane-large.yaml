# A second, larger crane (issue 13): ten times the paper's masses and force,
# almost twice its rope, a faster trolley. It exists to show that the learned
# safe distance (docs/safe-distance.md) is not tuned to the paper's crane:
# crane-learn learns config/safe-distance-large.yaml from this file, and
# tests/safety evaluates it like the paper crane's models.
# SI units throughout.
crane:
  trolley_mass_kg: 200.0  # M
  payload_mass_kg: 50.0   # m
  rope_length_m: 3.0      # l
  gravity_mps2: 9.8       # g
  period_s: 0.05          # T, control period
  theta_max_rad: 0.02     # swing limit
  force_max_n: 100.0      # |F| limit
  v_max_mps: 0.5          # trolley speed limit

# Swing period of the loaded pendulum 2 pi / sqrt((M+m) g / (l M)) = 3.11 s
# (paper crane: 2.27 s). The shortest stop from v_max within the swing limit
# takes 3.3 s (crane-limit --config config/crane-large.yaml --v0 0.5: 0.810 m;
# BrakingMpc: 0.819 m in 3.30 s), up to 4.15 s from the corners of the
# envelope. The braking horizon is the paper crane's 80 periods = 4 s, 1.29
# swing periods: a 128-period horizon (6.4 s, two swing periods) gave the
# same brakings to 1e-6 m from rest swing (v0 = 0.5 m/s, theta0 = 0, +-0.015)
# and from five corner states (v0 = 0.5, |theta0| = 0.02, |omega0| = 0.03),
# the 4.15 s stop included (the receding horizon plans on); it only doubled
# the step time (p99 105 against 65 us). See docs/safe-distance.md.
braking_mpc:
  block_lengths: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 4, 4, 4, 4, 4, 8, 8, 8, 8, 8]
  swing_margin_rad: 0.0003      # sampled swing bound = theta_max - margin
  swing_penalty_per_rad: 1.0e7  # exact penalty: above the multipliers (1e4 x 0.8 m / 0.02 rad)
  reach_weight_per_m: 1.0e4     # linear cost on the predicted payload reach
  # The energy left is ten times the paper crane's at the same speed (ten
  # times the mass): a tenth of its weight keeps the same balance.
  energy_weight_per_j: 0.1
  input_weight_per_n2: 1.0e-6   # forces ten times larger: a hundredth of the weight
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.001

# The paper's braking MPC: its horizon covers about one swing period (3 s).
paper_braking_mpc:
  lambda_per_s: 0.6
  horizon_steps: 60
  control_moves: 10
  weight_theta: 100.0
  weight_velocity: 100.0
  weight_theta_dot: 10.0
  input_weight_per_n2: 1.0e-6
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.001

# The positioning MPC: horizon about one swing period (3 s); the input weight
# scaled with the square of the force.
positioning_mpc:
  c0: 0.97
  beta_per_s2: 0.05
  horizon_steps: 60
  control_moves: 10
  weight_position_per_m2: 10.0
  weight_velocity: 1.0
  weight_theta: 100.0
  weight_theta_dot: 10.0
  input_weight_per_n2: 1.0e-5
  swing_margin_rad: 0.001
  swing_penalty_per_rad: 1.0e4
  velocity_penalty_per_mps: 1.0e4
  arrive_tolerance_m: 0.005
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.002

# FastPositioningMpc ("fast"): the settings of crane.yaml; its horizon follows
# the crane (swing period and stopping time of this one).
fast_positioning:
  # Horizon = horizon_swing_periods x the swing period 2 pi / omega plus the
  # stopping time v_max / min(F_max / (M + m), g theta_max): it follows the
  # crane. Too short a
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

# Uniform acceleration: the velocity gain scaled with the mass (ten times).
uniform_acceleration:
  accel_mps2: 0.2
  ramp_swing_periods: 1.0
  velocity_gain_n_per_mps: 200.0
  position_gain_per_s: 0.5
  arrive_tolerance_m: 0.005
  rest_velocity_mps: 0.001
  rest_swing_rad: 0.002

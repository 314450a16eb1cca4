# craned on the HARDWARE drivers: the CiA 402 trolley drive and the CiA 406
# swing encoder on CAN (vcan0 here: crane-drive-sim in the E2E test; can0 on
# the crane), and a SICK LMS1xx/TiM lidar speaking CoLa A at 127.0.0.1 (sick-sim
# in the E2E test; the scanner's address on the crane). The paper's scenario
# as in config/craned.yaml: GOTO 1.8 m at start, a person 1.2 m ahead (here the
# person is in sick-sim's world: sick-sim --craned-world config/craned.yaml).
# docs/drivers.md explains how to wire and bring up the real devices.
#
# Everything from crane: to supervisor:, perception:, estimator:, loop:,
# travel: and dds: is config/craned.yaml's (the learned safe-distance model
# carries the crane's and the controllers' fingerprints). Differences: no
# world: (no sim driver), loop.staleness.trolley_drive.max_age_s 0.03 (the
# drive's feedback comes every 10 ms over the bus, not every 1 ms), and the
# CAN timeouts below, relaxed for user-mode Linux (see "Timeouts" in
# docs/drivers.md for the values on a real crane).
#
# Check: craned --check-config config/craned-hw.yaml
crane:
  trolley_mass_kg: 20.0   # M
  payload_mass_kg: 5.0    # m
  rope_length_m: 1.6      # l
  gravity_mps2: 9.8       # g
  period_s: 0.05          # T, control period
  theta_max_rad: 0.02     # swing limit
  force_max_n: 10.0       # |F| limit
  v_max_mps: 0.3          # trolley speed limit
  # The travel drive (docs/drivers.md "Force or speed mode"): force = the
  # controllers command a force (CiA 402 CST, the paper's lab crane); velocity
  # = they command a speed setpoint to the drive's speed loop (CSV, a
  # frequency inverter in speed control). The speed-loop values act in
  # velocity mode only (and in force mode they are not in the fingerprint);
  # measure them at commissioning.
  drive:
    mode: force
    speed_lag_s: 0.05        # time constant of the closed speed loop (63 % of a setpoint step)
    accel_limit_mps2: 0.4    # the drive's ramp; M a + m g theta_max must stay <= force_max_n
    jerk_limit_mps3: 100.0   # the ramp's rounding (>= 10 accel_limit / period_s)

# BrakingMpc ("optimal"): stops the payload as short as the force and swing
# limits allow (docs/control.md). The QP minimises the predicted payload reach
# (plus a small weight on the energy left, so that it comes to rest early)
# subject to |theta| <= theta_max - swing_margin_rad at every predicted step
# (soft, exact penalty), |F| <= F_max, no reversing and rest at the end of
# the horizon.
braking_mpc:
  # Input blocking: move j is held for block_lengths[j] periods; their sum is
  # the horizon (80 periods = 4 s).
  block_lengths: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 4, 4, 4, 4, 4, 8, 8, 8, 8, 8]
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

# Which controllers run: the nominal one for moves, the braking one when the
# obstacle is inside the danger zone (or on STOP / FAULT / ESTOP).
controllers:
  normal: mpc        # fast | mpc | ua
  braking: optimal   # optimal | paper | ua

# The danger zone and the learned braking reach (craned/safety/safety_config.hpp).
safe_distance:
  model: state                # velocity (the paper's x_d(v)) | state (x_d(v, theta, theta_dot))
  file: safe-distance.yaml    # written by crane-learn for the sections above
  payload_width_m: 0.1        # w
  payload_height_m: 0.1       # h
  expansion_k: 0.8            # K
  sensor_latency_s: 0.0       # the lidar's stamp to the cycle, added to the zone
supervisor:
  auto_resume: false          # HOLDING -> MOVING only on a RESUME command
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

# A GOTO issued in the first cycle, once the drivers are active (the paper's
# scenario).
startup:
  goto_m: 1.8

drivers:
  # CiA 406 absolute encoder on the rope's pivot (drivers/canopen/README.md).
  swing_sensor:
    type: canopen_cia406
    parameters:
      interface: vcan0
      node_id: 2
      steps_per_rev: 65536          # 16-bit single-turn: 96 urad per step
      zero_offset_counts: 1000      # position value with the rope hanging still
      direction: 1                  # -1 when the counts grow with the payload towards -x
      max_rate_radps: 5.0
      cyclic_period_ms: 10          # 0x6200: 100 Hz
      stale_ms: 500
      sdo_timeout_ms: 1000
      start_timeout_ms: 3000
  # 2D lidar on the trolley, CoLa A over TCP (drivers/sick/.../cola_scanner.hpp).
  range_scanner:
    type: sick_cola
    parameters:
      host: "127.0.0.1"
      port: 2111
      connect_timeout_s: 2.0
      reply_timeout_s: 2.0
      activate_timeout_s: 10.0
      stale_after_s: 0.25
      range_min_m: 0.05
      range_max_m: 20.0
      x_axis_angle_deg: 90.0        # LMS1xx: the scanner's x axis at telegram angle 90 deg
      expected_angle_step_deg: 0.5
      expected_fov_deg: 180.0       # sick-sim --fov-deg 180 (the sim scanner's -90..90 deg)
  # CiA 402 servo drive on the trolley's drum, cyclic synchronous torque.
  trolley_drive:
    type: canopen_cia402
    parameters:
      interface: vcan0
      node_id: 1
      master_node_id: 127           # our heartbeat: 0x77F
      mode: cst                     # 0x6071 target torque = F r / (gear rated) * 1000
      drum_radius_m: 0.05
      gear_ratio: 10.0
      rated_torque_nm: 0.5          # 0x6076: 10 N on the trolley = 100 per mille
      counts_per_motor_rev: 4096
      invert_direction: false
      max_torque_permille: 200      # 20 N: twice crane.force_max_n, a backstop only
      quick_stop_option: 2          # 0x605A: quick-stop ramp, then switch on disabled
      heartbeat_period_ms: 50       # ours, stepped by the 20 Hz loop
      drive_consumer_timeout_ms: 1000   # 0x1016: the drive stops 1 s after craned died
      drive_heartbeat_period_ms: 50     # 0x1017
      drive_heartbeat_timeout_ms: 1000
      feedback_period_ms: 10
      feedback_stale_ms: 500
      sdo_timeout_ms: 1000
      enable_timeout_ms: 3000
      configure_pdos: true

# Obstacle detection in the payload's corridor (craned/perception/obstacle_detector.hpp).
# The mounting pose must match the scanner's.
perception:
  x_offset_m: 0.0
  y_offset_m: 0.0
  yaw_rad: 0.0
  lateral_margin_m: 0.1
  look_ahead_m: 4.0
  cluster_gap_m: 0.2
  min_cluster_points: 3
  min_object_width_m: 0.2
  max_blind_fraction: 0.2

# The swing-rate observer (steady-state Kalman filter on theta, theta_dot).
estimator:
  angle_noise_rad: 1.0e-4          # the encoder's noise, standard deviation
  swing_accel_noise_radps2: 0.02   # unmodelled angular acceleration

# The real-time loop (docs/daemon.md).
loop:
  period_s: 0.05          # must equal crane.period_s
  priority: 80            # SCHED_FIFO of the control thread; 0 = normal scheduling
  cpu: -1                 # CPU of the control thread; -1 = any
  overrun_fault_count: 3  # overruns in a row -> FAULT (controlled stop)
  heap_prefault_mb: 16
  stack_prefault_kb: 256
  staleness:              # a late, repeated or invalid sample is stale
    swing_sensor:  {max_age_s: 0.03, max_stale_cycles: 3}
    range_scanner: {max_age_s: 0.10, max_stale_cycles: 3}
    trolley_drive: {max_age_s: 0.03, max_stale_cycles: 3}   # TPDOs every 10 ms
  plausibility:           # one implausible value -> FAULT
    max_swing_rad: 0.35
    max_swing_step_rad: 0.05
    max_speed_mps: 0.6
    travel_margin_m: 0.2
  delay_compensation:     # the controllers plan from the state when their force acts
    enabled: true
    actuation_delay_s: 0.002   # solve start -> force acting (measured in UML: docs/drivers.md)
    max_horizon_s: 0.25     # longest carry of a sample (stale streams fault first)

# Where the trolley may go: GOTO targets outside are rejected.
travel:
  x_min_m: -0.5
  x_max_m: 3.0

# DDS (craned/dds/settings.hpp): loopback only.
dds:
  domain_id: 0
  crane_id: crane-1
  config_file: cyclonedds.xml
  commands:
    max_per_second: 5

# craned's default configuration: the SIMULATED crane in the paper's scenario
# (section 5.1.3): the trolley starts at x = 0 and is sent to 1.8 m with the
# positioning MPC; a person stands 1.2 m ahead; the loopback DDS
# configuration. Every key is checked strictly (craned --check-config FILE);
# docs/daemon.md lists them all. SI units throughout; relative paths are
# relative to this file's folder.

# The crane and its controllers: ONE file, named here by path (relative to
# this file) and read strictly (craned/controllers/crane_file.hpp). The
# learned safe-distance model (safe_distance.file) carries the fingerprints
# of its values and is refused if they differ. Defining crane: or a
# controller section here as well is an error.
crane_config: crane.yaml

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
  # envelope_speed_tolerance_mps: optional (state model): |v| this far beyond the learned box is extrapolated, not a fault (speed noise at cruise); default min(0.002, a quarter of the model's speed node spacing)
supervisor:
  auto_resume: false          # HOLDING -> MOVING only on a RESUME command
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

# The simulated demo only. craned starts latched in FAULT (no motion after a
# start or a restart until an operator's RESET at rest, with every fault
# input clear); `armed: true` starts it in IDLE instead, so that the paper's
# scenario runs by itself: a GOTO to `goto_m` in the first cycle with a scan (goto_m
# needs armed: true). A crane's configuration (craned-hw.yaml) has no
# startup section: an operator arms it with `crane-cmd reset`.
startup:
  armed: true
  goto_m: 1.8

# The drivers: `type:` a built-in driver (sim, canopen_cia402,
# canopen_cia406, sick_cola) or `plugin:` a shared object exporting the
# craned/drivers/plugin.hpp symbols; `parameters:` go to its configure().
drivers:
  swing_sensor:
    type: sim
    parameters:
      sample_period_s: 0.01     # 100 Hz encoder
      latency_s: 0.0
      noise_std_rad: 1.0e-4     # seeded: every run sees the same noise
      counts_per_rev: 0
      seed: 1
  # The range scanners: a list, one entry per scanner, each with its own
  # pose on the trolley (configured here only, used by the driver and the
  # perception alike; craned/drivers/scanner_mount.hpp). The perception fuses
  # them and checks that each direction of travel is covered out to
  # perception.look_ahead_m: a direction no usable scanner covers is refused
  # (docs/daemon.md, "Perception"). One looks along +x, one along -x.
  range_scanners:
    - name: front
      type: sim
      mount:
        x_offset_m: 0.0   # ahead of the trolley's reference point (the rope's suspension)
        y_offset_m: 0.0   # to the left of the rail axis
        yaw_rad: 0.0      # its x axis against +x, counter-clockwise
      parameters:
        angle_min_rad: -1.5707963
        angle_max_rad: 1.5707963
        angle_step_rad: 0.0087266 # 0.5 deg
        range_min_m: 0.05
        range_max_m: 20.0
        range_noise_std_m: 0.003
        dropout_probability: 0.0
        no_echo: nan
        scan_period_s: 0.04       # 25 Hz
        latency_s: 0.0
        seed: 2
    - name: rear
      type: sim
      mount:
        x_offset_m: 0.0
        y_offset_m: 0.0
        yaw_rad: 3.14159265   # looking along -x
      parameters:
        angle_min_rad: -1.5707963
        angle_max_rad: 1.5707963
        angle_step_rad: 0.0087266 # 0.5 deg
        range_min_m: 0.05
        range_max_m: 20.0
        range_noise_std_m: 0.003
        dropout_probability: 0.0
        no_echo: nan
        scan_period_s: 0.04       # 25 Hz
        latency_s: 0.0
        seed: 4
  trolley_drive:
    type: sim
    parameters:
      mode: force
      feedback_period_s: 0.001
      position_noise_std_m: 1.0e-4
      velocity_noise_std_mps: 2.0e-4
      seed: 3

# The simulated hall (craned/drivers/sim/world.hpp; the hall and the
# obstacles are craned's one world schema, craned/world/world_layout.hpp,
# shared with the scenarios and sick-sim): the person is a 0.4 m box given by
# its centre, so its face towards the crane is at 1.4 - 0.4 / 2 = 1.2 m.
world:
  tick_s: 0.001
  history_s: 1.0
  initial_state:
    x_m: 0.0
  hall:
    x_min_m: -2.0
    x_max_m: 8.0
    y_min_m: -3.0
    y_max_m: 3.0
  obstacles:
    - shape: box
      x_m: 1.4
      y_m: 0.0
      width_m: 0.4
      length_m: 0.4

# Obstacle detection in the payload's corridor (craned/perception/obstacle_detector.hpp).
# Each scanner's pose is its drivers.range_scanners entry's mount.
perception:
  lateral_margin_m: 0.1
  look_ahead_m: 4.0
  cluster_gap_m: 0.2
  min_cluster_points: 3
  min_object_width_m: 0.2
  max_blind_fraction: 0.2
  fusion_tolerance_m: 0.05   # several scanners: nearest points this close are one object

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
  controller_fault_cycles: 3  # the active controller failing this many cycles in a row -> FAULT, quick stop
  heap_prefault_mb: 16
  stack_prefault_kb: 256
  staleness:              # a late, repeated or invalid sample is stale
    swing_sensor:  {max_age_s: 0.03, max_stale_cycles: 3}
    range_scanner: {max_age_s: 0.10, max_stale_cycles: 3}
    trolley_drive: {max_age_s: 0.01, max_stale_cycles: 3}
  plausibility:           # one implausible value -> FAULT
    max_swing_rad: 0.35
    max_swing_step_rad: 0.05
    max_speed_mps: 0.6
    travel_margin_m: 0.2
  delay_compensation:     # the controllers plan from the state when their force acts
    enabled: true
    actuation_delay_s: 0.0     # solve start -> force acting (the sim drive applies a force at once)
    max_horizon_s: 0.25     # longest carry of a sample (stale streams fault first)

# Where the trolley may go: GOTO targets outside are rejected.
travel:
  x_min_m: -0.5
  x_max_m: 3.0

# DDS (craned/dds/settings.hpp): loopback only, and OPEN (no dds.security):
# the demo accepts commands from anyone on the machine, and craned says so
# with a warning at start-up. config/craned-hw.yaml shows DDS Security on
# (docs/security.md).
dds:
  domain_id: 0
  crane_id: crane-1
  config_file: cyclonedds.xml
  commands:
    max_per_second: 5

# No stop_monitor section: the simulated demo keeps the stop-performance
# monitor's history in memory only (craned says so at start-up). On a crane:
#   stop_monitor:
#     state_directory: /var/lib/craned   # systemd's StateDirectory=craned

# The Prometheus endpoint (docs/daemon.md, "Metrics"): OFF in this simulated
# demo, because several simulated craned often run side by side on one
# machine (the tests, crane-scenario comparisons, a demo beside a test) and
# a fixed port would make every one but the first fail at start-up. To
# scrape the demo: enabled: true, then curl -s 127.0.0.1:9464/metrics.
metrics:
  enabled: false
  listen: 127.0.0.1:9464   # IPv4 address:port; keep it on loopback (no authentication)

# The MCAP recording of every driver sample, drive command, DDS command,
# event and cycle (docs/replay.md): OFF in this demo (`craned --record
# run.mcap` records one run, which crane-replay reruns). On a crane
# (config/template/craned.yaml): on, into a folder, rotated and pruned.
record:
  enabled: false

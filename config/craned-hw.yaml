# craned on the HARDWARE drivers: the CiA 402 trolley drive and the CiA 406
# swing encoder on CAN (vcan0 here: crane-drive-sim in the E2E test; can0 on
# the crane), and a SICK LMS1xx/TiM lidar speaking CoLa A at 127.0.0.1 (sick-sim
# in the E2E test; the scanner's address on the crane). The paper's scenario
# as in config/craned.yaml: GOTO 1.8 m at start, a person 1.2 m ahead (here the
# person is in sick-sim's world: sick-sim --craned-world config/craned.yaml).
# docs/drivers.md explains how to wire and bring up the real devices.
#
# The crane file (crane_config), controllers:, safe_distance:, supervisor:,
# perception:, estimator:, loop:, travel: and dds: are config/craned.yaml's
# (the learned safe-distance model carries the crane's and the controllers'
# fingerprints). Differences: no
# world: (no sim driver), loop.staleness.trolley_drive.max_age_s 0.03 (the
# drive's feedback comes every 10 ms over the bus, not every 1 ms), the
# CAN timeouts below, relaxed for user-mode Linux (see "Timeouts" in
# docs/drivers.md for the values on a real crane), dds.security: this
# configuration runs with DDS Security on, and metrics.enabled: true (the
# Prometheus endpoint on loopback; off in the simulated demo).
#
# Check: craned --check-config config/craned-hw.yaml (needs the DDS Security
# files in /etc/craned/security: docs/security.md)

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

# No startup section: craned starts latched in FAULT with the drive held at
# rest, and moves only after an operator's RESET (crane-cmd reset) at rest
# with every fault input clear, then a GOTO. (startup.armed and goto_m are
# for the simulated demo, config/craned.yaml; a test asserts that this file
# has neither.)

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
  # The range scanners, a list (see config/craned.yaml). This template has
  # ONE scanner, looking along +x: the -x corridor is then not covered and
  # every move towards -x is refused ("no usable scanner covers the corridor
  # towards -x"). Add a second entry (name: rear, yaw_rad: 3.14159265, its
  # own host/port) on a crane with a scanner at each end.
  range_scanners:
    - name: front
      type: sick_cola
      # Where the scanner sits on the trolley: configured here only, used by the
      # driver and the perception alike (craned/drivers/scanner_mount.hpp).
      mount:
        x_offset_m: 0.0   # ahead of the trolley's reference point (the rope's suspension)
        y_offset_m: 0.0   # to the left of the rail axis
        yaw_rad: 0.0      # its x axis against +x, counter-clockwise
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
      quick_stop_decel_mps2: 0.3    # 0x6085: the ramp of every quick stop (7.5 N on M + m)
      abort_connection_option: 3    # 0x6007: quick stop when our heartbeat or RPDO stops
      heartbeat_period_ms: 50       # ours, sent by the control thread (the 20 Hz loop)
      drive_consumer_timeout_ms: 1000   # 0x1016: the drive stops 1 s after craned died
      rpdo_timeout_ms: 1000         # 0x1400 sub 5: ... or 1 s after its last command
      drive_heartbeat_period_ms: 50     # 0x1017
      drive_heartbeat_timeout_ms: 1000
      feedback_period_ms: 10
      feedback_stale_ms: 500
      sdo_timeout_ms: 1000
      enable_timeout_ms: 3000
      configure_pdos: true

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

# DDS (craned/dds/settings.hpp): loopback only here, and with DDS Security:
# only certificates of our identity CA, with permissions signed by our
# permissions CA, take part (docs/security.md). The files are those of
# `tools/craned-pki daemon DIR crane-1` (DIR/craned.crane-1/*), installed in
# /etc/craned/security (private key readable by the craned user only).
dds:
  domain_id: 0
  crane_id: crane-1
  config_file: cyclonedds.xml
  commands:
    max_per_second: 5
  security:
    identity_ca: /etc/craned/security/identity_ca.pem
    permissions_ca: /etc/craned/security/permissions_ca.pem
    governance: /etc/craned/security/governance.p7s
    certificate: /etc/craned/security/cert.pem
    private_key: /etc/craned/security/key.pem
    permissions: /etc/craned/security/permissions.p7s
    crl: /etc/craned/security/crl.pem

# The Prometheus endpoint (docs/daemon.md, "Metrics"): on, on loopback only
# (the endpoint has no authentication; a Prometheus or node-exporter-style
# agent on the crane PC scrapes it: curl -s 127.0.0.1:9464/metrics). A port
# already in use is a start-up error (exit 1) naming the address.
metrics:
  enabled: true
  listen: 127.0.0.1:9464   # IPv4 address:port

# The MCAP recording (docs/replay.md): every sample each driver delivered,
# every call on the drive, every DDS command and its verdict, every event and
# cycle, the configuration, crane file and learned model attached with their
# SHA-256. Files <folder>/craned_<UTC>Z_<NNNN>.mcap, rotated at
# max_file_bytes; the oldest deleted beyond max_files or max_total_bytes
# (0: no limit). The folder is created at start-up if missing; one that
# cannot be is a start-up error (exit 2). Open a file in Foxglove, or rerun
# it through another configuration with crane-replay. Off in this reference
# configuration so that the UML reference runs measure the loop without the
# recorder's disk writes; the template (config/template/craned.yaml) has it on.
record:
  enabled: false
  folder: /var/lib/craned/recordings   # under systemd's StateDirectory=craned
  max_file_bytes: 67108864             # 64 MiB per file
  max_files: 200
  max_total_bytes: 4294967296          # 4 GiB kept
  compression: zstd                    # none | zstd

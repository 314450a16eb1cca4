# THE INSTALLED TEMPLATE of craned's configuration (/etc/craned/craned.yaml
# of the Debian package), for a crane on the hardware drivers: a CiA 402
# trolley drive and a CiA 406 swing encoder on CAN, a SICK LMS1xx/TiM lidar
# speaking CoLa A over TCP. craned refuses to start while any value still
# reads FILL-IN and names each one (file:line: key: not filled in):
#
#   craned --check-config /etc/craned/craned.yaml
#
# docs/commissioning.md (/usr/share/doc/craned/commissioning.md) walks
# through every value; docs/drivers.md through the wiring, docs/security.md
# through the DDS Security files (tools/craned-pki). The CAN timeouts below
# are those of the E2E test: see "Timeouts" in docs/drivers.md for a real
# crane. The simulated crane of the source tree is in
# /usr/share/doc/craned/examples/.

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
  # Learn it for THIS crane (crane-learn --config /etc/craned/crane.yaml
  # --model state --out /etc/craned/safe-distance.yaml), then check it with
  # real stops at rising speed (docs/commissioning.md).
  file: FILL-IN               # e.g. safe-distance.yaml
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
# with every fault input clear, then a GOTO.

drivers:
  # CiA 406 absolute encoder on the rope's pivot (drivers/canopen/README.md).
  swing_sensor:
    type: canopen_cia406
    parameters:
      interface: FILL-IN            # the CAN interface, e.g. can0 (docs/commissioning.md: systemd-networkd)
      node_id: FILL-IN              # the encoder's CANopen node id (1..127)
      steps_per_rev: 65536          # 16-bit single-turn: 96 urad per step
      zero_offset_counts: FILL-IN   # position value with the rope hanging still (read it at rest)
      direction: FILL-IN            # 1, or -1 when the counts grow with the payload towards -x
      max_rate_radps: 5.0
      cyclic_period_ms: 10          # 0x6200: 100 Hz
      stale_ms: 500
      sdo_timeout_ms: 1000
      start_timeout_ms: 3000
  # 2D lidars on the trolley, CoLa A over TCP (drivers/sick/.../cola_scanner.hpp); one
  # looking along +x here: motion towards -x is refused until a second entry (its own
  # name, mount with yaw_rad 3.14159, host) covers it (docs/daemon.md, perception).
  range_scanners:
    - name: front
      type: sick_cola
      # Where the scanner sits on the trolley: configured here only, used by the
      # driver and the perception alike (craned/drivers/scanner_mount.hpp).
      mount:
        x_offset_m: FILL-IN   # ahead of the trolley's reference point (the rope's suspension)
        y_offset_m: FILL-IN   # to the left of the rail axis
        yaw_rad: FILL-IN      # its x axis against +x, counter-clockwise
      parameters:
        host: FILL-IN                 # the scanner's IP address
        port: 2111
        connect_timeout_s: 2.0
        reply_timeout_s: 2.0
        activate_timeout_s: 10.0
        stale_after_s: 0.25
        range_min_m: 0.05
        range_max_m: 20.0
        x_axis_angle_deg: 90.0        # LMS1xx: the scanner's x axis at telegram angle 90 deg
        expected_angle_step_deg: 0.5
        expected_fov_deg: FILL-IN     # the field of view configured in the scanner, deg
  # CiA 402 servo drive on the trolley's drum, cyclic synchronous torque.
  trolley_drive:
    type: canopen_cia402
    parameters:
      interface: FILL-IN            # the CAN interface, e.g. can0
      node_id: FILL-IN              # the drive's CANopen node id (1..127)
      master_node_id: 127           # our heartbeat: 0x77F
      mode: cst                     # 0x6071 target torque = F r / (gear rated) * 1000
      drum_radius_m: FILL-IN        # m
      gear_ratio: FILL-IN           # motor revolutions per drum revolution
      rated_torque_nm: FILL-IN      # 0x6076 of the drive, N m
      counts_per_motor_rev: FILL-IN # position counts per motor revolution
      invert_direction: FILL-IN     # true when a positive torque drives the trolley towards -x
      max_torque_permille: FILL-IN  # backstop above crane.force_max_n (e.g. twice it), per mille of the rated torque
      quick_stop_option: 2          # 0x605A: quick-stop ramp, then switch on disabled
      quick_stop_decel_mps2: FILL-IN # 0x6085: the ramp of every quick stop, m/s^2 (within force_max_n / (M + m))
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
  x_min_m: FILL-IN   # the end stops of the runway, minus the stopping margin, m
  x_max_m: FILL-IN

# DDS (craned/dds/settings.hpp): loopback only here, and with DDS Security:
# only certificates of our identity CA, with permissions signed by our
# permissions CA, take part (docs/security.md). The files are those of
# `tools/craned-pki daemon DIR crane-1` (DIR/craned.crane-1/*), installed in
# /etc/craned/security (private key readable by the craned user only).
dds:
  domain_id: 0
  crane_id: FILL-IN   # this crane's name on DDS, e.g. crane-1 (unique on the domain)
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

# The stop-performance monitor's history (docs/safe-distance.md): every real
# braking against its prediction, the region margins short stops widened
# (re-applied at start-up for the same learned model) and the operator's
# resets (crane-cmd reset-stop-margins). The unit's StateDirectory=craned.
stop_monitor:
  state_directory: /var/lib/craned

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
# it through another configuration with crane-replay.
record:
  enabled: true
  folder: /var/lib/craned/recordings   # under systemd's StateDirectory=craned
  max_file_bytes: 67108864             # 64 MiB per file
  max_files: 200
  max_total_bytes: 4294967296          # 4 GiB kept
  compression: zstd                    # none | zstd

# sick-sim --world tools/sick-sim/example-world.yaml
# The scanner's pose in the world and its model; obstacles are circles
# (a person is ~0.25 m in radius), static or moving in a straight line.
scanner:
  x_m: 0.0
  y_m: 0.0
  yaw_deg: 0.0          # the scanner's x axis in the world
  frequency_hz: 25.0
  resolution_deg: 0.5
  fov_deg: 270.0        # centred on the x axis
  range_max_m: 20.0     # no echo beyond
  noise_m: 0.01         # standard deviation
  missing_probability: 0.01
  rssi: false
obstacles:
  - {x_m: 4.0, y_m: 0.0, radius_m: 0.25}                         # a person ahead
  - {x_m: 6.0, y_m: -3.0, radius_m: 0.25, vx_mps: 0.0, vy_mps: 0.5}  # walking across
  - {x_m: -2.0, y_m: 2.0, radius_m: 0.5}                         # a pillar

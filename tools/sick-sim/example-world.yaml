# sick-sim --world tools/sick-sim/example-world.yaml
# The scanner's pose in the world and its model, and the world it scans in
# craned's one world schema (craned/world/world_layout.hpp, as in
# config/craned.yaml's world: and the scenarios' world:): circles by their
# centre and diameter (a person is ~0.5 m across), static or moving in a
# straight line.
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
world:
  obstacles:
    - {name: person ahead, shape: circle, x_m: 4.0, y_m: 0.0, width_m: 0.5}
    - {name: walking across, shape: circle, x_m: 6.0, y_m: -3.0, width_m: 0.5, vx_mps: 0.0, vy_mps: 0.5}
    - {name: pillar, shape: circle, x_m: -2.0, y_m: 2.0, width_m: 1.0}

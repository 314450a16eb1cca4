# The paper's real-crane test with uniform acceleration, 0.2 m/s^2 (section 5.2,
# Fig. 11, Table 2): target 1.8 m, obstacle 1.2 m from the start; here simulated with a
# lidar of 5 mm noise and 50 ms latency. The paper brakes at 2.145 s and stops
# at 1.079 m (braking 0.7017 m in 6.43 s, largest swing while braking 0.003 rad).
scenario:
  name: real-ua
  crane_config: ../crane.yaml
  normal: ua
  braking: optimal
  initial_position_m: 0.0
  target_m: 1.8
  duration_s: 15.0
  sensor:
    noise_m: 0.005
    seed: 1
    latency_s: 0.05
world:                    # craned/world/world_layout.hpp (the schema of craned.yaml's world:)
  obstacles:
    - name: obstacle
      shape: box
      x_m: 1.35           # the centre: the face towards the crane is at 1.35 - 0.3 / 2 = 1.2 m
      y_m: 0.0
      width_m: 0.3
      length_m: 0.3
safe_distance:
  model: state
  file: ../safe-distance-ua.yaml
  payload_width_m: 0.1
  payload_height_m: 0.1
  expansion_k: 0.8
  sensor_latency_s: 0.05
supervisor:
  auto_resume: false
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

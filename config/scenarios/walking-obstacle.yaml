# A person walks towards the moving crane at 1.0 m/s (ordinary walking speed;
# ISO 13855 assumes 1.6 m/s) from 3.2 m, then stops at 1.7 m. The obstacle
# filter estimates the approach speed; the zone grows with it (v_rel, and the
# state predictor adds approach speed x predicted stop time), so the crane
# brakes early and stops with the person still clear.
scenario:
  name: walking-obstacle
  crane_config: ../crane.yaml
  normal: mpc
  braking: optimal
  initial_position_m: 0.0
  target_m: 1.8
  duration_s: 15.0
  sensor:
    noise_m: 0.005
    seed: 2
    latency_s: 0.05
world:                    # craned/world/world_layout.hpp (the schema of craned.yaml's world:)
  obstacles:
    - name: walking person
      shape: box
      x_m: 3.4            # the centre at appear_s: the face towards the crane at 3.2 m
      y_m: 0.0
      width_m: 0.4
      length_m: 0.4
      vx_mps: -1.0
      appear_s: 2.0
      moves_until_s: 3.5  # 1.5 m walked: the face stands at 1.7 m
safe_distance:
  model: state
  file: ../safe-distance.yaml
  payload_width_m: 0.1
  payload_height_m: 0.1
  expansion_k: 0.8
  sensor_latency_s: 0.05
supervisor:
  auto_resume: false
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

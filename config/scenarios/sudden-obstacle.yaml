# Someone steps into the corridor right in front of the moving payload: the
# obstacle appears already inside the danger zone. The supervisor still brakes
# at once and raises an "unavoidable" event with the predicted impact speed.
scenario:
  name: sudden-obstacle
  crane_config: ../crane.yaml
  normal: mpc
  braking: optimal
  initial_position_m: 0.0
  target_m: 1.8
  duration_s: 15.0
world:                    # craned/world/world_layout.hpp (the schema of craned.yaml's world:)
  obstacles:
    - name: person stepping in
      shape: box
      x_m: 1.4            # the centre: the face towards the crane is at 1.2 m
      y_m: 0.0
      width_m: 0.4
      length_m: 0.4
      appear_s: 4.0
safe_distance:
  model: state
  file: ../safe-distance.yaml
  payload_width_m: 0.1
  payload_height_m: 0.1
  expansion_k: 0.8
  sensor_latency_s: 0.0
supervisor:
  auto_resume: false
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

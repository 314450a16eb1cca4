# The paper's simulation (section 5.1.3, Fig. 6/7): the crane moves towards
# x = 1.8 m with the fast positioning MPC ("fast", issue 17); a person stands 1.2 m ahead of the start.
# Payload w = h = 0.1 m, K = 0.8. The paper brakes at 4.55 s at 0.204 m/s and
# stops at 1.062 m (with its MPC). Run: crane-scenario --scenario config/scenarios/paper-sim-fast.yaml
scenario:
  name: paper-sim-fast
  crane_config: ../crane.yaml
  normal: fast
  braking: optimal
  initial_position_m: 0.0
  target_m: 1.8
  duration_s: 15.0
world:                    # craned/world/world_layout.hpp (the schema of craned.yaml's world:)
  obstacles:
    - name: person
      shape: box
      x_m: 1.4            # the centre: the face towards the crane is at 1.4 - 0.4 / 2 = 1.2 m
      y_m: 0.0
      width_m: 0.4
      length_m: 0.4
safe_distance:
  model: state            # ours; paper-sim-velocity.yaml runs the paper's x_d(v)
  file: ../safe-distance-fast.yaml   # learned with crane-learn --normal fast
  payload_width_m: 0.1
  payload_height_m: 0.1
  expansion_k: 0.8
  sensor_latency_s: 0.0
supervisor:
  auto_resume: false
  clear_hysteresis_m: 0.2
  clear_time_s: 2.0

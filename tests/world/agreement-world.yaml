# One world file, three users (world_agreement_test.cpp): the sim drivers'
# SimWorld, crane-scenario's ideal lidar and sick-sim must see the same
# obstacle at the same place. The schema is craned/world/world_layout.hpp.
world:
  hall: {x_min_m: -2.0, x_max_m: 8.0, y_min_m: -3.0, y_max_m: 3.0}
  obstacles:
    # Appears at 0.5 s; its face towards the crane at 2.2 - 0.2 = 2.0 m.
    - {name: person, shape: box, x_m: 2.2, y_m: 0.05, width_m: 0.4, length_m: 0.4, appear_s: 0.5}
    # Walks in from 4.0 m at 1.2 m/s, stands from 3 s (face at 1.45 m), gone at 4 s.
    - {name: walker, shape: box, x_m: 4.0, y_m: -0.1, width_m: 0.3, length_m: 0.3, vx_mps: -1.2,
       appear_s: 1.0, moves_until_s: 3.0, disappear_s: 4.0}
    # Beside the rail: rays see it, the payload's lane does not.
    - {name: post, shape: circle, x_m: 3.0, y_m: 1.2, width_m: 0.3}

# The library of recordings (docs/replay.md, "The library of recordings"):
# each entry is recorded by tools/record-library into NAME.mcap here, in
# simulated time with the build that records it; ctest replays every
# *.mcap of this folder with crane-replay and requires the same decisions
# and forces (recording_library_<NAME>). To accept an intended change of
# behaviour, re-record:   build/bin/record-library --library tests/data/recordings
#
# Each entry: the base configuration with `set:` edits (dotted key -> YAML
# value), a duration (a few seconds: each file stays < 2 MB), and the DDS
# commands and injected faults of the run at their simulated times.
base_config: ../../../config/craned.yaml
recordings:
  - name: paper
    description: the paper's scenario, GOTO 1.8 m with a person standing at 1.2 m; braking before the person, holding
    duration_s: 6.0

  - name: walking-person
    description: a person walks towards the moving crane at 1.0 m/s from 3.2 m (from 1.0 s) and stops at 1.7 m (at 2.5 s)
    duration_s: 6.0
    set:
      world.obstacles:
        - {name: walking person, shape: box, x_m: 3.4, y_m: 0.0, width_m: 0.4, length_m: 0.4,
           vx_mps: -1.0, appear_s: 1.0, moves_until_s: 2.5}

  - name: person-stepping-in
    description: nobody in the way until a person steps in 1.2 m ahead of the start, inside the danger zone of the moving payload (at 3.6 s)
    duration_s: 6.0
    set:
      world.obstacles:
        - {name: person stepping in, shape: box, x_m: 1.4, y_m: 0.0, width_m: 0.4, length_m: 0.4,
           appear_s: 3.6}

  - name: dds-stop
    description: a DDS STOP while the trolley moves towards the free target (at 1.5 s), then a new GOTO 1.8 m (at 4.0 s)
    duration_s: 6.0
    set:
      world.obstacles: []
    commands:
      - {t_s: 1.5, kind: STOP}
      - {t_s: 4.0, kind: GOTO, target_m: 1.8}

  - name: encoder-stale
    description: the swing encoder stops delivering new samples while the trolley moves (at 1.5 s)
    duration_s: 4.0
    set:
      world.obstacles: []
    faults:
      - {t_s: 1.5, driver: swing_sensor, fault: stale}

  - name: encoder-invalid
    description: the swing encoder's samples arrive marked invalid while the trolley moves (at 1.5 s)
    duration_s: 4.0
    set:
      world.obstacles: []
    faults:
      - {t_s: 1.5, driver: swing_sensor, fault: invalid}

  - name: lidar-dropout
    description: the front scanner stops delivering scans while the trolley moves (at 1.5 s)
    duration_s: 4.0
    set:
      world.obstacles: []
    faults:
      - {t_s: 1.5, driver: range_scanner, scanner: front, fault: stale}

  - name: drive-fault
    description: the drive faults while the trolley moves (at 1.5 s, code 0x2310 overcurrent)
    duration_s: 4.0
    set:
      world.obstacles: []
    faults:
      - {t_s: 1.5, driver: trolley_drive, fault: fault, code: 0x2310}

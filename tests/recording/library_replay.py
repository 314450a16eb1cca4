#!/usr/bin/env python3
"""ctest recording_library_<NAME>: crane-replay reruns one recording of the
library (tests/data/recordings) with this build and must take the same
decisions with the same forces: exit 0, bit for bit (or within
--force-tolerance-n N when given). On a difference it says which recording
changed and how: the first divergent cycle and its fields, the mode
sequences, the brake decision, the largest force difference; and how to
accept an intended change (re-record).

    library_replay.py CRANE_REPLAY FILE.mcap [--force-tolerance-n N]
"""
import json
import os
import subprocess
import sys


def modes(v):
    return " ".join(f"{m['mode']}@{m['t_s']:.2f}(cycle {m['cycle']})" for m in v) or "(none)"


def main():
    replay, file = sys.argv[1], sys.argv[2]
    extra = sys.argv[3:]
    name = os.path.splitext(os.path.basename(file))[0]
    p = subprocess.run([replay, file, "--json", *extra], capture_output=True, text=True)
    if p.returncode == 2:
        print(f"recording {name}: crane-replay refused it (exit 2): {p.stderr.strip()}")
        return 1
    r = json.loads(p.stdout)
    same = (p.returncode == 0 and r["within_tolerance"] and
            r["cycles_replayed"] == r["cycles_recorded"] and
            r["brake_decision_t_s_recorded"] == r["brake_decision_t_s_replayed"] and
            [(m["cycle"], m["mode"]) for m in r["modes_recorded"]] ==
            [(m["cycle"], m["mode"]) for m in r["modes_replayed"]] and
            r["max_force_difference_n"] <= r["force_tolerance_n"])
    if same:
        how = "bit for bit" if r["identical"] else f"within {r['force_tolerance_n']} N"
        print(f"recording {name}: the same decisions and forces ({how}); "
              f"{r['cycles_recorded']} cycles, modes {modes(r['modes_recorded'])}, "
              f"brake decision {r['brake_decision_t_s_recorded']}")
        return 0
    print(f"recording {name} ({file}) CHANGED with this build (crane-replay exit {p.returncode}):")
    if r["first_divergent_cycle"] is not None:
        print(f"  first divergent cycle {r['first_divergent_cycle']} "
              f"(t = {r['first_divergent_t_s']} s), {r['cycles_differing']} cycles differ:")
        for d in r["first_differences"][:12]:
            print(f"    {d['field']}: recorded {d['recorded']}, replayed {d['replayed']}")
    print(f"  cycles: recorded {r['cycles_recorded']}, replayed {r['cycles_replayed']}")
    print(f"  modes recorded: {modes(r['modes_recorded'])}")
    print(f"  modes replayed: {modes(r['modes_replayed'])}")
    print(f"  brake decision: recorded {r['brake_decision_t_s_recorded']} s, "
          f"replayed {r['brake_decision_t_s_replayed']} s")
    print(f"  largest force difference: {r['max_force_difference_n']} N "
          f"(cycle {r['max_force_difference_cycle']}); drive calls "
          f"{'identical' if r['drive_commands_identical'] else 'DIFFERENT'} "
          f"({r['drive_commands_recorded']} recorded, {r['drive_commands_replayed']} replayed)")
    print("  if the new behaviour is the intended one, re-record the library and commit it:\n"
          "    build/bin/record-library --library tests/data/recordings   (docs/replay.md)")
    return 1


if __name__ == "__main__":
    sys.exit(main())

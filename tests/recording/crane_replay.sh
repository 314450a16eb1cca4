#!/usr/bin/env bash
# ctest crane_replay_paper: craned records the paper's scenario in simulated
# time (the GOTO to 1.8 m, the braking before the person at 1.2 m);
# crane-replay reruns it: identical with the recorded configuration (exit 0),
# different with a wider danger zone (safe_distance.expansion_k 0.8 -> 1.6,
# exit 1: it names the first divergent cycle and brakes earlier); a file
# that is not a recording is bad input (exit 2).
#   crane_replay.sh CRANED CRANE_REPLAY SOURCE_DIR WORK_DIR
set -euo pipefail
craned=$1
replay=$2
src=$3
work=$4
rm -rf "$work"
mkdir -p "$work"
"$craned" --config "$src/config/craned.yaml" --clock sim --duration 6 --no-dds \
  --record "$work/paper.mcap" --summary "$work/paper.json" >"$work/craned.log" 2>&1 ||
  { cat "$work/craned.log"; exit 1; }

rc=0
"$replay" "$work/paper.mcap" --json >"$work/same.json" || rc=$?
cat "$work/same.json"
[ "$rc" -eq 0 ] || { echo "crane_replay: the recorded configuration gave exit $rc, not 0" >&2; exit 1; }
python3 - "$work/same.json" "$work/paper.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); s = json.load(open(sys.argv[2]))
assert r["identical"] is True, r
assert r["first_divergent_cycle"] is None, r
assert r["cycles_recorded"] == s["cycles"] == r["cycles_replayed"], (r, s["cycles"])
assert r["brake_decision_t_s_recorded"] is not None, "the scenario brakes"
assert r["brake_decision_t_s_recorded"] == r["brake_decision_t_s_replayed"], r
assert r["modes_recorded"] == r["modes_replayed"], r
assert r["max_force_difference_n"] == 0.0, r
assert r["drive_commands_identical"] is True, r
PY

# Another margin: a wider danger zone (K).
sed -e "s|^crane_config: crane.yaml|crane_config: $src/config/crane.yaml|" \
    -e "s|  file: safe-distance.yaml |  file: $src/config/safe-distance.yaml |" \
    -e "s|  expansion_k: 0.8 |  expansion_k: 1.6 |" \
    "$src/config/craned.yaml" >"$work/wider.yaml"
grep -q "expansion_k: 1.6" "$work/wider.yaml" || { echo "crane_replay: the edit of K failed" >&2; exit 1; }
rc=0
"$replay" "$work/paper.mcap" --config "$work/wider.yaml" --json --plot "$work/wider.png" \
  >"$work/wider.json" || rc=$?
cat "$work/wider.json"
[ "$rc" -eq 1 ] || { echo "crane_replay: another margin gave exit $rc, not 1" >&2; exit 1; }
python3 - "$work/wider.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["identical"] is False, r
assert isinstance(r["first_divergent_cycle"], int), r
assert len(r["first_differences"]) > 0, r
assert any(d["field"] == "zone_length_m" for d in r["first_differences"]), r["first_differences"]
b0, b1 = r["brake_decision_t_s_recorded"], r["brake_decision_t_s_replayed"]
assert b0 is not None and b1 is not None and b1 < b0, (b0, b1)
PY
[ -s "$work/wider.png" ] || { echo "crane_replay: no --plot PNG" >&2; exit 1; }
"$replay" "$work/paper.mcap" >/dev/null  # the text form: exit 0 as well

# Bad input: exit 2.
echo "not a recording" >"$work/foreign.mcap"
for f in "$work/foreign.mcap" "$work/missing.mcap"; do
  rc=0
  "$replay" "$f" >/dev/null 2>"$work/err.txt" || rc=$?
  [ "$rc" -eq 2 ] || { echo "crane_replay: $f gave exit $rc, not 2" >&2; exit 1; }
done
echo "crane_replay: identical, different with K = 1.6, bad input refused"

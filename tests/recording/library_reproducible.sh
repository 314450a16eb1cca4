#!/usr/bin/env bash
# ctest recording_library_reproducible: record-library records two entries
# of the library (a DDS STOP then GOTO; an encoder that goes stale) twice
# into two folders: every message on every topic is the same (the cycle
# records' wall-clock timing apart), and crane-replay reruns them
# identically. Then the library's check (library_replay.py) on a recording
# replayed with another configuration (K 0.8 -> 1.6) must fail, naming the
# recording, the first divergent cycle and the brake decision.
#   library_reproducible.sh RECORD_LIBRARY CRANE_REPLAY LIBRARY_TEST SOURCE_DIR WORK_DIR
set -euo pipefail
record=$1
replay=$2
libtest=$3
src=$4
work=$5
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
for run in a b; do
  "$record" --library "$src/tests/data/recordings" --out "$work/$run" --zstd-level 3 \
    --only dds-stop --only encoder-stale
done
for name in dds-stop encoder-stale; do
  CRANED_RECORDING_A="$work/a/$name.mcap" CRANED_RECORDING_B="$work/b/$name.mcap" \
    "$libtest" --gtest_filter=RecordingLibrary.TwoRecordingsTakeTheSameDecisions
  python3 "$here/library_replay.py" "$replay" "$work/a/$name.mcap"
done

# A change of behaviour fails the check and says how.
sed -e "s|^crane_config: crane.yaml|crane_config: $src/config/crane.yaml|" \
    -e "s|  file: safe-distance.yaml |  file: $src/config/safe-distance.yaml |" \
    -e "s|  expansion_k: 0.8 |  expansion_k: 1.6 |" \
    "$src/config/craned.yaml" >"$work/wider.yaml"
grep -q "expansion_k: 1.6" "$work/wider.yaml" || { echo "the edit of K failed" >&2; exit 1; }
rc=0
python3 "$here/library_replay.py" "$replay" "$src/tests/data/recordings/paper.mcap" \
  --config "$work/wider.yaml" >"$work/changed.txt" || rc=$?
cat "$work/changed.txt"
[ "$rc" -eq 1 ] || { echo "a changed configuration gave exit $rc, not 1" >&2; exit 1; }
for want in "recording paper" "CHANGED" "first divergent cycle" "zone_length_m" "brake decision" \
            "largest force difference" "record-library"; do
  grep -q "$want" "$work/changed.txt" || { echo "the report lacks '$want'" >&2; exit 1; }
done
echo "library_reproducible: the same messages twice; a changed configuration is reported"

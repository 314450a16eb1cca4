#!/usr/bin/env bash
# ctest recording_library_npm_check: every recording of the library
# (tests/data/recordings/*.mcap) read by the reference TypeScript reader
# (@mcap/core, tools/mcap-check) against what craned's reader counts
# (mcap_sample --read): schemas, channels, statistics, messages per topic,
# the attachments (the compressed model decoded by fzstd, its size and SHA-256).
#   library_npm_check.sh MCAP_SAMPLE SOURCE_DIR WORK_DIR
set -euo pipefail
sample=$1
src=$2
work=$3
check_dir=$src/tools/mcap-check
if [ ! -d "$check_dir/node_modules/@mcap/core" ] || [ ! -d "$check_dir/node_modules/fzstd" ]; then
  echo "library_npm_check: $check_dir/node_modules is missing: run tools/deps (npm ci in tools/mcap-check)" >&2
  exit 1
fi
rm -rf "$work"
mkdir -p "$work"
n=0
for f in "$src"/tests/data/recordings/*.mcap; do
  name=$(basename "$f" .mcap)
  "$sample" --read "$f" --expect "$work/$name.json" >/dev/null
  node "$check_dir/check.mjs" "$f" "$work/$name.json"
  n=$((n + 1))
done
[ "$n" -ge 4 ] || { echo "library_npm_check: only $n recordings in the library" >&2; exit 1; }
echo "library_npm_check: $n recordings read alike by @mcap/core and craned"

#!/usr/bin/env bash
# ctest recording_npm_check: a recording made by craned itself (--clock sim,
# the default configuration, a few seconds) read by the reference TypeScript
# reader (@mcap/core, tools/mcap-check) against what craned's reader counts
# (mcap_sample --read): schemas, channels, statistics, messages per topic,
# Foxglove's LaserScan fields.
#   npm_check.sh CRANED MCAP_SAMPLE SOURCE_DIR WORK_DIR
set -euo pipefail
craned=$1
sample=$2
src=$3
work=$4
check_dir=$src/tools/mcap-check
if [ ! -d "$check_dir/node_modules/@mcap/core" ] || [ ! -d "$check_dir/node_modules/fzstd" ]; then
  echo "npm_check: $check_dir/node_modules is missing: run tools/deps (npm ci in tools/mcap-check)" >&2
  exit 1
fi
rm -rf "$work"
mkdir -p "$work"
"$craned" --config "$src/config/craned.yaml" --clock sim --duration 3 --no-dds \
  --record "$work/run.mcap" >"$work/craned.log" 2>&1 || { cat "$work/craned.log"; exit 1; }
"$sample" --read "$work/run.mcap" --expect "$work/run.json" >/dev/null
node "$check_dir/check.mjs" "$work/run.mcap" "$work/run.json"

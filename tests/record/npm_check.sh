#!/usr/bin/env bash
# ctest record_mcap_npm_check: craned's recorder writes an uncompressed and a
# zstd recording (mcap_sample, which also prints what craned's reader counts)
# and the reference TypeScript reader (@mcap/core, tools/mcap-check) must read
# the same schemas, channels and message counts.
#   npm_check.sh MCAP_SAMPLE_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
sample=$1
check_dir=$2/tools/mcap-check
work=$3
if [ ! -d "$check_dir/node_modules/@mcap/core" ] || [ ! -d "$check_dir/node_modules/fzstd" ]; then
  echo "npm_check: $check_dir/node_modules is missing: run tools/deps (npm ci in tools/mcap-check)" >&2
  exit 1
fi
if ! command -v node >/dev/null; then
  echo "npm_check: node is not installed: run tools/deps" >&2
  exit 1
fi
mkdir -p "$work"
for compression in none zstd; do
  file="$work/sample-$compression.mcap"
  rm -f "$file" "$file.json"
  "$sample" --out "$file" --expect "$file.json" --compression "$compression" >/dev/null
  node "$check_dir/check.mjs" "$file" "$file.json"
done

#!/usr/bin/env bash
# Every tool (and craned, craned-pki): --version prints "NAME X.Y.Z (git
# DESCRIBE)" with this tree's project version and exits 0; --help exits 0 and
# ends with "Exit status:" listing at least 0 and 2; an unknown option exits 2
# (never CLI11's own codes).
# Usage: tools_cli_test.sh SOURCE_DIR NAME=PATH ...
set -euo pipefail
src=$1
shift
project=$(sed -nE 's/^project\(craned VERSION ([0-9.]+) .*/\1/p' "$src/CMakeLists.txt")
[ -n "$project" ] || { echo "FAIL: no project(VERSION) in CMakeLists.txt"; exit 1; }
failed=0
bad() { echo "FAIL: $*"; failed=1; }
for pair in "$@"; do
  name=${pair%%=*}
  exe=${pair#*=}
  v=$("$exe" --version 2>&1) || bad "$name --version: exit $?"
  [[ $v =~ ^$name\ $project\ \(git\ [^\)]+\)$ ]] || bad "$name --version: '$v'"
  h=$("$exe" --help 2>&1) || bad "$name --help: exit $?"
  grep -q '^Exit status:' <<<"$h" || bad "$name --help: no 'Exit status:'"
  grep -Eq '^  0  ' <<<"$h" || bad "$name --help: no exit code 0"
  grep -Eq '^  2  ' <<<"$h" || bad "$name --help: no exit code 2"
  set +e
  "$exe" --no-such-option >/dev/null 2>&1
  rc=$?
  set -e
  [ $rc -eq 2 ] || bad "$name --no-such-option: exit $rc, want 2"
  echo "ok: $v"
done
# craned-pki (a script): --version names it; --help exits 0.
v=$("$src/tools/craned-pki" --version)
[[ $v == "craned-pki "* ]] || bad "craned-pki --version: '$v'"
"$src/tools/craned-pki" --help >/dev/null || bad "craned-pki --help: exit $?"
exit $failed

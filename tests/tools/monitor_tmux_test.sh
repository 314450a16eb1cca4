#!/usr/bin/env bash
# crane-monitor's ncurses view in a real terminal (tmux, 80x24), against a
# craned running the paper's scenario in real time on DDS domain DOMAIN:
#   - the view shows the crane, its mode, position, speed, the swing and
#     obstacle bars and the events (STARTED, then the brake decision), and
#     no line is wider than the terminal;
#   - resized to 132x30 it uses the width (the wide layout);
#   - q quits with exit status 0;
#   - --json: every line one object with a "type"; --field keeps only the
#     named State fields; --rate 2 prints at most 2 state samples a second.
# Uses DDS and real time: run under /tmp/craned-integration.lock.
# Usage: monitor_tmux_test.sh CRANE_MONITOR CRANED SOURCE_DIR DOMAIN
set -euo pipefail
monitor=$1
craned=$2
src=$3
domain=$4
command -v tmux >/dev/null || { echo "FAIL: tmux is not installed (tools/deps)"; exit 1; }
tmp=$(mktemp -d /tmp/craned-monitor-tmux.XXXXXX)
sock="craned-monitor-test-$$"
craned_pid=""
cleanup() {
  tmux -L "$sock" kill-server >/dev/null 2>&1 || true
  if [ -n "$craned_pid" ]; then kill "$craned_pid" 2>/dev/null || true; wait "$craned_pid" 2>/dev/null || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "---- screen:"
  tmux -L "$sock" capture-pane -p -t mon 2>/dev/null || true
  echo "---- craned:"
  tail -20 "$tmp/craned.log" 2>/dev/null || true
  exit 1
}

cp "$src"/config/craned.yaml "$src"/config/crane.yaml "$src"/config/cyclonedds.xml "$src"/config/safe-distance*.yaml "$tmp"/
sed -i "s/^  domain_id: 0$/  domain_id: $domain/" "$tmp/craned.yaml"
grep -q "domain_id: $domain" "$tmp/craned.yaml" || fail "could not set the DDS domain"
"$craned" --config "$tmp/craned.yaml" --clock real --duration 45 >"$tmp/craned.log" 2>&1 &
craned_pid=$!

dds="--domain $domain --dds-config $tmp/cyclonedds.xml --crane-id crane-1"
# Through sh, which writes the monitor's exit status to a file: tmux 3.3a
# sometimes marks the pane dead without recording #{pane_dead_status}.
tmux -L "$sock" -f /dev/null new-session -d -s mon -x 80 -y 24 \
  "sh -c '$monitor $dds; echo \$? > $tmp/monitor.exit'"
tmux -L "$sock" set-option -t mon remain-on-exit on >/dev/null

# Polls the screen until it contains $1 (at most $2 s).
screen_has() {
  local what=$1 limit=$2 i
  for ((i = 0; i < limit * 5; i++)); do
    if tmux -L "$sock" capture-pane -p -t mon | grep -qF -- "$what"; then return 0; fi
    sleep 0.2
  done
  return 1
}
screen_has "crane-1  " 30 || fail "no state of crane-1 on the screen"
screen_has "STARTED" 10 || fail "the STARTED event is not listed"
screen_has "BRAKE_DECISION" 30 || fail "no brake decision listed (the scenario brakes at about 3.3 s)"
shot=$(tmux -L "$sock" capture-pane -p -t mon)
for what in "position" "speed" "swing" " of 0.0200 rad" "obstacle" "stop at" "faults" "last events"; do
  grep -qF -- "$what" <<<"$shot" || fail "the view lacks '$what'"
done
grep -Eq '^swing +\[[# ]*\] ' <<<"$shot" || fail "no swing bar"
grep -Eq '(^obstacle +\[[#| >]*\] |^obstacle +none)' <<<"$shot" || fail "no obstacle bar"
lines=$(wc -l <<<"$shot")
[ "$lines" -le 24 ] || fail "$lines lines on a 24-line terminal"
while IFS= read -r l; do
  [ ${#l} -le 80 ] || fail "a line of ${#l} characters at 80 columns: $l"
done <<<"$shot"

# Wider: the wide layout (the domain in the title, the quit hint).
tmux -L "$sock" resize-window -t mon -x 132 -y 30
screen_has "DDS domain $domain" 10 || fail "the 132-column view does not use the width"
screen_has "q: quit" 5 || fail "no quit hint at 132 columns"

# q quits, exit status 0.
tmux -L "$sock" send-keys -t mon q
for ((i = 0; i < 50; i++)); do
  [ "$(tmux -L "$sock" display-message -p -t mon '#{pane_dead}')" = 1 ] && break
  sleep 0.1
done
[ "$(tmux -L "$sock" display-message -p -t mon '#{pane_dead}')" = 1 ] || fail "q did not quit"
[ -s "$tmp/monitor.exit" ] || fail "q: crane-monitor's exit status was not recorded"
[ "$(cat "$tmp/monitor.exit")" = 0 ] || fail "q: exit status $(cat "$tmp/monitor.exit"), not 0"

# --json with --field and --rate, for 3 s.
set +e
timeout -s INT 3 "$monitor" $dds --json --field x_m,mode --rate 2 >"$tmp/json" 2>"$tmp/json.err"
set -e
states=$(grep -c '^{"type":"state",' "$tmp/json" || true)
[ "$states" -ge 2 ] || fail "--json: $states state lines in 3 s: $(cat "$tmp/json" "$tmp/json.err")"
[ "$states" -le 7 ] || fail "--rate 2: $states state lines in 3 s"
while IFS= read -r l; do
  [[ $l == '{"type":"state",'* || $l == '{"type":"event",'* ]] || fail "--json line without a type first: $l"
  if [[ $l == '{"type":"state",'* ]]; then
    keys=$(grep -o '"[a-z_]*":' <<<"$l" | tr '\n' ' ')
    [[ $keys == '"type": "mode": "x_m": ' || $keys == '"type": "x_m": "mode": ' ]] ||
      fail "--field x_m,mode: $l"
  fi
done <"$tmp/json"
grep -q '^{"type":"event",.*"kind":"STARTED"' "$tmp/json" || fail "--json: no STARTED event (transient local)"
set +e
"$monitor" $dds --json --field x_m,warp_factor --timeout 1 >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 2 ] || fail "--field warp_factor: exit $rc, want 2"
grep -q 'warp_factor: not a State field' "$tmp/err" || fail "--field warp_factor: $(cat "$tmp/err")"
echo "PASS"

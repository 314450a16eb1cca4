#!/usr/bin/env bash
# Checks the systemd unit and sysusers file of craned:
#   verify_unit.sh SOURCE_UNIT INSTALLED_UNIT SYSUSERS EXECUTABLE
# 1. `systemd-analyze verify` on both units (the source one and the copy
#    `cmake --install` installs), with ExecStart's binary replaced by
#    EXECUTABLE (verify needs it to exist). It fails on a non-zero exit code
#    AND on any output: systemd-analyze reports unknown keys and bad values
#    as warnings with exit code 0.
# 2. The real-time and hardening policy of the unit (what must and must not
#    be there), and the timing relations: craned's --stop-timeout (in
#    ExecStart) plus a 3 s margin fits in TimeoutStopSec, so that systemd
#    never SIGKILLs a controlled stop; WatchdogSec is at most 1 s (20 periods
#    of the 20 Hz loop) and at least 200 ms (4 periods).
# 3. `systemd-sysusers --dry-run` on the sysusers file, and that it creates
#    the unit's User=.
# A missing systemd-analyze or systemd-sysusers is a failure, not a skip.
set -u
source_unit=$1 installed_unit=$2 sysusers=$3 executable=$4
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

for tool in systemd-analyze systemd-sysusers; do
  command -v "$tool" >/dev/null || { echo "FAIL: $tool not found (install systemd)"; exit 1; }
done
[ -x "$executable" ] || { echo "FAIL: $executable is not an executable"; exit 1; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

verify() {  # verify UNIT_FILE LABEL
  mkdir -p "$tmp/$2"
  local copy="$tmp/$2/craned.service"
  sed -E "s|^ExecStart=[^ ]+|ExecStart=$executable|" "$1" > "$copy"
  grep -q "^ExecStart=$executable " "$copy" || fail "$2: could not substitute ExecStart in $1"
  local out rc
  out=$(systemd-analyze verify "$copy" 2>&1)
  rc=$?
  if [ $rc -ne 0 ]; then fail "$2: systemd-analyze verify exited with $rc"; fi
  if [ -n "$out" ]; then fail "$2: systemd-analyze verify reported:"; echo "$out"; fi
  [ $rc -eq 0 ] && [ -z "$out" ] && echo "ok: systemd-analyze verify $2 ($1)"
}
verify "$source_unit" source
[ -f "$installed_unit" ] || fail "installed copy $installed_unit missing (configure first)"
[ -f "$installed_unit" ] && verify "$installed_unit" installed

# The policy: lines that must be present (exact) ...
for line in "Type=notify" "NotifyAccess=main" "Restart=on-failure" \
            "LimitMEMLOCK=infinity" "LimitRTPRIO=99" "User=craned" \
            "NoNewPrivileges=yes" "ProtectSystem=strict" "ProtectHome=yes" "PrivateTmp=yes" \
            "RestrictAddressFamilies=AF_UNIX AF_INET AF_INET6 AF_CAN AF_NETLINK" \
            "CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK" \
            "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK" \
            "ExecStart=/usr/bin/craned --config /etc/craned/craned.yaml --stop-timeout 6"; do
  grep -qxF "$line" "$source_unit" || fail "missing: $line"
done
# ... and settings that would forbid SCHED_FIFO for the control thread, or
# give it to every thread.
for key in RestrictRealtime CPUSchedulingPolicy CPUSchedulingPriority; do
  grep -Eq "^$key=" "$source_unit" && fail "must not be set: $key"
done
grep -Eq "^SystemCallFilter=~.*@resources" "$source_unit" && fail "must not be set: SystemCallFilter=~@resources"

# Timing: a systemd time span (s, ms, min) in milliseconds.
to_ms() {
  local v=$1
  case "$v" in
    *ms) echo "${v%ms}" ;;
    *min) echo $(( ${v%min} * 60000 )) ;;
    *s) awk -v x="${v%s}" 'BEGIN { printf "%d", x * 1000 }' ;;
    *) awk -v x="$v" 'BEGIN { printf "%d", x * 1000 }' ;;
  esac
}
stop_sec=$(sed -n 's/^TimeoutStopSec=//p' "$source_unit")
watchdog=$(sed -n 's/^WatchdogSec=//p' "$source_unit")
stop_timeout=$(sed -n 's/^ExecStart=.*--stop-timeout \([0-9.]*\).*/\1/p' "$source_unit")
if [ -z "$stop_sec" ] || [ -z "$watchdog" ] || [ -z "$stop_timeout" ]; then
  fail "TimeoutStopSec, WatchdogSec and ExecStart's --stop-timeout must all be set"
else
  stop_sec_ms=$(to_ms "$stop_sec")
  watchdog_ms=$(to_ms "$watchdog")
  stop_timeout_ms=$(to_ms "$stop_timeout")
  if [ $((stop_timeout_ms + 3000)) -gt "$stop_sec_ms" ]; then
    fail "--stop-timeout $stop_timeout s + 3 s margin exceeds TimeoutStopSec=$stop_sec"
  else
    echo "ok: --stop-timeout ${stop_timeout} s + 3 s <= TimeoutStopSec=$stop_sec"
  fi
  if [ "$watchdog_ms" -gt 1000 ] || [ "$watchdog_ms" -lt 200 ]; then
    fail "WatchdogSec=$watchdog: must be 200 ms .. 1 s (4 .. 20 periods of the 20 Hz loop)"
  else
    echo "ok: WatchdogSec=$watchdog"
  fi
fi
# The option exists (when the executable is craned itself).
if [ "$(basename "$executable")" = craned ]; then
  "$executable" --help 2>/dev/null | grep -q -- "--stop-timeout" ||
    fail "$executable does not know --stop-timeout"
fi

# sysusers
mkdir -p "$tmp/root/etc"
out=$(systemd-sysusers --root="$tmp/root" --dry-run "$sysusers" 2>&1)
rc=$?
[ $rc -eq 0 ] || { fail "systemd-sysusers --dry-run exited with $rc:"; echo "$out"; }
user=$(sed -n 's/^User=//p' "$source_unit")
echo "$out" | grep -q "Creating user '$user'" || { fail "sysusers does not create user $user:"; echo "$out"; }

if [ $failures -ne 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "ok: unit policy and sysusers"

#!/usr/bin/env bash
# The Debian package, end to end (ctest package_deb):
#   1. cpack builds craned_<version>_amd64.deb from this build (into a
#      scratch folder; tools/package does the same into out/);
#   2. its control data: name, version (= craned --version), dependencies,
#      the conffiles = every file under /etc, the maintainer scripts;
#   3. dpkg -x into a scratch root: the operator tools, the unit, sysusers,
#      docs, man pages; each tool's --version and --help (exit codes);
#      systemd-analyze verify of the installed unit and its policy;
#   4. the installed default configuration is the hardware template: craned
#      refuses it (exit 2) naming every FILL-IN value; filled in with the
#      values of config/craned-hw.yaml and the paper's crane it passes
#      --check-config, so the template holds nothing else that is wrong;
#   5. the installed craned runs the installed example (simulated crane);
#   6. dpkg --root (maintainer scripts chrootless, DPKG_ROOT): the system
#      user is made, the unit enabled (not started), an edited conffile
#      survives a reinstall, purge removes the conffiles and the enablement.
# Usage: package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d /tmp/craned-package-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
step() { echo "---- $*"; }

tools=(craned crane-monitor crane-cmd crane-learn crane-scenario crane-brake crane-limit crane-move
       crane-bench crane-plot)

step "1. cpack"
(cd "$build" && cpack -G DEB -B "$tmp/out" >"$tmp/cpack.log" 2>&1) || {
  cat "$tmp/cpack.log" >&2
  fail "cpack failed"
}
shopt -s nullglob
debs=("$tmp"/out/craned_*_amd64.deb)
[ ${#debs[@]} -eq 1 ] || fail "expected one craned_<version>_amd64.deb in $tmp/out, got: ${debs[*]:-none}"
deb=${debs[0]}
echo "package: $(basename "$deb") ($(du -h "$deb" | cut -f1))"

step "2. control data"
version=$(dpkg-deb -f "$deb" Version)
[ "$(dpkg-deb -f "$deb" Package)" = craned ] || fail "Package is not craned"
[ "$(dpkg-deb -f "$deb" Architecture)" = amd64 ] || fail "Architecture is not amd64"
[ "$(basename "$deb")" = "craned_${version}_amd64.deb" ] || fail "file name $(basename "$deb") vs version $version"
project=$("$build/bin/craned" --version | sed -E 's/^craned ([^ ]+) \(git .*\)$/\1/')
[[ $version == "$project" || $version == "$project+git"* ]] ||
  fail "package version $version does not start with craned --version's $project"
depends=$(dpkg-deb -f "$deb" Depends)
for dep in libc6 systemd init-system-helpers libyaml-cpp libprometheus-cpp-core libprometheus-cpp-pull; do
  [[ $depends == *"$dep"* ]] || fail "Depends lacks $dep: $depends"
done
mkdir -p "$tmp/control"
dpkg-deb -e "$deb" "$tmp/control"
for f in postinst prerm postrm conffiles; do
  [ -f "$tmp/control/$f" ] || fail "control member $f missing"
done
for f in postinst prerm postrm; do
  [ -x "$tmp/control/$f" ] || fail "$f is not executable"
  sh -n "$tmp/control/$f" || fail "$f: shell syntax"
done
grep -q 'systemd-sysusers' "$tmp/control/postinst" || fail "postinst does not run systemd-sysusers"
grep -q 'deb-systemd-helper enable' "$tmp/control/postinst" || fail "postinst does not enable the unit"
grep -q 'daemon-reload' "$tmp/control/postinst" || fail "postinst does not reload systemd"
# (Commands only: not the comments, nor the messages that tell the operator to.)
if grep -Ev '^\s*(#|echo|")' "$tmp/control/postinst" |
  grep -Eq 'deb-systemd-invoke (start|restart)|systemctl [^|]*(start|restart)'; then
  fail "postinst starts or restarts craned"
fi
# conffiles: exactly the files the package puts under /etc.
dpkg-deb -c "$deb" | awk '{print $NF}' | sed 's|^\./|/|' | grep '^/etc/.*[^/]$' | sort >"$tmp/etc-files"
sort "$tmp/control/conffiles" >"$tmp/conffiles"
diff -u "$tmp/etc-files" "$tmp/conffiles" || fail "conffiles differ from the files under /etc"
grep -qx /etc/craned/craned.yaml "$tmp/conffiles" || fail "/etc/craned/craned.yaml is no conffile"

step "3. contents (dpkg -x)"
root=$tmp/root
dpkg -x "$deb" "$root"
for f in usr/lib/systemd/system/craned.service usr/lib/sysusers.d/craned.conf \
         etc/craned/craned.yaml etc/craned/crane.yaml etc/craned/cyclonedds.xml \
         usr/share/doc/craned/copyright usr/share/doc/craned/README.md \
         usr/share/doc/craned/daemon.md usr/share/doc/craned/examples/craned.yaml \
         usr/bin/craned-pki; do
  [ -e "$root/$f" ] || fail "/$f is not in the package"
done
[ -e "$root/usr/share/doc/craned/commissioning.md" ] || fail "/usr/share/doc/craned/commissioning.md missing"
for t in crane-drive-sim sick-sim; do
  [ ! -e "$root/usr/bin/$t" ] || fail "the simulator $t must not be installed on a crane PC"
done
for t in "${tools[@]}"; do
  exe=$root/usr/bin/$t
  [ -x "$exe" ] || fail "/usr/bin/$t is not in the package"
  want=$("$build/bin/$t" --version)
  got=$("$exe" --version) || fail "$t --version: exit $?"
  [ "$got" = "$want" ] || fail "$t --version: '$got', the build's: '$want'"
  [[ $got =~ ^$t\ [0-9]+\.[0-9]+\.[0-9]+\ \(git\ .+\)$ ]] || fail "$t --version: '$got'"
  "$exe" --help >"$tmp/help" 2>&1 || fail "$t --help: exit $?"
  grep -q '^Exit status:' "$tmp/help" || fail "$t --help lists no exit codes"
  grep -Eq '^  2  ' "$tmp/help" || fail "$t --help: no exit code 2"
  man=$root/usr/share/man/man1/$t.1.gz
  [ -f "$man" ] || fail "no man page /usr/share/man/man1/$t.1.gz"
  zcat "$man" | grep -q '^\.TH' || fail "$t.1.gz is not a man page"
  zcat "$man" | grep -qi 'exit status' || fail "$t.1.gz does not list the exit codes"
done
got=$("$root/usr/bin/craned-pki" --version)
[[ $got == "craned-pki $project (git "* ]] || fail "craned-pki --version: '$got'"
"$root/usr/bin/craned-pki" --help >"$tmp/help" 2>&1 || fail "craned-pki --help: exit $?"
grep -q '^Exit status:' "$tmp/help" || fail "craned-pki --help lists no exit codes"
man=$root/usr/share/man/man1/craned-pki.1.gz
[ -f "$man" ] || fail "no man page /usr/share/man/man1/craned-pki.1.gz"
zcat "$man" | grep -q '^\.TH' || fail "craned-pki.1.gz is not a man page"
zcat "$man" | grep -qi 'exit status' || fail "craned-pki.1.gz does not list the exit codes"
unit=$root/usr/lib/systemd/system/craned.service
grep -qx 'ExecStart=/usr/bin/craned --config /etc/craned/craned.yaml --stop-timeout 6' "$unit" ||
  fail "the installed unit's ExecStart: $(grep ExecStart "$unit")"
grep -qx 'RestartPreventExitStatus=2 3' "$unit" || fail "the unit restarts on a configuration error"
# systemd-analyze verify of the packaged unit (ExecStart on the packaged
# craned) and the unit's whole policy, by the same script as
# systemd_unit_verify; also systemd-sysusers --dry-run of the packaged file.
bash "$src/tests/daemon/service/verify_unit.sh" "$unit" "$unit" \
  "$root/usr/lib/sysusers.d/craned.conf" "$root/usr/bin/craned" >"$tmp/verify.log" 2>&1 || {
  cat "$tmp/verify.log" >&2
  fail "the packaged unit fails tests/daemon/service/verify_unit.sh"
}
grep -q '^ok: systemd-analyze verify installed' "$tmp/verify.log" || fail "systemd-analyze verify did not run: $(cat "$tmp/verify.log")"

step "4. the installed configuration is the template"
set +e
out=$("$root/usr/bin/craned" --check-config "$root/etc/craned/craned.yaml" 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] || fail "craned --check-config on the template: exit $rc (want 2): $out"
n=$(grep -c 'FILL-IN' <(sed 's/#.*//' "$root/etc/craned/craned.yaml"))
[[ $out == *"$n values are not filled in"* ]] || fail "the template's error does not count $n values: $out"
for key in drivers.swing_sensor.parameters.interface drivers.trolley_drive.parameters.node_id \
           drivers.range_scanners[0].parameters.host drivers.range_scanners[0].mount.x_offset_m \
           safe_distance.file travel.x_max_m dds.crane_id; do
  [[ $out == *"craned.yaml:"*": $key: not filled in"* ]] || fail "the error does not name $key: $out"
done
# Filled in (the E2E hardware values, the paper's crane, no DDS Security
# files here): the template is otherwise complete and valid.
python3 - "$root/etc/craned" "$tmp/filled" "$src/config" <<'PY'
import os, shutil, sys, yaml
etc, out, cfg = sys.argv[1:4]
os.makedirs(out)
hw = yaml.safe_load(open(os.path.join(cfg, "craned-hw.yaml")))
paper = yaml.safe_load(open(os.path.join(cfg, "crane.yaml")))
def fill(node, ref, path):
    if isinstance(node, dict):
        return {k: fill(v, (ref or {}).get(k) if isinstance(ref, dict) else None, path + [k])
                for k, v in node.items()}
    if isinstance(node, list):
        return [fill(v, ref[i] if isinstance(ref, list) and i < len(ref) else None, path + [i])
                for i, v in enumerate(node)]
    if isinstance(node, str) and node.startswith("FILL-IN"):
        if ref is None:
            sys.exit("no value for %s" % ".".join(map(str, path)))
        return ref
    return node
d = fill(yaml.safe_load(open(os.path.join(etc, "craned.yaml"))), hw, [])
d["dds"].pop("security", None)
c = fill(yaml.safe_load(open(os.path.join(etc, "crane.yaml"))), paper, [])
c["crane"]["gravity_mps2"] = paper["crane"]["gravity_mps2"]  # the learned model's fingerprint
yaml.safe_dump(d, open(os.path.join(out, "craned.yaml"), "w"))
yaml.safe_dump(c, open(os.path.join(out, "crane.yaml"), "w"))
shutil.copy(os.path.join(etc, "cyclonedds.xml"), out)
shutil.copy(os.path.join(cfg, hw["safe_distance"]["file"]), out)
PY
out=$("$root/usr/bin/craned" --check-config "$tmp/filled/craned.yaml" 2>&1) ||
  fail "the filled-in template fails --check-config: $out"

step "5. the installed craned runs the installed example"
ex=$root/usr/share/doc/craned/examples
"$root/usr/bin/craned" --config "$ex/craned.yaml" --clock sim --duration 6 --no-dds \
  --summary "$tmp/summary.json" >"$tmp/run.log" 2>&1 || {
  cat "$tmp/run.log" >&2
  fail "craned on the installed example"
}
grep -q "\"version\": \"$project\"" "$tmp/summary.json" || fail "summary without the version: $(cat "$tmp/summary.json")"
grep -q '"collision": false' "$tmp/summary.json" || fail "the example run collided: $(cat "$tmp/summary.json")"

step "6. dpkg --root: maintainer scripts, conffiles"
if [ "$(id -u)" -ne 0 ]; then
  # CI runs as root (tools/deps installs with apt-get): there a missing step
  # is a failure, never a skip. A developer's non-root run skips it, saying so.
  [ -z "${CI:-}" ] || fail "dpkg --root needs root, and CI is set: the maintainer scripts were not tested"
  echo "SKIP: dpkg --root needs root (the rest passed)"
  exit 77
fi
r=$tmp/dpkgroot
mkdir -p "$r/var/lib/dpkg/info" "$r/var/lib/dpkg/updates" "$r/var/lib/dpkg/triggers" "$r/etc"
: >"$r/var/lib/dpkg/status"
: >"$r/var/lib/dpkg/available"
dpkg_r() {
  dpkg --root="$r" --force-script-chrootless --force-depends --force-confold --force-confdef \
    --log="$tmp/dpkg.log" "$@" >>"$tmp/dpkg.out" 2>&1 || {
    cat "$tmp/dpkg.out" >&2
    fail "dpkg $*"
  }
}
dpkg_r -i "$deb"
dpkg-query --admindir="$r/var/lib/dpkg" -W -f='${Status}\n' craned | grep -qx 'install ok installed' ||
  fail "craned is not installed in the scratch root"
grep -q '^craned:' "$r/etc/passwd" || fail "systemd-sysusers made no user craned"
grep -q '^craned:' "$r/etc/group" || fail "systemd-sysusers made no group craned"
wants=$r/etc/systemd/system/multi-user.target.wants/craned.service
[ -L "$wants" ] || fail "the unit is not enabled ($wants)"
[ "$(readlink "$wants")" = /lib/systemd/system/craned.service ] ||
  [ "$(readlink "$wants")" = /usr/lib/systemd/system/craned.service ] || fail "enabled as $(readlink "$wants")"
# An operator's edit survives a reinstall (a conffile, never overwritten).
echo "# edited on the crane" >>"$r/etc/craned/craned.yaml"
dpkg_r -i "$deb"
tail -1 "$r/etc/craned/craned.yaml" | grep -qx '# edited on the crane' || fail "the reinstall overwrote /etc/craned/craned.yaml"
[ -L "$wants" ] || fail "a reinstall lost the enablement"
dpkg_r --remove craned
[ -f "$r/etc/craned/craned.yaml" ] || fail "remove deleted the conffiles (only purge may)"
[ ! -e "$r/usr/bin/craned" ] || fail "remove left /usr/bin/craned"
dpkg_r --purge craned
[ ! -e "$r/etc/craned/craned.yaml" ] || fail "purge left /etc/craned/craned.yaml"
[ ! -e "$wants" ] || fail "purge left the enablement symlink"
echo "PASS: $(basename "$deb")"

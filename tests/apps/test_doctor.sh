#!/usr/bin/env bash
# omnidp doctor against an independent robot stand-in (the CycloneDDS peer) and against nothing.
set -uo pipefail
omnidp=$1
peer=$2
cyclone_config=$3
tmp=$(mktemp -d)
trap 'kill $peer_pid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
domain=131
CYCLONEDDS_URI="file://$cyclone_config" "$peer" $domain 30 >/dev/null &
peer_pid=$!
sleep 0.5
$omnidp doctor --domain $domain --iface lo --wait 2 >"$tmp/ok.txt" 2>&1
rc=$?
cat "$tmp/ok.txt"
[ $rc -eq 0 ] || fail "doctor should pass with a robot on the wire (rc $rc)"
grep -q "^  lo .*127.0.0.1" "$tmp/ok.txt" || fail "interfaces not listed"
grep -q "DDS: domain $domain on lo" "$tmp/ok.txt" || fail "domain/interface not shown"
grep -Eq "rt/lowstate +[0-9]+ samples +4[0-9]{2}\.[0-9] Hz" "$tmp/ok.txt" || fail "lowstate rate"
grep -q "mode_machine 5" "$tmp/ok.txt" || fail "mode_machine"
grep -q "samples dropped (CRC mismatch)" "$tmp/ok.txt" || fail "CRC drops not reported"
# The peer plays the robot's low level only: no locomotion service, said as a warning.
grep -q "locomotion service (rt/api/sport): no answer" "$tmp/ok.txt" || fail "loco service line"
grep -q "warning: the locomotion service (rt/api/sport) does not answer" "$tmp/ok.txt" || fail "loco service warning"
$omnidp doctor --domain $domain --iface lo --wait 2 --json >"$tmp/ok.json" || { cat "$tmp/ok.json"; fail "doctor --json"; }
/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['ok'] and j['mode_machine']==5, j" "$tmp/ok.json" || { cat "$tmp/ok.json"; fail "json"; }

# --robot with --domain / --iface given: those win (here: the peer on loopback).
$omnidp doctor --robot --domain $domain --iface lo --wait 2 >"$tmp/robot.txt" 2>&1 || { cat "$tmp/robot.txt"; fail "doctor --robot --domain --iface"; }
grep -q "DDS: domain $domain on lo" "$tmp/robot.txt" || fail "--robot overrode --domain/--iface"
# --robot alone needs an interface on the G1's network; without one it says so (every command).
if ! ip -4 -o addr 2>/dev/null | grep -q " 192\.168\.123\."; then
  $omnidp doctor --robot --wait 0.5 >"$tmp/nonet.txt" 2>&1 && fail "doctor --robot passed without the robot's network"
  grep -q "problem: --robot: no network interface on the G1's network" "$tmp/nonet.txt" || { cat "$tmp/nonet.txt"; fail "doctor --robot message"; }
  grep -q "^  lo " "$tmp/nonet.txt" || fail "doctor --robot: interfaces not listed first"
  $omnidp record --robot --duration 1 --out "$tmp/r" >/dev/null 2>"$tmp/nonet.err" && fail "record --robot without the network"
  grep -q "no network interface on the G1's network" "$tmp/nonet.err" || { cat "$tmp/nonet.err"; fail "record --robot message"; }
fi

$omnidp doctor --domain 132 --iface lo --wait 0.5 >"$tmp/none.txt" 2>&1 && fail "doctor passed with nothing on the wire"
grep -q "problem: no rt/lowstate on domain 132 on lo" "$tmp/none.txt" || fail "missing-robot message"
$omnidp doctor --iface nosuchif0 --wait 0.5 >"$tmp/bad.txt" 2>&1 && fail "bad interface accepted"
grep -q "network interface 'nosuchif0' not found" "$tmp/bad.txt" || { cat "$tmp/bad.txt"; fail "bad interface message"; }
echo "doctor: all checks passed"

#!/usr/bin/env bash
# omnidp teleop serving WebXR over HTTPS, driven by an independent Python WebSocket client:
# certificate made on first run, token checked, one episode controlled from the X button.
set -uo pipefail
omnidp=$1
client=$2
export HDF5_PLUGIN_PATH=$3
server_check=$4
tmp=$(mktemp -d)
trap 'kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; cat "$tmp/teleop.err" 2>/dev/null; exit 1; }
py=/usr/bin/python3
# The URL a running teleop printed on its stderr file $1 (waits up to 10 s; empty if none).
printed_url() {
  local url=""
  for _ in $(seq 100); do
    url=$(grep -o 'https://127.0.0.1:[0-9]*/?token=[0-9a-f]*' "$1" | head -1)
    [ -n "$url" ] && break
    sleep 0.1
  done
  echo "$url"
}

$omnidp teleop --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --record "$tmp/ds" --episodes 1 \
  --task "webxr test" --domain 141 --no-keyboard >"$tmp/teleop.out" 2>"$tmp/teleop.err" &
pid=$!
url=$(printed_url "$tmp/teleop.err")
[ -n "$url" ] || fail "no URL printed"
grep -q "made a self-signed TLS certificate" "$tmp/teleop.err" || fail "certificate message"
[ "$(stat -c %a "$tmp/cert/key.pem")" = "600" ] || fail "key.pem is not private"
$py "$client" "$url" "$tmp/cert/cert.pem" || fail "client"
for _ in $(seq 100); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
wait $pid || fail "teleop exited non-zero"
grep -q "page connected" "$tmp/teleop.err" || fail "no connect message"
grep -q "refused" "$tmp/teleop.err" || fail "no refusal message"
grep -q "bad XR message" "$tmp/teleop.err" || fail "bad message not reported"
grep -q "127.0.0.1 now drives the robot" "$tmp/teleop.err" || fail "no 'now drives' message"
path=$(cat "$tmp/teleop.out")
[ "$path" = "$tmp/ds/episode_000000.h5" ] || fail "teleop printed '$path'"
$py - "$path" <<'PY' || fail "episode content"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
t = f["observations/t_ns"][:]
import os  # a sanitizer build (OMNIDP_SANITIZED) steps slower: rates are judged in the normal build
# X at 0.5 s and 4.6 s: 4.1 s at 10 Hz (under a sanitizer the simulator lags real time and sends
# fewer: 33 of them once, with "no LiDAR frame for 500 ms" warnings)
assert (20 if os.environ.get("OMNIDP_SANITIZED") else 35) <= len(t) <= 45, len(t)
tt = f["raw/teleop/t_ns"][:]
# A control step per XR frame: the rows follow the client's 72 Hz stream (the clock's 100 Hz
# only fills a gap in it).
dur = len(t) / 10
assert os.environ.get("OMNIDP_SANITIZED") or 0.85 * 72 * dur <= len(tt) <= 100 * dur + 10, (len(tt), dur)
q = f["observations/qpos"][:]; a = f["action"][:]
assert np.ptp(a[:, 7:14], axis=0).max() > 0.05, "right arm targets did not move"
assert np.ptp(a[:, 21:28]) > 1.0, "right hand did not close"
assert f.attrs["success"] == 1 and f.attrs["task"] == "webxr test"
age = f["raw/teleop/latency_ns"][:, 0]
assert np.median(age) < 50e6, np.median(age)  # XR samples are fresh (72 Hz stream)
print("webxr episode ok:", len(t), "frames,", len(tt), "teleop rows")
PY
# Hostile and confused clients against a running session (no recording).
$omnidp teleop --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --domain 141 --no-keyboard >/dev/null 2>"$tmp/hostile.err" &
pid=$!
url=$(printed_url "$tmp/hostile.err")
[ -n "$url" ] || { cat "$tmp/hostile.err"; fail "hostile run: no URL printed"; }
$py "$server_check" "$url" "$tmp/cert/cert.pem" || { cat "$tmp/hostile.err"; fail "server checks"; }
kill -INT $pid
wait $pid || { cat "$tmp/hostile.err"; fail "hostile run exited non-zero"; }
err="$tmp/hostile.err"
refused=$(grep -c "webxr: refused" "$err")
[ "$refused" -ge 1 ] && [ "$refused" -le 3 ] || { cat "$err"; fail "$refused refusal lines for 60 refusals (rate-limited: 1-3)"; }
grep -q "more like this" "$err" || { cat "$err"; fail "the rate-limited line does not say how many were left out"; }
# Streaming takes a free robot only: the headset at first, again after the third page left, and
# the view check's stalling headset.
[ "$(grep -c "now drives the robot" "$err")" = 3 ] || { cat "$err"; fail "the robot changed hands without a take-over"; }
[ "$(grep -c "took the robot over from" "$err")" = 3 ] || { cat "$err"; fail "three explicit take-overs expected"; }
grep -q "tracking glitch" "$err" || { cat "$err"; fail "implausible pose not reported"; }
grep -q "bad XR message" "$err" || { cat "$err"; fail "bad message not reported"; }
grep -Eq "WebXR: .* 5 bad messages" "$err" || { cat "$err"; fail "summary without the bad message count"; }
grep -Eq "[1-9][0-9]* (timed out|slow connections closed)" "$err" || { cat "$err"; fail "slow clients not counted"; }
echo "webxr: hostile clients handled"

# A second run reuses the certificate.
$omnidp teleop --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --domain 141 --no-keyboard >/dev/null 2>"$tmp/again.err" &
pid=$!
sleep 2
kill -INT $pid
wait $pid
grep -q "made a self-signed" "$tmp/again.err" && fail "certificate made twice"
grep -q "https://127.0.0.1:" "$tmp/again.err" || fail "second run printed no URL"
echo "webxr: all checks passed"

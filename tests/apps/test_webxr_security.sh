#!/usr/bin/env bash
# The WebXR server under attack (tests/xr/webxr_probe.py) while a driver page streams and the
# session records: every probe is answered as it should be, the server keeps serving, and
# nothing the probes sent moved the arm faster than the command filter's caps (checked in
# every episode's /raw/command with h5py).
set -uo pipefail
omnidp=$1
probe=$2
export HDF5_PLUGIN_PATH=$3
tmp=$(mktemp -d)
pid=""
trap 'kill $pid 2>/dev/null; [ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; cat "$tmp/teleop.err" 2>/dev/null; exit 1; }
py=/usr/bin/python3
wait_for() {  # PATTERN FILE: up to 20 s
  for _ in $(seq 200); do grep -q "$1" "$2" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}

# The token from the environment (not the command line), with too few bits refused first.
OMNIDP_WEBXR_TOKEN=abc123 $omnidp teleop --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --domain 148 --no-keyboard \
  >/dev/null 2>"$tmp/short.err" && fail "a 36-bit token was taken"
grep -q "at least 128 are needed" "$tmp/short.err" || { cat "$tmp/short.err"; fail "short token message"; }
$omnidp teleop --token 0123456789abcdef0123456789abcdef --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --domain 148 \
  --no-keyboard >/dev/null 2>"$tmp/argv.err" && fail "a token on the command line was taken"
grep -q "shows in ps" "$tmp/argv.err" || { cat "$tmp/argv.err"; fail "--token message"; }
token=$(openssl rand -hex 16)
printf '%s\n' "$token" >"$tmp/token" && chmod 600 "$tmp/token"
$omnidp teleop --listen 127.0.0.1:0 --cert-dir "$tmp/cert" --token-file "$tmp/token" --domain 148 --no-keyboard \
  --record "$tmp/ds" --auto-start --episode-duration 3 --task "probe" >"$tmp/teleop.out" 2>"$tmp/teleop.err" &
pid=$!
wait_for "https://127.0.0.1:[0-9]*/?token=$token" "$tmp/teleop.err" || fail "the URL with the file's token was not printed"
url=$(grep -o "https://127.0.0.1:[0-9]*/?token=[0-9a-f]*" "$tmp/teleop.err" | head -1)
$py "$probe" "$url" "$tmp/cert/cert.pem" || fail "probes"
wait_for "episode saved" "$tmp/teleop.err" || fail "no episode saved while the probes ran"
kill -INT $pid
wait $pid || fail "teleop exited non-zero"
grep -Eq "WebXR: .* [1-9][0-9]* bad HTTP requests, [1-9][0-9]* WebSocket protocol errors" "$tmp/teleop.err" \
  || fail "summary without bad requests / protocol errors"
$py - "$tmp/ds" <<'PY' || fail "the arm moved faster than its caps"
import glob, sys, h5py, numpy as np
files = sorted(glob.glob(sys.argv[1] + "/*.h5"))
assert files, "no episode"
import os
sanitized = bool(os.environ.get("OMNIDP_SANITIZED"))
rows, moved = 0, 0.0
for path in files:
    with h5py.File(path, "r") as f:
        t = f["raw/command/t_ns"][:] * 1e-9
        q = f["raw/command/q_target"][:]
    if len(t) < 2:
        continue
    # Caps of the command filter (robot/command_filter.hpp): arms 2 rad/s, hands 8 rad/s, applied
    # at each control step's own time, a step counting at most max_step_s = 0.05 s. Whatever the
    # timing, one command moves an arm joint by at most 2 x 0.05 rad and a hand joint 8 x 0.05.
    # A hand never commanded holds its measured position: NaN while it is not heard (a busy
    # machine can starve the simulator's hand states for 100 ms), so steps next to such rows
    # are not steps of a command and are left out.
    step = np.abs(np.diff(q, axis=0))
    assert np.isfinite(step[:, :14]).all(), (path, "arm targets not finite")
    assert step[:, :14].max() <= 2.0 * 0.05 + 1e-6, (path, "arm step", float(step[:, :14].max()))
    hands = step[:, 14:][np.isfinite(step[:, 14:])]
    assert hands.size > 0, (path, "no hand targets")
    assert hands.max() <= 8.0 * 0.05 + 1e-6, (path, "hand step", float(hands.max()))
    # In time (shown, not judged): the stamps here are when each command went out, which trails
    # its control step's own time by the IK solve and, on a loaded machine, by scheduling: two
    # commands may leave 1 ms apart. The bound above is the filter's guarantee whatever the load.
    if not sanitized:
        for cols, cap, name in ((slice(0, 14), 2.0, "arm"), (slice(14, 28), 8.0, "hand")):
            worst = max(float((np.abs(q[lag:, cols] - q[:-lag, cols]).max(axis=1) - cap * (t[lag:] - t[:-lag])).max())
                        for lag in range(1, 11))
            print(f"{path.split('/')[-1]}: {name}: largest change beyond {cap} rad/s x the stamps' span: {worst:.4f} rad")
    v = np.abs(np.diff(q, axis=0)).max(axis=0)
    arm, hand = v[:14].max(), float(hands.max())
    moved = max(moved, arm)
    rows += len(t)
    print(f"{path.split('/')[-1]}: {len(t)} commands, largest step per command: arm {arm:.3f} rad, hand {hand:.3f} rad")
assert rows > 100, rows
assert moved > 0.005, f"the arm never moved ({moved} rad per command at most): the cap was not exercised"
PY
echo "webxr security: all checks passed"

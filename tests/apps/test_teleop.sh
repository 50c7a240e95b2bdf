#!/usr/bin/env bash
# omnidp demo and omnidp teleop end to end in the embedded simulator, driven by XR traces:
# episodes from the trace's buttons, validated; a saved XR trace replays; kill -9 -> recover.
set -uo pipefail
omnidp=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
export HDF5_PLUGIN_PATH=$2

# The demo: one play of the bundled trace -> one valid episode, its info and a PNG preview.
$omnidp demo --out "$tmp/demo" --episodes 1 --domain 137 >"$tmp/demo.txt" 2>"$tmp/demo.err" \
  || { cat "$tmp/demo.err"; fail "demo"; }
grep -q "episode_000000.h5: valid (0 errors" "$tmp/demo.err" || { cat "$tmp/demo.err"; fail "demo validation"; }
[ -s "$tmp/demo/episode_000000.png" ] || fail "no preview PNG"
[ -n "${OMNIDP_SANITIZED:-}" ] || grep -Eq "control steps \([0-9]+ on XR frames, [0-9]+ overran, IK reached on (9[0-9]|100) %\)" "$tmp/demo.err" \
  || { grep "control steps" "$tmp/demo.err"; fail "demo summary: the IK reached on < 90 % of the steps"; }
# 10 Hz of simulated time: a simulator slowed below real time by a busy 2-core machine (tests
# run in parallel) sends fewer frames in the same wall-clock episode, seen down to 78.
frames_re="(7[0-9]|8[0-9]|9[0-2])"
[ -n "${OMNIDP_SANITIZED:-}" ] && frames_re="([5-8][0-9]|9[0-2])"  # a sanitizer build's slower loop
grep -Eq "episode_000000.h5 +complete +1 +$frames_re " "$tmp/demo.txt" || { cat "$tmp/demo.txt"; fail "demo episode row"; }

# An independent reader checks the episode: the frame count matches the trace's X presses
# (0.3 s .. 9.0 s = 8.7 s at 10 Hz), streams are on one clock, the right arm followed the reach.
$py - "$tmp/demo/episode_000000.h5" "$tmp/demo/episode_000000.png" <<'PY' || fail "episode content"
import sys, zlib, struct, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
t = f["observations/t_ns"][:]
import os
sanitized = bool(os.environ.get("OMNIDP_SANITIZED"))  # make test-asan: the loop runs 2-5x slower
assert (60 if sanitized else 80) <= len(t) <= 92, len(t)
dt = np.diff(t) / 1e9
assert abs(np.median(dt) - 0.1) < 0.01, np.median(dt)
pt = f["raw/proprio/t_ns"][:]; ct = f["raw/command/t_ns"][:]; tt = f["raw/teleop/t_ns"][:]
for name, s in (("proprio", pt), ("command", ct), ("teleop", tt)):
    assert len(s) > 0 and np.all(np.diff(s) >= 0), name
    # every frame lies within the stream's span: one clock
    assert s[0] - 0.2e9 <= t[0] and t[-1] <= s[-1] + 0.2e9, (name, s[0], s[-1], t[0], t[-1])
# Rates are judged in the normal build only.
# A control step per XR frame: the rows follow the bundled trace's 72 Hz (not the 100 Hz clock).
assert sanitized or 65 <= len(tt) / (len(t) / 10) <= 80, ("teleop rows do not follow the 72 Hz trace", len(tt) / (len(t) / 10))
assert sanitized or abs(np.median(np.diff(tt)) - 1e9 / 72) < 1.5e6, ("teleop row spacing", np.median(np.diff(tt)) / 1e6)
# (Rows near the episode's ends fall either side of it: more of them in a slower sanitizer build.)
assert abs(len(ct) - len(tt)) <= (20 if sanitized else 5), ("one command row per teleop step", len(ct), len(tt))
q = f["observations/qpos"][:]; a = f["action"][:]
assert np.ptp(q[:, 25]) > 0.3, "right elbow did not move"
# The measured elbow follows its target (PD tracking lags a little, more on a loaded machine).
assert np.corrcoef(q[:, 25], a[:, 10])[0, 1] > 0.9, "measured right elbow does not follow its target"
assert np.median(np.abs(q[:, 22:29] - a[:, 7:14])) < 0.1, "measured arm far from its targets"
assert np.ptp(a[:, 21:28]) > 1.0, "right hand never closed"
# From the ready pose the bundled trace stays in reach: the IK reached (ik_ok) on >= 90 % of the
# steps (~26 % from the zero pose). A sanitizer build's IK runs into its time cap: normal build only.
ik_ok = f["raw/teleop/ik_ok"][:]
assert sanitized or ik_ok.mean() >= 0.9, ("ik_ok share", ik_ok.mean())
lat = f["raw/teleop/latency_ns"][:]
assert lat.shape == (len(tt), 3) and np.all(lat >= 0)
assert f.attrs["success"] == 1 and f.attrs["task"].startswith("pick and place")
pc = f["observations/point_cloud"]
assert pc.shape[1:] == (4096, 3) and np.linalg.norm(pc[len(t) // 2], axis=1).max() <= 1.3 + 1e-6
png = open(sys.argv[2], "rb").read()
assert png[:8] == b"\x89PNG\r\n\x1a\n"
w, h = struct.unpack(">II", png[16:24])
idat = png[png.index(b"IDAT") + 4:png.index(b"IEND") - 8]
raw = zlib.decompress(idat)
assert len(raw) == h * (3 * w + 1), "PNG scanlines"
print("episode content ok:", len(t), "frames", len(pt), "proprio", len(ct), "commands", len(tt), "teleop")
PY

# replay: a dry run sends nothing; a short replay in the simulator completes and is recorded;
# an episode that fails validation is refused without --force.
$omnidp replay "$tmp/demo/episode_000000.h5" --dry-run >"$tmp/dry.txt" || fail "dry run"
grep -q "nothing is sent" "$tmp/dry.txt" || fail "dry-run output"
$omnidp replay "$tmp/demo/episode_000000.h5" --to 2 --ramp 0.5 --domain 137 >"$tmp/replay.txt" 2>"$tmp/replay.err" \
  || { cat "$tmp/replay.err" "$tmp/replay.txt"; fail "replay"; }
grep -q "^completed: played" "$tmp/replay.txt" || { cat "$tmp/replay.txt"; fail "replay report"; }
grep -q "right_elbow_joint" "$tmp/replay.txt" || fail "per-joint report"
[ -f "$tmp/demo/replays/episode_000000.h5" ] || fail "replay not recorded"
# The replay starts recording once its recorder hears the hands and the replay's command
# topics: no NaN in the first rows (1 to 4 of them, before that wait).
grep -q "recorder does not hear" "$tmp/replay.err" && { cat "$tmp/replay.err"; fail "replay's recorder did not hear"; }
$py - "$tmp/demo/replays/episode_000000.h5" <<'PY' || fail "the replay's recording has NaN"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
for k in ("raw/proprio/q", "observations/qpos", "action"):
    bad = np.where(~np.isfinite(f[k][...]).all(axis=1))[0]
    assert len(bad) == 0, f"{k}: {len(bad)} rows with NaN, the first {bad[:5]}"
PY
cp "$tmp/demo/episode_000000.h5" "$tmp/broken.h5"
$py -c "
import h5py, sys
f = h5py.File(sys.argv[1], 'r+'); a = f['action'][...]; a[3, 10] = 9.0; f['action'][...] = a" "$tmp/broken.h5"
$omnidp replay "$tmp/broken.h5" --dry-run >/dev/null 2>"$tmp/refused.err" && fail "invalid episode replayed"
grep -q "fails validation" "$tmp/refused.err" || { cat "$tmp/refused.err"; fail "refusal message"; }
$omnidp replay "$tmp/broken.h5" --dry-run --force >"$tmp/forced.txt" 2>/dev/null || fail "--force"
grep -q "would be clamped" "$tmp/forced.txt" || fail "forced dry run"

# teleop with the trace, saving the XR session; the saved trace replays into an episode too.
$omnidp teleop --xr-trace pick-and-place --record "$tmp/ds" --task "trace test" --domain 138 \
  --save-xr-trace "$tmp/session.xrtrace" --no-keyboard >"$tmp/teleop.out" 2>"$tmp/teleop.err" \
  || { cat "$tmp/teleop.err"; fail "teleop"; }
[ "$(cat "$tmp/teleop.out")" = "$tmp/ds/episode_000000.h5" ] || fail "teleop printed '$(cat "$tmp/teleop.out")'"
lines=$(wc -l <"$tmp/session.xrtrace")
min_lines=600  # one per control step of the ~9 s trace; fewer in a slower sanitizer build
[ -n "${OMNIDP_SANITIZED:-}" ] && min_lines=200
[ "$lines" -gt $min_lines ] || fail "saved trace has $lines lines"
$omnidp teleop --xr-trace "$tmp/session.xrtrace" --record "$tmp/ds" --domain 138 --no-keyboard \
  >"$tmp/replay.out" 2>"$tmp/replay.err" || { cat "$tmp/replay.err"; fail "replay of the saved trace"; }
grep -q "episode_000001.h5" "$tmp/replay.out" || { cat "$tmp/replay.err"; fail "saved trace made no episode"; }

# CLI episode control: --auto-start and --episode-duration, unlabelled, and a bad trace file.
$omnidp teleop --xr-trace pick-and-place --record "$tmp/auto" --auto-start --episode-duration 2 \
  --episodes 2 --domain 138 --no-keyboard >"$tmp/auto.out" 2>"$tmp/auto.err" || { cat "$tmp/auto.err"; fail "auto"; }
[ "$(wc -l <"$tmp/auto.out")" -eq 2 ] || { cat "$tmp/auto.err"; fail "--episodes 2 saved $(wc -l <"$tmp/auto.out")"; }
echo '{"not": "a trace"}' >"$tmp/bad.xrtrace"
$omnidp teleop --xr-trace "$tmp/bad.xrtrace" --domain 138 >/dev/null 2>"$tmp/bad.err" && fail "bad trace accepted"
grep -q "bad.xrtrace:1: not an omnidp XR trace" "$tmp/bad.err" || { cat "$tmp/bad.err"; fail "bad trace message"; }
# An HSL linear solver for the IK: without libhsl.so (Debian ships none) one clear line at start.
if ! /sbin/ldconfig -p | grep -q "libhsl.so "; then
  $omnidp teleop --xr-trace pick-and-place --ipopt-linear-solver ma27 --domain 138 --no-keyboard \
    >/dev/null 2>"$tmp/hsl.err" && fail "ma27 accepted without libhsl.so"
  grep -q "linear solver 'ma27'.*libhsl.so" "$tmp/hsl.err" || { cat "$tmp/hsl.err"; fail "no libhsl.so message"; }
fi

# kill -9 of a recording teleop session, then recover: a valid episode.
$omnidp teleop --xr-trace pick-and-place --record "$tmp/crash" --domain 139 --no-keyboard \
  >/dev/null 2>&1 &
pid=$!
sleep 4
kill -9 $pid
wait $pid 2>/dev/null
ls "$tmp/crash"/episode_000000.h5.partial >/dev/null || fail "no .partial after kill -9"
$omnidp recover "$tmp/crash" >"$tmp/recover.txt" || { cat "$tmp/recover.txt"; fail "recover"; }
$omnidp info "$tmp/crash/episode_000000.h5" >"$tmp/crash.txt" || fail "info of the recovered episode"
grep -q "status=recovered" "$tmp/crash.txt" || fail "status"
grep -Eq "teleop +[1-9][0-9]{2} +" "$tmp/crash.txt" || { cat "$tmp/crash.txt"; fail "recovered teleop rows"; }
echo "teleop: all checks passed"

#!/usr/bin/env bash
# Faults while recording, against `omnidp sim` as its own process over the real wire:
#  1. the simulator frozen (SIGSTOP) for 2 s mid-episode: DDS and the LiDAR fall silent together,
#     then resume. The episode keeps going; the gap is said live and reported by validate and
#     info; no joint-state row is made up inside it; frames that lie in it are named by validate.
#  2. the LiDAR alone unplugged for 2 s and then power-cycled (its clock starts again near 0)
#     while DDS goes on: the silence and the gap are said, the frames after it are on the host
#     clock at once, the restart is counted (lidar_input).
#  3. the simulator killed (SIGKILL) mid-episode: the recorder warns, saves what came, exits 0.
set -uo pipefail
omnidp=$1
export HDF5_PLUGIN_PATH=$2
tmp=$(mktemp -d)
sim_pid=""
trap 'kill -CONT $sim_pid 2>/dev/null; kill $sim_pid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
port=$((20000 + RANDOM % 9800))
domain=149
# Starts `omnidp record` into $tmp/NAME for SECONDS in the background (pid in $rec) and returns
# once its episode has begun (its .partial exists; up to 20 s).
start_record() {
  $omnidp record --out "$tmp/$1" --duration "$2" --domain $domain --lidar-udp 127.0.0.1:$port --sim \
    >"$tmp/$1.out" 2>"$tmp/$1.err" &
  rec=$!
  for _ in $(seq 200); do [ -e "$tmp/$1/episode_000000.h5.partial" ] && return 0; sleep 0.1; done
  fail "$1: the recorder never started an episode"
}

# --- 1. frozen for 2 s ---------------------------------------------------------------------------
$omnidp sim --domain $domain --duration 300 --lidar-udp 127.0.0.1:$port >"$tmp/sim.txt" 2>&1 &
sim_pid=$!
start_record frozen 6
# The episode has begun; the state may take a moment (discovery): let 1 s of it be recorded.
sleep 1
kill -STOP $sim_pid
sleep 2  # the fault: 2 s of silence
kill -CONT $sim_pid
wait $rec || { cat "$tmp/frozen.err"; fail "record exited non-zero after a 2 s silence"; }
cat "$tmp/frozen.err"
grep -Eq "joint-state gap of (19|2[0-9])[0-9]{2} ms" "$tmp/frozen.err" || fail "the 2 s gap was not reported while recording"
path=$(cat "$tmp/frozen.out")
$omnidp validate "$path" >"$tmp/validate.txt" 2>&1
rc=$?
[ $rc -le 1 ] || { cat "$tmp/validate.txt"; fail "validate exit $rc"; }
grep -q "proprio.gap" "$tmp/validate.txt" || { cat "$tmp/validate.txt"; fail "validate does not name the joint-state gap"; }
$omnidp info --json "$path" >"$tmp/info.json" || fail "info"
$py - "$path" "$tmp/info.json" "$tmp/validate.txt" "$tmp/unmeasured" <<'PY' || fail "episode after a 2 s silence"
import json, sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
info = json.load(open(sys.argv[2]))
pt = f["raw/proprio/t_ns"][:]; ft = f["observations/t_ns"][:]; q = f["observations/qpos"][:]
gap = np.diff(pt).max() / 1e9
assert 1.8 < gap < 3.0, ("the longest joint-state gap", gap)
i = np.argmax(np.diff(pt))
before, after = pt[i], pt[i + 1]
# Both streams resumed after the silence.
assert (pt > after).sum() > 200 and (ft > after).sum() >= 5, ("rows after the silence", (pt > after).sum(), (ft > after).sum())
# qpos: measured only between joint-state rows at most 100 ms apart (docs/format.md); NaN in
# the silence, never made up. The rule judged here from the raw times.
hi = np.searchsorted(pt, ft, side="right")
lo_t, hi_t = pt[np.maximum(hi - 1, 0)], pt[np.minimum(hi, len(pt) - 1)]
measured = np.where(hi == 0, pt[0] - ft <= 1e8, np.where(hi == len(pt), ft - pt[-1] <= 1e8, (hi_t - lo_t <= 1e8) | (lo_t == ft)))
assert np.all(np.isfinite(q[measured, :29])), "body qpos not finite where the joints were measured"
assert np.all(np.isnan(q[~measured])), "qpos made up inside the silence"
vtext = open(sys.argv[3]).read()
assert measured.all() or "qpos.gap" in vtext, "frames without a measured joint state not named by validate"
open(sys.argv[4], "w").write(str(int((~measured).sum())))
s = info["streams"]
assert s["proprio"]["gaps"] >= 1 and s["proprio"]["max_gap_s"] > 1.8, s["proprio"]
li = info["lidar_input"]
assert li is not None and li["packets"] > 0, li
# The simulator gives a freeze up (docs/sim.md, Pacing) and its LiDAR's clock skips it, as a real
# sensor's runs on: no frame should lie inside the silence. One that does (a simulator that caught
# up instead) has no measured joint state there, and validate must name it (sync.proprio).
inside = ((ft > before + 20e6) & (ft < after - 20e6)).sum()
assert inside == 0 or "sync.proprio" in open(sys.argv[3]).read(), "frames inside the silence not named by validate"
print(f"frozen 2 s: joint-state gap {gap:.2f} s, reported; {len(ft)} frames, {inside} of them stamped inside the silence,"
      f" {(~measured).sum()} without measured joints (qpos NaN)")
PY
[ $? -eq 0 ] || exit 1
# The exporters leave the frames without measured joints out and say so.
$omnidp export --to dp3-zarr "$path" "$tmp/frozen.zarr" --state arms --action arms >"$tmp/export.out" 2>"$tmp/export.err" ||
  { cat "$tmp/export.err"; fail "export after a 2 s silence"; }
unmeasured=$(cat "$tmp/unmeasured")
if [ "$unmeasured" -gt 0 ]; then
  grep -q "$unmeasured frames* without a measured joint state left out" "$tmp/export.err" ||
    { cat "$tmp/export.err"; fail "export does not say it left out the $unmeasured frames of the silence"; }
fi

# --- 2. the LiDAR unplugged for 2 s, then power-cycled, while DDS goes on -----------------------
# The simulator's LiDAR reaches the recorder through a relay (tests/apps/livox_relay.py) that
# drops every packet for 2 s, then relays them with the sensor clock started again near 0.
relay_port=$((port + 1000))
# The relay reads its mode for every packet: each mode is written whole (a new file moved into
# place), never seen half-written. (`echo > file` truncates first: a packet read in that moment
# would go out as `forward`, on the old clock, among the restarted ones.)
relay_mode() { echo "$1" >"$tmp/relay_mode.new" && mv "$tmp/relay_mode.new" "$tmp/relay_mode"; }
relay_mode forward
$py "$(dirname "$0")/livox_relay.py" $port $relay_port "$tmp/relay_mode" 2>"$tmp/relay.err" &
relay_pid=$!
trap 'kill -CONT $sim_pid 2>/dev/null; kill $sim_pid $relay_pid 2>/dev/null; rm -rf "$tmp"' EXIT
saved_port=$port
port=$relay_port
start_record lidar 6
port=$saved_port
sleep 1.5
relay_mode drop
sleep 2
relay_mode restart
wait $rec || { cat "$tmp/lidar.err"; fail "record exited non-zero when the LiDAR stopped and restarted"; }
kill $relay_pid 2>/dev/null
wait $relay_pid 2>/dev/null
cat "$tmp/lidar.err" "$tmp/relay.err"
grep -q "no LiDAR frame for 500 ms: the LiDAR went silent" "$tmp/lidar.err" || fail "the LiDAR's silence was not said while recording"
grep -Eq "LiDAR frame gap of (19|2[0-9])[0-9]{2} ms" "$tmp/lidar.err" || fail "the LiDAR's 2 s gap was not reported"
grep -q "the LiDAR's clock started again 1 time" "$tmp/lidar.err" || fail "the LiDAR's clock restart was not reported"
path=$(cat "$tmp/lidar.out")
$omnidp validate "$path" >"$tmp/validate3.txt" 2>&1
rc=$?
[ $rc -le 1 ] || { cat "$tmp/validate3.txt"; fail "validate exit $rc after the LiDAR restart"; }
grep -q "frames.gap" "$tmp/validate3.txt" || { cat "$tmp/validate3.txt"; fail "validate does not name the frame gap"; }
$omnidp info --json "$path" >"$tmp/info3.json" || fail "info"
$py - "$path" "$tmp/info3.json" <<'PY' || fail "episode across the LiDAR restart"
import json, sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
info = json.load(open(sys.argv[2]))
pt, ft = f["raw/proprio/t_ns"][:], f["observations/t_ns"][:]
# DDS went on: no joint-state gap. The frames: one gap of about 2 s, nothing in it, frames after
# it on the host clock (not decades back: the restarted sensor clock was mapped at once).
assert np.diff(pt).max() < 200e6, ("joint-state gap", np.diff(pt).max() / 1e6)
d = np.diff(ft)
i = int(np.argmax(d))
assert 1.8e9 < d[i] < 3.0e9, ("frame gap", d[i] / 1e9)
assert (d > 300e6).sum() == 1, ("frame gaps", (d > 300e6).sum())
assert np.all(d > 0), "frame times not increasing"
after = ft[i + 1:]
assert len(after) >= 10 and ft[0] >= f.attrs["start_time_ns"] and after[-1] <= f.attrs["end_time_ns"], (len(after),)
# A frame per 100 ms period. Under a sanitizer (OMNIDP_SANITIZED) the simulator falls behind the
# host clock and then catches up, and its frames come at the pace it steps (69 ms apart once in CI):
# there only "about a frame per period" is judged.
import os
lo, hi = (40e6, 160e6) if os.environ.get("OMNIDP_SANITIZED") else (95e6, 105e6)
assert lo < np.median(np.diff(after)) < hi, ("rate after the restart", np.median(np.diff(after)) / 1e6)
# Every frame after the restart lies among the joint states (its qpos measured, not held).
assert after[-1] <= pt[-1] + 100e6 and np.all(np.isfinite(f["observations/qpos"][i + 1:, :29])), "frames after the restart"
li = info["lidar_input"]
assert li["sensor_clock_restarts"] == 1, li
print(f"LiDAR off 2 s and restarted: frame gap {d[i] / 1e9:.2f} s, {len(after)} frames after it at "
      f"{1e9 / np.median(np.diff(after)):.1f} Hz, joint states without a gap (longest {np.diff(pt).max() / 1e6:.1f} ms)")
PY
[ $? -eq 0 ] || exit 1

# --- 3. killed mid-episode -------------------------------------------------------------------
start_record killed 4
sleep 1.5
kill -KILL $sim_pid
wait $sim_pid 2>/dev/null
sim_pid=""
wait $rec || { cat "$tmp/killed.err"; fail "record exited non-zero when the simulator was killed"; }
cat "$tmp/killed.err"
grep -q "no rt/lowstate for 500 ms: the robot or simulator went silent" "$tmp/killed.err" || fail "the recorder did not say the robot went silent"
path=$(cat "$tmp/killed.out")
$omnidp validate "$path" >"$tmp/validate2.txt" 2>&1
[ $? -le 1 ] || { cat "$tmp/validate2.txt"; fail "validate after the kill"; }
$py - "$path" <<'PY' || fail "episode after the simulator was killed"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
pt = f["raw/proprio/t_ns"][:]; ft = f["observations/t_ns"][:]
end = f.attrs["end_time_ns"]
assert len(pt) > 300 and len(ft) >= 5, (len(pt), len(ft))
# The episode ends with the last sample that came: nothing made up after the kill.
assert end == max(pt[-1], ft[-1], f["raw/command/t_ns"][-1] if len(f["raw/command/t_ns"]) else 0), end
print(f"killed: {len(pt)} joint states and {len(ft)} frames up to the kill, episode saved")
PY
[ $? -eq 0 ] || exit 1
echo "record faults: all checks passed"

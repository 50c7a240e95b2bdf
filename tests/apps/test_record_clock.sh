#!/usr/bin/env bash
# The wall clock stepped by +5 s and then by -5 s while recording (NTP, or `date -s`), against
# `omnidp sim` over the real wire. Only the recorder's clock is stepped: libfaketime in that one
# process (CLOCK_REALTIME moved, CLOCK_MONOTONIC left alone), never the machine's.
# The episode afterwards: times strictly increasing and continuous through both steps (no 5 s
# jump, nothing reordered), its duration the time it really took, every stream at its rate; the
# recorder says each step as it happens.
set -uo pipefail
omnidp=$1
export HDF5_PLUGIN_PATH=$2
faketime_lib=${FAKETIME_LIB:-/usr/lib/x86_64-linux-gnu/faketime/libfaketime.so.1}
[ -e "$faketime_lib" ] || { echo "FAIL: $faketime_lib missing (scripts/install-deps.sh --test installs libfaketime)"; exit 1; }
tmp=$(mktemp -d)
sim_pid=""
trap 'kill $sim_pid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
port=$((20000 + RANDOM % 9800))
domain=150

$omnidp sim --domain $domain --duration 300 --lidar-udp 127.0.0.1:$port >"$tmp/sim.txt" 2>&1 &
sim_pid=$!
echo "+0" >"$tmp/offset"
t_start=$(date +%s%N)
LD_PRELOAD=$faketime_lib FAKETIME_TIMESTAMP_FILE="$tmp/offset" FAKETIME_NO_CACHE=1 FAKETIME_DONT_FAKE_MONOTONIC=1 \
  $omnidp record --out "$tmp/rec" --duration 7 --domain $domain --lidar-udp 127.0.0.1:$port --sim \
  >"$tmp/rec.out" 2>"$tmp/rec.err" &
rec=$!
for _ in $(seq 200); do [ -e "$tmp/rec/episode_000000.h5.partial" ] && break; sleep 0.1; done
[ -e "$tmp/rec/episode_000000.h5.partial" ] || { cat "$tmp/rec.err"; fail "the recorder never started an episode"; }
sleep 2
echo "+5" >"$tmp/offset"   # the wall clock jumps 5 s ahead
sleep 2
echo "+0" >"$tmp/offset"   # and 5 s back
wait $rec || { cat "$tmp/rec.err"; fail "record exited non-zero after the clock steps"; }
t_end=$(date +%s%N)
cat "$tmp/rec.err"
grep -q "wall clock stepped by +5.0 s" "$tmp/rec.err" || fail "the +5 s step was not reported"
grep -q "wall clock stepped by -5.0 s" "$tmp/rec.err" || fail "the -5 s step was not reported"
path=$(cat "$tmp/rec.out")
$omnidp validate "$path" >"$tmp/validate.txt" 2>&1
rc=$?
cat "$tmp/validate.txt"
[ $rc -eq 0 ] || [ $rc -eq 1 ] || fail "validate exit $rc after the clock steps"
grep -q "time.order\|frames.gap\|qpos.gap" "$tmp/validate.txt" && fail "the clock steps tore the episode"
$py - "$path" "$t_start" "$t_end" <<'PY' || fail "episode recorded through the clock steps"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
t_start, t_end = int(sys.argv[2]), int(sys.argv[3])
for name in ("raw/proprio/t_ns", "observations/t_ns", "raw/command/t_ns", "raw/teleop/t_ns"):
    t = f[name][:]
    if len(t) < 2:
        continue
    assert np.all(np.diff(t) > 0) if name == "observations/t_ns" else np.all(np.diff(t) >= 0), (name, "reordered")
    assert np.diff(t).max() < 1e9, (name, "a jump of", np.diff(t).max() / 1e9, "s")
pt, ft = f["raw/proprio/t_ns"][:], f["observations/t_ns"][:]
start, end = int(f.attrs["start_time_ns"]), int(f.attrs["end_time_ns"])
# Its duration is the time it took (7 s asked), not 7 +- 5 s; it lies within the real run.
assert 6.0 < (end - start) / 1e9 < 8.5, ("duration", (end - start) / 1e9)
assert t_start - 1e9 < start and end < t_end + 1e9, ("outside the run", start - t_start, t_end - end)
assert len(pt) > 0.8 * 500 * 7 and len(ft) >= 60, ("rows", len(pt), len(ft))
print(f"clock stepped +5 s and -5 s: {len(pt)} joint states and {len(ft)} frames over {(end - start) / 1e9:.2f} s, "
      f"longest joint-state interval {np.diff(pt).max() / 1e6:.1f} ms, longest frame interval {np.diff(ft).max() / 1e6:.1f} ms")
PY
[ $? -eq 0 ] || exit 1
echo "record clock steps: all checks passed"

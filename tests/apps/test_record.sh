#!/usr/bin/env bash
# omnidp record against omnidp sim over the real wire, and against nothing.
set -uo pipefail
omnidp=$1
tmp=$(mktemp -d)
trap 'kill $sim_pid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; echo "simulator said:"; tail -c 600 "$tmp/sim.txt"; exit 1; }
# Below the kernel's ephemeral ports (32768+) and Fast DDS's ports of the test domains (100-199:
# 32400+), so no other test's socket can hold it; +100 (IMU) and +2 stay below 30000 too.
port=$((20000 + RANDOM % 9800))
# It runs until the trap stops it: a fixed duration ran out before the last check on a slow machine.
$omnidp sim --domain 135 --duration 300 --lidar-udp 127.0.0.1:$port >"$tmp/sim.txt" 2>&1 &
sim_pid=$!
sleep 1  # the simulator's participant is up before the recorder starts counting
path=$($omnidp record --out "$tmp/ds" --duration 2 --domain 135 --lidar-udp 127.0.0.1:$port \
       --sim --task "record test" 2>"$tmp/record.err") || { cat "$tmp/record.err"; fail "record"; }
cat "$tmp/record.err"
[ "$path" = "$tmp/ds/episode_000000.h5" ] || fail "record printed '$path'"
$omnidp info "$path" >"$tmp/info.txt" || fail "info of the recorded episode"
# 2 s at 10 Hz and 500 Hz; discovery and a loaded machine may cost the first few hundred ms.
# (A sanitizer build, OMNIDP_SANITIZED, is slower: only that something came is judged there.)
if [ -z "${OMNIDP_SANITIZED:-}" ]; then
  grep -Eq "frames +(1[4-9]|2[0-2]) +" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "frames"; }
  grep -Eq "proprio +([7-9][0-9]{2}|10[0-9]{2}) +" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "proprio"; }
else
  grep -Eq "frames +[1-9][0-9]* +" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "frames"; }
  grep -Eq "proprio +[1-9][0-9]{2,} +" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "proprio"; }
fi
grep -q 'task: "record test"' "$tmp/info.txt" || fail "task"
# kill -9 in the middle of an episode, then recover it.
$omnidp record --out "$tmp/crash" --domain 135 --lidar-udp 127.0.0.1:$port --sim \
  >/dev/null 2>&1 &
rec_pid=$!
sleep 2.5
kill -9 $rec_pid
wait $rec_pid 2>/dev/null
ls "$tmp/crash"/episode_000000.h5.partial >/dev/null || fail "no .partial after kill -9"
$omnidp recover "$tmp/crash" >"$tmp/recover.txt" || { cat "$tmp/recover.txt"; fail "recover"; }
cat "$tmp/recover.txt"
$omnidp info "$tmp/crash/episode_000000.h5" >"$tmp/crash.txt" || fail "info of the recovered episode"
grep -q "status=recovered" "$tmp/crash.txt" || fail "status"
grep -Eq "frames +(1[0-9]|2[0-9]) +" "$tmp/crash.txt" || { cat "$tmp/crash.txt"; fail "recovered frames"; }

# A full disk (here a file-size limit, which fails the write the same way, EFBIG instead of
# ENOSPC): the episode stops at once with one clear line, exit 1, nothing crashes, and what was
# written is recoverable.
( ulimit -f 600; exec $omnidp record --out "$tmp/full" --duration 8 --domain 135 \
    --lidar-udp 127.0.0.1:$port --sim >/dev/null 2>"$tmp/full.err" )
rc=$?
cat "$tmp/full.err"
[ $rc -eq 1 ] || fail "full disk: exit $rc, expected 1"
grep -q "recording stopped: .*File too large" "$tmp/full.err" || fail "full disk: no clear error"
grep -q "omnidp recover" "$tmp/full.err" || fail "full disk: no hint to recover"
grep -q "HDF5-DIAG" "$tmp/full.err" && fail "full disk: HDF5 printed its error stack"
$omnidp recover "$tmp/full" >"$tmp/full-recover.txt" || { cat "$tmp/full-recover.txt"; fail "recover after a full disk"; }
$omnidp info "$tmp/full/episode_000000.h5" >"$tmp/full.txt" || fail "info after a full disk"
grep -Eq "frames +([5-9]|[1-9][0-9]) +" "$tmp/full.txt" || { cat "$tmp/full.txt"; fail "frames kept after a full disk"; }

# The same in a teleop session: the operator is told, the session goes on, the exit code says so.
( ulimit -f 600; exec $omnidp teleop --xr-trace pick-and-place --record "$tmp/tfull" --domain 144 \
    --no-keyboard >/dev/null 2>"$tmp/tfull.err" )
rc=$?
[ $rc -eq 1 ] || { cat "$tmp/tfull.err"; fail "teleop with a full disk: exit $rc, expected 1"; }
grep -q "recording stopped: .*File too large" "$tmp/tfull.err" || { cat "$tmp/tfull.err"; fail "teleop: no clear error"; }
grep -q "could not be saved: run omnidp recover" "$tmp/tfull.err" || { cat "$tmp/tfull.err"; fail "teleop: no summary"; }
$omnidp recover "$tmp/tfull" >/dev/null || fail "recover after teleop with a full disk"

# An output directory that cannot be made is said at once, before waiting for the robot.
$omnidp record --out /proc/omnidp-test --duration 1 --domain 136 --lidar-udp 127.0.0.1:$((port + 2)) \
    2>"$tmp/badout.err" && fail "record into /proc succeeded"
grep -q "/proc/omnidp-test: not a directory and cannot be created" "$tmp/badout.err" || { cat "$tmp/badout.err"; fail "bad --out message"; }
grep -q "no rt/lowstate" "$tmp/badout.err" && fail "bad --out was reported only after waiting for the robot"

# Nothing on the wire: still a valid (empty) episode, and a clear hint.
path=$($omnidp record --out "$tmp/empty" --duration 0.5 --domain 136 --lidar-udp 127.0.0.1:$((port + 1)) 2>"$tmp/empty.err") || fail "record without robot"
grep -q "no rt/lowstate arrived" "$tmp/empty.err" || { cat "$tmp/empty.err"; fail "missing-robot hint"; }
$omnidp info "$path" >/dev/null || fail "empty episode unreadable"

# Junk on the LiDAR port (a 10-byte datagram every 10 ms while it records): counted by kind
# and named in the summary.
/usr/bin/python3 -c "
import socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
end = time.monotonic() + 4
while time.monotonic() < end:
    s.sendto(b'0123456789', ('127.0.0.1', int(sys.argv[1])))
    time.sleep(0.01)
" $((port + 3)) &
junk=$!
$omnidp record --out "$tmp/junk" --duration 1 --domain 136 --lidar-udp 127.0.0.1:$((port + 3)) >/dev/null 2>"$tmp/junk.err"
kill $junk 2>/dev/null
grep -Eq "[0-9]+ Livox packets rejected \(shorter than the 36-byte header\)" "$tmp/junk.err" || { cat "$tmp/junk.err"; fail "rejected packets not in the summary"; }
# ... and stored with the episode: omnidp info shows them, --json has the counts.
$omnidp info "$tmp/junk/episode_000000.h5" >"$tmp/junk_info.txt" || fail "info of the junk episode"
grep -Eq "LiDAR input: 0 packets, [1-9][0-9]* rejected \([1-9][0-9]* too short\) \(CRC not checked\)" "$tmp/junk_info.txt" \
  || { cat "$tmp/junk_info.txt"; fail "LiDAR counters not in omnidp info"; }
$omnidp info --json "$tmp/junk/episode_000000.h5" | /usr/bin/python3 -c "
import json, sys
d = json.load(sys.stdin)
j = (d[0] if isinstance(d, list) else d)['lidar_input']
assert j['packets_rejected']['too_short'] > 10 and j['packets'] == 0 and j['crc_checked'] == 0, j
" || fail "LiDAR counters in info --json"
echo "record: all checks passed"

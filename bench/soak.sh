#!/usr/bin/env bash
# Soak at real time: `omnidp sim` (its own process, real-time speed) + `omnidp teleop --robot`
# replaying the bundled pick-and-place trace in a loop and recording the episode of each play
# (its X presses start and save it: ~9 s each), for MINUTES minutes. Every SAMPLE_S seconds it
# reads each process's RSS, open file descriptors and CPU time from /proc; at the end it
# validates every episode and prints per-episode stream counts against the nominal rates, gaps,
# and the resource table.
# Fails when RSS grows by 5 MB or more, descriptors grow, an episode fails validation or a
# stream dropped samples (scripts: bench/soak_report.py).
# usage: bench/soak.sh MINUTES [BUILD_DIR=build]
set -euo pipefail
minutes=${1:?usage: soak.sh MINUTES [BUILD_DIR]}
build=${2:-build}
omnidp=$build/apps/omnidp/omnidp
[ -x "$omnidp" ] || { echo "soak: $omnidp not built (make build)" >&2; exit 2; }
export HDF5_PLUGIN_PATH=$build/hdf5-plugins
tmp=$(mktemp -d)
sim_pid="" tel_pid=""
cleanup() { kill "$sim_pid" "$tel_pid" 2>/dev/null || true; [ -n "${SOAK_KEEP:-}" ] && echo "soak: kept $tmp" >&2 || rm -rf "$tmp"; }
trap cleanup EXIT
domain=${SOAK_DOMAIN:-172}
port=$((40000 + RANDOM % 20000))
total_s=$((minutes * 60))
sample_s=${SAMPLE_S:-5}

$omnidp sim --domain "$domain" --speed 1 --duration $((total_s + 60)) --lidar-udp 127.0.0.1:$port \
  >"$tmp/sim.txt" 2>&1 &
sim_pid=$!
$omnidp teleop --robot --domain "$domain" --iface lo --xr-trace pick-and-place --plays 1000 --no-keyboard \
  --record "$tmp/ds" --task "soak" \
  --lidar-udp 127.0.0.1:$port >"$tmp/teleop.out" 2>"$tmp/teleop.err" &
tel_pid=$!

clk=$(getconf CLK_TCK)
echo "t_s,process,rss_kb,fds,cpu_ticks" >"$tmp/samples.csv"
start=$(date +%s)
echo "soak: ${minutes} min at real time (sim pid $sim_pid, teleop pid $tel_pid), a sample every ${sample_s} s" >&2
while :; do
  now=$(date +%s)
  t=$((now - start))
  for p in sim:$sim_pid teleop:$tel_pid; do
    name=${p%%:*} pid=${p#*:}
    [ -r /proc/$pid/status ] || { echo "soak: $name (pid $pid) exited at ${t} s" >&2; cat "$tmp/$name."* >&2 || true; exit 1; }
    rss=$(awk '/^VmRSS:/ {print $2}' /proc/$pid/status)
    # Open descriptors less the episode being written (its file and lock come and go with it).
    fds=$(($(ls /proc/$pid/fd | wc -l) - $(find /proc/$pid/fd -lname "$tmp/ds/*" 2>/dev/null | wc -l)))
    ticks=$(awk '{print $14 + $15}' /proc/$pid/stat)
    echo "$t,$name,$rss,$fds,$ticks" >>"$tmp/samples.csv"
  done
  [ $t -ge $total_s ] && break
  if [ $((t % 60)) -lt $sample_s ]; then echo "soak: ${t} s, $(ls "$tmp/ds" 2>/dev/null | grep -c '\.h5$' || true) episodes saved" >&2; fi
  sleep "$sample_s"  # the sampling period itself, not an ordering of events
done
kill -INT $tel_pid
wait $tel_pid || { cat "$tmp/teleop.err" >&2; echo "soak: teleop exited non-zero" >&2; exit 1; }
kill -INT $sim_pid 2>/dev/null || true
wait $sim_pid 2>/dev/null || true
$omnidp validate "$tmp/ds" >"$tmp/validate.txt" 2>&1 || true
$omnidp info --json "$tmp/ds" >"$tmp/info.json"
/usr/bin/python3 "$(dirname "$0")/soak_report.py" "$tmp/samples.csv" "$tmp/info.json" "$tmp/validate.txt" \
  "$tmp/teleop.err" "$clk"

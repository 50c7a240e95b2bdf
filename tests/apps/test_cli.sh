#!/usr/bin/env bash
# End-to-end checks of the omnidp command line: help, info (text and JSON), recover, errors.
set -uo pipefail
omnidp=$1
fixture=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

for sub in "" info recover demo doctor sim record teleop validate export import replay infer run-policy; do
  $omnidp $sub --help >"$tmp/help.txt" 2>&1 || fail "omnidp $sub --help exited non-zero"
  grep -qi "usage" "$tmp/help.txt" || fail "omnidp $sub --help printed no usage"
done

"$fixture" write "$tmp/ds" 8 >/dev/null || fail "fixture"
"$fixture" write "$tmp/ds" 4 >/dev/null || fail "fixture"
echo "garbage" >"$tmp/ds/episode_000002.h5"

$omnidp info "$tmp/ds" >"$tmp/out.txt" 2>"$tmp/err.txt"
rc=$?
cat "$tmp/out.txt"
[ $rc -eq 1 ] || fail "info on a directory with an unreadable file should exit 1, got $rc"
grep -q "episode_000000.h5 *complete" "$tmp/out.txt" || fail "episode 0 not listed"
grep -q "episode_000001.h5 *complete" "$tmp/out.txt" || fail "episode 1 not listed"
grep -q "episode_000002.h5  UNREADABLE: episode_000002.h5: not an HDF5 file" "$tmp/out.txt" \
  || fail "unreadable file not named"
grep -q "^2 episodes, 12 frames" "$tmp/out.txt" || fail "totals wrong"

$omnidp info "$tmp/ds/episode_000000.h5" >"$tmp/one.txt" || fail "info on one file"
grep -q "proprio *400 *500.00 Hz" "$tmp/one.txt" || { cat "$tmp/one.txt"; fail "proprio rate"; }
grep -q "left_hand_thumb_0_joint" "$tmp/one.txt" || fail "joint ranges missing"

$omnidp info --json "$tmp/ds/episode_000000.h5" >"$tmp/one.json" || fail "info --json"
/usr/bin/python3 - "$tmp/one.json" <<'PY' || fail "json content"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["num_frames"] == 8, j["num_frames"]
assert j["attributes"]["status"] == "complete"
assert abs(j["streams"]["proprio"]["rate_hz"] - 500) < 1e-6
assert len(j["joints"]) == 43
assert 0 < j["point_cloud_compression_ratio"] < 1
PY

$omnidp info "$tmp/nowhere" 2>"$tmp/err.txt" && fail "missing path should fail"
grep -q "nowhere: no such file or directory" "$tmp/err.txt" || fail "missing path message"

$omnidp recover "$tmp/ds" >"$tmp/rec.txt" || fail "recover on a directory without partials"
grep -q "no .partial episodes" "$tmp/rec.txt" || fail "recover message"
$omnidp recover "$tmp/ds/episode_000000.h5" 2>"$tmp/err.txt" && fail "recover of a finished file"
grep -q "not an episode_NNNNNN.h5.partial file" "$tmp/err.txt" || fail "recover error message"

$omnidp demo --out "$tmp/demo" --synthetic --duration 1 >"$tmp/demo.txt" || fail "demo"
grep -q "status=complete" "$tmp/demo.txt" || fail "demo info"
$omnidp demo --out "$tmp/demo" --duration 1 --synthetic --lidar-precision mm >/dev/null || fail "demo mm"
[ -f "$tmp/demo/episode_000001.h5" ] || fail "second demo episode"
$omnidp demo --out "$tmp/demo" --lidar-precision cm >/dev/null 2>&1 && fail "bad precision accepted"
$omnidp bogus >/dev/null 2>"$tmp/err.txt" && fail "unknown subcommand accepted"
grep -qx "omnidp: error: 'bogus' is not a command (see omnidp --help)" "$tmp/err.txt" || { cat "$tmp/err.txt"; fail "unknown command message"; }
# A bad option: one line naming the command and the option.
$omnidp export "$tmp/ds" --to nope >/dev/null 2>"$tmp/err.txt" && fail "bad --to accepted"
[ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || { cat "$tmp/err.txt"; fail "bad option: not one line"; }
grep -q "^omnidp export: error: --to: nope not in" "$tmp/err.txt" || { cat "$tmp/err.txt"; fail "bad option message"; }
# An error while the command runs: the same one line, naming the command.
$omnidp infer "$tmp/ds/episode_000000.h5" --weights "$tmp/ds/episode_000000.h5" >/dev/null 2>"$tmp/err.txt" &&
  fail "an episode accepted as weights"
[ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || { cat "$tmp/err.txt"; fail "run-time error: not one line"; }
grep -q "^omnidp infer: error: " "$tmp/err.txt" || { cat "$tmp/err.txt"; fail "run-time error message"; }
echo "cli: all checks passed"

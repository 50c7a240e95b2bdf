#!/usr/bin/env bash
# omnidp generate and omnidp eval, end to end on the embedded simulator: one pick-place episode
# by the scripted expert (through the teleop path and the recorder) validates, its recorded box
# ends in the zone — judged here from /raw/sim, independently of the predicate — and is labelled
# a success; `eval --policy replay` of it on the same layout succeeds, `eval --policy hold` fails;
# `eval --record` records both trials as episodes.
set -uo pipefail
omnidp=$1
export HDF5_PLUGIN_PATH=$2
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
domain=$((160 + RANDOM % 20))
seed=2

$omnidp generate --task pick-place --episodes 1 --seed $seed --out "$tmp/gen" --domain $domain \
  >"$tmp/gen.out" 2>"$tmp/gen.err" || { tail -20 "$tmp/gen.err"; fail "generate exited non-zero"; }
grep "omnidp generate: episode_" "$tmp/gen.err"
ep=$(head -1 "$tmp/gen.out")
[ -f "$ep" ] || fail "generate printed no episode: $(cat "$tmp/gen.out")"
$omnidp validate "$ep" >"$tmp/validate.txt" 2>&1 || { cat "$tmp/validate.txt"; fail "the generated episode does not validate"; }
# The scene's sparse LiDAR frames are counted in the episode's summary line, not warned each second.
grep -q "LiDAR frame with only" "$tmp/gen.err" && fail "generate warned about sparse frames one by one"
sparse=$($py -c 'import sys, h5py; f = h5py.File(sys.argv[1], "r"); print(int((f["raw/lidar/num_cropped_points"][...] < f.attrs["points_per_frame"]).sum()))' "$ep") \
  || fail "cannot read raw/lidar/num_cropped_points"
grep "episode saved" "$tmp/gen.err" | grep -q ", $sparse sparse frames," \
  || fail "the saved line does not say the file's $sparse sparse frames: $(grep 'episode saved' "$tmp/gen.err")"

# Under a sanitizer (2-5x slower) the real-time loop lags and the physics with it: there the
# mechanics are checked (recorded, labelled, evaluated), the outcomes only in the normal build.
judge=1
[ "${OMNIDP_SANITIZED:-0}" = 1 ] && judge=0
$py - "$ep" $judge <<'PY' || fail "the recorded box is not in the zone"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
sim = f["raw/sim"]
names = [n.decode() if isinstance(n, bytes) else n for n in sim["object_names"][...]]
pose = sim["object_pose"][...]
t = sim["t_ns"][...]
assert pose.shape == (len(t), len(names), 7), pose.shape
assert np.all(np.diff(t) > 0)
frames = f["observations/t_ns"][...]
assert frames[0] <= t[0] and t[-1] <= frames[-1], "snapshots outside the episode"
box = pose[:, names.index("box"), :3]
assert int(f.attrs["success"]) in (0, 1)
if sys.argv[2] == "0":
    print("sanitized build: outcome not judged:", sim.attrs["verdict"]); sys.exit(0)
zone = sim.attrs["zone_center"]; half = float(sim.attrs["zone_half_size"][0])
top = float(sim.attrs["table_top_z"][0])
def in_zone(p): return abs(p[0] - zone[0]) <= half and abs(p[1] - zone[1]) <= half
assert not in_zone(box[0]), f"the box starts in the zone: {box[0]}"
assert in_zone(box[-1]), f"the box ends at {box[-1]}, the zone is {zone} +- {half}"
assert box[:, 2].max() > box[0, 2] + 0.015, f"the box was never lifted: z {box[:, 2].max()} vs {box[0, 2]}"
assert abs(box[-1, 2] - box[0, 2]) < 0.01, "the box does not rest on the table at the end"
assert int(f.attrs["success"]) == 1, f.attrs["success"]
assert sim.attrs["task"] in ("pick-place", b"pick-place")
assert int(sim.attrs["layout_seed"]) == 2
print(f"box from {box[0].round(3)} to {box[-1].round(3)}, highest {box[:, 2].max():.3f} m; zone {np.round(zone, 3)}")
PY

# Faster than real time (--speed 0): the simulator drives the process's clock, so the episode's
# stamps are simulated time — 10 Hz frames and 500 Hz joint states as at real time, an episode
# as long as the real-time one — and the expert still succeeds. (The wall times are printed, not
# judged.)
s0=$(date +%s.%N)
$omnidp generate --task pick-place --episodes 1 --seed $seed --out "$tmp/fast" --domain $domain \
  --speed 0 >"$tmp/fast.out" 2>"$tmp/fast.err" || { tail -20 "$tmp/fast.err"; fail "generate --speed 0 exited non-zero"; }
s1=$(date +%s.%N)
grep "omnidp generate: episode_\|episodes per hour" "$tmp/fast.err"
fast=$(head -1 "$tmp/fast.out")
$omnidp validate "$fast" >"$tmp/validate_fast.txt" 2>&1 || { cat "$tmp/validate_fast.txt"; fail "the --speed 0 episode does not validate"; }
$py - "$ep" "$fast" $judge <<'PY' || fail "the --speed 0 episode's clock or outcome"
import sys, h5py, numpy as np
real, fast = (h5py.File(p, "r") for p in sys.argv[1:3])
def rates(f):
    frames = np.diff(f["observations/t_ns"][...]) * 1e-9
    proprio = np.diff(f["raw/proprio/t_ns"][...]) * 1e-9
    return np.median(frames), np.median(proprio), (f["observations/t_ns"][-1] - f["observations/t_ns"][0]) * 1e-9
for name, f in (("real time", real), ("--speed 0", fast)):
    fr, pr, dur = rates(f)
    print(f"{name}: frames every {fr * 1e3:.1f} ms, joint states every {pr * 1e3:.2f} ms, {dur:.2f} s")
fr, pr, dur = rates(fast)
assert abs(fr - 0.1) < 0.002, f"frames every {fr} s of the episode's clock, not 0.1"
assert abs(pr - 0.002) < 0.0002, f"joint states every {pr} s, not 0.002"
dur_real = rates(real)[2]
assert abs(dur - dur_real) < 0.05 * dur_real, f"{dur} s against {dur_real} s at real time"
if sys.argv[3] == "1":
    assert int(fast.attrs["success"]) == 1, fast["raw/sim"].attrs["verdict"]
PY
echo "wall: generate at real time and at --speed 0: $(awk -v a="$s0" -v b="$s1" 'BEGIN{printf "%.1f", b-a}') s for the latter"

$omnidp eval --task pick-place --policy replay --episode "$ep" --seed $seed --trials 1 --domain $domain \
  --json --out "$tmp/eval_replay" --record "$tmp/eval_rec" >"$tmp/replay.json" 2>"$tmp/replay.err" || { tail "$tmp/replay.err"; fail "eval replay exited non-zero"; }
$omnidp eval --task pick-place --policy hold --seed $seed --trials 1 --time-limit 6 --domain $domain \
  --json --record "$tmp/eval_rec" >"$tmp/hold.json" 2>"$tmp/hold.err" || { tail "$tmp/hold.err"; fail "eval hold exited non-zero"; }
# Progress goes to stderr with --json too (a long run in a batch job says where it is).
grep -q "omnidp eval: trial 1/1 (seed $seed): " "$tmp/hold.err" || { cat "$tmp/hold.err"; fail "eval --json printed no progress line on stderr"; }
# The same replay with the simulator driving the clock (--speed 0): the same outcome.
s0=$(date +%s.%N)
$omnidp eval --task pick-place --policy replay --episode "$ep" --seed $seed --trials 1 --domain $domain \
  --speed 0 --json >"$tmp/replay_fast.json" 2>"$tmp/replay_fast.err" || { tail "$tmp/replay_fast.err"; fail "eval replay --speed 0 exited non-zero"; }
s1=$(date +%s.%N)
echo "wall: eval replay at --speed 0: $(awk -v a="$s0" -v b="$s1" 'BEGIN{printf "%.1f", b-a}') s"
$py - "$tmp/replay.json" "$tmp/hold.json" "$tmp/eval_replay" $judge "$tmp/replay_fast.json" <<'PY' || fail "eval results"
import sys, json, os
replay, hold = (json.load(open(p)) for p in sys.argv[1:3])
print("replay:", replay["results"][0]["outcome"], replay["results"][0]["verdict"])
print("hold:", hold["results"][0]["outcome"], hold["results"][0]["verdict"])
out = sys.argv[3]
assert os.path.exists(os.path.join(out, "report.json"))
assert any(n.startswith("trial_000") and n.endswith(".png") for n in os.listdir(out)), os.listdir(out)
assert replay["trials"] == 1 and hold["trials"] == 1
fast = json.load(open(sys.argv[5]))
assert fast["trials"] == 1 and fast["results"][0]["layout_seed"] == replay["results"][0]["layout_seed"], fast
# Holding, the robot stands where it stood, at the simulator's own height (none commanded).
# The expert never walks into the table; holding, nothing touches it but maybe the fingers.
for res in (replay, hold, fast):
    r0 = res["results"][0]
    assert r0["body_scene_force_max_n"] == 0 and r0["body_scene_first_touch_s"] is None, r0
    assert r0["body_scene_first_touch_where"] is None and r0["body_scene_force_max_where"] is None, r0
    assert r0["arms_scene_force_max_n"] is not None and r0["arms_scene_force_max_n"] >= 0, r0
    assert r0["sim_lag_given_up_s"] is not None and r0["sim_lag_given_up_s"] >= 0, r0
hb = hold["results"][0]
assert hb["base_travel_max_m"] < 0.005 and hb["base_turn_max_rad"] < 0.005, hb
assert abs(hb["base_turn_toward_object_max_rad"]) < 0.005, hb  # measured, and no turn
assert abs(hb["base_height_min_m"] - 0.793) < 0.002, hb
if sys.argv[4] == "0":
    sys.exit(0)
assert replay["successes"] == 1, replay
assert fast["successes"] == 1, fast
assert replay["results"][0]["layout_seed"] == 2
assert "its bottom -0.0" in replay["results"][0]["verdict"] or "its bottom 0.00" in replay["results"][0]["verdict"], replay
assert replay["results"][0]["object_rise_max_m"] > 0.015, replay  # carried, not pushed
assert hold["successes"] == 0, hold
assert hold["results"][0]["outcome"] == "time limit", hold
assert abs(hold["results"][0]["object_rise_max_m"]) < 0.005, hold  # the box stays on the table
lo, hi = hold["interval_95"]
z = 1.959963984540054
assert lo == 0 and abs(hi - z * z / (1 + z * z)) < 1e-9, hold["interval_95"]  # Wilson, 0 of 1
PY

# eval --record: each trial an episode that validates, labelled by its outcome, with the objects'
# poses in /raw/sim; judged here from those poses, independently of eval's own predicate.
for name in replay hold; do
  rec=$($py -c 'import sys, json; print(json.load(open(sys.argv[1]))["results"][0]["episode"])' "$tmp/$name.json") \
    || fail "eval --record: no episode in the $name report"
  [ -f "$rec" ] || fail "eval --record: $name's episode '$rec' is not there"
  $omnidp validate "$rec" >"$tmp/validate_$name.txt" 2>&1
  [ $? -le 1 ] || { cat "$tmp/validate_$name.txt"; fail "eval --record: $name's episode does not validate"; }
done
$py - "$tmp/replay.json" "$tmp/hold.json" $judge <<'PY' || fail "eval --record's episodes"
import sys, json, h5py, numpy as np
for report, want in ((sys.argv[1], 1), (sys.argv[2], 0)):
    t = json.load(open(report))["results"][0]
    f = h5py.File(t["episode"], "r")
    sim = f["raw/sim"]
    assert int(f.attrs["success"]) == int(t["success"]), (f.attrs["success"], t)
    assert int(sim.attrs["layout_seed"]) == t["layout_seed"]
    names = [n.decode() if isinstance(n, bytes) else n for n in sim["object_names"][...]]
    box = sim["object_pose"][:, names.index("box"), :3]
    ft = f["observations/t_ns"][...]
    assert len(box) > 50 and ft[0] <= sim["t_ns"][0] and sim["t_ns"][-1] <= ft[-1], (len(box), "snapshots outside the frames")
    assert f["action"].shape == (len(ft), 28), f["action"].shape
    # Recorded once its recorder hears the hands and the trial's command topics: no NaN rows.
    for k in ("raw/proprio/q", "observations/qpos", "action"):
        bad = np.where(~np.isfinite(f[k][...]).all(axis=1))[0]
        assert len(bad) == 0, f"{t['episode']}: {k}: {len(bad)} rows with NaN, the first {bad[:5]}"
    rise = box[:, 2].max() - box[0, 2]
    print(f"{t['episode']}: success {int(f.attrs['success'])}, {len(ft)} frames, {len(box)} snapshots; "
          f"box rose {rise:.3f} m (eval: {t['object_rise_max_m']:.3f})")
    assert abs(rise - t["object_rise_max_m"]) < 0.005, (rise, t["object_rise_max_m"])
    if sys.argv[3] == "0":
        continue
    zone = sim.attrs["zone_center"]; half = float(sim.attrs["zone_half_size"][0])
    in_zone = abs(box[-1, 0] - zone[0]) <= half and abs(box[-1, 1] - zone[1]) <= half
    assert in_zone == (want == 1) and int(t["success"]) == want, (box[-1], zone, t)
PY

# pour-ov's expert turns towards the cup and back: replayed, eval's turn towards the cup's side
# is the whole turn (seed 2: the cup on the right, so the yaw goes negative; the plan's notes).
$omnidp generate --task pour-ov --episodes 1 --seed 2 --out "$tmp/pour" --domain $domain --speed 0 \
  >"$tmp/pour.out" 2>"$tmp/pour.err" || { tail -20 "$tmp/pour.err"; fail "generate pour-ov exited non-zero"; }
pour=$(head -1 "$tmp/pour.out")
$omnidp eval --task pour-ov --policy replay --episode "$pour" --seed 2 --trials 1 --domain $domain \
  --speed 0 --json >"$tmp/pour_replay.json" 2>"$tmp/pour_replay.err" || { tail "$tmp/pour_replay.err"; fail "eval replay of pour-ov exited non-zero"; }
$py - "$pour" "$tmp/pour_replay.json" <<'PY' || fail "pour-ov's turn towards the cup"
import sys, json, h5py
f = h5py.File(sys.argv[1], "r")
notes = f.attrs["notes"]
notes = notes.decode() if isinstance(notes, bytes) else notes
turn = float(notes.split("turn ")[1].split(" rad")[0])  # the plan's, signed (left +)
cup_y = float(notes.split("cup at ")[1].split(";")[0].split(",")[1])
assert (turn < 0) == (cup_y < 0), notes
t = json.load(open(sys.argv[2]))["results"][0]
print(f"plan: turn {turn:.2f} rad, cup at y {cup_y:.3f}; replayed: turned {t['base_turn_max_rad']:.2f}, "
      f"towards the cup {t['base_turn_toward_object_max_rad']:.2f} rad")
assert t["base_turn_toward_object_max_rad"] > 0.8 * abs(turn), t
assert t["body_scene_force_max_n"] == 0 and t["body_scene_first_touch_s"] is None, t  # walks clear
assert t["body_scene_first_touch_where"] is None, t
assert abs(t["base_turn_toward_object_max_rad"] - t["base_turn_max_rad"]) < 0.02, t  # never away
PY
echo PASS

#!/usr/bin/env bash
# The loop end to end: episodes -> omnidp export dp3-zarr -> train.py (a few steps) -> weights ->
# omnidp infer on the episode (C++), finite errors reported.
set -uo pipefail
omnidp=$1
train=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
export HDF5_PLUGIN_PATH=$3
$omnidp demo --synthetic --out "$tmp/ds" --duration 3 >/dev/null 2>&1 || fail "demo"
$omnidp export --to dp3-zarr "$tmp/ds" "$tmp/data.zarr" >/dev/null 2>&1 || fail "export"
# A sanitizer build (OMNIDP_SANITIZED) runs the policy ~10x slower: a smaller one there.
points=256
[ -n "${OMNIDP_SANITIZED:-}" ] && points=32
/usr/bin/python3 "$train" "$tmp/data.zarr" "$tmp/w.h5" --steps 4 --batch 4 --points $points >"$tmp/train.txt" 2>&1 \
  || { cat "$tmp/train.txt"; fail "train"; }
grep -q "step 4/4  loss" "$tmp/train.txt" || { cat "$tmp/train.txt"; fail "no loss printed"; }
$omnidp infer "$tmp/ds/episode_000000.h5" --weights "$tmp/w.h5" --every 5 --json >"$tmp/infer.json" \
  || fail "infer"
/usr/bin/python3 -c "
import json, math, sys
r = json.load(open(sys.argv[1]))[0]
assert r['steps'] >= 5 and math.isfinite(r['rms_rad']) and r['rms_rad'] > 0, r
assert len(r['per_joint_rms_rad']) == 28
# The hold-the-pose baseline, computed here from the episode itself by an independent reader.
import h5py, numpy as np
with h5py.File(sys.argv[2], 'r') as f:
    q, a = f['observations/qpos'][:].astype(float), f['action'][:].astype(float)
H, T = 16, 3
errs = [q[k, 15:43] - a[k + h] for k in range(T - 1, len(a), 5)[:r['steps']] for h in range(H) if k + h < len(a)]
hold = float(np.sqrt(np.mean(np.square(errs))))
assert abs(r['hold_rms_rad'] - hold) < 1e-6 * max(1, hold), (r['hold_rms_rad'], hold)
print('infer ok: %d steps, RMS %.3f rad, %.1f ms per step' % (r['steps'], r['rms_rad'], r['step_ms_median']))
" "$tmp/infer.json" "$tmp/ds/episode_000000.h5" || fail "infer report"
# A policy that walks: the export's upper,loco_velocity,loco_height (33 columns) trained with
# --action the same; omnidp infer reads it and compares its loco velocities too. The other
# export (28 columns) is refused for it, naming both.
$omnidp export --to dp3-zarr "$tmp/ds" "$tmp/loco.zarr" --action upper,loco_velocity,loco_height >/dev/null 2>&1 \
  || fail "export upper,loco_velocity,loco_height"
/usr/bin/python3 "$train" "$tmp/loco.zarr" "$tmp/wl.h5" --action upper,loco_velocity,loco_height --steps 2 --batch 4 \
  --points $points >"$tmp/trainl.txt" 2>&1 || { cat "$tmp/trainl.txt"; fail "train --action upper,loco_velocity,loco_height"; }
grep -q "loco: a height commanded in" "$tmp/trainl.txt" || { cat "$tmp/trainl.txt"; fail "loco summary"; }
/usr/bin/python3 "$train" "$tmp/data.zarr" "$tmp/never.h5" --action upper,loco_velocity,loco_height --steps 1 \
  --points $points >"$tmp/trainbad.txt" 2>&1 && fail "a 28-column export trained as a walking policy"
grep -q "upper,loco_velocity,loco_height (33), got 43 / 28" "$tmp/trainbad.txt" || { cat "$tmp/trainbad.txt"; fail "layout message"; }
$omnidp infer "$tmp/ds/episode_000000.h5" --weights "$tmp/wl.h5" --every 10 --json >"$tmp/wl.json" || fail "infer wl"
/usr/bin/python3 -c "
import json, math, sys
r = json.load(open(sys.argv[1]))[0]
assert r['loco_velocity_rms'] is not None and math.isfinite(r['loco_velocity_rms']), r
" "$tmp/wl.json" || { cat "$tmp/wl.json"; fail "infer wl report"; }
/usr/bin/python3 -c "
import json, math, sys
assert json.load(open(sys.argv[1]))[0]['loco_velocity_rms'] is None
" "$tmp/infer.json" || fail "a policy without loco columns reports a loco error"
# The ablation baseline (max pooling over one frame), checkpoints and resume, and two processes
# under PyTorch's launcher (gloo on CPU; Debian's launcher needs the explicit --redirects/--tee
# mapping, docs/inference.md): each writes a weight file the C++ policy reads.
/usr/bin/python3 "$train" "$tmp/data.zarr" "$tmp/wm.h5" --encoder maxpool --steps 2 --batch 4 --points $points \
  --checkpoint-dir "$tmp/ck" --checkpoint-every 2 >"$tmp/trainm.txt" 2>&1 || { cat "$tmp/trainm.txt"; fail "train maxpool"; }
grep -q "(maxpool, 1 frames" "$tmp/trainm.txt" || { cat "$tmp/trainm.txt"; fail "maxpool summary"; }
/usr/bin/python3 "$train" "$tmp/data.zarr" "$tmp/wr.h5" --encoder maxpool --steps 3 --batch 4 --points $points \
  --resume "$tmp/ck/step_0000002.pt" >"$tmp/trainr.txt" 2>&1 || { cat "$tmp/trainr.txt"; fail "resume"; }
grep -q "resumed from .* at step 2" "$tmp/trainr.txt" && ! grep -q "step 1/3" "$tmp/trainr.txt" \
  && grep -q "step 3/3" "$tmp/trainr.txt" || { cat "$tmp/trainr.txt"; fail "resume did not continue at step 3"; }
/usr/bin/python3 "$train" "$tmp/data.zarr" "$tmp/wx.h5" --steps 3 --points $points --resume "$tmp/ck/step_0000002.pt" \
  >"$tmp/trainx.txt" 2>&1 && fail "a maxpool checkpoint resumed as tap"
grep -q "checkpoint config differs" "$tmp/trainx.txt" || { cat "$tmp/trainx.txt"; fail "resume mismatch message"; }
/usr/bin/python3 -m torch.distributed.run --standalone --nproc_per_node 2 --redirects 0:1,1:1 --tee 0:1,1:1 \
  --log_dir "$tmp/ddp" "$train" "$tmp/data.zarr" "$tmp/wd.h5" --steps 2 --batch 2 --points $points \
  >"$tmp/traind.txt" 2>&1 || { cat "$tmp/traind.txt"; fail "train under torch.distributed.run"; }
grep -q "2 processes on cpu" "$tmp/traind.txt" && grep -q "replicas equal on all 2 processes" "$tmp/traind.txt" \
  || { cat "$tmp/traind.txt"; fail "distributed summary"; }
for w in wm wr wd; do
  $omnidp infer "$tmp/ds/episode_000000.h5" --weights "$tmp/$w.h5" --every 10 --json >"$tmp/$w.json" || fail "infer $w"
done
$omnidp infer "$tmp/ds/episode_000000.h5" --weights "$tmp/ds/episode_000000.h5" >/dev/null 2>"$tmp/bad.err" && fail "an episode accepted as weights"
grep -q "config" "$tmp/bad.err" || { cat "$tmp/bad.err"; fail "bad weights message"; }
# Closing the loop in the simulator through the replay safety layer: in the normal build only.
# Under ASan its ~230 ms policy steps tripped the 0.5 s chunk deadline (CI, 3d990ca), and with
# --chunk-timeout 2 one run hung until ctest's 300 s limit (CI, 5a2bf04): not yet diagnosed,
# named in the Step 12 closing note.
if [ -n "${OMNIDP_SANITIZED:-}" ]; then
  echo "run-policy: not run under sanitizers (see above); train + infer: all checks passed"
  exit 0
fi
$omnidp run-policy --weights "$tmp/w.h5" --duration 2 --ramp 0.5 --max-error 3 --chunk-timeout 0.5 --domain 143 \
  >"$tmp/run.txt" 2>&1 \
  || { cat "$tmp/run.txt"; fail "run-policy"; }
grep -Eq "^completed: ran 2.0 s, [1-9][0-9]* policy steps" "$tmp/run.txt" || { cat "$tmp/run.txt"; fail "run-policy report"; }
# omnidp eval reads the trained weights (here the max-pooling ones): one short trial, reported.
$omnidp eval --task pick-place --trials 1 --seed 7 --weights "$tmp/wm.h5" --time-limit 3 --domain 144 --json \
  >"$tmp/eval.json" 2>"$tmp/eval.err" || { cat "$tmp/eval.err"; fail "eval --weights"; }
/usr/bin/python3 -c "
import json, sys
r = json.load(open(sys.argv[1]))
assert r['policy'] == 'wm.h5' and r['trials'] == 1 and len(r['results']) == 1, r
t = r['results'][0]
assert t['layout_seed'] == 7 and t['duration_s'] > 0 and t['verdict'], t
" "$tmp/eval.json" || { cat "$tmp/eval.json"; fail "eval report"; }
echo "train + infer + run-policy + eval: all checks passed"

#!/usr/bin/env bash
# The TAP / max-pool ablation of docs/inference.md's recipe, split where it runs best: the
# demonstrations are made and the policies judged on this machine, only the training runs on a
# GPU machine that has PyTorch but neither zarr nor omnidp (docs/inference.md, "On a GPU").
#
#   gpu-ablation.sh prepare DIR               here: 100 generated pick-place episodes (seeds
#                                             1000-1099, --speed 0), the successful ones exported
#                                             with 1024 points per frame, packed for train.py into
#                                             DIR/pick-place.npz (pack.py: lossless, ~45 MiB)
#   gpu-ablation.sh train DATA.npz OUT [MIN]  on the GPU: TAP (3 frames) and max pooling (1 frame)
#                                             trained at once on the same data, the recipe's 20000
#                                             steps of batch 64, each in at most MIN minutes (7)
#                                             (train.py --max-minutes fits the schedule to it);
#                                             OUT gets tap.h5, maxpool.h5, their logs, env.txt
#   gpu-ablation.sh eval OUT [TRIALS] [RES]   here: omnidp eval of both on pick-place seeds
#                                             5000-..., TRIALS each (50), one after the other at
#                                             real time; each one's report.json and picture
#                                             strips in RES/tap/ and RES/maxpool/
#                                             (RES: .ablation/eval; OUT may be read-only, as the
#                                             device tool's files are)
#
# Environment: PYTHON (the interpreter with PyTorch: /usr/bin/python3; `python3` on the GPU
# machine), OMNIDP (build/apps/omnidp/omnidp), DEVICE (cuda; cpu to try the train step here).
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYTHON:-/usr/bin/python3}
omnidp=${OMNIDP:-build/apps/omnidp/omnidp}
device=${DEVICE:-cuda}
steps=${STEPS:-20000}
die() { echo "gpu-ablation.sh: $*" >&2; exit 1; }

case ${1:-} in
  prepare)
    dir=${2:?"usage: gpu-ablation.sh prepare DIR"}
    mkdir -p "$dir"
    [ -x "$omnidp" ] || die "$omnidp: not built (cmake --build build)"
    "$omnidp" generate --task pick-place --episodes 100 --seed 1000 --speed 0 --out "$dir/episodes"
    "$omnidp" export --to dp3-zarr "$dir/episodes" "$dir/pick-place.zarr" --success-only --points 1024
    HDF5_PLUGIN_PATH=${HDF5_PLUGIN_PATH:-build/hdf5-plugins} \
      "$py" inference/python/pack.py "$dir/pick-place.zarr" "$dir/pick-place.npz"
    ;;
  train)
    data=${2:?"usage: gpu-ablation.sh train DATA.npz OUT [MINUTES]"}
    out=${3:?"usage: gpu-ablation.sh train DATA.npz OUT [MINUTES]"}
    minutes=${4:-7}
    [ -f "$data" ] || die "$data: no such file (gpu-ablation.sh prepare makes it)"
    mkdir -p "$out"
    {
      date -u
      nvidia-smi -L 2>&1 || true
      "$py" -c 'import sys, torch, numpy, h5py; print(sys.version.split()[0], "torch", torch.__version__,
"numpy", numpy.__version__, "h5py", h5py.__version__, "cuda", torch.cuda.is_available() and torch.cuda.get_device_name(0))'
    } >"$out/env.txt" 2>&1
    cat "$out/env.txt"
    pids=()
    for enc in tap maxpool; do
      PYTHONUNBUFFERED=1 "$py" inference/python/train.py "$data" "$out/$enc.h5" --encoder "$enc" \
        --steps "$steps" --batch 64 --device "$device" --max-minutes "$minutes" --log-every 500 \
        >"$out/$enc.log" 2>&1 &
      pids+=($!)
    done
    rc=0
    for i in 0 1; do wait "${pids[$i]}" || rc=1; done
    for enc in tap maxpool; do
      echo "== $enc"
      grep -v '^step ' "$out/$enc.log" || true
      grep '^step ' "$out/$enc.log" | tail -2 || true
    done
    exit $rc
    ;;
  eval)
    out=${2:?"usage: gpu-ablation.sh eval OUT [TRIALS] [RESULTS]"}
    trials=${3:-50}
    results=${4:-.ablation/eval}
    [ -x "$omnidp" ] || die "$omnidp: not built (cmake --build build)"
    for enc in tap maxpool; do
      [ -f "$out/$enc.h5" ] || die "$out/$enc.h5: no such file (gpu-ablation.sh train writes it)"
    done
    mkdir -p "$results" && [ -w "$results" ] || die "$results: not a directory this user can write"
    for enc in tap maxpool; do
      "$omnidp" eval --task pick-place --trials "$trials" --seed 5000 --weights "$out/$enc.h5" \
        --out "$results/$enc"
      "$py" -c 'import json, sys; r = json.load(open(sys.argv[1]))
print(sys.argv[2], r["successes"], "/", r["trials"], "95 % interval", r["interval_95"])' "$results/$enc/report.json" "$enc"
    done
    ;;
  *)
    awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
    [ "${1:-}" = --help ] || [ "${1:-}" = -h ] || exit 2
    ;;
esac

"""omnidp export --to dp3-zarr against a straightforward h5py -> zarr script doing the same
conversion (the DP3 convert_real_robot_data.py way: read each episode, stack, write the arrays
with Blosc zstd 3, chunks of 100). Same input, same machine, best of 3 runs each, ratio printed. The
default export copies the point-cloud chunks as stored (numcodecs Shuffle + Zstd); the python
peer is also run writing that codec (one frame per chunk), and the recode paths are timed too.

usage: bench_export.py BUILD_DIR [EPISODES=6] [SECONDS=50]
"""
import os, shutil, subprocess, sys, tempfile, time

build = sys.argv[1]
episodes = int(sys.argv[2]) if len(sys.argv) > 2 else 6
seconds = sys.argv[3] if len(sys.argv) > 3 else "50"
omnidp = f"{build}/apps/omnidp/omnidp"
os.environ["HDF5_PLUGIN_PATH"] = f"{build}/hdf5-plugins"
import h5py, numpy as np, zarr  # noqa: E402

tmp = tempfile.mkdtemp()
src = f"{tmp}/src"
for i in range(episodes):
    subprocess.run([omnidp, "demo", "--synthetic", "--out", src, "--duration", seconds, "--seed", str(i + 1)],
                   check=True, capture_output=True)
files = sorted(os.path.join(src, n) for n in os.listdir(src))
frames = 0
for p in files:
    with h5py.File(p, "r") as f:
        frames += f["observations/t_ns"].shape[0]
size_mb = sum(os.path.getsize(p) for p in files) / 1e6
print(f"bench_export: {episodes} episodes, {frames} frames, {size_mb:.0f} MB of episodes, {os.cpu_count()} cores")


def python_export(out, c=None, shuffle_zstd=False):
    pcs, states, actions, ends = [], [], [], []
    total = 0
    for p in files:
        with h5py.File(p, "r") as f:
            pcs.append(f["observations/point_cloud"][...])
            states.append(f["observations/qpos"][...].astype(np.float32))
            actions.append(f["action"][...].astype(np.float32))
            total += pcs[-1].shape[0]
            ends.append(total)
    root = zarr.group(out)
    data, meta = root.create_group("data"), root.create_group("meta")
    c = c or zarr.Blosc(cname="zstd", clevel=3, shuffle=1)
    pc = np.concatenate(pcs)
    if shuffle_zstd:
        from numcodecs import Shuffle, Zstd
        data.create_dataset("point_cloud", data=pc, chunks=(1, *pc.shape[1:]), dtype="float32",
                            compressor=Zstd(level=3), filters=[Shuffle(elementsize=4)])
    else:
        data.create_dataset("point_cloud", data=pc, chunks=(100, *pc.shape[1:]), dtype="float32", compressor=c)
    st = np.concatenate(states)
    data.create_dataset("state", data=st, chunks=(100, st.shape[1]), dtype="float32", compressor=c)
    ac = np.concatenate(actions)
    data.create_dataset("action", data=ac, chunks=(100, ac.shape[1]), dtype="float32", compressor=c)
    meta.create_dataset("episode_ends", data=np.array(ends), chunks=(100,), dtype="int64", compressor=c)


REPEAT = 3  # each timing is the best of this many runs (this machine's timings vary by ~1.5x)


def timed(fn, out=None):
    best = float("inf")
    for _ in range(REPEAT):
        if out:
            shutil.rmtree(out, ignore_errors=True)
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


inside = {}  # the export's own time (its summary line: "in X s"), without the process start


def run(*args):
    import re
    out = {"inside": float("inf")}

    def go():
        p = subprocess.run([omnidp, "export", *args], check=True, capture_output=True, text=True)
        out["inside"] = min(out["inside"], float(re.search(r" in ([0-9.]+) s:", p.stderr).group(1)))
    t = timed(go, args[3])
    inside[args[3]] = out["inside"]
    return t


t_py = timed(lambda: python_export(f"{tmp}/py.zarr"), f"{tmp}/py.zarr")
t_py_copyfmt = timed(lambda: python_export(f"{tmp}/py_sz.zarr", None, shuffle_zstd=True), f"{tmp}/py_sz.zarr")
t_copy = run("--to", "dp3-zarr", src, f"{tmp}/copy.zarr")
t_recode1 = run("--to", "dp3-zarr", src, f"{tmp}/recode1.zarr", "--point-chunks", "recode", "--jobs", "1")
t_recode = run("--to", "dp3-zarr", src, f"{tmp}/recode.zarr", "--point-chunks", "recode")
t_lz4 = run("--to", "dp3-zarr", src, f"{tmp}/lz4.zarr", "--compressor", "lz4", "--clevel", "5")
t_py_lz4 = timed(lambda: python_export(f"{tmp}/py_lz4.zarr", zarr.Blosc(cname="lz4", clevel=5, shuffle=1)),
                 f"{tmp}/py_lz4.zarr")
t_act_copy = run("--to", "act-hdf5", src, f"{tmp}/act_copy")
t_act_recode = run("--to", "act-hdf5", src, f"{tmp}/act_recode", "--point-chunks", "recode")
keys = ("data/point_cloud", "data/state", "data/action", "meta/episode_ends")
a = zarr.open(f"{tmp}/py.zarr", "r")
same = {n: all(np.array_equal(a[k][:], zarr.open(f"{tmp}/{n}.zarr", "r")[k][:]) for k in keys)
        for n in ("copy", "recode", "py_sz")}
mb = lambda d: sum(os.path.getsize(os.path.join(r, f)) for r, _, fs in os.walk(d) for f in fs) / 1e6
print(f"  python h5py -> zarr (Blosc zstd 3, chunks of 100): {t_py:6.2f} s  {frames / t_py:7.0f} frames/s  {mb(f'{tmp}/py.zarr'):.0f} MB")
print(f"  python h5py -> zarr (Shuffle + Zstd 3, 1 frame):   {t_py_copyfmt:6.2f} s  {frames / t_py_copyfmt:7.0f} frames/s  {mb(f'{tmp}/py_sz.zarr'):.0f} MB")
print(f"  omnidp export (chunks copied as stored):          {t_copy:6.2f} s  {frames / t_copy:7.0f} frames/s  {mb(f'{tmp}/copy.zarr'):.0f} MB"
      f"  ({t_py / t_copy:.1f}x the Blosc script, {t_py_copyfmt / t_copy:.1f}x the same-codec one)")
print(f"    of which the export itself (its summary line): {inside[f'{tmp}/copy.zarr']:.2f} s "
      f"({t_py / inside[f'{tmp}/copy.zarr']:.1f}x); the rest is the process start")
t_cp = timed(lambda: subprocess.run(["cp", "-r", f"{tmp}/copy.zarr", f"{tmp}/cp.zarr"], check=True), f"{tmp}/cp.zarr")
print(f"  floor: cp -r of the exported zarr ({frames} chunk files):  {t_cp:6.2f} s")
print(f"  omnidp --point-chunks recode --jobs 1:            {t_recode1:6.2f} s  {frames / t_recode1:7.0f} frames/s  ({t_py / t_recode1:.1f}x)")
print(f"  omnidp --point-chunks recode (all cores):         {t_recode:6.2f} s  {frames / t_recode:7.0f} frames/s  ({t_py / t_recode:.1f}x)")
print(f"  python, Blosc lz4-5:                              {t_py_lz4:6.2f} s  {frames / t_py_lz4:7.0f} frames/s")
print(f"  omnidp --compressor lz4 --clevel 5:               {t_lz4:6.2f} s  {frames / t_lz4:7.0f} frames/s  ({t_py_lz4 / t_lz4:.1f}x the python lz4 run)")
print(f"  omnidp --to act-hdf5 (chunks copied):             {t_act_copy:6.2f} s  {frames / t_act_copy:7.0f} frames/s  {mb(f'{tmp}/act_copy'):.0f} MB")
print(f"  omnidp --to act-hdf5 --point-chunks recode:       {t_act_recode:6.2f} s  {frames / t_act_recode:7.0f} frames/s  {mb(f'{tmp}/act_recode'):.0f} MB  ({t_act_recode / t_act_copy:.1f}x slower)")
print(f"  outputs equal the python one element for element: {same}")
shutil.rmtree(tmp)

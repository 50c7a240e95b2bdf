"""omnidp export checked by independent readers: Debian's zarr and h5py read every format back
and it must equal the source episodes element for element.

usage: test_export.py OMNIDP HDF5_PLUGIN_DIR
"""
import json, os, shutil, subprocess, sys, tempfile

omnidp, plugins = sys.argv[1], sys.argv[2]
os.environ["HDF5_PLUGIN_PATH"] = plugins
import h5py, numpy as np, zarr  # noqa: E402

tmp = tempfile.mkdtemp()
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def run(*args, ok=True):
    p = subprocess.run([omnidp, *args], capture_output=True, text=True)
    if ok and p.returncode != 0:
        print(p.stdout, p.stderr)
        raise SystemExit(f"FAIL: omnidp {' '.join(args)} exited {p.returncode}")
    return p


# Three source episodes: float32 clouds (direct-chunk path) and one scale-offset (HDF5 path).
src = f"{tmp}/src"
run("demo", "--synthetic", "--out", src, "--duration", "3", "--seed", "1")
run("demo", "--synthetic", "--out", src, "--duration", "2.5", "--seed", "2", "--lidar-precision", "mm")
run("demo", "--synthetic", "--out", src, "--duration", "2", "--seed", "3")
with h5py.File(f"{src}/episode_000001.h5", "r+") as f:
    f.attrs["success"] = np.int64(0)
files = sorted(os.path.join(src, n) for n in os.listdir(src))
eps = []
for p in files:
    with h5py.File(p, "r") as f:
        eps.append({k: f[k][...] for k in ("observations/point_cloud", "observations/qpos", "action", "loco_command")}
                   | {"success": int(f.attrs["success"]), "sim": bool(f.attrs["sim"])})

# DP3 / iDP3 zarr.
out = f"{tmp}/dp3.zarr"
run("export", "--to", "dp3-zarr", src, out, "--jobs", "3")
z = zarr.open(out, "r")
ends = z["meta/episode_ends"][:]
check(list(ends) == list(np.cumsum([len(e["action"]) for e in eps])), f"episode_ends {ends}")
pc = z["data/point_cloud"][:]
check(pc.dtype == np.float32 and pc.shape[1:] == (4096, 3), f"point_cloud {pc.dtype} {pc.shape}")
check(np.array_equal(pc, np.concatenate([e["observations/point_cloud"] for e in eps])), "point_cloud values")
check(np.array_equal(z["data/state"][:], np.concatenate([e["observations/qpos"] for e in eps]).astype(np.float32)),
      "state values")
check(np.array_equal(z["data/action"][:], np.concatenate([e["action"] for e in eps]).astype(np.float32)), "action values")
check(z["data/point_cloud"].chunks == (100, 4096, 3), "chunks")
# Metadata byte for byte as zarr-python writes it for the same array.
ref = zarr.open(f"{tmp}/ref.zarr", mode="w", shape=pc.shape, chunks=(100, 4096, 3), dtype="float32",
                compressor=zarr.Blosc(cname="zstd", clevel=3, shuffle=1))
check(open(f"{out}/data/point_cloud/.zarray").read() == open(f"{tmp}/ref.zarr/.zarray").read(), ".zarray text differs")
check(open(f"{out}/.zgroup").read() == open(zarr.open_group(f"{tmp}/g.zarr", "w").store.path + "/.zgroup").read(),
      ".zgroup text differs")

# Options: fewer points (a prefix), other state/action parts, success only, index selection.
out2 = f"{tmp}/dp3_small.zarr"
# The frames before the first command have no loco height (NaN, never commanded): a trainer must
# not get them, so the full loco command is refused, naming the file; its velocity part is fine.
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/nan.zarr", "--state", "upper,loco", ok=False)
check("episode_000000.h5" in p.stderr and "loco_velocity" in p.stderr and "--skip-invalid" in p.stderr,
      f"NaN loco height refusal: {p.stderr}")
# Found while every episode is checked, before anything is written: --skip-invalid leaves each out.
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/nan.zarr", "--state", "upper,loco", "--skip-invalid", ok=False)
check("no episode left to export" in p.stderr and not os.path.exists(f"{tmp}/nan.zarr.partial"),
      f"NaN loco height with --skip-invalid: {p.stderr}")
run("export", "--to", "dp3-zarr", src, out2, "--points", "1024", "--state", "upper,loco_velocity", "--action", "arms",
    "--success-only")
z2 = zarr.open(out2, "r")
good = [e for e in eps if e["success"] == 1]
check(list(z2["meta/episode_ends"][:]) == list(np.cumsum([len(e["action"]) for e in good])), "success-only ends")
check(np.array_equal(z2["data/point_cloud"][:], np.concatenate([e["observations/point_cloud"][:, :1024] for e in good])),
      "1024-point prefix")
st = np.concatenate([np.concatenate([e["observations/qpos"][:, 15:43], e["loco_command"][:, :3]], axis=1) for e in good])
check(np.array_equal(z2["data/state"][:], st.astype(np.float32)), "state upper,loco_velocity")
check(z2["data/action"].shape[1] == 14, "action arms width")
# loco_height: the height with its flag, (0, 0) where none was commanded (NaN in the episode).
out_h = f"{tmp}/height.zarr"
run("export", "--to", "dp3-zarr", src, out_h, "--points", "64", "--action", "upper,loco_velocity,loco_height")
zh = zarr.open(out_h, "r")["data/action"][:]
lc = np.concatenate([e["loco_command"][:] for e in eps])
commanded = ~np.isnan(lc[:, 3])
check(zh.shape[1] == 33, f"upper,loco_velocity,loco_height is 33 wide: {zh.shape}")
check(np.array_equal(zh[:, 31], np.where(commanded, lc[:, 3], 0).astype(np.float32)), "loco_height's height")
check(np.array_equal(zh[:, 32], commanded.astype(np.float32)), "loco_height's flag")
check(np.array_equal(zh[:, 28:31], lc[:, :3].astype(np.float32)), "loco_velocity beside it")
check(commanded.any() and not commanded.all(), f"the test data has frames with and without a height: {commanded.mean()}")
out3 = f"{tmp}/one.zarr"
run("export", "--to", "dp3-zarr", src, "--out", out3, "--episodes", "2")  # --out instead of the last path
p = run("export", "--to", "dp3-zarr", src, out2, "--out", f"{tmp}/never.zarr", ok=False)  # out2: no episodes in it
check("a directory without episode_NNNNNN.h5 files" in p.stderr and not os.path.exists(f"{tmp}/never.zarr"),
      "a directory without episodes among the inputs is an error")
check(zarr.open(out3, "r")["meta/episode_ends"][:].tolist() == [len(eps[2]["action"])], "--episodes 2")

# ACT: one episode_N.hdf5 per episode.
act = f"{tmp}/act"
run("export", "--to", "act-hdf5", src, act)
for i, e in enumerate(eps):
    with h5py.File(f"{act}/episode_{i}.hdf5", "r") as f:
        # ACT's recorder writes float32 (h5py's default); float64 meets its float32 model as a dtype error.
        for k in ("observations/qpos", "observations/qvel", "action"):
            check(f[k].dtype == np.float32, f"act {i} {k} is {f[k].dtype}, not float32")
        check(np.array_equal(f["observations/qpos"][...], e["observations/qpos"].astype(np.float32)), f"act {i} qpos")
        check(np.array_equal(f["action"][...], e["action"].astype(np.float32)), f"act {i} action")
        check(np.array_equal(f["observations/point_cloud"][...], e["observations/point_cloud"]), f"act {i} points")
        check(f["observations/qvel"].shape == e["observations/qpos"].shape, f"act {i} qvel shape")
        check(bool(f.attrs["sim"]) == e["sim"] and isinstance(f.attrs["sim"], np.bool_), f"act {i} sim attr")

# robomimic: one file.
rm = f"{tmp}/demos.hdf5"
run("export", "--to", "robomimic", src, rm, "--points", "512")
with h5py.File(rm, "r") as f:
    check(int(f["data"].attrs["total"]) == sum(len(e["action"]) for e in eps), "robomimic total")
    env = json.loads(f["data"].attrs["env_args"])
    check("env_name" in env and "type" in env and "env_kwargs" in env, f"env_args {env}")
    check(abs(env["env_kwargs"]["frame_hz"] - 10) < 0.5, f"env_args frame_hz {env['env_kwargs'].get('frame_hz')}")
    for i, e in enumerate(eps):
        g = f[f"data/demo_{i}"]
        check(int(g.attrs["num_samples"]) == len(e["action"]), f"demo_{i} num_samples")
        check(np.array_equal(g["actions"][...], e["action"]), f"demo_{i} actions")
        check(np.array_equal(g["obs/point_cloud"][...], e["observations/point_cloud"][:, :512]), f"demo_{i} points")
        check(g["dones"][-1] == 1 and g["dones"][:-1].sum() == 0, f"demo_{i} dones")

# Errors: an existing output without --force; a corrupt episode fails the export, leaving nothing.
p = run("export", "--to", "dp3-zarr", src, out, ok=False)
check(p.returncode != 0 and "exists (use --force" in p.stderr, "existing output: " + p.stderr)
bad = f"{tmp}/bad"
shutil.copytree(src, bad)
with open(f"{bad}/episode_000001.h5", "r+b") as fh:
    fh.truncate(os.path.getsize(f"{bad}/episode_000001.h5") // 3)
p = run("export", "--to", "dp3-zarr", bad, f"{tmp}/bad.zarr", ok=False)
check(p.returncode != 0 and "episode_000001.h5" in p.stderr, "corrupt input message: " + p.stderr)
check(not os.path.exists(f"{tmp}/bad.zarr") and not os.path.exists(f"{tmp}/bad.zarr.partial"), "partial output left")
p = run("export", "--to", "dp3-zarr", bad, f"{tmp}/skip.zarr", "--skip-invalid")
check("skipped" in p.stderr and zarr.open(f"{tmp}/skip.zarr", "r")["meta/episode_ends"].shape == (2,), "--skip-invalid")
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/x.zarr", "--state", "qpos,bogus", ok=False)
check(p.returncode != 0 and "unknown part 'bogus'" in p.stderr, "bad --state")

# A trailing slash names the same output; an output that would replace an input is refused.
run("export", "--to", "act-hdf5", src, f"{tmp}/act_slash/")
check(os.path.exists(f"{tmp}/act_slash/episode_0.hdf5") and not os.path.exists(f"{tmp}/act_slash.partial"), "trailing slash")
p = run("export", "--to", "act-hdf5", src, src, "--force", ok=False)
check(p.returncode != 0 and "would replace or contain the input" in p.stderr and os.path.exists(files[0]),
      "output == input: " + p.stderr)

# Import from xr_teleoperate: a data.json as its episode writer makes it (60 Hz, G1 + Dex3-1).
xr = f"{tmp}/xr/episode_0001"
os.makedirs(xr)
limbs = ("left_arm", "right_arm", "left_ee", "right_ee")
S = eps[0]["observations/qpos"][:, 15:43]; A = eps[0]["action"]  # poses within the G1's limits
n = len(S)
doc = {"info": {"version": "1.0.0", "date": "2025-07-18", "author": "unitree",
                "image": {"width": 640, "height": 480, "fps": 60.0}, "sim_state": ""},
       "text": {"goal": "pick up the cup", "desc": "", "steps": ""},
       "data": [{"idx": i, "colors": {}, "depths": {},
                 "states": {l: {"qpos": S[i, 7 * k:7 * k + 7].tolist(), "qvel": [], "torque": []} for k, l in enumerate(limbs)}
                 | {"body": {"qpos": []}},
                 "actions": {l: {"qpos": A[i, 7 * k:7 * k + 7].tolist(), "qvel": [], "torque": []} for k, l in enumerate(limbs)}
                 | {"body": {"qpos": []}},
                 "tactiles": None, "audios": None, "sim_state": None} for i in range(n)]}
json.dump(doc, open(f"{xr}/data.json", "w"), indent=4)
imp = f"{tmp}/imported"
p = run("import", "--from", "xr-teleoperate", xr, "--out", imp)
path = p.stdout.strip()
with h5py.File(path, "r") as f:
    q, a, t = f["observations/qpos"][...], f["action"][...], f["observations/t_ns"][...]
    check(q.shape == (n, 43) and np.allclose(q[:, 15:43], S, atol=0, rtol=0), "imported qpos")
    check(np.array_equal(a, A), "imported action")
    check(np.all(q[:, :15] == 0), "legs are zero")
    check(abs(np.median(np.diff(t)) - 1e9 / 60) < 1, "60 Hz frame times")
    check(f.attrs["imported_from"] == "xr_teleoperate" and "point_cloud" in f.attrs["missing"], "missing marked")
    check(f.attrs["task"] == "pick up the cup", "task from text.goal")
p = run("validate", path, ok=False)
check(p.returncode in (0, 1), "imported episode has validation errors: " + p.stdout)
bad = f"{tmp}/xr/bad"
os.makedirs(bad)
doc["data"][5]["states"]["right_ee"]["qpos"] = [0.0] * 6
json.dump(doc, open(f"{bad}/data.json", "w"))
p = run("import", "--from", "xr-teleoperate", bad, "--out", f"{tmp}/imported_bad", ok=False)
check(p.returncode != 0 and "data[5].states.right_ee.qpos: expected 7 numbers" in p.stderr, "bad import: " + p.stderr)

# --min-weight: each episode's leading and trailing frames sent below the weight are left out, in
# every format, with the frames between them unchanged; one below it in the middle stays.
wsrc = f"{tmp}/wsrc"
run("demo", "--synthetic", "--out", wsrc, "--duration", "3", "--seed", "4")
with h5py.File(f"{wsrc}/episode_000000.h5", "r+") as f:
    src0 = {k: f[k][...] for k in ("observations/point_cloud", "observations/qpos", "action")}
    m = len(f["action"])
    w = np.ones(m)
    w[:4] = np.linspace(0.1, 0.9, 4)   # ramp in
    w[-3:] = [0.7, 0.3, 0.0]           # hand back
    w[10] = 0.5                        # a dip in the middle: kept
    f["action_weight"][...] = w
keep = slice(4, m - 3)
for fmt, path in (("dp3-zarr", f"{tmp}/w.zarr"), ("act-hdf5", f"{tmp}/w_act"), ("robomimic", f"{tmp}/w.hdf5")):
    p = run("export", "--to", fmt, wsrc, path, "--min-weight", "1")
    check("left out 7 ramp frames" in p.stderr and "kept 1 below it" in p.stderr, f"{fmt} --min-weight summary: {p.stderr}")
    if fmt == "dp3-zarr":
        zw = zarr.open(path, "r")
        check(zw["meta/episode_ends"][:].tolist() == [m - 7], f"--min-weight dp3 ends {zw['meta/episode_ends'][:]}")
        check(np.array_equal(zw["data/point_cloud"][:], src0["observations/point_cloud"][keep]), "--min-weight dp3 clouds")
        check(np.array_equal(zw["data/action"][:], src0["action"][keep].astype(np.float32)), "--min-weight dp3 action")
    elif fmt == "act-hdf5":
        with h5py.File(f"{path}/episode_0.hdf5", "r") as a:
            check(np.array_equal(a["action"][:], src0["action"][keep].astype(np.float32)), "--min-weight act action")
            check(np.array_equal(a["observations/point_cloud"][:], src0["observations/point_cloud"][keep]),
                  "--min-weight act clouds")
            check(np.array_equal(a["observations/qpos"][:], src0["observations/qpos"][keep].astype(np.float32)),
                  "--min-weight act qpos")
    else:
        with h5py.File(path, "r") as r:
            d = r["data/demo_0"]
            check(d.attrs["num_samples"] == m - 7 and np.array_equal(d["actions"][:], src0["action"][keep]),
                  "--min-weight robomimic")
# A file from before the weight was kept: refused with --min-weight, named.
with h5py.File(f"{wsrc}/episode_000000.h5", "r+") as f:
    del f["action_weight"]
p = run("export", "--to", "dp3-zarr", wsrc, f"{tmp}/w2.zarr", "--min-weight", "1", ok=False)
check(p.returncode != 0 and "has no /action_weight" in p.stderr, f"--min-weight without weights: {p.stderr}")

# A joint-state silence of 1 s (the robot or simulator fell silent): the frames in it have no
# measured joints; every format leaves them out, exports the runs around them as sequences of
# their own, and says so. The rule (docs/format.md) judged here from the raw times.
gsrc = f"{tmp}/gsrc"
run("demo", "--synthetic", "--out", gsrc, "--duration", "3", "--seed", "5")
with h5py.File(f"{gsrc}/episode_000000.h5", "r+") as f:
    pt = f["raw/proprio/t_ns"][...]
    cut = np.searchsorted(pt, pt[0] + 1_000_000_000)
    pt[cut:] += 1_000_000_000
    f["raw/proprio/t_ns"][...] = pt
    ft = f["observations/t_ns"][...]
    g0 = {k: f[k][...] for k in ("observations/point_cloud", "observations/qpos", "action")}
bound = 100_000_000
hi = np.searchsorted(pt, ft, side="right")
measured = np.array([(h == 0 and pt[0] - t <= bound) or (h == len(pt) and t - pt[-1] <= bound) or
                     (0 < h < len(pt) and (pt[h] - pt[h - 1] <= bound or pt[h - 1] == t))
                     for h, t in zip(hi, ft)])
runs, k = [], 0
while k < len(ft):
    if measured[k]:
        j = k
        while j < len(ft) and measured[j]:
            j += 1
        runs.append((k, j))
        k = j
    else:
        k += 1
check(len(runs) == 2 and (~measured).sum() >= 8, f"silence test set-up: runs {runs}, {(~measured).sum()} unmeasured")
left = int((~measured).sum())
for fmt, path in (("dp3-zarr", f"{tmp}/gap.zarr"), ("act-hdf5", f"{tmp}/gap_act"), ("robomimic", f"{tmp}/gap.hdf5")):
    p = run("export", "--to", fmt, gsrc, path)
    check(f"{left} of {len(ft)} frames lie in a joint-state silence over 100 ms" in p.stderr and
          "2 sequences exported" in p.stderr, f"{fmt} silence summary: {p.stderr}")
    if fmt == "dp3-zarr":
        zg = zarr.open(path, "r")
        check(zg["meta/episode_ends"][:].tolist() == np.cumsum([b - a for a, b in runs]).tolist(),
              f"silence dp3 ends {zg['meta/episode_ends'][:]}")
        check(np.array_equal(zg["data/point_cloud"][:], g0["observations/point_cloud"][measured]), "silence dp3 clouds")
        check(np.array_equal(zg["data/state"][:], g0["observations/qpos"][measured].astype(np.float32)), "silence dp3 state")
    elif fmt == "act-hdf5":
        for i, (a, b) in enumerate(runs):
            with h5py.File(f"{path}/episode_{i}.hdf5", "r") as e:
                check(np.array_equal(e["action"][:], g0["action"][a:b].astype(np.float32)) and e.attrs["source_first_frame"] == a,
                      f"silence act sequence {i}")
    else:
        with h5py.File(path, "r") as r:
            d0, d1 = r["data/demo_0"], r["data/demo_1"]
            check(d0.attrs["num_samples"] == runs[0][1] - runs[0][0] and np.array_equal(d1["actions"][:], g0["action"][runs[1][0]:runs[1][1]]),
                  "silence robomimic demos")
            check(d0["rewards"][-1] == 0 and d0["dones"][-1] == 1, "silence robomimic: the first sequence does not end in success")

# ---- What each trainer's own loader expects (read off their sources; docs/converters.md) ----
here = os.path.dirname(os.path.abspath(__file__))
repo = os.path.dirname(os.path.dirname(here))
f32 = [0, 2]  # the float32 source episodes (1 is scale-offset)

# dp3-zarr: the stored chunks are copied byte for byte when every episode allows it.
cz = f"{tmp}/copy.zarr"
p = run("export", "--to", "dp3-zarr", src, cz, "--episodes", "0,2")
check("point clouds copied as stored" in p.stderr, f"copy path not said: {p.stderr}")
zc = zarr.open(cz, "r")
pcc = zc["data/point_cloud"]
check(pcc.chunks == (1, 4096, 3) and pcc.compressor.codec_id == "zstd" and
      [c.codec_id for c in pcc.filters] == ["shuffle"], f"copied array codecs {pcc.compressor} {pcc.filters}")
from numcodecs import Shuffle, Zstd  # noqa: E402
zarr.open(f"{tmp}/ref_sz.zarr", mode="w", shape=pcc.shape, chunks=(1, 4096, 3), dtype="float32",
          compressor=Zstd(level=3), filters=[Shuffle(elementsize=4)])
check(open(f"{cz}/data/point_cloud/.zarray").read() == open(f"{tmp}/ref_sz.zarr/.zarray").read(),
      ".zarray of the copied array differs from zarr-python's")
check(np.array_equal(pcc[:], np.concatenate([eps[i]["observations/point_cloud"] for i in f32])),
      "copied point clouds differ from the source")
row = 0
for i in f32:
    with h5py.File(files[i], "r") as f:
        d = f["observations/point_cloud"]
        for k in range(d.shape[0]):
            mask, raw = d.id.read_direct_chunk((k, 0, 0))
            if open(f"{cz}/data/point_cloud/{row}.0.0", "rb").read() != raw:
                failures.append(f"chunk {row} is not the stored bytes of {files[i]} frame {k}")
                break
            row += 1
# iDP3's ReplayBuffer (numpy backend): zarr.open, then meta[key][:] and data[key][:].
rb = {k: zc["data"][k][:] for k in ("state", "action", "point_cloud")}
check(all(v.shape[0] == zc["meta/episode_ends"][-1] for v in rb.values()), "ReplayBuffer: rows != episode_ends[-1]")
# The mixed source (a scale-offset episode) falls back, and says why; copy cannot be forced.
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/fb.zarr")
check("decoded and recompressed" in p.stderr and "scale-offset" in p.stderr, f"fallback not said: {p.stderr}")
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/cp.zarr", "--point-chunks", "copy", ok=False)
check(p.returncode != 0 and "episode_000001.h5" in p.stderr, f"--point-chunks copy on a mm source: {p.stderr}")

# DP3 (RealDexDataset / AdroitDataset read data/img) with the ego-depth stand-in and 1024 points.
dz = f"{tmp}/dp3_img.zarr"
run("export", "--to", "dp3-zarr", src, dz, "--points", "1024", "--image", "ego-depth")
zd = zarr.open(dz, "r")
img = zd["data/img"][:]
check(img.dtype == np.uint8 and img.shape == (len(zd["data/action"]), 84, 84, 3), f"data/img {img.dtype} {img.shape}")
check(zd["data/img"].compressor.cname == "zstd", "data/img Blosc zstd as DP3's convert script")


def ego_depth(xyz, size=84, r=1.3):  # independent of cloud_image.cpp: the documented projection
    out = np.zeros((size, size), np.uint8)
    fwd, left, up = xyz[:, 0].astype(np.float64), -xyz[:, 1].astype(np.float64), -xyz[:, 2].astype(np.float64)
    dist = np.sqrt(fwd ** 2 + left ** 2 + up ** 2)
    ok = (dist <= r) & (fwd > 1e-3)
    f = size / 2 / np.tan(np.radians(60))
    u = np.floor(size / 2 - f * left[ok] / fwd[ok]).astype(int)
    v = np.floor(size / 2 - f * up[ok] / fwd[ok]).astype(int)
    g = (1 + np.round(254 * np.clip(1 - dist[ok] / r, 0, 1))).astype(np.uint8)
    inside = (u >= 0) & (u < size) & (v >= 0) & (v < size)
    for a, b, c in zip(v[inside], u[inside], g[inside]):
        out[a, b] = max(out[a, b], c)
    return out


mine = ego_depth(eps[0]["observations/point_cloud"][3, :1024])
check((img[3, :, :, 0] == mine).mean() > 0.99 and (mine > 0).sum() > 50,
      f"ego-depth image differs from the documented projection: {(img[3, :, :, 0] == mine).mean():.3f} equal")
check(np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 0], img[..., 2]), "grey in R = G = B")

# The shipped trainer configs match what the export writes.
import yaml  # noqa: E402
cfg_dir = f"{repo}/converters/trainer_configs"
idp3 = yaml.safe_load(open(f"{cfg_dir}/idp3_omnidp_g1-3d.yaml"))["shape_meta"]
check(idp3["obs"]["point_cloud"]["shape"] == list(rb["point_cloud"].shape[1:]) and
      idp3["obs"]["agent_pos"]["shape"] == [rb["state"].shape[1]] and idp3["action"]["shape"] == [rb["action"].shape[1]],
      f"iDP3 config {idp3} vs export {[v.shape for v in rb.values()]}")
dp3 = yaml.safe_load(open(f"{cfg_dir}/dp3_omnidp_g1.yaml"))
check(dp3["shape_meta"]["obs"]["point_cloud"]["shape"] == list(zd["data/point_cloud"].shape[1:]) and
      dp3["shape_meta"]["obs"]["agent_pos"]["shape"] == [zd["data/state"].shape[1]] and
      dp3["shape_meta"]["action"]["shape"] == [zd["data/action"].shape[1]] and
      dp3["dataset"]["_target_"].endswith("RealDexDataset"), f"DP3 config {dp3['shape_meta']}")

# ACT (14-D model): --state arms --action arms, qvel always, a camera, one length for all.
act2 = f"{tmp}/act14"
T = max(len(e["action"]) for e in eps) + 5
p = run("export", "--to", "act-hdf5", src, act2, "--state", "arms", "--action", "arms", "--image", "ego-depth",
        "--pad-to", str(T))
check(f"--pad-to {T}: {sum(T - len(e['action']) for e in eps)} frames padded" in p.stderr, f"pad summary: {p.stderr}")
for i, e in enumerate(eps):
    with h5py.File(f"{act2}/episode_{i}.hdf5", "r") as f:
        n = len(e["action"])
        q, v, a = f["observations/qpos"][...], f["observations/qvel"][...], f["action"][...]
        check(q.shape == (T, 14) and v.shape == (T, 14) and a.shape == (T, 14), f"act14 {i} shapes {q.shape} {v.shape} {a.shape}")
        check(all(x.dtype == np.float32 for x in (q, v, a)), f"act14 {i} dtypes")
        check(np.array_equal(q[:n], e["observations/qpos"][:, 15:29].astype(np.float32)), f"act14 {i} qpos arms")
        check(np.array_equal(q[n:], np.repeat(q[n - 1:n], T - n, 0)) and np.array_equal(a[n:], np.repeat(a[n - 1:n], T - n, 0)),
              f"act14 {i} padding repeats the last frame")
        pad = f["observations/is_pad"][...]
        check(pad[:n].sum() == 0 and pad[n:].all() and f.attrs["num_recorded_frames"] == n, f"act14 {i} is_pad")
        with h5py.File(files[i], "r") as s_:
            dq, pt, ft = s_["raw/proprio/dq"][...], s_["raw/proprio/t_ns"][...], s_["observations/t_ns"][...]
        ref = np.stack([np.interp(ft.astype(np.float64), pt.astype(np.float64), dq[:, j]) for j in range(15, 29)], 1)
        check(np.allclose(v[:n], ref, atol=1e-5), f"act14 {i} qvel is not raw dq at frame time: {np.abs(v[:n] - ref).max()}")
        im = f["observations/images/lidar_ego_depth"]
        check(im.dtype == np.uint8 and im.shape == (T, 84, 84, 3) and im.chunks == (1, 84, 84, 3), f"act14 {i} image {im.shape}")
        check(isinstance(f.attrs["sim"], np.bool_), "act sim attr")
# ACT's get_norm_stats stacks whole episodes: equal shapes, as torch.stack needs.
shapes = {h5py.File(f"{act2}/episode_{i}.hdf5", "r")["action"].shape for i in range(len(eps))}
check(len(shapes) == 1, f"--pad-to lengths {shapes}")
p = run("export", "--to", "act-hdf5", src, f"{tmp}/act_cut", "--pad-to", "10")
check(f"{sum(len(e['action']) - 10 for e in eps)} cut" in p.stderr, f"cut summary: {p.stderr}")
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/isz.zarr", "--image-size", "64", ok=False)
check(p.returncode != 0 and "--image-size needs --image" in p.stderr, "--image-size alone")
p = run("export", "--to", "dp3-zarr", src, f"{tmp}/pad.zarr", "--pad-to", "10", ok=False)
check(p.returncode != 0 and "--pad-to is for --to act-hdf5" in p.stderr, "--pad-to on dp3")

# robomimic: normalised actions, next_obs, train/valid masks (get_dataset_info.py, SequenceDataset).
import xml.etree.ElementTree as ET  # noqa: E402
urdf = ET.parse(f"{repo}/robot/urdf/g1_29dof_dex3.urdf").getroot()
limits = [(float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
          for j in urdf.iter("joint") if j.get("type") in ("revolute", "prismatic")]
rm2 = f"{tmp}/rm_norm.hdf5"
p = run("export", "--to", "robomimic", src, rm2, "--normalize-actions", "--val-fraction", "0.34", "--image", "top")
with h5py.File(rm2, "r") as f:
    names = sorted(f["data"].keys(), key=lambda x: int(x[5:]))
    train = [x.decode("utf-8") for x in np.array(f["mask/train"])]
    valid = [x.decode("utf-8") for x in np.array(f["mask/valid"][:])]
    check(f["mask/train"].dtype.kind == "S", f"mask dtype {f['mask/train'].dtype}")
    check(sorted(train + valid) == sorted(names) and not set(train) & set(valid) and len(valid) == int(0.34 * len(names)),
          f"masks train {train} valid {valid}")
    scale, offset = f["data"].attrs["action_scale"], f["data"].attrs["action_offset"]
    lo, hi = np.array([l for l, _ in limits[15:43]]), np.array([u for _, u in limits[15:43]])
    check(np.allclose(scale, (hi - lo) / 2) and np.allclose(offset, (hi + lo) / 2), "scale/offset from the URDF limits")
    amin = min(f[f"data/{n}/actions"][...].min() for n in names)
    amax = max(f[f"data/{n}/actions"][...].max() for n in names)
    check(amin >= -1 and amax <= 1, f"get_dataset_info.py would refuse bounds [{amin}, {amax}]")
    for i, n in enumerate(names):
        g = f[f"data/{n}"]
        check(np.allclose(g["actions"][...] * scale + offset, eps[i]["action"], atol=1e-12), f"{n}: normalisation does not undo")
        check(set(g["next_obs"].keys()) == set(g["obs"].keys()), f"{n} next_obs keys {list(g['next_obs'])}")
        for k in g["obs"].keys():
            o, nx = g[f"obs/{k}"][...], g[f"next_obs/{k}"][...]
            check(o.shape == nx.shape and np.array_equal(nx[:-1], o[1:]) and np.array_equal(nx[-1], o[-1]),
                  f"{n} next_obs/{k} is not obs/{k} one step on")
        check(g["obs/lidar_top"].dtype == np.uint8 and g["obs/lidar_top"].shape[1:] == (84, 84, 3), f"{n} image")
check("0 values beyond the limits clipped" in p.stderr, f"clip summary: {p.stderr}")

# Imports (no clouds, 60 Hz) beside LiDAR episodes: refused, named; --allow-mixed warns.
p = run("export", "--to", "dp3-zarr", src, imp, f"{tmp}/mixed.zarr", ok=False)
check(p.returncode != 0 and "has no point clouds" in p.stderr and "--allow-mixed" in p.stderr, f"mixed: {p.stderr}")
p = run("export", "--to", "act-hdf5", src, imp, f"{tmp}/mixed_act", "--allow-mixed")
check("warning" in p.stderr and "has no point clouds" in p.stderr, f"--allow-mixed warning: {p.stderr}")
p = run("export", "--to", "act-hdf5", imp, f"{tmp}/imp_act")
check("no episode has point clouds" in p.stderr, f"imports only: {p.stderr}")

# xr_teleoperate's fps: data.json's own rate wins over --fps (warned); without one --fps is needed.
def imported_rate(d):
    with h5py.File(d, "r") as f:
        return 1e9 / np.median(np.diff(f["observations/t_ns"][...]))
p = run("import", "--from", "xr-teleoperate", xr, "--out", f"{tmp}/imp_fps", "--fps", "30")
check(abs(imported_rate(p.stdout.strip()) - 60) < 0.01 and "--fps 30 ignored" in p.stderr, f"--fps over data.json: {p.stderr}")
nofps = f"{tmp}/xr/nofps"
os.makedirs(nofps)
del doc["info"]["image"]["fps"]
doc["data"][5]["states"]["right_ee"]["qpos"] = S[5, 21:28].tolist()
json.dump(doc, open(f"{nofps}/data.json", "w"))
p = run("import", "--from", "xr-teleoperate", nofps, "--out", f"{tmp}/imp_nofps", ok=False)
check(p.returncode != 0 and "info.image.fps is missing" in p.stderr and "--fps" in p.stderr, f"no fps: {p.stderr}")
p = run("import", "--from", "xr-teleoperate", nofps, "--out", f"{tmp}/imp_nofps", "--fps", "50")
check(abs(imported_rate(p.stdout.strip()) - 50) < 0.01, "--fps where data.json has none")

shutil.rmtree(tmp)
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("export: all checks passed")

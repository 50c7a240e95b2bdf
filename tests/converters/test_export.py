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
check("episode_000000.h5" in p.stderr and "loco_velocity" in p.stderr, f"NaN loco height refusal: {p.stderr}")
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
        check(np.array_equal(f["observations/qpos"][...], e["observations/qpos"]), f"act {i} qpos")
        check(np.array_equal(f["action"][...], e["action"]), f"act {i} action")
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
            check(np.array_equal(a["action"][:], src0["action"][keep]), "--min-weight act action")
            check(np.array_equal(a["observations/point_cloud"][:], src0["observations/point_cloud"][keep]),
                  "--min-weight act clouds")
            check(np.array_equal(a["observations/qpos"][:], src0["observations/qpos"][keep]), "--min-weight act qpos")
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
                check(np.array_equal(e["action"][:], g0["action"][a:b]) and e.attrs["source_first_frame"] == a,
                      f"silence act sequence {i}")
    else:
        with h5py.File(path, "r") as r:
            d0, d1 = r["data/demo_0"], r["data/demo_1"]
            check(d0.attrs["num_samples"] == runs[0][1] - runs[0][0] and np.array_equal(d1["actions"][:], g0["action"][runs[1][0]:runs[1][1]]),
                  "silence robomimic demos")
            check(d0["rewards"][-1] == 0 and d0["dones"][-1] == 1, "silence robomimic: the first sequence does not end in success")

shutil.rmtree(tmp)
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("export: all checks passed")

"""pack.py and train.py's .npz input: a dp3-zarr export of a simulated (Livox, whole mm) episode
packs as int16 mm and reads back exactly the export's float32 points; a synthetic one (not
whole mm) packs as float32; training on the .npz gives the same weights, bit for bit, as on the
export; --max-minutes stops and still writes the weights; bad inputs fail with one clear line.

usage: /usr/bin/python3 test_pack.py OMNIDP INFERENCE_PYTHON_DIR HDF5_PLUGIN_DIR
"""
import os, random, shutil, subprocess, sys, tempfile

import h5py
import numpy as np
import zarr

omnidp, pydir, plugins = sys.argv[1:4]
os.environ["HDF5_PLUGIN_PATH"] = plugins
sys.path.insert(0, pydir)
import train  # noqa: E402  (load_data)

py = "/usr/bin/python3"
pack, trainer = os.path.join(pydir, "pack.py"), os.path.join(pydir, "train.py")


def run(*args, ok=True):
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    if ok and p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(map(str, args))} exited {p.returncode}:\n{p.stdout}{p.stderr}")
    if not ok and p.returncode == 0:
        sys.exit(f"FAIL: {' '.join(map(str, args))} succeeded")
    return p


def weights(path):
    with h5py.File(path, "r") as f:
        out = {}
        f.visititems(lambda k, v: out.__setitem__(k, v[...]) if isinstance(v, h5py.Dataset) else None)
        return out, f.attrs["config"]


with tempfile.TemporaryDirectory() as tmp:
    domain = 180 + random.randrange(20)
    run(omnidp, "generate", "--task", "pick-place", "--episodes", "1", "--seed", "3", "--speed", "0",
        "--domain", domain, "--out", f"{tmp}/sim")
    run(omnidp, "demo", "--synthetic", "--out", f"{tmp}/syn", "--duration", "3")
    for name in ("sim", "syn"):
        run(omnidp, "export", "--to", "dp3-zarr", f"{tmp}/{name}", f"{tmp}/{name}.zarr", "--points", "256")
        out = run(py, pack, f"{tmp}/{name}.zarr", f"{tmp}/{name}.npz").stdout
        print(out.strip())
        want = "as int16 mm (exact)" if name == "sim" else "as float32 (not whole millimetres)"
        assert want in out, (name, out)
        pc, state, action, ends = train.load_data(f"{tmp}/{name}.npz")
        assert pc.dtype == (np.int16 if name == "sim" else np.float32), pc.dtype
        z = zarr.open(f"{tmp}/{name}.zarr", "r")
        ref = z["data/point_cloud"][:]
        got = pc.astype(np.float32) * np.float32(1e-3) if pc.dtype == np.int16 else pc
        assert got.dtype == ref.dtype and np.array_equal(got, ref), f"{name}: the points differ"
        for k, v in (("data/state", state), ("data/action", action), ("meta/episode_ends", ends)):
            assert np.array_equal(z[k][:], v), f"{name}: {k} differs"
    # The same training on either input: the same weights.
    for src in ("zarr", "npz"):
        run(py, trainer, f"{tmp}/sim.{src}", f"{tmp}/w_{src}.h5", "--steps", "3", "--batch", "4",
            "--points", "128", "--threads", "1")
    (wz, cz), (wn, cn) = weights(f"{tmp}/w_zarr.h5"), weights(f"{tmp}/w_npz.h5")
    assert cz == cn and wz.keys() == wn.keys() and len(wz) > 10
    assert all(np.array_equal(wz[k], wn[k]) for k in wz), "training on the .npz differs from the export"
    # A time budget far shorter than the steps: stopped, said so, the weights written.
    p = run(py, trainer, f"{tmp}/sim.npz", f"{tmp}/w_budget.h5", "--steps", "100000", "--batch", "4",
            "--points", "128", "--threads", "1", "--max-minutes", "0.002", "--log-every", "1000")
    assert "stopped by --max-minutes 0.002 after step " in p.stdout, p.stdout
    assert "wrote " in p.stdout and os.path.exists(f"{tmp}/w_budget.h5"), p.stdout
    run(omnidp, "infer", f"{tmp}/sim/episode_000000.h5", "--weights", f"{tmp}/w_budget.h5", "--every", "20")
    # Bad inputs: one line naming the file.
    shutil.copy(f"{tmp}/syn/episode_000000.h5", f"{tmp}/episode.npz")  # an HDF5 file, not a zip
    np.savez(f"{tmp}/other.npz", x=np.zeros(3))  # a zip without the arrays
    with open(f"{tmp}/sim.npz", "rb") as f, open(f"{tmp}/cut.npz", "wb") as g:
        g.write(f.read()[: os.path.getsize(f"{tmp}/sim.npz") // 2])  # half a copy
    for bad in ("episode.npz", "other.npz", "cut.npz"):
        p = run(py, trainer, f"{tmp}/{bad}", f"{tmp}/x.h5", ok=False)
        assert f"{bad}: not a file pack.py wrote" in p.stderr and len(p.stderr.splitlines()) == 1, p.stderr
    # A Python without zarr (the GPU machine's): a .zarr is refused with one line naming pack.py.
    no_zarr = ("import runpy, sys; sys.modules['zarr'] = None; sys.argv = sys.argv[1:]; "
               "runpy.run_path(sys.argv[0], run_name='__main__')")
    p = run(py, "-c", no_zarr, trainer, f"{tmp}/sim.zarr", f"{tmp}/x.h5", ok=False)
    assert "sim.zarr: reading a dp3-zarr export needs zarr (python3-zarr)" in p.stderr, p.stderr
    assert "pack.py" in p.stderr and len(p.stderr.splitlines()) == 1, p.stderr
    p = run(py, "-c", no_zarr, pack, f"{tmp}/sim.zarr", f"{tmp}/out.npz", ok=False)
    assert p.stderr.startswith("pack.py: ") and "needs zarr" in p.stderr, p.stderr
    assert len(p.stderr.splitlines()) == 1, p.stderr
    p = run(py, trainer, f"{tmp}/missing.npz", f"{tmp}/x.h5", ok=False)
    assert p.stderr.strip().endswith("missing.npz: no such file or directory"), p.stderr
    p = run(py, pack, f"{tmp}/sim.zarr", f"{tmp}/out.zip", ok=False)
    assert "out.zip: the output must end in .npz" in p.stderr, p.stderr
    p = run(py, pack, f"{tmp}/sim.zarr", f"{tmp}/out.npz", "--points", "5000", ok=False)
    assert "--points 5000: the export has 256 points per frame" in p.stderr, p.stderr
print("pack: all checks passed")

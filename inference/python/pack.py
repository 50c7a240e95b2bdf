"""Packs a dp3-zarr export into one numpy file (.npz) for train.py on a machine without zarr.

The file holds the state, the action, the episode ends and the first P points of each frame;
train.py reads it with numpy alone (a GPU machine with pip's PyTorch and nothing else, say).

usage: /usr/bin/python3 pack.py DATA.zarr OUT.npz [--points P]

The points are stored as whole millimetres (int16, as two byte planes: point_cloud_mm_bytes
[2, N, P, 3], low bytes first) when that gives back every value exactly, as float32
(point_cloud) otherwise. A Livox MID-360 reports millimetres (its Cartesian packets carry int32 mm),
so an export of its frames packs losslessly at half the size: train.py then computes the same
float32 values the export holds (mm as float32 times 1e-3f, as the packet decoder does).
The file is compressed (zip, deflate); nothing in it is rounded unless the output says so.
"""
import argparse, os, sys, time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_data  # noqa: E402


def fail(msg):
    sys.exit(f"pack.py: {msg}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", help="dp3-zarr export (omnidp export --to dp3-zarr)")
    ap.add_argument("out", help="numpy file to write (.npz)")
    ap.add_argument("--points", type=int, default=None,
                    help="points per frame to keep, the first P (default: all the export has)")
    a = ap.parse_args()
    if not a.out.endswith(".npz"):
        fail(f"{a.out}: the output must end in .npz")
    if not os.path.exists(a.data):
        fail(f"{a.data}: no such file or directory")
    try:
        pc, state, action, ends = export_data.read_zarr(a.data)
    except export_data.ExportError as e:
        fail(e)
    points = pc.shape[1] if a.points is None else a.points
    if points < 1 or points > pc.shape[1]:
        fail(f"--points {points}: the export has {pc.shape[1]} points per frame")
    t0 = time.monotonic()
    xyz = pc[:, :points].astype(np.float32)
    mm = export_data.to_mm(xyz)
    exact = mm is not None
    arrays = {"state": state, "action": action, "episode_ends": ends,
              "source": np.array(os.path.abspath(a.data))}
    if exact:
        arrays[export_data.MM_PLANES] = export_data.to_mm_planes(mm)
    else:
        arrays["point_cloud"] = xyz
    tmp = a.out + ".tmp.npz"
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, a.out)  # never half a file under the name
    size = os.path.getsize(a.out)
    print(f"wrote {a.out}: {len(ends)} episodes, {len(state)} frames, {points} points per frame "
          f"as {'int16 mm (exact)' if exact else 'float32 (not whole millimetres)'}; "
          f"{size / 2**20:.1f} MiB ({xyz.nbytes / 2**20:.0f} MiB of float32 points) "
          f"in {time.monotonic() - t0:.1f} s")


if __name__ == "__main__":
    main()

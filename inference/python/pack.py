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


MM = np.float32(1e-3)  # the Livox decoder's scale: float(int32 mm) * 1e-3f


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
    import zarr  # here, not where the file is read
    try:
        z = zarr.open(a.data, "r")
        pc, state, action = z["data/point_cloud"], z["data/state"][:], z["data/action"][:]
        ends = z["meta/episode_ends"][:]
    except (KeyError, ValueError, OSError) as e:
        fail(f"{a.data}: not a dp3-zarr export ({e})")
    points = pc.shape[1] if a.points is None else a.points
    if points < 1 or points > pc.shape[1]:
        fail(f"--points {points}: the export has {pc.shape[1]} points per frame")
    t0 = time.monotonic()
    xyz = pc[:, :points].astype(np.float32)
    mm = np.rint(xyz / MM)
    exact = bool(np.all(np.abs(mm) <= np.iinfo(np.int16).max) and
                 np.array_equal(mm.astype(np.int16).astype(np.float32) * MM, xyz))
    arrays = {"state": state, "action": action, "episode_ends": ends,
              "source": np.array(os.path.abspath(a.data))}
    if exact:
        # Little-endian int16 as two byte planes, the low bytes then the high bytes: deflate
        # packs these about 30 % smaller than the int16 values side by side.
        arrays["point_cloud_mm_bytes"] = np.moveaxis(
            mm.astype("<i2").view(np.uint8).reshape(mm.shape + (2,)), -1, 0).copy()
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

"""Reads a dp3-zarr export (omnidp export --to dp3-zarr), or pack.py's .npz of one, with numpy
alone (and zarr for a .zarr). No torch: pack.py uses it where zarr is, train.py where it trains.

read(path) -> (point_cloud [N, P, 3], state [N, 43], action [N, A], episode_ends [E]).
point_cloud is the export's float32 metres in the LiDAR frame, lazily read from a .zarr (slice
it), or int16 whole millimetres from an .npz that pack.py packed so: metres(points) gives the
export's float32 values back, with the Livox packet decoder's arithmetic.
Every failure is an ExportError whose text names the file.
"""
import os, zipfile, zlib

import numpy as np

MM = np.float32(1e-3)  # the Livox decoder's scale: float(int32 mm) * 1e-3f
MM_PLANES = "point_cloud_mm_bytes"  # pack.py's int16 mm, as two byte planes [2, N, P, 3], low first


class ExportError(Exception):
    pass


def read(path):
    if not os.path.exists(path):
        raise ExportError(f"{path}: no such file or directory")
    return read_npz(path) if path.endswith(".npz") else read_zarr(path)


def read_zarr(path):
    try:
        import zarr
    except ImportError:
        raise ExportError(f"{path}: reading a dp3-zarr export needs zarr (python3-zarr), which this "
                          "Python lacks; pack.py, where zarr is, packs the export into an .npz that "
                          "needs only numpy") from None
    try:
        z = zarr.open(path, "r")
        return (z["data/point_cloud"], z["data/state"][:], z["data/action"][:],
                z["meta/episode_ends"][:])
    except (KeyError, ValueError, OSError) as e:
        raise ExportError(f"{path}: not a dp3-zarr export ({e})") from None


def read_npz(path):
    try:
        with np.load(path) as f:
            pc = from_mm_planes(f[MM_PLANES]) if MM_PLANES in f.files else f["point_cloud"]
            return pc, f["state"], f["action"], f["episode_ends"]
    except (KeyError, ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        # (a cut or damaged zip: BadZipFile, EOFError or zlib.error, as far as it got)
        raise ExportError(f"{path}: not a file pack.py wrote, or not all of one ({e})") from None


def to_mm(xyz):
    """int16 whole millimetres of float32 metres, or None where that would not give back every
    value exactly (not whole mm, or beyond int16's ±32.767 m)."""
    mm = np.rint(xyz / MM)
    if not np.all(np.abs(mm) <= np.iinfo(np.int16).max):
        return None
    mm = mm.astype(np.int16)
    return mm if np.array_equal(metres(mm), xyz) else None


def metres(points):
    """float32 metres of int16 mm (the export's values again); float32 points as they are."""
    return points.astype(np.float32) * MM if points.dtype == np.int16 else points


def to_mm_planes(mm):
    """Little-endian int16 as two byte planes, the low bytes then the high bytes: deflate packs
    these about 30 % smaller than the int16 values side by side."""
    return np.moveaxis(mm.astype("<i2").view(np.uint8).reshape(mm.shape + (2,)), -1, 0).copy()


def from_mm_planes(planes):
    return np.ascontiguousarray(np.moveaxis(planes, 0, -1)).view("<i2")[..., 0]

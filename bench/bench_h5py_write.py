"""Reference: the same 200 benchmark frames written with h5py (Debian's /usr/bin/python3).

usage: /usr/bin/python3 bench/bench_h5py_write.py FRAMES_F32 PLUGIN_DIR
FRAMES_F32 comes from `bench_dataset --frames-out FILE`. One 4096x3 float32 frame per chunk,
appended one frame at a time, as the recorder does.
"""
import os
import sys
import tempfile
import time

frames_file, plugin_dir = sys.argv[1], sys.argv[2]
os.environ["HDF5_PLUGIN_PATH"] = plugin_dir
import h5py  # noqa: E402
import numpy as np  # noqa: E402

frames = np.fromfile(frames_file, dtype=np.float32).reshape(-1, 4096, 3)
raw = frames.nbytes
codecs = {
    "none": {},
    "shuffle+deflate-4": {"shuffle": True, "compression": "gzip", "compression_opts": 4},
    "shuffle+zstd-3 (omnidp plugin)": {"shuffle": True, "compression": 32015,
                                       "compression_opts": (3,)},
}
with tempfile.TemporaryDirectory() as tmp:
    for name, kw in codecs.items():
        best = None
        for _ in range(3):
            path = os.path.join(tmp, "b.h5")
            t0 = time.perf_counter()
            with h5py.File(path, "w") as f:
                d = f.create_dataset("pc", shape=(0, 4096, 3), maxshape=(None, 4096, 3),
                                     chunks=(1, 4096, 3), dtype=np.float32, **kw)
                for k in range(len(frames)):
                    d.resize(k + 1, axis=0)
                    d[k] = frames[k]
                stored = d.id.get_storage_size()
            dt = time.perf_counter() - t0
            best = dt if best is None else min(best, dt)
        print(f"h5py {name:32s} {len(frames) / best:8.0f} frames/s  {raw / best / 1e6:7.1f} MB/s"
              f"  stored/raw {stored / raw:.3f}")

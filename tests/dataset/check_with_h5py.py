"""Independent peer: Debian's h5py reads a fixture episode through our zstd plugin.

usage: /usr/bin/python3 check_with_h5py.py EPISODE_FIXTURE_BIN PLUGIN_DIR
The expected values mirror tests/dataset/fixture_values.hpp.
"""
import os
import subprocess
import sys
import tempfile

fixture, plugin_dir = sys.argv[1], sys.argv[2]
os.environ["HDF5_PLUGIN_PATH"] = plugin_dir  # before h5py loads HDF5
import h5py  # noqa: E402
import numpy as np  # noqa: E402

START = 1_000_000_000_000_000_000
FRAMES = 12

with tempfile.TemporaryDirectory() as tmp:
    path = subprocess.run([fixture, "write", tmp, str(FRAMES)], check=True,
                          capture_output=True, text=True).stdout.strip()
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "omnidp.episode", f.attrs["format"]
        assert f.attrs["format_version"] == 1
        assert f.attrs["status"] == "complete"
        assert f.attrs["points_per_frame"] == 4096
        pc = f["observations/point_cloud"]
        assert pc.shape == (FRAMES, 4096, 3) and pc.dtype == np.float32, (pc.shape, pc.dtype)
        assert pc.chunks == (1, 4096, 3), pc.chunks
        assert "32015" in pc._filters and "shuffle" in pc._filters, pc._filters
        k = np.arange(FRAMES, dtype=np.int64)[:, None, None]
        i = np.arange(4096, dtype=np.int64)[None, :, None]
        c = np.arange(3, dtype=np.int64)[None, None, :]
        expected = (((k * 131 + i * 17 + c * 7) % 2001 - 1000) / 1000.0 * 0.7).astype(np.float32)
        np.testing.assert_array_equal(pc[:], expected)

        t = f["raw/proprio/t_ns"][:]
        n = len(t)
        assert n == FRAMES * 50, n
        np.testing.assert_array_equal(t, START + np.arange(n, dtype=np.int64) * 2_000_000)
        row = np.arange(n, dtype=np.int64)[:, None]
        joint = np.arange(43, dtype=np.int64)[None, :]
        q = ((row * 3 + joint * 11) % 1000) / 500.0 - 1.0
        np.testing.assert_array_equal(f["raw/proprio/q"][:], q)
        np.testing.assert_array_equal(f["raw/proprio/tau"][:], 3.0 * q)

        # Frame-aligned rows: frames fall exactly on proprio samples (50 ms + k * 100 ms).
        frame_t = f["observations/t_ns"][:]
        np.testing.assert_array_equal(frame_t, START + 50_000_000 + np.arange(FRAMES) * 100_000_000)
        qpos = f["observations/qpos"][:]
        np.testing.assert_array_equal(qpos, q[(frame_t - START) // 2_000_000])

        ct = f["raw/command/t_ns"][:]
        r = np.arange(len(ct), dtype=np.int64)[:, None]
        a = np.arange(28, dtype=np.int64)[None, :]
        target = ((r * 5 + a * 3) % 628) / 100.0 - 3.14
        np.testing.assert_array_equal(f["raw/command/q_target"][:], target)
        action = f["action"][:]
        for kk, tk in enumerate(frame_t):
            j = np.searchsorted(ct, tk, side="right") - 1
            want = qpos[kk, 15:] if j < 0 else target[j]
            np.testing.assert_array_equal(action[kk], want)
        names = [s.decode() if isinstance(s, bytes) else s for s in f["meta/joint_names"][:]]
        assert len(names) == 43 and names[15] == "left_shoulder_pitch_joint", names[:16]
        assert f["raw/teleop"].attrs["frame"] == "torso_link"

    # Without the plugin the point cloud must not decode: the plugin is what read it above.
    probe = ("import h5py,sys; f=h5py.File(sys.argv[1],'r'); "
             "f['observations/point_cloud'][0]")
    env = {k: v for k, v in os.environ.items() if k != "HDF5_PLUGIN_PATH"}
    env["HDF5_PLUGIN_PATH"] = tmp  # a directory without any filter plugin
    res = subprocess.run([sys.executable, "-c", probe, path], env=env, capture_output=True)
    assert res.returncode != 0, "point cloud decoded without the zstd plugin?"

print("h5py peer: all values equal what was written")

"""omnidp validate against broken copies of a good episode, made by an independent writer (h5py).

usage: test_validate.py OMNIDP HDF5_PLUGIN_DIR
"""
import json, os, shutil, subprocess, sys, tempfile

omnidp, plugins = sys.argv[1], sys.argv[2]
os.environ["HDF5_PLUGIN_PATH"] = plugins
import h5py, numpy as np  # noqa: E402

tmp = tempfile.mkdtemp()
failures = []


def run(*args):
    p = subprocess.run([omnidp, "validate", *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def rules_of(path):
    rc, out, err = run("--json", path)
    rep = json.loads(out)
    found = {f["rule"] for e in rep["episodes"] for f in e["findings"]} | {f["rule"] for f in rep["findings"]}
    return rc, found, rep


subprocess.run([omnidp, "demo", "--synthetic", "--out", f"{tmp}/good", "--duration", "3"],
               check=True, capture_output=True)
good = f"{tmp}/good/episode_000000.h5"
rc, found, _ = rules_of(good)
if rc != 0 or found:
    failures.append(f"good episode: rc {rc}, findings {found}")


def case(name, expected_rule, expected_rc, edit):
    d = f"{tmp}/{name}"
    os.makedirs(d)
    path = f"{d}/episode_000000.h5"
    shutil.copy(good, path)
    edit(path)
    rc, found, rep = rules_of(path)
    if expected_rule not in found or rc != expected_rc:
        failures.append(f"{name}: expected {expected_rule} (rc {expected_rc}), got rc {rc} {sorted(found)}")
    return rep


def h5edit(fn):
    def edit(path):
        with h5py.File(path, "r+") as f:
            fn(f)
    return edit


def set_item(ds, index, value):
    a = ds[...]
    a[index] = value
    ds[...] = a


case("nan", "values.finite", 2, h5edit(lambda f: set_item(f["observations/qpos"], (3, 5), np.nan)))
case("raw_nan", "values.finite", 2, h5edit(lambda f: set_item(f["raw/proprio/tau"], (7, 2), np.inf)))
case("point", "points.radius", 2, h5edit(lambda f: set_item(f["observations/point_cloud"], (2, 10), [2.0, 0, 0])))
case("action_limit", "action.limits", 2, h5edit(lambda f: set_item(f["action"], (4, 0), 5.0)))
rep = case("misaligned", "align.qpos", 2, h5edit(lambda f: set_item(f["observations/qpos"], (6, 20), f["observations/qpos"][6, 20] + 0.1)))
msgs = [x for e in rep["episodes"] for x in e["findings"] if x["rule"] == "align.qpos"]
if not msgs or msgs[0]["row"] != 6 or msgs[0]["where"] != "/observations/qpos":
    failures.append(f"align.qpos finding names the wrong row/dataset: {msgs}")
case("action_misaligned", "align.action", 2, h5edit(lambda f: set_item(f["loco_command"], (9, 0), 0.77)))


def gap(f):
    t = f["observations/t_ns"][...]
    t[10:] += 500_000_000
    f["observations/t_ns"][...] = t
case("frame_gap", "frames.gap", 2, h5edit(gap))  # alignment breaks too: rc 2


def frame_order(f):
    t = f["observations/t_ns"][...]
    t[5] = t[4]
    f["observations/t_ns"][...] = t
rep = case("frame_order", "contract", 2, h5edit(frame_order))  # the reader's contract check
if "t_ns" not in json.dumps(rep):
    failures.append("frame order finding does not name t_ns")


def raw_order(f):
    t = f["raw/command/t_ns"][...]
    t[5] = t[4] - 1
    f["raw/command/t_ns"][...] = t
case("raw_order", "time.order", 2, h5edit(raw_order))


def pgap(f):
    t = f["raw/proprio/t_ns"][...]
    t[100:] += 50_000_000
    f["raw/proprio/t_ns"][...] = t
case("proprio_gap", "proprio.gap", 2, h5edit(pgap))


# A joint-state silence of 1 s: frames in it have no measured joints. qpos recomputed here by the
# rule of docs/format.md (interpolated only between rows at most 100 ms apart), independently.
def silence(fill):
    def edit(f):
        pt = f["raw/proprio/t_ns"][...]
        cut = np.searchsorted(pt, pt[0] + 1_000_000_000)
        pt[cut:] += 1_000_000_000
        f["raw/proprio/t_ns"][...] = pt
        ft = f["observations/t_ns"][...]
        q_raw = f["raw/proprio/q"][...]
        q = np.stack([np.interp(ft, pt, q_raw[:, j]) for j in range(43)], axis=1)
        hi = np.searchsorted(pt, ft, side="right")
        unmeasured = (hi > 0) & (hi < len(pt)) & (pt[np.minimum(hi, len(pt) - 1)] - pt[np.maximum(hi - 1, 0)] > 100_000_000)
        assert unmeasured.sum() >= 8, unmeasured.sum()
        if fill == "nan":
            q[unmeasured] = np.nan
        elif fill == "made_up":
            q[unmeasured] = 0.0
        f["observations/qpos"][...] = q  # fill "old": interpolated across, as files before the rule
    return h5edit(edit)
for fill, rule, rc_expected, says in (("nan", "qpos.gap", 0, "qpos NaN, exporters leave them out"),
                                      ("old", "qpos.gap", 0, "written before this rule"),
                                      ("made_up", "align.qpos", 2, "qpos must be NaN")):
    rep = case(f"silence_{fill}", rule, rc_expected, silence(fill))
    msgs = [x["message"] for e in rep["episodes"] for x in e["findings"] if x["rule"] == rule]
    if not any(says in m for m in msgs):
        failures.append(f"silence_{fill}: no {rule} finding saying '{says}': {msgs}")
    if fill == "nan" and not any("joint-state silence of 10" in m for m in msgs):
        failures.append(f"silence_nan: the silence is not measured in the finding: {msgs}")


def names(f):
    n = f["meta/joint_names"][...]
    n[0], n[1] = n[1], n[0]
    f["meta/joint_names"][...] = n
case("names", "joints.names", 2, h5edit(names))


def ramp(f):  # the first 5 frames' actions sent while the arm_sdk weight ramped in
    w = f["action_weight"][...]
    w[:5] = np.linspace(0.2, 0.9, 5)
    w[5:] = 1.0
    f["action_weight"][...] = w
rep = case("ramp", "action.weight", 0, h5edit(ramp))
msgs = [x for e in rep["episodes"] for x in e["findings"] if x["rule"] == "action.weight"]
if len(msgs) != 1 or msgs[0]["row"] != 0 or "rows 0-4" not in msgs[0]["message"] or "at the start" not in msgs[0]["message"]:
    failures.append(f"action.weight finding: {msgs}")


def unlabel(f):
    f.attrs["success"] = np.int64(-1)
case("unlabelled", "label.missing", 0, h5edit(unlabel))


def drop_action(f):
    del f["action"]
rep = case("contract", "contract", 2, h5edit(drop_action))
if "/action" not in json.dumps(rep):
    failures.append("contract finding does not name /action")


def truncate(path):
    size = os.path.getsize(path)
    with open(path, "r+b") as fh:
        fh.truncate(size // 2)
case("truncated", "file.open", 2, truncate)


def garbage(path):
    with open(path, "wb") as fh:
        fh.write(b"not an episode\n" * 100)
case("garbage", "file.open", 2, garbage)

# --strict turns warnings into exit 1.
rc, _, _ = run("--strict", f"{tmp}/unlabelled/episode_000000.h5")
if rc != 1:
    failures.append(f"--strict with warnings: rc {rc}, expected 1")

# A directory: a corrupt episode does not stop the others; partials and indices are checked.
d = f"{tmp}/dir"
os.makedirs(d)
shutil.copy(good, f"{d}/episode_000000.h5")
shutil.copy(good, f"{d}/episode_000003.h5")           # its episode_index attribute says 0
shutil.copy(f"{tmp}/garbage/episode_000000.h5", f"{d}/episode_000004.h5")
shutil.copy(good, f"{d}/episode_000005.h5.partial")
shutil.copy(good, f"{d}/episode_000006.h5.compacting")  # an interrupted finalize's copy
rc, found, rep = rules_of(d)
for rule in ("index.duplicate", "index.missing", "dir.partial", "file.open"):
    if rule not in found:
        failures.append(f"directory: {rule} missing from {sorted(found)}")
if rc != 2 or len(rep["episodes"]) != 3:
    failures.append(f"directory: rc {rc}, {len(rep['episodes'])} episodes checked")
if sum(e["ok"] for e in rep["episodes"]) != 2:
    failures.append("directory: the two good episodes were not checked as ok")
rc, out, _ = run(d)
if "episode_000004.h5: INVALID" not in out or "missing: 1, 2" not in out:
    failures.append("human report: " + out)
if "episode_000006.h5.compacting" not in out or "interrupted recovery or finalize" not in out:
    failures.append("leftover .compacting not reported: " + out)

# Nonexistent path: one clear line, exit 2.
rc, out, _ = run(f"{tmp}/nope")
if rc != 2 or "no such file" not in out:
    failures.append(f"missing path: rc {rc}: {out}")

shutil.rmtree(tmp)
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("validate: all checks passed")

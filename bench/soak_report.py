"""The soak's report (bench/soak.sh): resources over time per process, per-episode streams
against their nominal rates, validation. Exit status 1 when something leaked or was lost."""
import csv, json, sys
from collections import defaultdict

samples_csv, info_json, validate_txt, teleop_err, clk = sys.argv[1:6]
clk = float(clk)
NOMINAL_HZ = {"proprio": 500.0, "frames": 10.0, "command": 100.0, "teleop": 100.0}

by_proc = defaultdict(list)
for r in csv.DictReader(open(samples_csv)):
    by_proc[r["process"]].append((int(r["t_s"]), int(r["rss_kb"]), int(r["fds"]), int(r["cpu_ticks"])))

failures = []
print("\n== resources (every minute; CPU: share of one core over the minute before)")
print(f"{'t [s]':>6} " + " ".join(f"{p + ' RSS MB':>14} {p + ' fds':>9} {p + ' CPU %':>11}" for p in by_proc))
procs = list(by_proc)
ts = [s[0] for s in by_proc[procs[0]]]
marks = [t for t in ts if t % 60 < (ts[1] - ts[0] if len(ts) > 1 else 60)] + [ts[-1]]
marks = sorted(set(marks))
for t in marks:
    cells = []
    for p in procs:
        rows = by_proc[p]
        cur = next(r for r in rows if r[0] == t)
        prev = [r for r in rows if r[0] <= t - 60] or [rows[0]]
        prev = prev[-1]
        cpu = 100 * (cur[3] - prev[3]) / clk / max(1, cur[0] - prev[0])
        cells.append(f"{cur[1] / 1024:14.1f} {cur[2]:9d} {cpu:11.1f}")
    print(f"{t:6d} " + " ".join(cells))

for p, rows in by_proc.items():
    total = rows[-1][0]
    warm = min(60, total // 4)  # start-up (libraries, DDS discovery, first episode's buffers)
    window = max(10, min(60, total // 4))
    early = sorted(r[1] for r in rows if warm <= r[0] < warm + window)
    late = sorted(r[1] for r in rows if r[0] >= total - window)
    if not early or not late:
        continue
    growth_mb = (late[len(late) // 2] - early[len(early) // 2]) / 1024
    # (soak.sh leaves the episode being written out of the count: it comes and goes.)
    fd_growth = max(r[2] for r in rows if r[0] >= total - window) - max(r[2] for r in rows if warm <= r[0] < warm + window)
    cpu = 100 * (rows[-1][3] - rows[0][3]) / clk / max(1, total - rows[0][0])
    print(f"{p}: RSS {early[len(early) // 2] / 1024:.1f} MB after {warm} s -> {late[len(late) // 2] / 1024:.1f} MB "
          f"at the end (growth {growth_mb:+.1f} MB), descriptors {min(r[2] for r in rows)}..{max(r[2] for r in rows)}, "
          f"CPU {cpu:.1f} % of one core on average")
    if growth_mb >= 5:
        failures.append(f"{p}: RSS grew {growth_mb:.1f} MB")
    if fd_growth > 0:
        failures.append(f"{p}: {fd_growth} more open descriptors at the end than after start-up")

episodes = json.load(open(info_json))
if isinstance(episodes, dict):
    episodes = episodes.get("episodes", [episodes])
print(f"\n== episodes ({len(episodes)} saved)")
print("(gaps: intervals over twice the median, as omnidp info counts them; lost samples show as rows below nominal)")
print(f"{'episode':>18} {'s':>6} " + " ".join(f"{k + ' rows/nominal':>24} {'gaps':>4} {'max gap ms':>10}" for k in NOMINAL_HZ))
for e in episodes:
    cells = []
    for k, hz in NOMINAL_HZ.items():
        s = e["streams"][k]
        nominal = round(s["duration_s"] * hz) + 1
        cells.append(f"{s['count']:>11d}/{nominal:<12d} {s['gaps']:4d} {1000 * s['max_gap_s']:10.1f}")
        # Lost samples, not scheduling jitter: fewer rows than the nominal rate gives (1 %), or
        # an interval of 100 ms (50 joint states, one LiDAR frame) or more.
        if k in ("proprio", "frames") and (s["count"] < 0.99 * nominal or s["max_gap_s"] >= 0.1 + 1 / hz):
            failures.append(f"{e['file']}: {k} has {s['count']} of {nominal} rows, longest interval {1000 * s['max_gap_s']:.0f} ms")
    print(f"{e['file'].split('/')[-1]:>18} {e['duration_s']:6.1f} " + " ".join(cells))
saved = [l for l in open(teleop_err) if "episode saved" in l]
dropped = [l for l in saved if " 0 dropped" not in l]
print(f"\nrecorder: {len(saved)} episodes saved; {len(dropped)} with dropped samples")
for l in dropped:
    failures.append("dropped samples: " + l.strip())
report = open(validate_txt).read().strip().splitlines()
print("validate: " + (report[-1] if report else "(no output)"))
if not report or " 0 errors" not in report[-1]:
    failures.append("validation: " + (report[-1] if report else "no output"))
if not episodes:
    failures.append("no episode saved")
if failures:
    print("\nsoak FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("\nsoak passed: memory and descriptors flat, nothing dropped, every episode valid")

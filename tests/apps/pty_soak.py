"""omnidp teleop --record and omnidp record on pseudo-terminals (status lines on, keys read),
for minutes, beside one simulator sending DDS, Livox UDP and PointCloud2 at full rate.

  sim (pipe) ──DDS rt/lowstate 500 Hz, Livox UDP, PointCloud2──┬─> teleop --robot --record (PTY 1)
                                                               └─> record --lidar-topic (PTY 2)
  teleop drives the sim from the bundled trace (episodes from its X presses).

A watchdog fails the run at once if either status line stops for more than 1 s, or teleop's
control loop (its live "loop N Hz", steps in the last second) reports 0; Ctrl-C on the PTY
must end teleop cleanly. Afterwards the recorded command streams must have no gap over 1 s and
every episode must validate.
usage: pty_soak.py OMNIDP SECONDS WORKDIR HDF5_PLUGIN_DIR
"""
import os, pty, re, select, signal, socket, subprocess, sys, time

omnidp, seconds, work, plugins = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
STALL_S = 1.0
domain = "147"


def free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class PtyProcess:
    """A program on a pseudo-terminal: its output is read and each status line redraw timed."""

    def __init__(self, name, argv, status_re):
        self.name, self.status_re = name, re.compile(status_re)
        self.pid, self.fd = pty.fork()
        if self.pid == 0:
            os.execv(argv[0], argv)
        self.out = b""
        self.pending = ""
        self.last_status = None
        self.statuses = 0
        self.max_gap = 0.0
        self.loop_zero = None
        self.steps_seen = False

    def pump(self, now):
        try:
            data = os.read(self.fd, 65536)
        except OSError:  # EIO: the program has closed the terminal
            return False
        if not data:
            return False
        self.out += data
        self.pending += data.decode("utf-8", "replace")
        # Redraws start with \r; event lines with \r\033[K and end with \n.
        parts = re.split(r"[\r\n]", self.pending)
        self.pending = parts.pop()
        for p in parts:
            if self.status_re.search(p):
                if self.last_status is not None:
                    self.max_gap = max(self.max_gap, now - self.last_status)
                self.last_status = now
                self.statuses += 1
                m = re.search(r"loop (\d+) Hz", p)
                # 0 steps in the last second, once driving has begun (after the robot wait)
                if m and int(m.group(1)) == 0 and self.loop_zero is None and self.steps_seen:
                    self.loop_zero = p.strip()
                if m and int(m.group(1)) > 0:
                    self.steps_seen = True
        return True

    def text(self):
        return self.out.decode("utf-8", "replace")


def fail(what, procs=()):
    print("FAIL:", what, flush=True)
    for p in procs:
        print(f"--- {p.name} (last 3000 characters) ---\n" + p.text()[-3000:].replace("\r", "\n"))
    for p in procs:
        try:
            os.kill(p.pid, signal.SIGKILL)
        except OSError:
            pass
    sim.kill()
    sys.exit(1)


os.makedirs(work, exist_ok=True)
port = free_udp_port()
sim = subprocess.Popen([omnidp, "sim", "--domain", domain, "--lidar-udp", f"127.0.0.1:{port}", "--pointcloud2"],
                       stdout=subprocess.DEVNULL, stderr=open(os.path.join(work, "sim.err"), "w"))
teleop = PtyProcess("teleop", [omnidp, "teleop", "--robot", "--domain", domain, "--iface", "lo",
                               "--record", os.path.join(work, "teleop"), "--lidar-udp", f"127.0.0.1:{port}",
                               "--xr-trace", "pick-and-place", "--plays", "1000"],
                    r"(robot ok|ROBOT STALE).* loop \d+ Hz")
record = PtyProcess("record", [omnidp, "record", "--domain", domain, "--iface", "lo", "--out", os.path.join(work, "record"),
                               "--lidar-topic", "rt/livox/lidar", "--duration", str(seconds + 5)],
                    r"proprio .* disk free")
procs = [teleop, record]
start = time.monotonic()
open_fds = {p.fd: p for p in procs}
ctrl_c_at = None
while open_fds:
    now = time.monotonic()
    ready, _, _ = select.select(list(open_fds), [], [], 0.05)
    for fd in ready:
        if not open_fds[fd].pump(now):
            del open_fds[fd]
    for p in procs:
        if p.fd not in open_fds or p.last_status is None:
            if p.last_status is None and now - start > 15:
                fail(f"{p.name}: no status line within 15 s", procs)
            continue
        if (p is teleop and ctrl_c_at is not None) or (p is record and now - start > seconds + 4):
            continue  # ending: the status line goes away
        if now - p.last_status > STALL_S:
            fail(f"{p.name}: the status line stopped for {now - p.last_status:.1f} s after {now - start:.0f} s "
                 f"({p.statuses} redraws before)", procs)
        if p.loop_zero:
            fail(f"{p.name}: its control loop stopped for a second: {p.loop_zero!r}", procs)
    if sim.poll() is not None:
        fail("the simulator exited", procs)
    if ctrl_c_at is None and now - start >= seconds:
        ctrl_c_at = now
        os.write(teleop.fd, b"\x03")  # Ctrl-C on its terminal
    if ctrl_c_at is not None and now - ctrl_c_at > 20:
        fail("teleop did not end within 20 s of Ctrl-C", procs)
    if now - start > seconds + 60:
        fail("the run did not end", procs)

codes = {}
for p in procs:
    _, status = os.waitpid(p.pid, 0)
    codes[p.name] = os.waitstatus_to_exitcode(status)
sim.send_signal(signal.SIGINT)
sim.wait(timeout=20)
for p in procs:
    with open(os.path.join(work, p.name + ".pty"), "wb") as f:
        f.write(p.out)
for name, code in codes.items():
    if code != 0:
        fail(f"{name} exited with {code}", procs)
for p in procs:
    print(f"{p.name}: {p.statuses} status redraws, longest gap {p.max_gap * 1000:.0f} ms", flush=True)

# The command streams as recorded: no gap over 1 s inside any episode; everything validates.
check = subprocess.run(["/usr/bin/python3", "-c", r'''
import glob, os, sys
import h5py, numpy as np
worst = {}
for d in ("teleop", "record"):
    files = sorted(glob.glob(os.path.join(sys.argv[1], d, "episode_*.h5")))
    assert files, "no episodes in " + d
    for f in files:
        with h5py.File(f, "r") as h:
            t = h["raw/command/t_ns"][:]
            assert len(t) > 10, (f, len(t))
            gap = float(np.diff(t).max()) / 1e9
            worst[d] = max(worst.get(d, 0.0), gap)
            assert gap <= 1.0, "%s: the command stream stopped for %.2f s" % (f, gap)
    print("%s: %d episodes, longest command gap %.0f ms" % (d, len(files), worst[d] * 1000))
''', work], capture_output=True, text=True, env=dict(os.environ, HDF5_PLUGIN_PATH=os.path.abspath(plugins)))
print(check.stdout, end="")
if check.returncode != 0:
    fail("recorded command streams: " + check.stderr.strip().splitlines()[-1], procs)
val = subprocess.run([omnidp, "validate", os.path.join(work, "teleop"), os.path.join(work, "record")],
                     capture_output=True, text=True)
if val.returncode != 0:
    fail("validate:\n" + val.stdout + val.stderr, procs)
print("pty soak: %.0f s, both status lines and the control loop never stopped for over %.0f s" % (seconds, STALL_S))

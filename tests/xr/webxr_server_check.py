"""The WebXR server against hostile and confused clients, over real TLS + RFC 6455 (Python's ssl).

usage: webxr_server_check.py URL CERT_PEM
  1. eight connections trickling a TLS ClientHello one byte every 0.5 s: the page with the token
     still loads 7 times of 7, and every slow connection is closed at its deadline;
  2. two pages: one streams and drives; the other, idle, stays connected (it answers pings),
     its frames do not take the robot; its explicit take-over does, announced to both;
  3. a stale token: the page's session check says so (403 + reason); repeated refusals;
  4. favicon, bad messages, an implausible pose;
  5. the operator's view: clouds as binary messages (full, cropped, off), the robot and the HUD;
     a page that stops reading while it drives: its XR frames still steer, and afterwards it gets
     the newest clouds, not the backlog.
Prints what it checked; exits 1 naming the first failure.
"""
import base64, json, os, socket, ssl, struct, sys, threading, time, urllib.parse

url = urllib.parse.urlparse(sys.argv[1])
token = urllib.parse.parse_qs(url.query)["token"][0]
host, port = url.hostname, url.port
ctx = ssl.create_default_context(cafile=sys.argv[2])


def check(cond, what):
    if not cond:
        print("FAIL:", what, flush=True)
        sys.exit(1)


def connect(timeout=10, rcvbuf=None):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:  # a small receive window: what the page does not read backs up to the server
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(timeout)
    s.connect((host, port))
    return ctx.wrap_socket(s, server_hostname=host)


def http_get(path, timeout=10):
    s = connect(timeout)
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\n\r\n".encode())
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    s.close()
    return data


def client_hello():
    """The bytes a TLS client sends first (a real ClientHello from Python's ssl)."""
    inc, out = ssl.MemoryBIO(), ssl.MemoryBIO()
    obj = ctx.wrap_bio(inc, out, server_hostname=host)
    try:
        obj.do_handshake()
    except ssl.SSLWantReadError:
        pass
    return out.read()


# --- 1. slow clients --------------------------------------------------------------------------
hello = client_hello()
check(len(hello) > 100, "no ClientHello")
slow = []
for _ in range(32):  # as many as may be pending at once: each page load below closes the oldest
    s = socket.create_connection((host, port), timeout=10)
    slow.append(s)
closed_at = [None] * len(slow)
start = time.monotonic()
stop_trickle = threading.Event()


def trickle(i, s):
    k = 0
    while not stop_trickle.is_set() and k < len(hello):
        try:
            s.sendall(hello[k:k + 1])
        except OSError:
            closed_at[i] = time.monotonic() - start
            return
        k += 1
        # Closed by the server? (a reset or an EOF shows up as readable)
        s.settimeout(0.5)
        try:
            if s.recv(1) == b"":
                closed_at[i] = time.monotonic() - start
                return
        except socket.timeout:
            pass
        except OSError:
            closed_at[i] = time.monotonic() - start
            return


threads = [threading.Thread(target=trickle, args=(i, s)) for i, s in enumerate(slow)]
for t in threads:
    t.start()
time.sleep(1.0)  # all 32 are in their handshake now
ok = 0
for _ in range(7):
    try:
        r = http_get("/?token=" + token, timeout=5)
        ok += r.startswith(b"HTTP/1.1 200") and b"navigator.xr" in r
    except OSError as e:
        print("page attempt failed:", e)
    time.sleep(0.2)
check(ok == 7, f"the page with the token loaded {ok} of 7 times while 32 slow clients trickled")
for t in threads:
    t.join(timeout=12)
stop_trickle.set()
late = [c for c in closed_at if c is None or c > 7.5]
check(not late, f"slow connections not closed by their deadline (closed at {closed_at})")
print("slow clients: page loaded 7/7; slow connections closed at %.1f-%.1f s" %
      (min(closed_at), max(closed_at)), flush=True)


# --- WebSocket client -------------------------------------------------------------------------
class Page:
    """One page: a WebSocket session that answers pings, keeps the role messages."""

    def __init__(self, name, answer_pings=True, rcvbuf=None):
        self.name, self.answer_pings = name, answer_pings
        key = base64.b64encode(os.urandom(16)).decode()
        self.s = connect(rcvbuf=rcvbuf)
        self.s.sendall((f"GET /ws?token={token} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                        f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.s.recv(1)
            check(chunk, f"{name}: closed during the upgrade")
            head += chunk
        check(head.startswith(b"HTTP/1.1 101"), f"{name}: upgrade refused: {head[:60]!r}")
        self.roles, self.closed, self.pings, self.pongs = [], False, 0, []
        self.clouds, self.robot, self.hud = [], None, None  # the view: (receipt ns, header) per cloud
        self.reading = threading.Event()
        self.reading.set()  # cleared: the page stops reading (a stalled headset)
        self.lock = threading.Lock()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def send(self, opcode, payload):
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x80 | opcode])
        head += bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
        with self.lock:
            self.s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def _exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.s.recv(n - len(data))
            if not chunk:
                raise ConnectionError("closed")
            data += chunk
        return data

    def _read(self):
        self.s.settimeout(None)
        try:
            while True:
                self.reading.wait()
                h = self._exact(2)
                n = h[1] & 0x7F
                if n == 126:
                    n = struct.unpack(">H", self._exact(2))[0]
                elif n == 127:
                    n = struct.unpack(">Q", self._exact(8))[0]
                data = self._exact(n)
                op = h[0] & 0x0F
                if op == 9:  # ping: a browser answers at once
                    self.pings += 1
                    if self.answer_pings:
                        self.send(10, data)
                elif op == 10:
                    self.pongs.append(data)
                elif op == 1:
                    m = json.loads(data)
                    if m.get("type") == "role":
                        self.roles.append(m)
                    elif m.get("type") == "robot":
                        self.robot = m
                    elif m.get("type") == "hud":
                        self.hud = m
                elif op == 2:  # a cloud: "ODVC", version, kind, t_ns, count ... (docs/teleop.md)
                    magic, version, kind, t_ns, count = struct.unpack_from("<4sBBxxqI", data)
                    ok = magic == b"ODVC" and version == 1 and len(data) == 32 + 6 * count
                    self.clouds.append((time.time_ns(), kind, t_ns, count, ok))
                elif op == 8:
                    break
        except (OSError, ConnectionError, ValueError):
            pass
        self.closed = True

    def sync(self):
        """Returns once the server has handled everything this page sent before (it answers a
        ping after the frames ahead of it)."""
        token = os.urandom(8)
        self.send(9, token)
        end = time.monotonic() + 5
        while token not in self.pongs:
            check(time.monotonic() < end and not self.closed, f"{self.name}: no pong")
            time.sleep(0.01)

    def role(self):
        return self.roles[-1]["role"] if self.roles else None

    def wait_role(self, role, timeout=5):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.role() == role:
                return True
            time.sleep(0.02)
        return False

    def close(self):
        try:
            self.send(8, struct.pack(">H", 1000))
        except OSError:
            pass
        self.s.close()


def frame(right_p=(0.2, 1.3, -0.3), grip=0.0):
    return json.dumps({
        "head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]},
        "left": {"p": [-0.2, 1.25, -0.3], "q": [0, 0, 0, 1], "grip": grip},
        "right": {"p": list(right_p), "q": [0, 0, 0, 1], "grip": grip},
    }).encode()


class Streamer(threading.Thread):
    def __init__(self, page, make=frame):
        super().__init__(daemon=True)
        self.page, self.make, self.stop = page, make, threading.Event()

    def run(self):
        k, t0 = 0, time.monotonic()
        while not self.stop.is_set() and not self.page.closed:
            try:
                self.page.send(1, self.make())
            except OSError:
                return
            k += 1
            time.sleep(max(0.0, t0 + k / 72.0 - time.monotonic()))


# --- 2. two pages -----------------------------------------------------------------------------
a = Page("headset")
check(a.wait_role("free"), f"headset page: first role {a.roles}")
sa = Streamer(a)
sa.start()
check(a.wait_role("driving"), f"the streaming page was not told it drives: {a.roles}")
b = Page("laptop tab")
check(b.wait_role("other"), f"a second page was not told another drives: {b.roles}")
# The laptop tab sits there, not in XR: it stays connected (pings) and takes nothing.
time.sleep(4.5)
check(not b.closed, "an idle page was dropped (it answers pings)")
check(b.pings >= 3, f"the server pinged the idle page {b.pings} times in 4.5 s")
check(a.role() == "driving" and not a.closed, "the headset lost the robot to an idle page")
# It streams too (a second headset, say): its frames are dropped while the headset streams.
sb = Streamer(b, lambda: frame(right_p=(0.3, 1.0, -0.2)))
sb.start()
time.sleep(1.5)
check(a.role() == "driving" and b.role() == "other", f"a second streaming page took over: {a.roles[-1]} {b.roles[-1]}")
sb.stop.set()
sb.join()
# An explicit take-over from the tab: announced to both.
b.send(1, b'{"type":"take_over"}')
check(b.wait_role("driving"), f"take-over not confirmed to the taker: {b.roles}")
check(a.wait_role("taken_over"), f"take-over not announced to the headset: {a.roles}")
check(a.roles[-1].get("by") == "127.0.0.1", f"take-over message names no peer: {a.roles[-1]}")
# The headset keeps streaming, but the robot stays with the tab: no fight.
time.sleep(1.5)
check(b.role() == "driving" and a.role() == "taken_over", "the headset took the robot back by streaming")
a.send(1, b'{"type":"take_over"}')
check(a.wait_role("driving"), "the headset could not take the robot back explicitly")
# A third page takes over: both earlier pages only watch, and the tab, which lost the robot to a
# take-over before, does not win it back by streaming while the new driver is silent.
sa.stop.set()
sa.join()
c = Page("second laptop")
c.send(1, b'{"type":"take_over"}')
check(c.wait_role("driving") and a.wait_role("taken_over"), f"third take-over: {c.roles} {a.roles}")
time.sleep(0.3)
check(b.role() == "taken_over", f"the tab's 'taken over' became {b.role()!r} after another driver change")
sb = Streamer(b, lambda: frame(right_p=(0.3, 1.0, -0.2)))
sb.start()
time.sleep(2.0)  # the driver (c) has been silent for 2 s
check(c.role() == "driving" and b.role() == "taken_over", f"a taken-over page retook the robot by streaming: {b.roles[-1]}")
sb.stop.set()
sb.join()
b.sync()  # its last frames are handled: they cannot take the robot once c has left
c.close()
check(a.wait_role("free") and b.wait_role("free"), "the driver left: pages not told the robot is free")
print("two pages: the streaming page drives, the idle page stays (%d pings) and takes nothing; "
      "explicit take-over announced both ways" % b.pings, flush=True)

# A page that trickles an unfinished frame and answers no ping is a dead link all the same.
t = Page("trickler", answer_pings=False)
head = bytes([0x81, 0x80 | 126]) + struct.pack(">H", 2000) + os.urandom(4)
t0 = time.monotonic()
for k in range(12):
    try:
        with t.lock:
            t.s.sendall(head[k:k + 1] if k < len(head) else b"x")
    except OSError:
        break
    if t.closed:
        break
    time.sleep(0.5)
check(t.closed, "a page trickling an unfinished frame was never dropped")
print("dead link: a trickling page dropped after %.1f s" % (time.monotonic() - t0), flush=True)

# --- 4. implausible pose and bad messages (the headset drives) --------------------------------
far = Streamer(a, lambda: frame(right_p=(50, 50, 50), grip=1.0))  # tracked, but a glitch for the arm
far.start()
time.sleep(0.8)
far.stop.set()
far.join()
for i in range(5):
    a.send(1, b'{"right": {"grip": "full"}}')
a.sync()  # handled before the close: closing over unread clouds resets the connection
b.close()
a.close()
time.sleep(0.3)

# --- 3. stale tokens --------------------------------------------------------------------------
r = http_get("/session?token=" + token)
check(r.startswith(b"HTTP/1.1 200") and b'"ok":true' in r, "session check with the right token")
r = http_get("/session?token=0123456789abcdef")
check(r.startswith(b"HTTP/1.1 403") and b"restarted" in r, f"stale token: {r[:200]!r}")
for _ in range(30):  # a page from before a restart, retrying
    http_get("/ws?token=stale")
    http_get("/session?token=stale")
r = http_get("/favicon.ico?token=" + token)
check(r.startswith(b"HTTP/1.1 204"), f"favicon: {r[:40]!r}")
print("stale token: told (403 with the reason); favicon 204", flush=True)
# --- 5. the operator's view -------------------------------------------------------------------
def wait(what, cond, timeout=10):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.02)
    check(False, "timed out waiting for " + what)


v = Page("viewer")
wait("the viewer's first clouds", lambda: len(v.clouds) >= 3)
check(all(c[4] for c in v.clouds), f"malformed cloud messages: {v.clouds[:3]}")
check(all(c[1] == 1 and c[3] > 1000 for c in v.clouds), f"not full scans: {v.clouds[:3]}")
wait("robot and HUD messages", lambda: v.robot is not None and v.hud is not None)
check(len(v.robot["floor_T_lidar"]) == 16 and v.hud["robot_ok"] is True, f"robot/HUD: {v.robot} {v.hud}")
v.send(1, b'{"type":"view","cloud":"cropped"}')
wait("a cropped cloud", lambda: v.clouds[-1][1] == 2)
check(v.clouds[-1][3] <= 4096, f"a cropped cloud of {v.clouds[-1][3]} points")
v.send(1, b'{"type":"view","cloud":"off"}')
time.sleep(0.5)  # one already on its way may land
n = len(v.clouds)
time.sleep(1.0)
check(len(v.clouds) == n, f"{len(v.clouds) - n} clouds after the view was turned off")
print("view: full scans of %d points, cropped of %d, none when off; robot and HUD messages" %
      (v.clouds[0][3], v.clouds[n - 1][3]), flush=True)

# A page that drives and stops reading for 1.5 s: the server keeps reading its XR frames (the arms
# stay engaged, as the viewer sees), and then it gets the newest clouds, not 15 stale ones.
h = Page("stalling headset", rcvbuf=32768)
hs = Streamer(h, lambda: frame(grip=1.0))
hs.start()
check(h.wait_role("driving"), f"the stalling headset does not drive: {h.roles}")
wait("both arms engaged", lambda: v.robot["engaged"] == [True, True])
wait("the headset's clouds", lambda: len(h.clouds) >= 3)
h.reading.clear()
time.sleep(0.3)  # what was in flight fills the socket buffers
engaged, end = [], time.monotonic() + 1.5
while time.monotonic() < end:
    engaged.append(v.robot["engaged"] == [True, True])
    time.sleep(0.05)
stalled_at = len(h.clouds)
resumed_ns = time.time_ns()
h.reading.set()
time.sleep(0.6)
# (A sanitizer build runs 5-15x slower: there only the page's survival and the order are judged.)
sanitized = bool(os.environ.get("OMNIDP_SANITIZED"))
if sanitized:
    wait("a cloud after the stall", lambda: len(h.clouds) > stalled_at)
after = h.clouds[stalled_at:]
# A server that waited on the page would read none of its frames: the arms would let go after
# 200 ms (the XR timeout) for the rest of the stall. A sample or two may catch a frame that this
# Python client sent late (its threads share one interpreter lock).
check(sanitized or engaged.count(False) <= len(engaged) // 10,
      f"the arms let go while the headset's page did not read ({engaged.count(False)} of {len(engaged)} samples)")
check(not h.closed, "the stalled page was dropped")
check(after, "no clouds after the page read again")
newest_age_ms = (after[-1][0] - after[-1][2]) / 1e6
# What the kernel's buffers held from the stall's start (stale), then at once the newest.
stale = [c for c in after if c[0] - c[2] > 300_000_000]
fresh = [c for c in after if c[0] - c[2] <= 300_000_000]
check(sanitized or len(stale) <= 6,
      f"{len(stale)} stale clouds queued for the stalled page (newest only was asked)")
check(sanitized or (fresh and fresh[0][0] - resumed_ns < 150_000_000),
      f"the newest cloud came {(fresh[0][0] - resumed_ns) / 1e6 if fresh else -1:.0f} ms after the page read again")
check(sanitized or newest_age_ms < 300, f"the newest cloud after the stall is {newest_age_ms:.0f} ms old")
hs.stop.set()
hs.join()
h.close()
v.close()
first = fresh[0] if fresh else after[0]
print("stalled page: arms stayed engaged for 1.5 s (%d of %d samples); then the %d stale clouds "
      "the kernel's buffers held, and %.0f ms after it read again the newest (%.0f ms old)" %
      (engaged.count(True), len(engaged), len(stale), (first[0] - resumed_ns) / 1e6, (first[0] - first[2]) / 1e6), flush=True)
print("webxr server checks passed")

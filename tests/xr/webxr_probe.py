"""Security probes of the WebXR server with a real TLS + WebSocket client on loopback (Python's
ssl, no WebSocket library): tokens, malformed HTTP, RFC 6455 violations, bad XR messages, many
concurrent connections. Each probe checks the server's answer (status line or close code), then
that it still serves the page. Usage: webxr_probe.py URL CERT.pem"""
import base64, json, os, socket, ssl, struct, sys, threading, time, urllib.parse

url = urllib.parse.urlparse(sys.argv[1])
host, port = url.hostname, url.port
token = urllib.parse.parse_qs(url.query)["token"][0]
ctx = ssl.create_default_context(cafile=sys.argv[2])
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)


def connect(timeout=10):
    s = socket.create_connection((host, port), timeout=timeout)
    return ctx.wrap_socket(s, server_hostname=host)


def answer(raw, timeout=10):
    """Sends raw request bytes; returns what the server answered before closing."""
    s = connect(timeout)
    s.sendall(raw)
    out = b""
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            out += chunk
    except (OSError, ssl.SSLError):
        pass
    s.close()
    return out


def status(raw):
    return answer(raw).split(b"\r\n", 1)[0].decode(errors="replace")


def get(path):
    return status(f"GET {path} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())


def frame(op, payload, fin=True, mask=True, rsv=0):
    head = bytes([(0x80 if fin else 0) | rsv | op])
    n = len(payload)
    m = 0x80 if mask else 0
    if n < 126:
        head += bytes([m | n])
    elif n < 65536:
        head += bytes([m | 126]) + struct.pack(">H", n)
    else:
        head += bytes([m | 127]) + struct.pack(">Q", n)
    if not mask:
        return head + payload
    key = os.urandom(4)
    return head + key + bytes(b ^ key[i % 4] for i, b in enumerate(payload))


class Session:
    """A WebSocket session; upgrade() returns the status line."""

    def __init__(self, tok=None):
        self.s = connect()
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall((f"GET /ws?token={token if tok is None else tok} HTTP/1.1\r\nHost: {host}\r\n"
                        f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                        "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            c = self.s.recv(1)
            if not c:
                break
            head += c
        self.status = head.split(b"\r\n", 1)[0].decode(errors="replace")
        self.buf = b""

    def read_frame(self, timeout=5):
        self.s.settimeout(timeout)
        while True:
            if len(self.buf) >= 2:
                n, pos = self.buf[1] & 0x7F, 2
                if n == 126 and len(self.buf) >= 4:
                    n, pos = struct.unpack(">H", self.buf[2:4])[0], 4
                elif n == 127 and len(self.buf) >= 10:
                    n, pos = struct.unpack(">Q", self.buf[2:10])[0], 10
                if n < 126 or pos > 2:
                    if len(self.buf) >= pos + n:
                        op, data = self.buf[0] & 0x0F, self.buf[pos:pos + n]
                        self.buf = self.buf[pos + n:]
                        return op, data
            chunk = self.s.recv(65536)
            if not chunk:
                return None, b""
            self.buf += chunk

    def close_code(self, timeout=5):
        """Reads until the server's close frame; its status code (None: closed without one)."""
        end = time.monotonic() + timeout
        try:
            while time.monotonic() < end:
                op, data = self.read_frame(max(0.1, end - time.monotonic()))
                if op is None:
                    return None
                if op == 8:
                    return struct.unpack(">H", data[:2])[0] if len(data) >= 2 else 1005
        except (OSError, ssl.SSLError):
            return None
        return "still open"

    def alive(self):
        """True when the server answers a ping with its pong."""
        try:
            self.s.sendall(frame(9, b"alive?"))
            end = time.monotonic() + 5
            while time.monotonic() < end:
                op, data = self.read_frame(5)
                if op is None or op == 8:
                    return False
                if op == 10 and data == b"alive?":
                    return True
        except (OSError, ssl.SSLError):
            return False
        return False

    def close(self):
        try:
            self.s.sendall(frame(8, struct.pack(">H", 1000)))
        except (OSError, ssl.SSLError):
            pass
        self.s.close()


def serving(what):
    check(get(f"/?token={token}").startswith("HTTP/1.1 200"), f"the page no longer loads after {what}")


# --- a driver streams all along: the arm follows it, whatever the probes below send -----------
class Driver(threading.Thread):
    def __init__(self):
        super().__init__(daemon=True)
        self.session, self.stop, self.wild = Session(), threading.Event(), threading.Event()
        self.sent = 0

    def run(self):
        k, t0 = 0, time.monotonic()
        while not self.stop.is_set():
            # Wild: tracked, finite poses that jump 5 m and flip the grip every frame (a glitching
            # headset); the command filter must keep the arm within its velocity cap.
            # The grip (the arm's clutch) is held throughout; the trigger flips the hand.
            wild = self.wild.is_set()
            # 12 cm back and forth each frame (8.6 m/s: just inside the tracking gate's 10 m/s),
            # far more than the arm may follow.
            right = [0.2 + 0.08 * (k % 2), 1.3 - 0.08 * (k % 2), -0.3 + 0.04 * (k % 2)] if wild else [0.2, 1.3, -0.3]
            if wild and k % 10 == 5:
                right = [3.0, -2.0, 5.0]  # a 5 m jump now and then
            trigger = float(k % 2) if wild else 0.0
            msg = {"head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]},
                   "left": {"p": [-0.2, 1.25, -0.3], "q": [0, 0, 0, 1], "grip": 1.0, "trigger": trigger},
                   "right": {"p": right, "q": [0, 0, 0, 1], "grip": 1.0, "trigger": trigger}}
            try:
                self.session.s.sendall(frame(1, json.dumps(msg).encode()))
                # Answer the server's pings (its role messages and pings are read and dropped).
                self.session.s.setblocking(False)
                try:
                    self.session.buf += self.session.s.recv(65536)
                except (BlockingIOError, ssl.SSLWantReadError):
                    pass
                self.session.s.setblocking(True)
                while True:
                    self.session.s.settimeout(0)
                    try:
                        op, data = self.session.read_frame(0)
                    except (BlockingIOError, ssl.SSLWantReadError, socket.timeout):
                        break
                    if op is None:
                        return
                    if op == 9:
                        self.session.s.settimeout(5)
                        self.session.s.sendall(frame(10, data))
                self.session.s.settimeout(5)
            except (OSError, ssl.SSLError):
                return
            k += 1
            self.sent = k
            time.sleep(max(0.0, t0 + k / 72.0 - time.monotonic()))  # the headset's frame rate


driver = Driver()
check(driver.session.status.startswith("HTTP/1.1 101"), "driver: " + driver.session.status)
driver.start()

# --- a glitching headset first (the episode recording now): finite, tracked poses that jump 5 m
# every frame, for 2 s --------------------------------------------------------------------------
driver.wild.set()
end = time.monotonic() + 2.0
while time.monotonic() < end and driver.is_alive():
    time.sleep(0.05)
driver.wild.clear()

# --- tokens -----------------------------------------------------------------------------------
check(get("/").startswith("HTTP/1.1 403"), "page without a token: " + get("/"))
check(get("/?token=" + "0" * 32).startswith("HTTP/1.1 403"), "page with a wrong token")
check(Session(tok="").status.startswith("HTTP/1.1 403"), "WebSocket without a token")
check(Session(tok="f" * 32).status.startswith("HTTP/1.1 403"), "WebSocket with a wrong token")
serving("token refusals")
print("tokens: page and socket refuse a missing or wrong one (403)", flush=True)

# --- malformed HTTP: answered with a status the browser can show, never a bare close ------------
cases = [
    (b"GARBAGE\r\n\r\n", "400"),
    (b"GET / HTTP/1.1\r\nHost: a\r\n folded\r\n\r\n", "400"),
    (b"GET / HTTP/1.1\r\nHost : a\r\n\r\n", "400"),
    (b"GET / HTTP/1.1\r\nX: a\rb\r\n\r\n", "400"),
    (b"POST / HTTP/1.1\r\nHost: a\r\nContent-Length: 4\r\n\r\nabcd", "400"),
    (b"GET / HTTP/2.0\r\nHost: a\r\n\r\n", "505"),
    (b"GET /" + b"a" * 9000 + b" HTTP/1.1\r\n\r\n", "414"),
    (b"GET / HTTP/1.1\r\n" + b"X-Big: " + b"b" * 17000 + b"\r\n\r\n", "431"),
    (b"PUT / HTTP/1.1\r\nHost: a\r\n\r\n", "405"),
    (f"GET /ws?token={token} HTTP/1.1\r\nHost: a\r\n\r\n".encode(), "400"),  # no Upgrade
]
for raw, want in cases:
    got = status(raw)
    check(got.startswith("HTTP/1.1 " + want), f"{raw[:40]!r}: expected {want}, got {got!r}")
serving("malformed requests")
print(f"malformed HTTP: {len(cases)} requests answered 400/405/414/431/505", flush=True)

# --- RFC 6455 violations: each closes with its status code -------------------------------------
violations = [
    ("reserved opcode 3", [frame(3, b"x")], 1002),
    ("reserved opcode 0xB", [frame(0xB, b"x")], 1002),
    ("continuation without a start", [frame(0, b"x")], 1002),
    ("a 200-byte ping", [frame(9, b"p" * 200)], 1002),
    ("a fragmented ping", [frame(9, b"p", fin=False)], 1002),
    ("invalid UTF-8 in a text frame", [frame(1, b"{\"x\": \"\xc3\x28\"}")], 1007),
    ("invalid UTF-8 across fragments", [frame(1, b"{\"x\": \"\xf0\x9f", fin=False), frame(0, b"\x41\"}")], 1007),
    ("a new message inside a fragmented one", [frame(1, b"{", fin=False), frame(1, b"{}")], 1002),
    ("an unmasked frame", [frame(1, b"{}", mask=False)], 1002),
    ("a reserved bit", [frame(1, b"{}", rsv=0x40)], 1002),
    ("a binary message", [frame(2, b"\x00\x01")], 1003),
    ("an oversized frame (70 000 bytes)", [frame(1, b"x" * 70000)], 1009),
    ("an oversized fragmented message", [frame(1, b"x" * 40000, fin=False), frame(0, b"x" * 40000)], 1009),
    ("a 1-byte close", [frame(8, b"x")], 1002),
    ("close code 1005 on the wire", [frame(8, struct.pack(">H", 1005))], 1002),
]
for what, frames, code in violations:
    s = Session()
    check(s.status.startswith("HTTP/1.1 101"), f"{what}: upgrade {s.status}")
    s.read_frame()  # the role message
    try:
        for f in frames:
            s.s.sendall(f)
    except (OSError, ssl.SSLError):
        pass  # the server may refuse a frame by its header, before its payload is all sent
    got = s.close_code()
    check(got == code, f"{what}: closed with {got}, expected {code}")
    s.s.close()
serving("protocol violations")
s = Session()
s.read_frame()
s.s.sendall(frame(1, b'{"type":', fin=False) + frame(9, b"between") + frame(0, b'"bogus"}'))
check(s.alive(), "a fragmented message with a ping between its fragments ended the session")
s.close()
print(f"RFC 6455: {len(violations)} violations closed with 1002/1003/1007/1009; fragments with a ping between accepted",
      flush=True)

# --- bad XR messages: counted and dropped, the session stays -----------------------------------
bad = [b"{not json", b'{"right": {"p": [NaN, 0, 0], "q": [0, 0, 0, 1]}}',
       b'{"right": {"p": [1e308, 1e308, 0], "q": [0, 0, 0, 1]}, "head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]}}',
       b'{"right": {"p": [1e999, 0, 0], "q": [0, 0, 0, 1]}}', b'{"right": {"p": [0, 1, 0], "q": [0, 0, 0, 0]}}',
       b'{"right": {"grip": "full"}}', b'[1, 2, 3]', b'{"type": "launch"}', b'{"t_ns": 1.5}']
s = Session()
s.read_frame()
for m in bad:
    s.s.sendall(frame(1, m))
check(s.alive(), "bad XR messages ended the session")
# Denormal numbers are numbers: a pose with them is accepted (and moves nothing of note).
s.s.sendall(frame(1, json.dumps({"head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]},
                                  "right": {"p": [5e-324, 1.3, -0.3], "q": [0, 0, 0, 1]}}).encode()))
check(s.alive(), "a denormal pose ended the session")
s.close()
print(f"bad XR messages: {len(bad)} refused, the session kept", flush=True)

# --- many at once: 24 page loads and 24 upgrades at the same time ------------------------------
results = []
lock = threading.Lock()


def load():
    try:
        r = get(f"/?token={token}")
    except (OSError, ssl.SSLError) as e:
        r = f"error {e}"
    with lock:
        results.append(r)


def at_once(fn, n=24):
    """n threads running fn at the same time; returns when all are done."""
    threads = [threading.Thread(target=fn) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


at_once(load)
ok = sum(r.startswith("HTTP/1.1 200") for r in results)
busy = sum(r.startswith("HTTP/1.1 503") for r in results)
check(ok + busy == 24, f"24 concurrent page loads: {ok} ok, {busy} busy, others {[r for r in results if not r.startswith(('HTTP/1.1 200', 'HTTP/1.1 503'))][:3]}")
check(ok >= 1, "none of 24 concurrent page loads was served")
sessions, upgrades = [], []


def upgrade():
    try:
        s = Session()
    except (OSError, ssl.SSLError) as e:
        with lock:
            upgrades.append(f"error {e}")
        return
    with lock:
        upgrades.append(s.status)
        sessions.append(s)


at_once(upgrade)
opened = sum(u.startswith("HTTP/1.1 101") for u in upgrades)
full = sum(u.startswith("HTTP/1.1 503") for u in upgrades)
check(opened == 3 and full == 21,  # 4 open pages allowed: the driver holds one
      f"24 concurrent upgrades: {opened} opened (3 free of 4), {full} told 503: {upgrades[:3]}")
for s in sessions:
    s.close()
serving("48 concurrent connections")
print(f"concurrency: 24 page loads ({ok} served, {busy} told 503), 24 upgrades ({opened} opened, {full} told 503)",
      flush=True)

check(driver.is_alive(), "the driver's session ended during the probes")
driver.stop.set()
driver.join()
driver.session.close()
print(f"driver: {driver.sent} XR frames streamed through the probes (the first 2 s glitching)", flush=True)

if failures:
    print(f"{len(failures)} probe(s) failed")
    sys.exit(1)
print("webxr probes: all passed")

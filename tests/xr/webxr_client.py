"""An independent WebXR client: Python's ssl + a hand-written RFC 6455 client.

Checks the server's certificate against cert.pem (IP SAN 127.0.0.1), the token, the page, the
WebSocket handshake and ping/pong, then streams XR messages like the Quest browser does:
left X to start an episode, the right grip held while the controller rises 6 cm and the trigger
closes, one malformed message, left X again to save.
usage: webxr_client.py URL CERT_PEM
"""
import base64, hashlib, json, os, socket, ssl, struct, sys, time, urllib.parse

url = urllib.parse.urlparse(sys.argv[1])
token = urllib.parse.parse_qs(url.query)["token"][0]
host, port = url.hostname, url.port
ctx = ssl.create_default_context(cafile=sys.argv[2])  # verifies the self-signed certificate


def connect():
    s = socket.create_connection((host, port), timeout=10)
    return ctx.wrap_socket(s, server_hostname=host)


def http_get(path, extra=""):
    s = connect()
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\n{extra}\r\n".encode())
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
        if b"\r\n\r\n" in data and extra:  # an upgrade keeps the connection open
            break
    return s, data


def check(cond, what):
    if not cond:
        print("FAIL:", what)
        sys.exit(1)


_, r = http_get("/?token=wrong")
check(r.startswith(b"HTTP/1.1 403"), "wrong token not refused: %r" % r[:40])
_, r = http_get("/")
check(r.startswith(b"HTTP/1.1 403"), "missing token not refused")
_, r = http_get("/?token=" + token)
check(r.startswith(b"HTTP/1.1 200") and b"navigator.xr" in r and b"wss://" in r, "page")
_, r = http_get("/nope?token=" + token)
check(r.startswith(b"HTTP/1.1 404"), "unknown path")

key = base64.b64encode(os.urandom(16)).decode()
s, r = http_get("/ws?token=" + token,
                f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n")
check(r.startswith(b"HTTP/1.1 101"), "upgrade: %r" % r[:60])
expected = base64.b64encode(hashlib.sha1((key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11").encode()).digest())
check(b"Sec-WebSocket-Accept: " + expected in r, "Sec-WebSocket-Accept")


# Two pages: neither streams, so neither drives; the older one stays open (no take-over on
# connect). The client streams on the newer one.
def upgrade():
    key = base64.b64encode(os.urandom(16)).decode()
    c, r = http_get("/ws?token=" + token,
                    f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n")
    check(r.startswith(b"HTTP/1.1 101"), "second upgrade")
    return c
first = s
s = upgrade()
first.settimeout(0.5)
try:
    still_open = first.recv(16) != b""   # its role message
except socket.timeout:
    still_open = True
except (ssl.SSLError, ConnectionError, OSError):
    still_open = False
check(still_open, "the older page was closed when a newer one connected")
s.settimeout(10)


def send(opcode, payload):
    mask = os.urandom(4)
    n = len(payload)
    head = bytes([0x80 | opcode])
    head += bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
    s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


def recv_exact(n, closing=False):
    data = b""
    while len(data) < n:
        chunk = s.recv(n - len(data))
        if not chunk and closing:
            raise ConnectionError("connection closed")
        check(chunk, "connection closed")
        data += chunk
    return data


def recv_frame(closing=False):
    """The next pong or close; the server's pings are answered, its role messages kept."""
    while True:
        h = recv_exact(2, closing)
        n = h[1] & 0x7F
        if n == 126:
            n = struct.unpack(">H", recv_exact(2, closing))[0]
        elif n == 127:  # a cloud sent before our "off" arrived
            n = struct.unpack(">Q", recv_exact(8, closing))[0]
        data = recv_exact(n, closing)
        op = h[0] & 0x0F
        if op == 9:
            send(10, data)
        elif op == 1:
            m = json.loads(data)
            if m.get("type") == "role":
                roles.append(m)
        elif op != 2:  # clouds (binary) and the robot/HUD messages are the view's
            return op, data


roles = []

# This client reads only to answer pings: it asks for no LiDAR cloud (the robot and HUD messages,
# ~25 kB/s, fit the socket buffers for the test's few seconds).
for page in (first, s):
    mask = os.urandom(4)
    off = b'{"type":"view","cloud":"off"}'
    page.sendall(bytes([0x81, 0x80 | len(off)]) + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(off)))

send(9, b"hello")
op, data = recv_frame()
check(op == 10 and data == b"hello", "pong")


def message(t, grip, up, trigger, x_button):
    return {
        "head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]},
        "left": {"p": [-0.2, 1.25, -0.3], "q": [0, 0, 0, 1], "grip": 0, "trigger": 0,
                 "lower": x_button, "upper": False, "click": False, "stick": [0, 0], "thumb": False},
        "right": {"p": [0.2, 1.3 + up, -0.3], "q": [0, 0, 0, 1], "grip": grip, "trigger": trigger,
                  "lower": False, "upper": False, "click": False, "stick": [0, 0], "thumb": False},
    }


rate = 72.0
start = time.monotonic()
k = 0
while True:
    t = k / rate
    if t > 5.0:
        break
    x = (0.5 <= t < 0.65) or (4.6 <= t < 4.75)      # start, then save
    grip = 1.0 if 1.0 <= t <= 4.2 else 0.0
    up = 0.06 * min(1.0, max(0.0, (t - 1.3) / 1.5))
    trigger = min(1.0, max(0.0, (t - 2.5) / 0.5))
    payload = json.dumps(message(t, grip, up, trigger, x)).encode()
    if k == 30:
        send(1, b'{"right": {"grip": "full"}}')  # malformed: counted, reported once
    try:
        send(1, payload)
    except (ssl.SSLError, ConnectionError, OSError):
        # After the save press the session ends (--episodes 1) once the arms have ramped down
        # (1 s): a client slowed down by a busy machine may still be sending then.
        check(t > 4.75, "connection lost at t = %.2f s, before the save" % t)
        s = None
        break
    k += 1
    time.sleep(max(0.0, start + k / rate - time.monotonic()))
if s is not None:
    # The session ends (--episodes 1) about 1 s after the save press; a client slowed down by a
    # busy machine may reach its close after that: then the server has gone, which is fine.
    try:
        send(8, struct.pack(">H", 1000))
        op, _ = recv_frame(closing=True)
        check(op == 8, "close answered")
    except (ssl.SSLError, ConnectionError, OSError) as e:
        print("webxr client: the session had ended before the close handshake (%s)" % e)
check([r["role"] for r in roles][-1:] == ["driving"], "the streaming page was not told it drives: %r" % roles)

print("webxr client: %d messages sent" % k)

"""A stand-in for a MID-360's cable and power: relays Livox SDK2 UDP packets (points on PORT,
IMU on PORT+100) from the simulator to the recorder, and does what the control file says:
  forward   relay as they come
  drop      relay nothing (unplugged, or powered off)
  restart   relay with the sensor clock started again near 0, as a MID-360 without time sync
            does after a power cycle: each packet's timestamp (bytes 28..35, little-endian ns)
            minus the first such timestamp, plus 5 ms

usage: livox_relay.py LISTEN_PORT FORWARD_PORT CONTROL_FILE
Runs until killed; prints counts per mode to stderr when it ends (SIGTERM).
"""
import selectors, signal, socket, struct, sys

listen, forward, control = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
sel = selectors.DefaultSelector()
socks = []
for off in (0, 100):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", listen + off))
    sel.register(s, selectors.EVENT_READ, forward + off)
    socks.append(s)
out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
counts = {"forward": 0, "drop": 0, "restart": 0}
base = None
mode = "forward"


def done(*_):
    print(f"livox_relay: {counts}", file=sys.stderr, flush=True)
    sys.exit(0)


signal.signal(signal.SIGTERM, done)
while True:
    for key, _ in sel.select(timeout=0.1):
        data = key.fileobj.recv(65536)
        try:  # an empty or unreadable file keeps the mode in force
            mode = open(control).read().strip() or mode
        except OSError:
            pass
        counts[mode] = counts.get(mode, 0) + 1
        if mode == "drop":
            continue
        if mode == "restart" and len(data) >= 36:
            (t,) = struct.unpack_from("<Q", data, 28)
            if base is None:
                base = t - 5_000_000
            data = data[:28] + struct.pack("<Q", max(0, t - base)) + data[36:]
        out.sendto(data, ("127.0.0.1", key.data))

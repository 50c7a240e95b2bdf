// What the browser tests share: Debian's headless Chromium driven over the DevTools protocol
// (a minimal client over Debian's node-ws), a real `omnidp teleop` serving the page, and iwer
// (Meta's Immersive Web Emulation Runtime) emulating a Quest 3 in a tab.
import { spawn } from "node:child_process";
import fs from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

// node 18 has no WebSocket of its own.
const WebSocket = createRequire(import.meta.url)("/usr/share/nodejs/ws");

const here = path.dirname(fileURLToPath(import.meta.url));
const chromiumBin = process.env.CHROMIUM || "/usr/lib/chromium/chromium";
const iwerBundle = path.join(here, "node_modules/iwer/build/iwer.min.js");

/// Exits 1 naming what `make test` installs when the browser or iwer is missing.
export function requireTools() {
  for (const f of [chromiumBin, iwerBundle])
    if (!fs.existsSync(f)) {
      console.error(`FAIL: ${f} is missing: run make test (it installs chromium and the pinned npm test tools)`);
      process.exit(1);
    }
}

export const sleep = (n) => new Promise((r) => setTimeout(r, n));
export async function until(what, fn, timeout = 15000, every = 50) {
  const end = Date.now() + timeout;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error("timed out waiting for " + what);
    await sleep(every);
  }
}
export function check(cond, what) {
  if (!cond) throw new Error(what);
}

// --- omnidp teleop ------------------------------------------------------------------------------
export class Teleop {
  constructor(omnidp, work, name, listen, domain, extra = []) {
    this.log = "";
    this.proc = spawn(omnidp, ["teleop", "--listen", listen, "--cert-dir", path.join(work, "cert"), "--domain", String(domain),
                               "--no-keyboard", ...extra], { stdio: ["ignore", "ignore", "pipe"] });
    this.proc.stderr.on("data", (d) => { this.log += d; });
    this.exited = new Promise((r) => this.proc.on("exit", (code, signal) => r({ code, signal })));
    this.name = name;
    this.work = work;
  }
  async url() {
    return until(this.name + "'s URL", () => (this.log.match(/https:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/) || [])[0], 20000);
  }
  count(re) { return (this.log.match(re) || []).length; }
  /// CPU time of the process so far [s] (user + system, from /proc).
  cpuSeconds() {
    const f = fs.readFileSync(`/proc/${this.proc.pid}/stat`, "utf8");
    const fields = f.slice(f.lastIndexOf(")") + 2).split(" ");
    return (Number(fields[11]) + Number(fields[12])) / 100;  // utime, stime in clock ticks (USER_HZ 100)
  }
  async stop() {
    this.proc.kill("SIGINT");
    const r = await this.exited;
    fs.writeFileSync(path.join(this.work, this.name + ".log"), this.log);
    return r;
  }
}

// --- a minimal DevTools client (flattened sessions over the browser endpoint) --------------------
export class CDP {
  constructor(ws) {
    this.ws = ws;
    this.id = 0;
    this.pending = new Map();
    this.listeners = [];
    ws.onmessage = (e) => {
      const m = JSON.parse(e.data);
      if (m.id !== undefined) {
        const p = this.pending.get(m.id);
        this.pending.delete(m.id);
        m.error ? p.reject(new Error(p.method + ": " + m.error.message)) : p.resolve(m.result);
      } else for (const l of this.listeners) l(m);
    };
  }
  static connect(url) {
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(url);
      ws.onopen = () => resolve(new CDP(ws));
      ws.onerror = () => reject(new Error("DevTools connection failed: " + url));
    });
  }
  send(method, params = {}, sessionId) {
    const id = ++this.id;
    this.ws.send(JSON.stringify({ id, method, params, sessionId }));
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject, method }));
  }
  on(fn) { this.listeners.push(fn); }
}

// One browser tab: its page's WebSocket messages, connection attempts, HTTP statuses, errors.
export class Tab {
  static async open(cdp, name, preload) {
    const { targetId } = await cdp.send("Target.createTarget", { url: "about:blank" });
    const { sessionId } = await cdp.send("Target.attachToTarget", { targetId, flatten: true });
    const t = new Tab(cdp, name, sessionId);
    for (const d of ["Page.enable", "Runtime.enable", "Network.enable", "Log.enable"]) await t.send(d);
    if (preload) await t.send("Page.addScriptToEvaluateOnNewDocument", { source: preload });
    return t;
  }
  constructor(cdp, name, sessionId) {
    Object.assign(this, { cdp, name, sessionId, sent: [], received: { text: 0, binary: 0, bytes: 0 }, sockets: 0, statuses: [], errors: [], logErrors: [] });
    cdp.on((m) => {
      if (m.sessionId !== sessionId) return;
      const p = m.params;
      if (m.method === "Network.webSocketFrameSent") this.sent.push(p.response.payloadData);
      else if (m.method === "Network.webSocketFrameReceived") {
        if (p.response.opcode === 2) this.received.binary++; else this.received.text++;
        this.received.bytes += p.response.payloadData.length;
      } else if (m.method === "Network.webSocketCreated") this.sockets++;
      else if (m.method === "Network.responseReceived") this.statuses.push([p.response.status, p.response.url]);
      else if (m.method === "Runtime.exceptionThrown") this.errors.push(p.exceptionDetails.exception?.description || p.exceptionDetails.text);
      else if (m.method === "Runtime.consoleAPICalled" && p.type === "error") this.errors.push("console.error: " + p.args.map((a) => a.value ?? a.description).join(" "));
      // The browser's own error lines (failed loads, WebSocket refusals): some are expected (a restart).
      else if (m.method === "Log.entryAdded" && p.entry.level === "error") this.logErrors.push(p.entry.text + (p.entry.url ? " (" + p.entry.url + ")" : ""));
    });
  }
  send(method, params) { return this.cdp.send(method, params, this.sessionId); }
  async eval(expression) {
    const r = await this.send("Runtime.evaluate", { expression, returnByValue: true, awaitPromise: true });
    if (r.exceptionDetails) throw new Error(this.name + ": " + (r.exceptionDetails.exception?.description || r.exceptionDetails.text));
    return r.result.value;
  }
  text(id) { return this.eval(`document.getElementById(${JSON.stringify(id)}).textContent`); }
  async navigate(url) {
    const nav = await this.send("Page.navigate", { url });
    if (nav.errorText) throw new Error(this.name + ": navigation failed: " + nav.errorText);
    await until(this.name + " loaded", () => this.eval("document.readyState === 'complete'"));
  }
  // A real, trusted mouse click in the middle of an element.
  async click(id) {
    const box = await this.eval(`(() => { const r = document.getElementById(${JSON.stringify(id)}).getBoundingClientRect();
                                          return { x: r.x + r.width / 2, y: r.y + r.height / 2, w: r.width }; })()`);
    check(box.w > 0, `${this.name}: #${id} is not visible`);
    await this.send("Page.bringToFront");
    for (const type of ["mouseMoved", "mousePressed", "mouseReleased"])
      await this.send("Input.dispatchMouseEvent", { type, x: box.x, y: box.y, button: "left", clickCount: 1 });
  }
  frames() { return this.sent.map((s) => { try { return JSON.parse(s); } catch { return {}; } }).filter((m) => m.head !== undefined); }
  /// A PNG screenshot of the viewport, written to `file`; returns the decoded RGBA image.
  async screenshot(file) {
    const shot = await this.send("Page.captureScreenshot", { format: "png" });
    const png = Buffer.from(shot.data, "base64");
    fs.writeFileSync(file, png);
    return decodePng(png);
  }
}

// iwer over navigator.xr (Chromium has a device-less native one: forceInstall), controllers
// marked tracked (iwer 2.5.0 reports every space as emulated, which the page treats as lost).
export function iwerSetup() {
  return fs.readFileSync(iwerBundle, "utf8") + `
;(() => {
  if (window.top !== window) return;
  const device = new IWER.XRDevice(IWER.metaQuest3);
  device.installRuntime({ forceInstall: true });
  window.__iwer = device;
  for (const hand of ["left", "right"]) {
    const src = device.controllers[hand].inputSource;
    src.targetRaySpace[IWER.P_SPACE].emulated = false;
    src.gripSpace[IWER.P_SPACE].emulated = false;
  }
})();`;
}
export const noWebXr = `Object.defineProperty(Navigator.prototype, "xr", { get: () => undefined, configurable: true });`;

/// Starts headless Chromium (software WebGL) and connects to it. `finish(code, message)` stops
/// it and everything in `cleanup`, then exits.
export async function launchChromium(work, cleanup) {
  fs.mkdirSync(work, { recursive: true });
  const profile = fs.mkdtempSync(path.join(work, "chromium-"));
  const chromium = spawn(chromiumBin, ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--ignore-certificate-errors",
                                        "--remote-debugging-port=0", "--user-data-dir=" + profile, "--no-first-run",
                                        "--no-default-browser-check", "--disable-dev-shm-usage", "--disable-background-networking",
                                        "--disable-component-update", "--disable-sync", "--mute-audio",
                                        // tabs keep running their timers and XR frames while in the background
                                        "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                                        "--disable-backgrounding-occluded-windows", "--window-size=1280,800", "about:blank"],
                         { stdio: ["ignore", "ignore", "pipe"], detached: true });
  let log = "";
  chromium.stderr.on("data", (d) => { log = (log + d).slice(-4000); });
  const exited = new Promise((r) => chromium.on("exit", r));
  const finish = async (code, message) => {
    if (message) console.log(message);
    await cleanup().catch(() => {});
    try { process.kill(-chromium.pid, "SIGKILL"); } catch {}
    await exited;
    fs.rmSync(profile, { recursive: true, force: true });
    process.exit(code);
  };
  const portFile = path.join(profile, "DevToolsActivePort");
  const [dtPort, dtPath] = await until("Chromium's DevTools port", () => {
    if (chromium.exitCode !== null) throw new Error("chromium exited: " + log);
    const l = fs.existsSync(portFile) ? fs.readFileSync(portFile, "utf8").trim().split("\n") : [];
    return l.length === 2 && l;
  }, 30000);
  const cdp = await CDP.connect(`ws://127.0.0.1:${dtPort}${dtPath}`);
  return { cdp, finish, log: () => log };
}

// --- PNG (8-bit RGB/RGBA, non-interlaced: what Chromium writes) ----------------------------------
import zlib from "node:zlib";
export function decodePng(buf) {
  let at = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (at < buf.length) {
    const len = buf.readUInt32BE(at), type = buf.toString("ascii", at + 4, at + 8);
    const data = buf.subarray(at + 8, at + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error("PNG: only 8-bit, non-interlaced");
      channels = { 2: 3, 6: 4 }[data[9]];
      if (!channels) throw new Error("PNG: colour type " + data[9]);
    } else if (type === "IDAT") idat.push(data);
    at += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels, out = Buffer.alloc(width * height * 4);
  const prev = Buffer.alloc(stride), cur = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    raw.copy(cur, 0, y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; i++) {
      const a = i >= channels ? cur[i - channels] : 0, b = prev[i], c = i >= channels ? prev[i - channels] : 0;
      let v = cur[i];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      cur[i] = v & 255;
    }
    for (let x = 0; x < width; x++)
      for (let k = 0; k < 4; k++) out[(y * width + x) * 4 + k] = k < channels ? cur[x * channels + k] : 255;
    cur.copy(prev);
  }
  return { width, height, pixel: (x, y) => { const i = (Math.round(y) * width + Math.round(x)) * 4; return [out[i], out[i + 1], out[i + 2]]; } };
}

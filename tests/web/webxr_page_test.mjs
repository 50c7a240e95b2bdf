// The WebXR page's real code in Debian's headless Chromium, a Quest 3 emulated by iwer (Meta's
// Immersive Web Emulation Runtime), driven over the DevTools protocol, against a real
// `omnidp teleop` serving it (embedded simulator):
//   - without WebXR the page says why, and "connected" does not overwrite it; no favicon 404;
//   - in VR it streams; pressing X is not "thumb touching" (the stick or the thumb rest is);
//   - a second tab left open stays connected, only watches, never takes the robot; an explicit
//     take-over is announced on both pages and on the terminal;
//   - after omnidp restarts (a new token) both pages say to reload and stop retrying.
// usage: node webxr_page_test.mjs OMNIDP WORKDIR
import { spawn } from "node:child_process";
import fs from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

// The DevTools client speaks over Debian's node-ws (node 18 has no WebSocket of its own).
const WebSocket = createRequire(import.meta.url)("/usr/share/nodejs/ws");

const here = path.dirname(fileURLToPath(import.meta.url));
const [omnidp, work] = process.argv.slice(2);
if (!omnidp || !work) {
  console.error("usage: webxr_page_test.mjs OMNIDP WORKDIR");
  process.exit(2);
}
const chromiumBin = process.env.CHROMIUM || "/usr/lib/chromium/chromium";
const iwerBundle = path.join(here, "node_modules/iwer/build/iwer.min.js");
for (const f of [chromiumBin, iwerBundle])
  if (!fs.existsSync(f)) {
    console.error(`FAIL: ${f} is missing: run make test (it installs chromium and the pinned npm test tools)`);
    process.exit(1);
  }

const sleep = (n) => new Promise((r) => setTimeout(r, n));
async function until(what, fn, timeout = 15000, every = 50) {
  const end = Date.now() + timeout;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error("timed out waiting for " + what);
    await sleep(every);
  }
}
function check(cond, what) {
  if (!cond) throw new Error(what);
}

// --- omnidp teleop ------------------------------------------------------------------------------
class Teleop {
  constructor(name, listen) {
    this.log = "";
    this.proc = spawn(omnidp, ["teleop", "--listen", listen, "--cert-dir", path.join(work, "cert"), "--domain", "146",
                               "--no-keyboard"], { stdio: ["ignore", "ignore", "pipe"] });
    this.proc.stderr.on("data", (d) => { this.log += d; });
    this.exited = new Promise((r) => this.proc.on("exit", (code, signal) => r({ code, signal })));
    this.name = name;
  }
  async url() {
    return until(this.name + "'s URL", () => (this.log.match(/https:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/) || [])[0], 20000);
  }
  count(re) { return (this.log.match(re) || []).length; }
  async stop() {
    this.proc.kill("SIGINT");
    const r = await this.exited;
    fs.writeFileSync(path.join(work, this.name + ".log"), this.log);
    return r;
  }
}

// --- a minimal DevTools client (flattened sessions over the browser endpoint) --------------------
class CDP {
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

// One browser tab: its page's WebSocket messages, connection attempts and HTTP statuses.
class Tab {
  static async open(cdp, name, preload) {
    const { targetId } = await cdp.send("Target.createTarget", { url: "about:blank" });
    const { sessionId } = await cdp.send("Target.attachToTarget", { targetId, flatten: true });
    const t = new Tab(cdp, name, sessionId);
    for (const d of ["Page.enable", "Runtime.enable", "Network.enable"]) await t.send(d);
    if (preload) await t.send("Page.addScriptToEvaluateOnNewDocument", { source: preload });
    return t;
  }
  constructor(cdp, name, sessionId) {
    Object.assign(this, { cdp, name, sessionId, sent: [], sockets: 0, statuses: [], errors: [] });
    cdp.on((m) => {
      if (m.sessionId !== sessionId) return;
      const p = m.params;
      if (m.method === "Network.webSocketFrameSent") this.sent.push(p.response.payloadData);
      else if (m.method === "Network.webSocketCreated") this.sockets++;
      else if (m.method === "Network.responseReceived") this.statuses.push([p.response.status, p.response.url]);
      else if (m.method === "Runtime.exceptionThrown") this.errors.push(p.exceptionDetails.exception?.description || p.exceptionDetails.text);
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
}

// iwer over navigator.xr (Chromium has a device-less native one: forceInstall), controllers
// marked tracked (iwer 2.5.0 reports every space as emulated, which the page treats as lost).
const iwerSetup = fs.readFileSync(iwerBundle, "utf8") + `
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
const noWebXr = `Object.defineProperty(Navigator.prototype, "xr", { get: () => undefined, configurable: true });`;

// --- the run ------------------------------------------------------------------------------------
fs.mkdirSync(work, { recursive: true });
const profile = fs.mkdtempSync(path.join(work, "chromium-"));
const chromium = spawn(chromiumBin, ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--ignore-certificate-errors",
                                      "--remote-debugging-port=0", "--user-data-dir=" + profile, "--no-first-run",
                                      "--no-default-browser-check", "--disable-dev-shm-usage", "--disable-background-networking",
                                      "--disable-component-update", "--disable-sync", "--mute-audio",
                                      // both tabs keep running their timers and XR frames while in the background
                                      "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                                      "--disable-backgrounding-occluded-windows", "--window-size=1280,800", "about:blank"],
                       { stdio: ["ignore", "ignore", "pipe"], detached: true });
let chromiumLog = "";
chromium.stderr.on("data", (d) => { chromiumLog = (chromiumLog + d).slice(-4000); });
const chromiumExited = new Promise((r) => chromium.on("exit", r));
let teleop = null, teleop2 = null;
async function finish(code, message) {
  if (message) console.log(message);
  for (const t of [teleop, teleop2]) if (t && t.proc.exitCode === null) await t.stop().catch(() => {});
  try { process.kill(-chromium.pid, "SIGKILL"); } catch {}
  await chromiumExited;
  fs.rmSync(profile, { recursive: true, force: true });
  process.exit(code);
}
const watchdog = setTimeout(() => finish(1, "FAIL: the browser test ran past 150 s\n" + chromiumLog), 150000);

try {
  teleop = new Teleop("teleop", "127.0.0.1:0");
  const url = await teleop.url();
  const port = new URL(url).port;
  const portFile = path.join(profile, "DevToolsActivePort");
  const [dtPort, dtPath] = await until("Chromium's DevTools port", () => {
    if (chromium.exitCode !== null) throw new Error("chromium exited: " + chromiumLog);
    const l = fs.existsSync(portFile) ? fs.readFileSync(portFile, "utf8").trim().split("\n") : [];
    return l.length === 2 && l;
  }, 30000);
  const cdp = await CDP.connect(`ws://127.0.0.1:${dtPort}${dtPath}`);

  // 1. A browser without WebXR (the laptop tab).
  const laptop = await Tab.open(cdp, "laptop tab", noWebXr);
  await laptop.navigate(url);
  await until("laptop: connected", async () => (await laptop.text("link")) === "connected to omnidp");
  const why = await laptop.text("why");
  check(/no WebXR/.test(why), `laptop: the reason for a grey Enter VR is missing: "${why}"`);
  check(await laptop.eval("document.getElementById('enter').disabled"), "laptop: Enter VR enabled without WebXR");
  const notFound = laptop.statuses.filter(([s]) => s === 404);
  check(notFound.length === 0, "laptop: 404 on load: " + JSON.stringify(notFound));
  await until("laptop: told nobody drives", async () => /nobody drives/.test(await laptop.text("role")));
  console.log(`no WebXR: "${why}" shown beside "connected to omnidp"; no 404 (${laptop.statuses.length} responses)`);

  // 2. The headset: iwer's Quest 3, a real click on Enter VR.
  const headset = await Tab.open(cdp, "headset", iwerSetup);
  await headset.navigate(url);
  await until("headset: Enter VR enabled", () => headset.eval("!document.getElementById('enter').disabled"));
  check((await headset.text("why")) === "", "headset: a reason is shown although VR is supported");
  await headset.click("enter");
  await until("headset: streaming", () => headset.frames().length > 30, 15000);
  await until("headset: drives", async () => (await headset.text("role")) === "this page drives the robot");
  await until("laptop: told another page drives", async () => /another page drives the robot/.test(await laptop.text("role")));
  check(!(await laptop.eval("document.getElementById('takeover').hidden")), "laptop: no Take over button");
  console.log(`headset: streaming (${headset.frames().length} frames), drives; the laptop tab watches`);

  // 3. X is a button, not the thumb; the thumb rest and the stick are.
  const left = (f) => f.left || {};
  const press = async (js) => headset.eval(`(() => { const L = __iwer.controllers.left; ${js} })()`);
  await press(`L.updateButtonValue("x-button", 1)`);
  let n = headset.sent.length;
  await until("headset: X pressed", () => headset.frames().slice(-5).some((f) => left(f).lower === true));
  const withX = headset.frames().filter((f) => left(f).lower === true);
  check(withX.every((f) => left(f).thumb === false), "pressing X counts as the thumb touching: " + JSON.stringify(withX[0].left));
  await press(`L.updateButtonValue("x-button", 0)`);
  await until("headset: X released", () => left(headset.frames().at(-1)).lower === false);
  await press(`L.updateButtonTouch("thumbrest", true)`);
  await until("headset: thumb on the rest", () => left(headset.frames().at(-1)).thumb === true);
  await press(`L.updateButtonTouch("thumbrest", false)`);
  await until("headset: thumb off", () => left(headset.frames().at(-1)).thumb === false);
  await press(`L.updateButtonTouch("thumbstick", true)`);
  await until("headset: thumb on the stick", () => left(headset.frames().at(-1)).thumb === true);
  await press(`L.updateButtonTouch("thumbstick", false)`);
  console.log(`thumb: false with X pressed (${withX.length} frames), true on the thumb rest and on the stick`);

  // 4. Two pages for 6 s: nobody reconnects, nobody takes over.
  const sockets0 = laptop.sockets + headset.sockets;
  const drops0 = teleop.count(/page disconnected/g);
  await sleep(6000);
  check(laptop.sockets + headset.sockets === sockets0, `pages reconnected ${laptop.sockets + headset.sockets - sockets0} times in 6 s`);
  check(teleop.count(/page disconnected/g) === drops0, "a page was dropped:\n" + teleop.log);
  check((await headset.text("role")) === "this page drives the robot", "the headset lost the robot without a take-over");
  check(teleop.count(/now drives the robot/g) === 1, "the robot changed hands:\n" + teleop.log);
  console.log("two pages for 6 s: no reconnect, no drop, the headset kept the robot");

  // 5. The laptop takes over explicitly: announced on both pages and the terminal.
  await laptop.click("takeover");
  await until("laptop: drives", async () => (await laptop.text("role")) === "this page drives the robot");
  await until("headset: told", async () => /another page took the robot over \(127\.0\.0\.1\)/.test(await headset.text("role")));
  await until("terminal: take-over", () => teleop.count(/took the robot over from 127\.0\.0\.1/g) === 1);
  await sleep(1500);  // the headset streams on: the robot stays with the laptop
  check((await laptop.text("role")) === "this page drives the robot", "the streaming headset took the robot back");
  // In VR the page's own DOM is under iwer's XR layer (on a Quest, under the headset's view):
  // the operator leaves VR to press it. A script click stands in for that.
  await headset.eval(`document.getElementById("takeover").click()`);
  await until("headset: drives again", async () => (await headset.text("role")) === "this page drives the robot");
  console.log("take-over: explicit, announced on both pages and the terminal; streaming alone did not take it back");

  // 6. omnidp restarts with a new token on the same port: both pages say so and stop.
  await teleop.stop();
  teleop2 = new Teleop("teleop-restarted", "127.0.0.1:" + port);
  const url2 = await teleop2.url();
  check(url2 !== url, "the restart kept the token");
  for (const tab of [laptop, headset])
    await until(tab.name + ": told to reload", async () => /session token is no longer valid|session is over/.test(await tab.text("link")), 30000);
  const s1 = laptop.sockets + headset.sockets;
  await sleep(4000);
  check(laptop.sockets + headset.sockets === s1, "a page kept retrying after it was told its token is stale");
  const refusedLines = teleop2.count(/webxr: refused/g);
  check(refusedLines <= 2, `${refusedLines} refusal lines on the terminal:\n` + teleop2.log);
  console.log(`restart: both pages say "${(await laptop.text("link")).slice(0, 60)}..." and stopped; ${refusedLines} refusal line(s)`);
  const shot = await headset.send("Page.captureScreenshot", { format: "png" });
  fs.writeFileSync(path.join(work, "headset-page.png"), Buffer.from(shot.data, "base64"));
  const shot2 = await laptop.send("Page.captureScreenshot", { format: "png" });
  fs.writeFileSync(path.join(work, "laptop-page.png"), Buffer.from(shot2.data, "base64"));
  for (const tab of [laptop, headset]) check(tab.errors.length === 0, tab.name + ": page errors: " + tab.errors.join("; "));
  clearTimeout(watchdog);
  await finish(0, "webxr page: all checks passed");
} catch (e) {
  clearTimeout(watchdog);
  await finish(1, "FAIL: " + e.message + (teleop ? "\n--- teleop ---\n" + teleop.log : "") +
                  (teleop2 ? "\n--- restarted teleop ---\n" + teleop2.log : ""));
}

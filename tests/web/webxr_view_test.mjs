// What the operator sees, in Debian's headless Chromium against a real `omnidp teleop` (embedded
// simulator), driven over the DevTools protocol:
//   - the monitor view (no WebXR) loads with no errors, connects with the token, receives the
//     LiDAR cloud as binary messages, and a screenshot has the cloud's points where the
//     simulator's scene is: the table top at its height's colour, the floor at the floor's, the
//     empty space above the table dark;
//   - the cloud toggle: cropped is <= 4096 points within 1.3 m, off stops the binary messages;
//   - inside an XR session (iwer emulating a Quest 3, the page's real WebXR code) a screenshot
//     shows the cloud and the HUD, not black.
// It prints what it measured: bytes/s on the socket, the server's CPU with the stream on and off,
// XR->wire latency with the stream on and off, frame and draw time for 30k points.
// usage: node webxr_view_test.mjs OMNIDP WORKDIR
import path from "node:path";
import { check, iwerSetup, launchChromium, noWebXr, requireTools, sleep, Tab, Teleop, until } from "./browser.mjs";

const [omnidp, work] = process.argv.slice(2);
if (!omnidp || !work) {
  console.error("usage: webxr_view_test.mjs OMNIDP WORKDIR");
  process.exit(2);
}
requireTools();

let teleop = null;
const { cdp, finish, log: chromiumLog } = await launchChromium(work, async () => {
  if (teleop && teleop.proc.exitCode === null) await teleop.stop();
});
const watchdog = setTimeout(() => finish(1, "FAIL: the view test ran past 170 s\n" + chromiumLog()), 170000);

// The simulator's scene (sim/scenes/table.xml), in the floor frame F: the robot stands at the
// world's origin facing +x, so F is the world frame. Points on the table top clear of objects.
const TABLE_TOP = 0.75;
const tableSpots = [[0.95, 0.0], [0.95, 0.4], [0.95, -0.45], [0.45, 0.45], [0.8, -0.1]].map(([x, y]) => [x, y, TABLE_TOP]);
// The floor is seen in rings (the inverted MID-360's pattern), shadowed by the table and shelf.
const floorSpots = [[0.5, -1.3, 0], [0.0, -1.4, 0], [1.0, -1.5, 0], [-0.5, -1.2, 0], [0.2, -1.9, 0], [-0.3, -1.7, 0]];
const emptySpots = [[1.0, 0.0, 2.1], [0.7, 0.3, 1.9]];  // nothing there, nothing behind

const near = (a, b, tol) => a.every((v, i) => Math.abs(v - b[i]) <= tol);

// Pixels of a w×w window around (x, y) whose colour is within `tol` of one of `colours` (0..255).
function matching(img, x, y, colours, tol, w = 9) {
  let n = 0;
  for (let dy = -(w >> 1); dy <= w >> 1; dy++)
    for (let dx = -(w >> 1); dx <= w >> 1; dx++) {
      const p = img.pixel(x + dx, y + dy);
      if (colours.some((c) => near(p, c, tol))) n++;
    }
  return n;
}

async function colours(tab, h0, h1) {  // the page's colours for heights h0..h1 [m], 0..255
  return tab.eval(`(() => { const o = []; for (let h = ${h0}; h <= ${h1} + 1e-9; h += 0.01) o.push(omnidpView.colourFor(h).map((v) => Math.round(v * 255))); return o; })()`);
}

try {
  teleop = new Teleop(omnidp, work, "teleop", "127.0.0.1:0", 147);
  const url = await teleop.url();

  // 1. The monitor view: a browser without WebXR.
  const monitor = await Tab.open(cdp, "monitor", noWebXr);
  await monitor.navigate(url);
  await until("monitor: connected", async () => (await monitor.text("link")) === "connected to omnidp");
  const st = await until("monitor: clouds and the robot", async () => {
    const s = await monitor.eval("omnidpView.state()");
    return s.clouds >= 5 && s.robot && s.hud && s.frames > 30 && s;
  }, 30000);
  check(st.cloud.kind === "full" && st.cloud.count > 5000 && st.cloud.count <= 30000,
        "monitor: the full scan: " + JSON.stringify(st.cloud));
  const lidarHeight = st.robot.floor_T_lidar[14];
  check(lidarHeight > 1.0 && lidarHeight < 1.5, "monitor: the LiDAR stands " + lidarHeight + " m over the floor");
  console.log(`monitor: ${st.clouds} clouds, ${st.cloud.count} of ${st.cloud.raw} points, LiDAR ${lidarHeight.toFixed(3)} m over the floor, ` +
              `HUD: robot_ok ${st.hud.robot_ok}, LiDAR ${st.hud.lidar_hz} Hz`);

  // Where the scene's surfaces land, and what colour the page gives their heights.
  // Two frames: each scan of the simulated MID-360 covers the floor's rings a little differently.
  const shot = await monitor.screenshot(path.join(work, "monitor-view.png"));
  await sleep(300);
  const shot2 = await monitor.screenshot(path.join(work, "monitor-view-2.png"));
  const rect = await monitor.eval(`(() => { const r = document.getElementById("view").getBoundingClientRect(); return { left: r.left, top: r.top, right: r.right, bottom: r.bottom }; })()`);
  const hudRight = rect.left + 0.32 * (rect.right - rect.left), hudBottom = rect.top + 0.42 * (rect.bottom - rect.top);
  const onCanvas = (q) => q.w > 0 && q.x > rect.left + 6 && q.x < rect.right - 6 && q.y > rect.top + 6 && q.y < rect.bottom - 6 &&
                          !(q.x < hudRight && q.y < hudBottom);
  const tableColours = await colours(monitor, TABLE_TOP - 0.06, TABLE_TOP + 0.06);
  const floorColours = await colours(monitor, 0, 0.06);
  const spots = async (list) => Promise.all(list.map((p) => monitor.eval(`omnidpView.project(${JSON.stringify(p)})`)));
  let tableHits = 0, tableChecked = 0, floorHits = 0, floorChecked = 0;
  const tableCounts = [], floorCounts = [];
  for (const q of await spots(tableSpots)) {
    if (!onCanvas(q)) continue;
    tableChecked++;
    const n = matching(shot, q.x, q.y, tableColours, 40);
    tableCounts.push(n);
    if (n >= 6) tableHits++;
  }
  for (const q of await spots(floorSpots)) {
    if (!onCanvas(q)) continue;
    floorChecked++;
    const n = Math.max(matching(shot, q.x, q.y, floorColours, 40, 13), matching(shot2, q.x, q.y, floorColours, 40, 13));
    floorCounts.push(n);
    if (n >= 3) floorHits++;
  }
  check(tableChecked >= 3 && tableHits >= tableChecked - 1,
        `monitor: the table top (0.75 m) is not where the scene puts it: ${tableHits} of ${tableChecked} spots show its colour (${tableCounts})`);
  check(floorChecked >= 3 && floorHits >= Math.ceil(floorChecked / 2),
        `monitor: the floor is not where the scene puts it: ${floorHits} of ${floorChecked} spots (${floorCounts})`);
  const bg = [[5, 5, 8]];
  for (const q of await spots(emptySpots)) {
    if (!onCanvas(q)) continue;
    const n = matching(shot, q.x, q.y, bg, 12);
    check(n >= 70, `monitor: points drawn in empty space above the table at (${q.x.toFixed(0)}, ${q.y.toFixed(0)}): ${81 - n} of 81 pixels lit`);
  }
  console.log(`monitor screenshot: table top at its colour in ${tableHits}/${tableChecked} spots (${tableCounts} of 81 px), ` +
              `floor in ${floorHits}/${floorChecked} (${floorCounts} of 169 px), empty space dark`);

  // 2. What the stream costs: bytes/s to the page and the server's CPU, full scan vs cloud off.
  const measure = async (seconds) => {
    const b0 = (await monitor.eval("omnidpView.state()")).bytes, c0 = teleop.cpuSeconds(), t0 = Date.now();
    await sleep(seconds * 1000);
    const b1 = (await monitor.eval("omnidpView.state()")).bytes, c1 = teleop.cpuSeconds(), dt = (Date.now() - t0) / 1000;
    return { bytesPerS: (b1 - b0) / dt, cpu: (c1 - c0) / dt };
  };
  const full = await measure(5);

  // 3. The toggle: cropped as recorded, then off.
  await monitor.eval(`(() => { const s = document.getElementById("cloud"); s.value = "cropped"; s.onchange(); })()`);
  const cropped = await until("monitor: a cropped cloud", async () => {
    const s = await monitor.eval("omnidpView.state()");
    return s.cloud && s.cloud.kind === "cropped" && s;
  }, 10000);
  const radius = await monitor.eval("omnidpView.cloudRadius()");
  check(cropped.cloud.count <= 4096 && cropped.cloud.count > 1000, "monitor: the cropped cloud has " + cropped.cloud.count + " points");
  check(radius <= 1.3 + 0.002, "monitor: a cropped point lies " + radius + " m from the LiDAR");
  console.log(`cropped: ${cropped.cloud.count} points, the farthest ${radius.toFixed(3)} m from the LiDAR`);
  await monitor.eval(`(() => { const s = document.getElementById("cloud"); s.value = "off"; s.onchange(); })()`);
  await sleep(500);  // a cloud already on its way may still land
  const binary0 = monitor.received.binary;
  const off = await measure(5);
  check(monitor.received.binary === binary0, `monitor: ${monitor.received.binary - binary0} clouds came after the cloud was turned off`);
  console.log(`stream: full scan ${(full.bytesPerS / 1e6).toFixed(2)} MB/s to the page, omnidp teleop CPU ${(100 * full.cpu).toFixed(0)} % of a core; ` +
              `cloud off ${(off.bytesPerS / 1e3).toFixed(1)} kB/s, CPU ${(100 * off.cpu).toFixed(0)} %`);

  // 4. The page's frame time with 30k points (a synthetic cloud, drawn and finished each frame).
  await monitor.eval(`(() => { const s = document.getElementById("cloud"); s.value = "full"; s.onchange(); })()`);
  const frames = await monitor.eval("omnidpView.measureFrames(30000, 3)");
  const few = await monitor.eval("omnidpView.measureFrames(100, 3)");  // the page's own floor
  check(frames.frames > 20, "monitor: only " + frames.frames + " frames in 3 s");
  const line = (f) => `${f.fps.toFixed(1)} fps, draw+finish p50 ${f.draw_ms_p50.toFixed(2)} ms p99 ${f.draw_ms_p99.toFixed(2)} ms`;
  console.log(`frame time, software WebGL (SwiftShader): 30000 points ${line(frames)}; 100 points ${line(few)}`);

  // 5. In XR: the headset (iwer's Quest 3) enters VR; the cloud and the HUD are drawn.
  const headset = await Tab.open(cdp, "headset", iwerSetup());
  await headset.navigate(url);
  await until("headset: Enter VR enabled", () => headset.eval("!document.getElementById('enter').disabled"));
  await headset.click("enter");
  await until("headset: streaming", () => headset.frames().length > 30, 15000);
  await until("headset: XR frames drawn with a cloud", async () => {
    const s = await headset.eval("omnidpView.state()");
    return s.inXr && s.clouds >= 3 && s.frames > 30;
  }, 20000);
  await sleep(300);
  const xrShot = await headset.screenshot(path.join(work, "headset-xr.png"));
  const hud = await headset.eval("omnidpView.xrHudRect()");
  check(hud && hud.right - hud.left > 100, "headset: the HUD is not in view: " + JSON.stringify(hud));
  const cloudColours = await colours(headset, 0, 1.8);
  let lit = 0, cloudPx = 0, hudText = 0;
  for (let y = 0; y < xrShot.height; y += 4)
    for (let x = 0; x < xrShot.width; x += 4) {
      const p = xrShot.pixel(x, y);
      const inHud = x >= hud.left && x <= hud.right && y >= hud.top && y <= hud.bottom;
      if (p[0] + p[1] + p[2] > 40) lit++;
      if (!inHud && cloudColours.some((c) => near(p, c, 30))) cloudPx++;
      if (inHud && p[0] + p[1] + p[2] > 300) hudText++;  // light text on the HUD's dark panel
    }
  const samples = Math.ceil(xrShot.height / 4) * Math.ceil(xrShot.width / 4);
  check(lit > samples * 0.02, `headset: the XR view is black (${lit} of ${samples} samples lit)`);
  check(cloudPx > 200, `headset: no cloud in the XR view (${cloudPx} samples of cloud colours)`);
  check(hudText > 30, `headset: no HUD text in the XR view (${hudText} light samples in its panel)`);
  console.log(`XR view: ${(100 * lit / samples).toFixed(1)} % lit, ${cloudPx} cloud samples, HUD ${Math.round(hud.right - hud.left)}x${Math.round(hud.bottom - hud.top)} px with ${hudText} text samples`);

  // 6. XR->wire with the stream on (full scan to both pages), on but not drawn (the browsers'
  // software rendering shares this machine's two cores with omnidp), and off.
  const xrToWire = async () => {
    await sleep(10500);  // the session's window: the last 1000 steps (10 s)
    const h = (await headset.eval("omnidpView.state()")).hud;
    return `p50 ${h.xr_to_wire_p50_ms?.toFixed(2)} ms p99 ${h.xr_to_wire_p99_ms?.toFixed(2)} ms`;
  };
  const withStream = await xrToWire();
  for (const tab of [monitor, headset]) await tab.eval("omnidpView.drawPoints = false");
  const undrawn = await xrToWire();
  for (const tab of [monitor, headset]) await tab.eval(`(() => { const s = document.getElementById("cloud"); s.value = "off"; s.onchange(); })()`);
  const without = await xrToWire();
  console.log(`XR->wire (session, last 10 s): stream on, drawn: ${withStream}; on, not drawn: ${undrawn}; off: ${without}`);

  for (const tab of [monitor, headset]) {
    check(tab.errors.length === 0, tab.name + ": page errors: " + tab.errors.join("; "));
    check(tab.logErrors.length === 0, tab.name + ": browser errors: " + tab.logErrors.join("; "));
  }
  const r = await teleop.stop();
  check(r.code === 0, "omnidp teleop exited with " + JSON.stringify(r) + ":\n" + teleop.log);
  const viewLine = (teleop.log.match(/view: .*/) || [""])[0];
  check(viewLine !== "", "no view summary line:\n" + teleop.log);
  console.log(viewLine);
  clearTimeout(watchdog);
  await finish(0, "webxr view: all checks passed");
} catch (e) {
  clearTimeout(watchdog);
  await finish(1, "FAIL: " + e.message + (teleop ? "\n--- teleop ---\n" + teleop.log : ""));
}

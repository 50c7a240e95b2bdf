// The WebXR page's real code in Debian's headless Chromium, a Quest 3 emulated by iwer (Meta's
// Immersive Web Emulation Runtime), driven over the DevTools protocol, against a real
// `omnidp teleop` serving it (embedded simulator):
//   - without WebXR the page says why, and "connected" does not overwrite it; no favicon 404;
//   - in VR it streams; pressing X is not "thumb touching" (the stick or the thumb rest is);
//   - a second tab left open stays connected, only watches, never takes the robot; an explicit
//     take-over is announced on both pages and on the terminal;
//   - after omnidp restarts (a new token) both pages say to reload and stop retrying.
// usage: node webxr_page_test.mjs OMNIDP WORKDIR
import fs from "node:fs";
import path from "node:path";
import { check, iwerSetup as makeIwerSetup, launchChromium, noWebXr, requireTools, sleep, Tab, Teleop as TeleopProcess, until } from "./browser.mjs";

const [omnidp, work] = process.argv.slice(2);
if (!omnidp || !work) {
  console.error("usage: webxr_page_test.mjs OMNIDP WORKDIR");
  process.exit(2);
}
requireTools();
const iwerSetup = makeIwerSetup();
class Teleop extends TeleopProcess {
  constructor(name, listen) { super(omnidp, work, name, listen, 146); }
}

// --- the run ------------------------------------------------------------------------------------
let teleop = null, teleop2 = null;
const { cdp, finish, log: chromiumLog } = await launchChromium(work, async () => {
  for (const t of [teleop, teleop2]) if (t && t.proc.exitCode === null) await t.stop().catch(() => {});
});
const watchdog = setTimeout(() => finish(1, "FAIL: the browser test ran past 150 s\n" + chromiumLog()), 150000);

try {
  teleop = new Teleop("teleop", "127.0.0.1:0");
  const url = await teleop.url();
  const port = new URL(url).port;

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

// omnidp view's page on a long episode, in headless Chromium: the time from opening the episode's
// page to its first frame drawn, and from asking for a frame (scrubbing) to its points uploaded.
// The episode: bench_browse writes a 10-minute one (/tmp/omnidp-bench-browse by default).
//   node bench/bench_viewer_page.mjs OMNIDP DIR [WORKDIR]
import { spawn } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { launchChromium, requireTools, Tab, until } from "../tests/web/browser.mjs";

const [omnidp, dir, work = "/tmp/omnidp-bench-viewer"] = process.argv.slice(2);
if (!omnidp || !dir) {
  console.error("usage: bench_viewer_page.mjs OMNIDP DIR [WORKDIR]");
  process.exit(2);
}
requireTools();
const name = fs.readdirSync(dir).find((f) => f.endsWith(".h5"));
const bytes = fs.statSync(path.join(dir, name)).size;
fs.mkdirSync(work, { recursive: true });
const viewer = spawn(omnidp, ["view", dir, "--listen", "127.0.0.1:0", "--cert-dir", path.join(work, "cert")], { stdio: ["ignore", "pipe", "ignore"] });
let out = "";
viewer.stdout.on("data", (d) => { out += d; });
const { cdp, finish } = await launchChromium(work, async () => { viewer.kill("SIGINT"); });
try {
  const url = await until("URL", () => (out.match(/https:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/) || [])[0], 20000);
  const tab = await Tab.open(cdp, "bench");
  const opened = [];
  for (let run = 0; run < 3; run++) {
    await tab.navigate("about:blank");
    const t0 = Date.now();
    await tab.navigate(url + "#episode=" + encodeURIComponent(name));
    await until("frame 0", async () => (await tab.eval("omnidpViewer.state()")).shown === 0, 60000, 5);
    opened.push(Date.now() - t0);
  }
  const n = (await tab.eval("omnidpViewer.state()")).frames;
  const scrub = [];
  for (let i = 0; i < 30; i++) {
    const k = Math.floor(((i * 0.6180339887) % 1) * n);
    scrub.push(await tab.eval(`(async () => { const t = performance.now(); await omnidpViewer.show(${k}); return performance.now() - t; })()`));
  }
  scrub.sort((a, b) => a - b);
  await finish(0, `${name}: ${(bytes / 1e6).toFixed(0)} MB, ${n} frames; page load to the first frame drawn ${opened.join(", ")} ms; ` +
                  `scrubbing (fetch + upload + cursor) p50 ${scrub[15].toFixed(1)} ms, max ${scrub.at(-1).toFixed(1)} ms`);
} catch (e) {
  await finish(1, "FAIL: " + e.message);
}

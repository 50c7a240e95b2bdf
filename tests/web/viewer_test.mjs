// omnidp view in Debian's headless Chromium over the DevTools protocol, against a real
// `omnidp view` of a dataset made here: two synthetic episodes (one given a 0.5 s frame gap with
// h5py) and a corrupt file.
//   - no page or browser errors; the episode list matches `omnidp info --json`; the corrupt file
//     is listed as unreadable with its error, not a blank page;
//   - the player's canvas shows frame 0's points where they are (pixel checks against the points
//     themselves, fetched from the API), and empty space stays dark;
//   - the timeline marks the gap `omnidp validate` finds, at its time; its finding is listed.
// Prints what it measured: time to the first frame drawn, frame fetch times while scrubbing.
// usage: node viewer_test.mjs OMNIDP WORKDIR
import { execFileSync, spawn } from "node:child_process";
import fs from "node:fs";
import https from "node:https";
import path from "node:path";
import { check, launchChromium, requireTools, sleep, Tab, until } from "./browser.mjs";

const [omnidp, work] = process.argv.slice(2);
if (!omnidp || !work) {
  console.error("usage: viewer_test.mjs OMNIDP WORKDIR");
  process.exit(2);
}
requireTools();
fs.mkdirSync(work, { recursive: true });
const ds = path.join(work, "ds");
for (const [seed, duration] of [[1, 4], [2, 3]])
  execFileSync(omnidp, ["demo", "--synthetic", "--out", ds, "--duration", String(duration), "--seed", String(seed)], { stdio: "ignore" });
// Episode 0: frames 10.. half a second later (a LiDAR dropout).
execFileSync("/usr/bin/python3", ["-c", `
import h5py, sys
with h5py.File(sys.argv[1], "r+") as f:
    t = f["observations/t_ns"][...]
    t[10:] += 500_000_000
    f["observations/t_ns"][...] = t
`, path.join(ds, "episode_000000.h5")]);
fs.writeFileSync(path.join(ds, "episode_000002.h5"), Buffer.from("this is not an HDF5 file\n".repeat(100)));
// Both exit non-zero here (the corrupt file, the gap): their JSON is on stdout all the same.
const json = (args) => {
  try { return JSON.parse(execFileSync(omnidp, args, { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] })); }
  catch (e) { return JSON.parse(e.stdout); }
};
const info = json(["info", "--json", ds]);
const validated = json(["validate", "--json", ds]);
const gapFinding = validated.episodes.find((e) => e.file.endsWith("episode_000000.h5")).findings.find((f) => f.rule === "frames.gap");
check(gapFinding && gapFinding.row === 10, "omnidp validate does not find the gap at row 10: " + JSON.stringify(gapFinding));

let viewer = null, viewerLog = "";
const { cdp, finish, log: chromiumLog } = await launchChromium(work, async () => {
  if (viewer && viewer.exitCode === null) {
    viewer.kill("SIGINT");
    await new Promise((r) => viewer.on("exit", r));
  }
});
const watchdog = setTimeout(() => finish(1, "FAIL: the viewer test ran past 150 s\n" + chromiumLog()), 150000);

// GET from the viewer over TLS (its certificate as the CA).
function get(url) {
  return new Promise((resolve, reject) => {
    https.get(url, { ca: fs.readFileSync(path.join(work, "cert", "cert.pem")) }, (r) => {
      const chunks = [];
      r.on("data", (c) => chunks.push(c));
      r.on("end", () => resolve({ status: r.statusCode, body: Buffer.concat(chunks) }));
    }).on("error", reject);
  });
}

try {
  viewer = spawn(omnidp, ["view", ds, "--listen", "127.0.0.1:0", "--cert-dir", path.join(work, "cert")], { stdio: ["ignore", "pipe", "pipe"] });
  let out = "";
  viewer.stdout.on("data", (d) => { out += d; });
  viewer.stderr.on("data", (d) => { viewerLog += d; });
  const url = await until("the viewer's URL", () => (out.match(/https:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/) || [])[0], 20000);
  const u = new URL(url), token = u.searchParams.get("token"), base = u.origin;

  // 1. The dataset page.
  const tab = await Tab.open(cdp, "viewer");
  const t0 = Date.now();
  await tab.navigate(url);
  const st = await until("the list validated", async () => {
    const s = await tab.eval("omnidpViewer.state()");
    return s.validated === 3 && s;
  }, 60000);
  const infoEpisodes = info.episodes;
  check(JSON.stringify(st.episodes) === JSON.stringify(infoEpisodes.map((e) => path.basename(e.file || ""))),
        `the list ${JSON.stringify(st.episodes)} is not omnidp info's ${JSON.stringify(infoEpisodes.map((e) => e.file))}`);
  const rows = await tab.eval(`[...document.querySelectorAll("#episodes tbody tr")].map((r) => [...r.cells].map((c) => c.textContent.trim()))`);
  check(rows.length === 3, "the table has " + rows.length + " rows");
  for (const e of infoEpisodes) {
    const name = path.basename(e.file);
    const row = rows.find((r) => r[0] === name);
    check(row, "no row for " + name);
    if (e.error) {
      check(row[1] === "unreadable" && row[10].length > 10, `${name}: the corrupt file's row says ${JSON.stringify(row)}`);
      continue;
    }
    const a = e.attributes;
    check(row[1] === a.status && row[2] === String(a.success) && row[3] === a.task && row[6] === String(e.num_frames) &&
          row[5] === e.duration_s.toFixed(1) + " s", `${name}: ${JSON.stringify(row)} against omnidp info ${JSON.stringify({ ...a, frames: e.num_frames, d: e.duration_s })}`);
  }
  const gapRow = rows.find((r) => r[0] === "episode_000000.h5");
  // The gap breaks the frame alignment too: an error, so that is its worst finding.
  check(Number(gapRow[8]) >= 1 && Number(gapRow[9]) >= 1 && gapRow[10].length > 10, "the gapped episode's row: " + JSON.stringify(gapRow));
  console.log(`list: 3 rows as omnidp info has them (the corrupt one unreadable: "${rows.find((r) => r[1] === "unreadable")[10].slice(0, 60)}..."), validated in ${Date.now() - t0} ms`);

  // 2. The episode page of the gapped episode: frame 0 drawn where its points are.
  const t1 = Date.now();
  await tab.eval(`location.hash = "#episode=episode_000000.h5"`);
  await until("frame 0 drawn", async () => (await tab.eval("omnidpViewer.state()")).shown === 0, 20000);
  const firstFrameMs = Date.now() - t1;
  await until("findings on the page", async () => (await tab.eval("omnidpViewer.state()")).findings > 0, 20000);
  await sleep(300);  // a frame of the render loop after the upload
  const shot = await tab.screenshot(path.join(work, "viewer-episode.png"));
  const ep = JSON.parse((await get(`${base}/api/episode?token=${token}&name=episode_000000.h5`)).body);
  const fr = await get(`${base}/api/frame?token=${token}&name=episode_000000.h5&k=0`);
  check(fr.status === 200 && fr.body.toString("ascii", 0, 4) === "ODVC", "frame 0: " + fr.status);
  const count = fr.body.readUInt32LE(16), scale = fr.body.readFloatLE(24);
  const T = ep.floor_T_lidar[0];
  const toF = (i) => {
    const q = [0, 1, 2].map((c) => fr.body.readInt16LE(32 + 6 * i + 2 * c) * scale);
    return [0, 1, 2].map((r) => T[r] * q[0] + T[4 + r] * q[1] + T[8 + r] * q[2] + T[12 + r]);
  };
  const projected = [];
  for (let i = 0; i < count; i += Math.floor(count / 80)) projected.push(await tab.eval(`omnidpViewer.project(${JSON.stringify(toF(i))})`));
  const canvas = await tab.eval(`(() => { const r = document.getElementById("player").getBoundingClientRect(); return { l: r.left, t: r.top, r: r.right, b: r.bottom }; })()`);
  const inside = projected.filter((q) => q.w > 0 && q.x > canvas.l + 3 && q.x < canvas.r - 3 && q.y > canvas.t + 3 && q.y < Math.min(canvas.b, shot.height) - 3);
  const lit = (x, y) => { for (let dy = -2; dy <= 2; dy++) for (let dx = -2; dx <= 2; dx++) { const p = shot.pixel(x + dx, y + dy); if (p[0] + p[1] + p[2] > 120) return true; } return false; };
  const hits = inside.filter((q) => lit(q.x, q.y)).length;
  check(inside.length >= 40 && hits >= 0.85 * inside.length, `the player does not show frame 0's points: ${hits} of ${inside.length} lit`);
  // Dark where no point projects (away from every point by 25 px, and from the grid lines' rows).
  let dark = 0, probed = 0;
  for (let y = canvas.t + 10; y < Math.min(canvas.b, shot.height) - 10; y += 37)
    for (let x = canvas.l + 10; x < canvas.r - 10; x += 41) {
      if (projected.some((q) => Math.hypot(q.x - x, q.y - y) < 25)) continue;
      probed++;
      const p = shot.pixel(x, y);
      if (p[0] + p[1] + p[2] < 60) dark++;
    }
  check(probed > 20 && dark >= 0.8 * probed, `the player lights empty space: ${probed - dark} of ${probed} probes lit`);
  console.log(`player: frame 0 drawn ${firstFrameMs} ms after the episode was opened; ${hits}/${inside.length} of its points lit, ${dark}/${probed} empty probes dark`);

  // 3. The timeline marks the gap, at its time, and the finding.
  const s = await tab.eval("omnidpViewer.state()");
  const tGap = (ep.frames.t_s[9]);
  const gapMark = s.marks.find((m) => m.kind === "frame gap");
  check(gapMark && Math.abs(gapMark.t_s - tGap) < 1e-3, `no frame-gap mark at ${tGap} s: ${JSON.stringify(s.marks)}`);
  const findingMark = s.marks.find((m) => m.kind === "finding" && m.rule === "frames.gap");
  check(findingMark && Math.abs(findingMark.t_s - ep.frames.t_s[10]) < 1e-3, "no frames.gap finding on the timeline: " + JSON.stringify(s.marks));
  const tl = await tab.eval("omnidpViewer.timelineRect()");
  const gp = shot.pixel(tl.left + gapMark.x, tl.top + 16);
  check(gp[0] > 200 && gp[1] < 120, "the gap's mark is not red on the timeline: " + gp);
  console.log(`timeline: the gap at ${gapMark.t_s.toFixed(2)} s (red), the frames.gap finding at ${findingMark.t_s.toFixed(2)} s`);

  // 4. Scrubbing: frames fetched on demand.
  const times = [];
  for (const k of [5, 20, 35, 12, 28]) {
    const ms = await tab.eval(`(async () => { const t = performance.now(); await omnidpViewer.show(${k}); return performance.now() - t; })()`);
    times.push(ms);
  }
  times.sort((a, b) => a - b);
  console.log(`scrubbing: a frame fetched and uploaded in ${times.map((t) => t.toFixed(1)).join(", ")} ms`);

  // 5. The corrupt file's page says why, the page keeps working.
  await tab.eval(`location.hash = "#episode=episode_000002.h5"`);
  const err = await until("the corrupt episode's error", async () => (await tab.text("error")).trim(), 10000);
  console.log(`corrupt episode: "${err.slice(0, 90)}..."`);
  check(tab.errors.length === 0, "page errors: " + tab.errors.join("; "));
  check(tab.logErrors.length === 0, "browser errors: " + tab.logErrors.join("; "));
  clearTimeout(watchdog);
  await finish(0, "viewer: all checks passed");
} catch (e) {
  clearTimeout(watchdog);
  await finish(1, "FAIL: " + e.message + "\n--- omnidp view ---\n" + viewerLog);
}

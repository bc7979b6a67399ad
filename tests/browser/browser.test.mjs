// The static site in headless Debian Chromium, once with WebGL2 and once
// with WebGPU (flags from shared/PLATFORM.md). Run by scripts/check.sh after
// web/build.sh. Screenshots land in tests/browser/out/ (git-ignored).
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, readFileSync, renameSync, rmSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import net from "node:net";
import { gzipSync } from "node:zlib";

const require = createRequire(import.meta.url);
const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "..", "..");
const { chromium } = require(join(root, "web", "node_modules", "playwright-core"));
const dist = join(root, "web", "dist");
const out = join(here, "out");
mkdirSync(out, { recursive: true });

/// With RECNA_SPEED_OUT=FILE, the speed figures this suite prints (steps a
/// second, in-page training seconds) are also written to FILE as JSON, with
/// the date, the commit and Chromium's version: the README's browser rows
/// come from `docs/results/bench/browser.json`, written so. A file from an
/// earlier run is replaced; each figure rewrites it whole (a temporary file,
/// then a rename).
const speedRun = new Date().toISOString();
/// The CPU, with bench.json's keys for its `machine` (this VM changes kind
/// between sessions): the first processor's model name, family and model from
/// /proc/cpuinfo; null where a field is missing.
function cpuInfo() {
  let text;
  try { text = readFileSync("/proc/cpuinfo", "utf8"); } catch { return null; }
  const field = (name) => text.match(new RegExp(`^${name}\\s*: (.*)$`, "m"))?.[1] ?? null;
  const number = (name) => { const v = Number.parseInt(field(name) ?? "", 10); return Number.isNaN(v) ? null : v; };
  return { cpu: field("model name"), cpu_family: number("cpu family"), cpu_model: number("model") };
}
/// The unit of /proc/stat's times (USER_HZ, `getconf CLK_TCK`; 100 where
/// that fails, as in Linux's x86 ABI).
const ticksPerSecond = (() => {
  try { const hz = Number.parseInt(execFileSync("getconf", ["CLK_TCK"]).toString(), 10); return hz > 0 ? hz : 100; } catch { return 100; }
})();
/// The host's steal so far, seconds (Linux's /proc/stat, all CPUs: the time
/// a shared VM's host paused its cores), or null: the aggregate `cpu` line's
/// eighth number, in clock ticks.
function stealSeconds() {
  try {
    const f = readFileSync("/proc/stat", "utf8").match(/^cpu\s+(.*)$/m)?.[1].trim().split(/\s+/);
    const ticks = Number.parseInt(f?.[7] ?? "", 10);
    return Number.isNaN(ticks) ? null : ticks / ticksPerSecond;
  } catch { return null; }
}
const stealAtStart = stealSeconds();
/// The steal since `from` (a stealSeconds() reading), or null.
const stealSince = (from) => { const now = stealSeconds(); return from === null || now === null ? null : Number((now - from).toFixed(2)); };
/// Records a figure; `steal`, where given, is the host's steal while it was
/// measured. The document also keeps the steal over the run so far.
function recordSpeed(key, value, what, steal) {
  const file = process.env.RECNA_SPEED_OUT;
  if (!file) return;
  let doc = null;
  try { doc = JSON.parse(readFileSync(file, "utf8")); } catch { /* none yet, or not ours */ }
  if (!doc || doc.run !== speedRun) {
    const said = (cmd, args) => { try { return execFileSync(cmd, args, { cwd: root }).toString().trim(); } catch { return null; } };
    const status = said("git", ["status", "--porcelain", "--untracked-files=no"]);
    doc = { run: speedRun, commit: said("git", ["rev-parse", "HEAD"]), modified: status === null ? null : status !== "",
      chromium: said("/usr/bin/chromium", ["--version"]), cores: said("nproc", []), machine: cpuInfo(), figures: {} };
  }
  doc.figures[key] = steal === undefined ? { value, what } : { value, what, steal_seconds: steal };
  doc.steal_seconds = stealSince(stealAtStart);
  const tmp = `${file}.tmp${process.pid}`;
  writeFileSync(tmp, JSON.stringify(doc, null, 2) + "\n");
  renameSync(tmp, file);
}

const BASE = ["--headless", "--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking",
  "--disable-component-update", "--disable-sync"];
const WEBGPU = ["--enable-unsafe-webgpu", "--use-angle=swiftshader", "--use-webgpu-adapter=opengles", "--enable-unsafe-swiftshader"];

function freePort() {
  return new Promise((resolve) => {
    const s = net.createServer();
    s.listen(0, "127.0.0.1", () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

async function serve(directory = dist) {
  const port = await freePort();
  const proc = spawn("python3", ["-m", "http.server", String(port), "--bind", "127.0.0.1", "--directory", directory], { stdio: "ignore" });
  for (let i = 0; i < 100; i++) {
    try { const r = await fetch(`http://127.0.0.1:${port}/`); if (r.ok) break; } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  return { url: `http://127.0.0.1:${port}/`, stop: () => proc.kill() };
}

async function launch(flags) {
  const dir = mkdtempSync(join(tmpdir(), "recna-chromium-"));
  const ctx = await chromium.launchPersistentContext(dir, { executablePath: "/usr/bin/chromium", headless: true, args: [...BASE, ...flags], viewport: { width: 1280, height: 1000 } });
  return { ctx, close: async () => { await ctx.close(); rmSync(dir, { recursive: true, force: true }); } };
}

/// Pixel colour counts in a PNG screenshot of the canvas, by decoding it in the page.
async function colourShare(page, png, rgb, tol = 40) {
  return page.evaluate(async ({ b64, rgb, tol }) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height);
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, img.width, img.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - rgb[0]) <= tol && Math.abs(d[i + 1] - rgb[1]) <= tol && Math.abs(d[i + 2] - rgb[2]) <= tol) n++;
    }
    return n / (d.length / 4);
  }, { b64: png.toString("base64"), rgb, tol });
}

// A served site, a fresh browser and a page on `query` that has started (or
// shown an error), with a scratch folder; all closed and removed after `t`.
async function openPage(t, query) {
  const server = await serve();
  const { ctx, close } = await launch([]);
  const tmp = mkdtempSync(join(tmpdir(), "recna-test-"));
  t.after(async () => { await close(); server.stop(); rmSync(tmp, { recursive: true, force: true }); });
  const page = await ctx.newPage();
  await page.goto(`${server.url}${query}`);
  await page.waitForFunction(() => window.recnaStats || window.recnaError, null, { timeout: 60000 });
  return { page, tmp, ctx, server };
}

// The E1 demonstrations of `recna collect --seed 1` (45,000 samples, the
// data of the shipped models), collected once into the system's temp folder.
let e1Data = null;
function e1Demonstrations() {
  if (!e1Data) {
    const dir = mkdtempSync(join(tmpdir(), "recna-e1-data-"));
    e1Data = join(dir, "e1-seed1.csv");
    execFileSync(join(root, "target", "release", "recna"), ["collect", "--arena", "assets/arenas/e1.json", "--seed", "1",
      "--out", e1Data], { cwd: root });
    process.on("exit", () => rmSync(dir, { recursive: true, force: true }));
  }
  return e1Data;
}

const stats = (page) => page.evaluate(() => window.recnaStats);
const waitSteps = (page, n) => page.waitForFunction((n) => window.recnaStats && window.recnaStats.step >= n, n, { timeout: 60000 });

function nativeHash(steps, model = "recna-600") {
  const dir = mkdtempSync(join(tmpdir(), "recna-eval-"));
  execFileSync(join(root, "target", "release", "recna"), ["eval", "--model", `assets/models/${model}.json`, "--arena", "assets/arenas/e1.json",
    "--seed", "1", "--steps", String(steps), "--out", dir], { cwd: root });
  const s = JSON.parse(readFileSync(join(dir, "summary.json"), "utf8"));
  rmSync(dir, { recursive: true, force: true });
  return s.trajectory_hash;
}

for (const [backend, flags, expect] of [["webgl", [], "gl"], ["webgpu", WEBGPU, "browserwebgpu"]]) {
  test(`page on ${backend}`, async (t) => {
    const server = await serve();
    const { ctx, close } = await launch(flags);
    t.after(async () => { await close(); server.stop(); });
    const page = await ctx.newPage();
    const errors = [];
    page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
    page.on("pageerror", (e) => errors.push(String(e)));
    const modules = [];
    page.on("request", (r) => { if (r.url().endsWith(".wasm")) modules.push(new URL(r.url()).pathname.split("/").slice(-2).join("/")); });
    await page.goto(`${server.url}?backend=${backend}`);
    await page.waitForFunction(() => window.recnaStats || window.recnaError, null, { timeout: 60000 });
    assert.equal(await page.evaluate(() => window.recnaError), undefined, "the page started");
    const s0 = await stats(page);
    assert.equal(s0.backend, expect);
    // WebGPU runs on the WebGPU-only module, WebGL2 on the one with wgpu's GL backend.
    assert.deepEqual(modules, [backend === "webgpu" ? "pkg/recna_viewer_bg.wasm" : "pkg-webgl/recna_viewer_bg.wasm"]);
    await waitSteps(page, 200);
    const canvas = page.locator("#view");
    const shot1 = await canvas.screenshot({ path: join(out, `${backend}-running.png`) });
    // Arena and robot are drawn: blue walls and the red robot in real pixels.
    assert.ok(await colourShare(page, shot1, [40, 70, 200]) > 0.05, "blue obstacles visible");
    assert.ok(await colourShare(page, shot1, [200, 30, 40], 30) > 0.0002, "red robot visible");
    // The switch changes the reported behaviour and the trail colour.
    assert.equal((await stats(page)).behavior, "EE");
    await page.click("#switch");
    assert.equal((await stats(page)).behavior, "TS");
    const at = (await stats(page)).step;
    await waitSteps(page, at + 400);
    const shot2 = await canvas.screenshot({ path: join(out, `${backend}-ts.png`) });
    assert.ok(await colourShare(page, shot2, [230, 120, 0], 30) > 0.0005, "orange TS trail visible");
    // The heatmap of all units draws (its saturated red and blue, which nothing else uses).
    const [red, blue] = [[178, 24, 43], [33, 102, 172]];
    const before = [await colourShare(page, shot2, red, 15), await colourShare(page, shot2, blue, 15)];
    await page.check("#heatmap");
    const ht = (await stats(page)).step;
    await waitSteps(page, ht + 300);
    const shot3 = await canvas.screenshot({ path: join(out, `${backend}-heatmap.png`) });
    const after = [await colourShare(page, shot3, red, 15), await colourShare(page, shot3, blue, 15)];
    assert.ok(after[0] > before[0] + 0.003 && after[1] > before[1] + 0.003, `heatmap colours: ${before} before, ${after} after`);
    await page.uncheck("#heatmap");
    // Pause stops the step counter.
    await page.click("#pause");
    const p1 = (await stats(page)).step;
    await page.waitForTimeout(400);
    const p2 = (await stats(page)).step;
    assert.equal(p1, p2, "paused");
    assert.equal((await stats(page)).paused, true);
    // Another model loads.
    await page.selectOption("#model", "100");
    await page.waitForFunction(() => window.recnaStats.units === 100, null, { timeout: 30000 });
    // The default pipeline's model reads distances in the proximity coding
    // (libm's exp): the protocol's first 3,000 steps give native's bits too.
    await page.selectOption("#model", "600-dagger");
    await page.waitForFunction(() => window.recnaStats.units === 600, null, { timeout: 30000 });
    await page.check("#protocol");
    const proximity = await page.evaluate((n) => { window.recna.run_steps(n); return JSON.parse(window.recna.stats()).trajectory_hash; }, 3000);
    assert.equal(proximity, nativeHash(3000, "recna-600-dagger"), "the default model: browser trajectory = native trajectory");
    await page.uncheck("#protocol");
    await page.selectOption("#model", "100");
    await page.waitForFunction(() => window.recnaStats.units === 100, null, { timeout: 30000 });
    // Same run as native: the protocol with the 600-unit model, seed 1.
    await page.selectOption("#model", "600");
    await page.waitForFunction(() => window.recnaStats.units === 600, null, { timeout: 30000 });
    await page.check("#protocol");
    const steps = 6000;
    const steal0 = stealSeconds();
    const t0 = Date.now();
    const hash = await page.evaluate((n) => { window.recna.run_steps(n); return JSON.parse(window.recna.stats()).trajectory_hash; }, steps);
    const rate = steps / ((Date.now() - t0) / 1000);
    const steal = stealSince(steal0);
    console.log(`${backend}: ${rate.toFixed(0)} steps/s (600 units, rendering paused; host steal ${steal} s); fps at default speed logged below`);
    recordSpeed(`${backend}-steps-per-second-6000`, Math.round(rate), `${backend}: steps a second at 600 units over 6,000 steps, rendering paused (target 15,000)`, steal);
    assert.equal(hash, nativeHash(steps), "browser trajectory = native trajectory");
    await page.uncheck("#protocol");
    // The page's protocol evaluation is `recna eval`'s run (20,000 steps).
    const evSteal0 = stealSeconds();
    await page.click("#evaluate");
    await page.waitForFunction(() => window.recnaEvaluation, null, { timeout: 60000 });
    const evSteal = stealSince(evSteal0);
    const ev = await page.evaluate(() => window.recnaEvaluation);
    assert.equal(ev.steps, 20000);
    // A second, longer window than the 6,000 steps above: the whole run in one call.
    console.log(`${backend}: ${(ev.steps / ev.seconds).toFixed(0)} steps/s over the 20,000-step evaluation (600 units, one call)`);
    recordSpeed(`${backend}-steps-per-second-20000`, Math.round(ev.steps / ev.seconds), `${backend}: steps a second at 600 units over the page's 20,000-step evaluation (target 15,000)`, evSteal);
    assert.equal(ev.trajectory_hash, nativeHash(20000), "the page's evaluation = recna eval");
    assert.match(await page.locator("#evaluation").textContent(), /E1, 600 units, seed 1: (correct|not correct)/);
    // Beside it, the shipped Table III row (docs/results/table.json) of this model and arena.
    const row = JSON.parse(readFileSync(join(root, "docs", "results", "table.json"), "utf8")).rows
      .find((x) => x.setting === "recna" && x.size === 600 && x.arena === "E1");
    await page.waitForFunction(() => /shipped results/.test(document.getElementById("evaluation").textContent));
    assert.match(await page.locator("#evaluation").textContent(),
      new RegExp(`shipped results \\(recna reproduce: reservoir seeds 1-5, noise seed 1\\): ${row.correct_percent.toFixed(0)} % correct, ${row.captures.toFixed(1)} captures`));
    await page.click("#pause");
    await page.waitForTimeout(1000);
    const fps = await page.evaluate(() => Number(document.getElementById("status").textContent.match(/(\d+) fps/)[1]));
    console.log(`${backend}: ${fps} fps at 10 steps/frame`);
    assert.deepEqual(errors, [], "no console errors");
  });
}

// Issue 13's size bar: each module the page loads within 1 MB gzipped, both
// by GNU gzip -9 (as web/build.sh prints it) and by zlib's deflate at level 9
// (node's gzipSync; what most servers use, and it packs this code about 1 %
// worse). Both modules are measured and recorded before either is held to it.
test("the wasm modules are within 1 MB gzipped", () => {
  const sizes = [];
  for (const [name, pkg] of [["webgpu", "pkg"], ["webgl", "pkg-webgl"]]) {
    const file = join(dist, pkg, "recna_viewer_bg.wasm");
    const wasm = readFileSync(file);
    const gz = execFileSync("gzip", ["-9", "-c", file], { maxBuffer: 1 << 26 }).length;
    const zlib = gzipSync(wasm, { level: 9 }).length;
    console.log(`${name}: wasm ${wasm.length} bytes, ${gz} gzipped (gzip -9), ${zlib} by zlib at level 9`);
    recordSpeed(`wasm-bytes-${name}`, wasm.length, `${name}: the module's bytes (${pkg}/recna_viewer_bg.wasm)`);
    recordSpeed(`wasm-gzipped-bytes-${name}`, gz, `${name}: the module by gzip -9, bytes (target 1,000,000)`);
    recordSpeed(`wasm-zlib9-bytes-${name}`, zlib, `${name}: the module by zlib at level 9 (node's gzipSync), bytes (target 1,000,000)`);
    sizes.push([pkg, gz, zlib]);
  }
  for (const [pkg, gz, zlib] of sizes) {
    assert.ok(gz <= 1_000_000, `${pkg}: ${gz} bytes by gzip -9, over 1 MB`);
    assert.ok(zlib <= 1_000_000, `${pkg}: ${zlib} bytes by zlib at level 9, over 1 MB`);
  }
});

test("a bad model URL shows an error message", async (t) => {
  const server = await serve();
  const { ctx, close } = await launch([]);
  t.after(async () => { await close(); server.stop(); });
  const page = await ctx.newPage();
  await page.goto(`${server.url}?backend=webgl&model=models/nope.json`);
  await page.waitForFunction(() => window.recnaError, null, { timeout: 30000 });
  const text = await page.locator("#error").textContent();
  assert.match(text, /nope\.json.*404/);
  assert.equal(await page.locator("#error").isVisible(), true);
  await page.locator(".stage").screenshot({ path: join(out, "bad-model.png") });
});

test("the site works from a sub-path (relative URLs only)", async (t) => {
  // Serve web/ so the site lives under /dist/.
  const server = await serve(join(root, "web"));
  const { ctx, close } = await launch([]);
  t.after(async () => { await close(); server.stop(); });
  const page = await ctx.newPage();
  await page.goto(`${server.url}dist/?backend=webgl`);
  await page.waitForFunction(() => window.recnaStats || window.recnaError, null, { timeout: 60000 });
  assert.equal(await page.evaluate(() => window.recnaError), undefined);
  await waitSteps(page, 50);
  assert.equal((await stats(page)).units, 600);
});

test("a person drives with the arrow keys, records a demonstration, and recna train fits its CSV", async (t) => {
  const { page, tmp } = await openPage(t, "?backend=webgl");
  await page.check("#person");
  assert.equal((await stats(page)).driver, "person");
  await page.click("#record");
  const at = (await stats(page)).step;
  await page.keyboard.down("ArrowLeft");
  await waitSteps(page, at + 300);
  await page.keyboard.up("ArrowLeft");
  await waitSteps(page, at + 400);
  await page.click("#record");
  const r = await page.evaluate(() => window.recnaRecordings);
  assert.equal(r.recording, null, "stopped");
  assert.equal(r.recordings.length, 1);
  assert.equal(r.recordings[0].source, "person");
  assert.equal(r.recordings[0].behavior, "ee");
  assert.ok(r.recordings[0].steps >= 400, `${r.recordings[0].steps} steps recorded`);
  assert.equal(await page.locator("#recordings tbody tr").count(), 1, "the panel lists it");
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download")]);
  const csv = join(tmp, "demo.csv");
  await download.saveAs(csv);
  const rows = readFileSync(csv, "utf8").trim().split("\n");
  assert.ok(rows[0].startsWith("step,behavior,d0,"), "the collect CSV's header");
  const turn = rows[0].split(",").indexOf("turn");
  const turns = rows.slice(1).map((l) => Number(l.split(",")[turn]));
  assert.ok(turns.filter((x) => x === 15).length >= 250, "the held left arrow turned 15° a step");
  assert.ok(turns.filter((x) => x === 0).length >= 50, "released, the robot went straight");
  execFileSync(join(root, "target", "release", "recna"), ["train", "--data", csv, "--reservoir", "50", "--out", join(tmp, "m.json")], { cwd: root });
  assert.ok(JSON.parse(readFileSync(join(tmp, "m.json"), "utf8")).readout, "recna train fitted the recording");
  // The downloaded file uploads again as a recording, row for row.
  await page.setInputFiles("#upload", csv);
  await page.waitForFunction(() => window.recnaRecordings.recordings.length === 2);
  const up = (await page.evaluate(() => window.recnaRecordings)).recordings[1];
  assert.deepEqual([up.source, up.steps], ["file", r.recordings[0].steps]);
  const both = await page.evaluate(() => window.recna.recordings_csv());
  assert.equal(both.trim().split("\n").length, 1 + 2 * (rows.length - 1), "both recordings in one CSV");
  // A file that is not a collect CSV is refused in words, naming it.
  const bad = join(tmp, "notes.csv");
  writeFileSync(bad, "hello,world\n1,2\n");
  await page.setInputFiles("#upload", bad);
  await page.waitForFunction(() => window.recnaError);
  assert.match(await page.locator("#error").textContent(), /notes\.csv/);
  assert.equal((await page.evaluate(() => window.recnaRecordings)).recordings.length, 2, "nothing added");
  // The message lies over the arena; a click puts it away (else it would
  // take the pointer below, where the robot may be).
  await page.click("#error");
  assert.equal(await page.locator("#error").isHidden(), true, "dismissed by a click");
  for (let i = 0; i < 2; i++) await page.click("#recordings tbody button");
  assert.equal(await page.locator("#recordings tbody tr").count(), 0, "removed");
  assert.equal(await page.locator("#download").isDisabled(), true);
  // The mouse steers too: held down on the arena, the robot turns toward the
  // pointer, 15° a step at most. Paused and stepped with S, so it is exact.
  await page.click("#pause");
  // A held step (the pause after a behaviour switch) does not turn: step
  // out of one first (where the page was paused depends on its speed).
  const holding = () => page.evaluate(() => JSON.parse(window.recna.stats()).holding);
  for (let i = 0; i < 20 && (await holding()); i++) await page.keyboard.press("s");
  assert.ok(!(await holding()), "out of the switch's pause");
  const pose = () => page.evaluate(() => {
    const mid = JSON.parse(window.recna.rays())[8]; // the straight-ahead ray
    return { x: mid[0], y: mid[1], h: Math.atan2(mid[3] - mid[1], mid[2] - mid[0]) };
  });
  const p0 = await pose();
  // A point 143° to the right, or to the left where that lies outside the
  // arena (where the robot stands, and so that, depends on the page's speed
  // above; a press outside the canvas would steer nothing).
  const { lo, hi } = await page.evaluate(() => JSON.parse(window.recna.arena_view()));
  const pointAt = (side) => [p0.x + 50 * Math.cos(p0.h + 2.5 * side), p0.y + 50 * Math.sin(p0.h + 2.5 * side)];
  const inside = ([x, y]) => x > lo[0] && x < hi[0] && y > lo[1] && y < hi[1];
  const side = inside(pointAt(-1)) ? -1 : 1;
  const aim = pointAt(side);
  assert.ok(inside(aim), `a point 143° to one side inside the arena: ${aim} from ${JSON.stringify(p0)}`);
  // The panels above may have scrolled the page (by 553 px in one run, the
  // press then landing above the window): bring the whole canvas into view.
  await page.evaluate(() => document.getElementById("view").scrollIntoView({ block: "start" }));
  const px = await page.evaluate(([x, y]) => {
    const { lo, hi, viewport: v } = JSON.parse(window.recna.arena_view());
    const c = document.getElementById("view");
    const r = c.getBoundingClientRect();
    const [cx, cy] = [v.x + ((x - lo[0]) / (hi[0] - lo[0])) * v.w, v.y + ((hi[1] - y) / (hi[1] - lo[1])) * v.h];
    return [r.left + (cx * r.width) / c.width, r.top + (cy * r.height) / c.height];
  }, aim);
  await page.mouse.move(px[0], px[1]);
  await page.mouse.down();
  const step0 = (await stats(page)).step;
  const headings = [];
  for (let i = 0; i < 12; i++) {
    await page.keyboard.press("s");
    headings.push((await pose()).h);
  }
  await page.mouse.up();
  assert.equal((await stats(page)).step, step0 + 12, "twelve single steps");
  const wrap = (a) => Math.atan2(Math.sin(a), Math.cos(a));
  const deg = (a) => (wrap(a) * 180) / Math.PI;
  const mouseTurns = headings.map((h, i) => deg(h - (i ? headings[i - 1] : p0.h)));
  assert.ok(
    mouseTurns.slice(0, 9).every((d) => Math.abs(d - 15 * side) < 1e-6),
    `full ${side < 0 ? "right" : "left"} turns toward the pointer: ${mouseTurns}`,
  );
  const last = headings[11];
  const p1 = await pose();
  const off = deg(Math.atan2(aim[1] - p1.y, aim[0] - p1.x) - last);
  assert.ok(Math.abs(off) < 15, `heading ${off}° off the pointer after 12 steps`);
});

test("a generated arena in the page is recna arena's, byte for byte, and a link reproduces it", async (t) => {
  const { page, tmp, ctx, server } = await openPage(t, "?backend=webgl");
  await page.fill("#arena-seed", "2000");
  await page.click("#random-arena");
  await page.waitForFunction(() => window.recnaStats.arena !== "E1", null, { timeout: 30000 });
  const name = (await stats(page)).arena;
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-arena")]);
  const mine = join(tmp, "page.json");
  await download.saveAs(mine);
  const cli = join(tmp, "cli.json");
  execFileSync(join(root, "target", "release", "recna"), ["arena", "--seed", "2000", "--out", cli], { cwd: root });
  assert.ok(readFileSync(mine).equals(readFileSync(cli)), "the page's arena file = recna arena --seed 2000");
  // Uploaded again, the arena downloads as the same bytes.
  await page.selectOption("#arena", "e2");
  await page.waitForFunction(() => window.recnaStats.arena === "E2", null, { timeout: 30000 });
  await page.setInputFiles("#upload-arena", mine);
  await page.waitForFunction((n) => window.recnaStats.arena === n, name, { timeout: 30000 });
  const [again0] = await Promise.all([page.waitForEvent("download"), page.click("#download-arena")]);
  const reup = join(tmp, "reupload.json");
  await again0.saveAs(reup);
  assert.ok(readFileSync(reup).equals(readFileSync(mine)), "an uploaded arena downloads byte for byte");
  await page.fill("#arena-seed", "2000");
  await page.selectOption("#arena", "random");
  await page.waitForFunction((n) => window.recnaStats.arena === n, name, { timeout: 30000 });
  // The next one, and a link that opens it.
  await page.click("#random-arena");
  await page.waitForFunction((n) => window.recnaStats.arena !== n, name, { timeout: 30000 });
  const next = (await stats(page)).arena;
  // The address bar follows the menus: it is the link to this run.
  await page.selectOption("#model", "200");
  await page.waitForFunction(() => window.recnaStats.units === 200, null, { timeout: 30000 });
  const link = new URL(page.url());
  assert.deepEqual([link.searchParams.get("arena"), link.searchParams.get("arena-seed"), link.searchParams.get("model")], ["random", "2001", "200"]);
  const page3 = await ctx.newPage();
  await page3.goto(link.href);
  await page3.waitForFunction(() => window.recnaStats || window.recnaError, null, { timeout: 60000 });
  assert.deepEqual([(await stats(page3)).arena, (await stats(page3)).units], [next, 200], "the copied link opens the same arena and model");
  await page3.close();
  const page2 = await ctx.newPage();
  await page2.goto(`${server.url}?backend=webgl&arena=random&arena-seed=2001`);
  await page2.waitForFunction(() => window.recnaStats || window.recnaError, null, { timeout: 60000 });
  assert.equal((await stats(page2)).arena, next);
  // Models in and out: the shipped file downloads as itself; another uploads.
  const [dm] = await Promise.all([page2.waitForEvent("download"), page2.click("#download-model")]);
  const model = join(tmp, "model.json");
  await dm.saveAs(model);
  assert.ok(readFileSync(model).equals(readFileSync(join(root, "assets", "models", "recna-600-dagger.json"))), "the default model file, byte for byte");
  await page2.setInputFiles("#upload-model", join(root, "assets", "models", "recna-100.json"));
  await page2.waitForFunction(() => window.recnaStats.units === 100, null, { timeout: 30000 });
  const [dm2] = await Promise.all([page2.waitForEvent("download"), page2.click("#download-model")]);
  const again = join(tmp, "again.json");
  await dm2.saveAs(again);
  assert.ok(readFileSync(again).equals(readFileSync(join(root, "assets", "models", "recna-100.json"))), "an uploaded model downloads byte for byte");
  // A broken arena file is refused with the loader's words; the run goes on.
  const broken = join(tmp, "broken.json");
  const spec = JSON.parse(readFileSync(cli, "utf8"));
  spec.start.heading_deg = "north";
  writeFileSync(broken, JSON.stringify(spec));
  await page2.setInputFiles("#upload-arena", broken);
  await page2.waitForFunction(() => !document.getElementById("error").hidden);
  assert.match(await page2.locator("#error").textContent(), /broken\.json.*heading_deg/);
  assert.equal((await stats(page2)).arena, next, "the arena is unchanged");
  // Dropped on the page, a model file becomes the model and an arena file the arena.
  const drop = (name, text) => page2.evaluate(([name, text]) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], name, { type: "application/json" }));
    window.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
  }, [name, text]);
  await drop("recna-200.json", readFileSync(join(root, "assets", "models", "recna-200.json"), "utf8"));
  await page2.waitForFunction(() => window.recnaStats.units === 200, null, { timeout: 30000 });
  await drop("e3.json", readFileSync(join(root, "assets", "arenas", "e3.json"), "utf8"));
  await page2.waitForFunction(() => window.recnaStats.arena === "E3-pillars", null, { timeout: 30000 });
});

test("a model trained in the page (in a worker, the page running on) is recna train's, bit for bit, and drives", async (t) => {
  const { page, tmp } = await openPage(t, "?backend=webgl");
  assert.equal(await page.locator("#train").isDisabled(), true, "nothing to train on yet");
  // The shipped models' E1 demonstrations (recna collect --seed 1: 45,000 samples).
  await page.setInputFiles("#upload", e1Demonstrations());
  await page.waitForFunction(() => window.recnaRecordings.recordings.length === 1, null, { timeout: 60000 });
  const [dl] = await Promise.all([page.waitForEvent("download"), page.click("#download")]);
  const csv = join(tmp, "recna-demonstrations.csv");
  await dl.saveAs(csv);
  // Every drawn frame's time and step, to see the page keep drawing and the
  // run keep its pace while the workers train.
  await page.evaluate(() => { window.drawLog = []; window.recnaOnDraw = (t) => window.drawLog.push([t, window.recnaStats.step]); });
  // 200 units (issue 12's check), 100 (the dense spectral path), 600 (the speed the README reports).
  for (const [units, seed] of [[200, 3], [100, 2], [600, 1]]) {
    await page.fill("#train-units", String(units));
    await page.fill("#train-seed", String(seed));
    await page.evaluate(() => { window.recnaTrained = null; });
    const trainSteal0 = stealSeconds();
    await page.click("#train");
    await page.waitForFunction(() => window.recnaTrained || window.recnaError, null, { timeout: 120000, polling: 100 });
    const trainSteal = stealSince(trainSteal0);
    assert.equal(await page.evaluate(() => window.recnaError || null), null);
    const trained = await page.evaluate(() => window.recnaTrained);
    const status = await page.locator("#train-status").textContent();
    assert.match(status, new RegExp(`trained ${units} units in [0-9.]+ s on ${trained.workers} workers? `));
    // The harvest is split over two workers where the browser has two cores
    // (the readout, compared with recna train's below, is the same bits).
    const cores = await page.evaluate(() => navigator.hardwareConcurrency || 1);
    assert.equal(trained.workers, cores >= 2 ? 2 : 1, `${cores} cores`);
    // While the workers trained, the page kept stepping and drawing (4
    // frames a second while the workers take every core): no gap of a
    // second without a frame, the window's edges counted, and the run moved.
    // A training shorter than two frame intervals (100 units on a fast CPU:
    // 0.15 s) may see no frame; a longer one (600 units: 1-3 s) must, since
    // the gap alone, capped by the window, cannot catch a stalled page in a
    // window under a second.
    const f = await page.evaluate(([t0, t1]) => {
      const inside = window.drawLog.filter(([t]) => t >= t0 && t <= t1);
      const before = window.drawLog.filter(([t]) => t < t0);
      const times = [t0, ...inside.map(([t]) => t), t1];
      // Steps a second over frames `l` (a new model restarts the count).
      const rate = (l) => l.length > 1
        ? 1000 * l.slice(1).reduce((n, [, s], i) => n + (s >= l[i][1] ? s - l[i][1] : s), 0) / (l.at(-1)[0] - l[0][0]) : 0;
      return { n: inside.length, gap: Math.max(...times.slice(1).map((t, i) => t - times[i])),
        during: rate([...before.slice(-1), ...inside]), before: rate(before.slice(-20)) };
    }, [trained.started, trained.started + 1000 * trained.seconds]);
    console.log(`in-page training, ${units} units on 45,000 samples, ${trained.workers} workers: ${trained.seconds.toFixed(2)} s, ` +
      `${f.n} frames drawn meanwhile (longest gap ${(f.gap / 1000).toFixed(2)} s), the run at ${f.during.toFixed(0)} steps/s ` +
      `(${f.before.toFixed(0)} before)`);
    recordSpeed(`in-page-training-${units}`, Number(trained.seconds.toFixed(3)),
      `in-page training, ${units} units on 45,000 samples, ${trained.workers} workers, seconds${units === 600 ? " (target 3)" : ""}`, trainSteal);
    assert.ok(f.gap <= 1000 && (f.n >= 1 || trained.seconds <= 0.5),
      `the page drew ${f.n} frames in ${trained.seconds.toFixed(2)} s of training, the longest gap ${f.gap.toFixed(0)} ms`);
    if (f.n >= 1) assert.ok(f.during > 0, "the run went on while training");
    // The trained model drives: it is the page's model now, and the run moves.
    await page.waitForFunction((u) => window.recnaStats.units === u, units, { timeout: 30000 });
    const at = (await stats(page)).step;
    await waitSteps(page, at + 50);
    const [dm] = await Promise.all([page.waitForEvent("download"), page.click("#download-model")]);
    const mine = join(tmp, `page-${units}.json`);
    await dm.saveAs(mine);
    const native = join(tmp, `native-${units}.json`);
    execFileSync(join(root, "target", "release", "recna"), ["train", "--data", csv, "--reservoir", String(units), "--seed", String(seed),
      "--out", native], { cwd: root });
    const [p, n] = [mine, native].map((f) => JSON.parse(readFileSync(f, "utf8")));
    assert.deepEqual(p.reservoir, n.reservoir, `${units} units: the reservoir (settings, scale, checksum)`);
    assert.deepEqual(p.readout, n.readout, `${units} units: the readout, weight for weight`);
    for (const k of ["samples", "nmse", "ridge_used", "data_hash"]) assert.equal(p.training[k], n.training[k], `${units} units: training.${k}`);
    assert.deepEqual(p.training.data_files, ["recna-demonstrations.csv"]);
  }
});

test("the teachers condition in the page's arena (in the worker) as recna collect does, then drive and record", async (t) => {
  const { page, tmp } = await openPage(t, "?backend=webgl&arena=random&arena-seed=2003&seed=4");
  await page.evaluate(() => { window.drawLog = []; window.recnaOnDraw = (t) => window.drawLog.push(t); });
  await page.click("#condition");
  await page.waitForFunction(() => window.recnaConditioned || window.recnaError, null, { timeout: 120000, polling: 100 });
  assert.equal(await page.evaluate(() => window.recnaError || null), null);
  const c = await page.evaluate(() => window.recnaConditioned);
  const frames = await page.evaluate(([t0, t1]) => window.drawLog.filter((t) => t >= t0 && t <= t1).length, [c.started, c.started + 1000 * c.seconds]);
  console.log(`in-page conditioning of both teachers (2 x 30,000 steps): ${c.seconds.toFixed(2)} s, ${frames} frames drawn meanwhile`);
  assert.ok(frames >= 2, `the page drew ${frames} frames while conditioning`);
  assert.match(await page.locator("#condition-status").textContent(), /conditioned both teachers in .* in [0-9.]+ s/);
  // recna collect conditions the same pair: the same curves, block for block.
  const arena = join(tmp, "arena.json");
  execFileSync(join(root, "target", "release", "recna"), ["arena", "--seed", "2003", "--out", arena], { cwd: root });
  const curves = join(tmp, "curves.json");
  execFileSync(join(root, "target", "release", "recna"), ["collect", "--arena", arena, "--seed", "4", "--steps", "1",
    "--curves", curves, "--out", join(tmp, "d.csv")], { cwd: root });
  assert.deepEqual(c.curves, JSON.parse(readFileSync(curves, "utf8")), "the page's learning curves = recna collect --curves");
  // They drive, and a recording of them is labelled theirs.
  await page.check("#teacher");
  await page.click("#record");
  const at = (await stats(page)).step;
  await waitSteps(page, at + 300);
  await page.click("#record");
  const r = await page.evaluate(() => window.recnaRecordings);
  assert.equal(r.recordings.length, 1);
  assert.match(r.recordings[0].source, /teacher/);
  assert.equal((await stats(page)).driver, "teacher");
});

test("the arena editor: an added box stops the rays, an invalid edit shows the loader's message, a drag moves a shape", async (t) => {
  const { page, tmp } = await openPage(t, "?backend=webgl");
  await page.click("#pause");
  await page.check("#edit");
  // Canvas pixels of an arena point, through the handle's layout, to page coordinates.
  const at = async (x, y) => page.evaluate(([x, y]) => {
    const { lo, hi, viewport: v } = JSON.parse(window.recna.arena_view());
    const c = document.getElementById("overlay");
    const r = c.getBoundingClientRect();
    const px = v.x + ((x - lo[0]) / (hi[0] - lo[0])) * v.w;
    const py = v.y + ((hi[1] - y) / (hi[1] - lo[1])) * v.h;
    return [r.left + (px * r.width) / c.width, r.top + (py * r.height) / c.height];
  }, [x, y]);
  const rays = async () => JSON.parse(await page.evaluate(() => window.recna.rays()));
  // E1's start pose is (22.5, 60) heading down (-y); nothing is between it and the bottom wall at y = 0.
  const onBox = (rs, y) => rs.filter(([, , x1, y1, hit]) => hit === "Obstacle" && Math.abs(y1 - y) < 0.01 && x1 > 14 && x1 < 31);
  assert.equal(onBox(await rays(), 48).length, 0, "no ray ends at y = 48 before the edit");
  let [px, py] = await at(22.5, 40);
  await page.mouse.click(px, py);
  await page.click("#add-box");
  await page.waitForFunction(() => window.recnaEditor && window.recnaEditor.valid && /valid/.test(window.recnaEditor.message));
  const hitting = onBox(await rays(), 48);
  assert.ok(hitting.length >= 3, `${hitting.length} rays end on the new box's top face (y = 48)`);
  // A box over the start pose: the loader refuses it, says why, and the run keeps its arena.
  [px, py] = await at(22.5, 60);
  await page.mouse.click(px, py);
  await page.click("#add-box");
  await page.waitForFunction(() => window.recnaEditor && !window.recnaEditor.valid);
  const message = await page.locator("#edit-status").textContent();
  assert.match(message, /✗ .*start/, message);
  assert.equal(onBox(await rays(), 48).length, hitting.length, "the run kept the last valid arena");
  await page.keyboard.press("Delete");
  await page.waitForFunction(() => window.recnaEditor.valid);
  // Drag the first box 10 d.u. to the right (its centre from x = 22.5 to 32.5).
  [px, py] = await at(22.5, 40);
  const [qx, qy] = await at(32.5, 40);
  await page.mouse.move(px, py);
  await page.mouse.down();
  await page.mouse.move(qx, qy, { steps: 5 });
  await page.mouse.up();
  await page.waitForFunction(() => window.recnaEditor.valid);
  const [dl] = await Promise.all([page.waitForEvent("download"), page.click("#download-arena")]);
  const file = join(tmp, "edited.json");
  await dl.saveAs(file);
  const spec = JSON.parse(readFileSync(file, "utf8"));
  assert.equal(spec.name, "E1 (edited)");
  const box = spec.obstacles[spec.obstacles.length - 1].box;
  assert.ok(Math.abs(box.min[0] - 24.5) < 0.6 && Math.abs(box.max[0] - 40.5) < 0.6 && Math.abs(box.min[1] - 32) < 0.6,
    `the dragged box lies at ${JSON.stringify(box)}`);
  // The edited file is a valid arena for the CLI too, and comes back in byte for byte.
  execFileSync(join(root, "target", "release", "recna"), ["eval", "--model", "assets/models/recna-100.json", "--arena", file,
    "--seed", "1", "--steps", "200", "--out", join(tmp, "eval")], { cwd: root });
  await page.uncheck("#edit");
  await page.setInputFiles("#upload-arena", file);
  await page.waitForFunction(() => window.recnaStats.arena === "E1 (edited)");
  const [dl2] = await Promise.all([page.waitForEvent("download"), page.click("#download-arena")]);
  const again = join(tmp, "again.json");
  await dl2.saveAs(again);
  assert.ok(readFileSync(again).equals(readFileSync(file)), "download, upload, download: the same bytes");
});

test("a third behaviour: named, demonstrated with the keyboard, trained in the page as recna train --taught-behavior does, and driven", async (t) => {
  const { page, tmp } = await openPage(t, "?backend=webgl");
  await page.setInputFiles("#upload", e1Demonstrations());
  await page.waitForFunction(() => window.recnaRecordings.recordings.length === 1, null, { timeout: 60000 });
  await page.fill("#behavior-name", "no/slash");
  await page.click("#add-behavior");
  await page.waitForFunction(() => window.recnaError);
  assert.match(await page.locator("#error").textContent(), /not a behaviour name/);
  await page.evaluate(() => { window.recnaError = undefined; });
  await page.fill("#behavior-name", "circle left");
  await page.click("#add-behavior");
  await page.waitForFunction(() => window.recnaStats.behavior_index === 2);
  assert.equal((await stats(page)).behavior_name, "circle left");
  assert.deepEqual(await page.evaluate(() => [...document.getElementById("behavior").options].map((o) => o.textContent)), ["EE", "TS", "circle left"]);
  // Demonstrate it: hold ← (15° a step) for 1,500 steps.
  await page.selectOption("#speed", "50");
  await page.check("#person");
  await page.click("#record");
  const at = (await stats(page)).step;
  await page.keyboard.down("ArrowLeft");
  await waitSteps(page, at + 1500);
  await page.keyboard.up("ArrowLeft");
  await page.click("#record");
  const r = await page.evaluate(() => window.recnaRecordings.recordings);
  assert.deepEqual([r.length, r[1].source, r[1].behavior], [2, "person", "taught"]);
  assert.equal(await page.locator("#recordings tbody tr:nth-child(2) td:nth-child(3)").textContent(), "circle left");
  await page.uncheck("#person");
  await page.fill("#train-units", "200");
  await page.fill("#train-seed", "1");
  await page.evaluate(() => { window.recnaTrained = null; });
  await page.click("#train");
  await page.waitForFunction(() => window.recnaTrained || window.recnaError, null, { timeout: 120000, polling: 100 });
  assert.equal(await page.evaluate(() => window.recnaError || null), null);
  const [dm] = await Promise.all([page.waitForEvent("download"), page.click("#download-model")]);
  const mine = join(tmp, "page.json");
  await dm.saveAs(mine);
  const [dc] = await Promise.all([page.waitForEvent("download"), page.click("#download")]);
  const csv = join(tmp, "recna-demonstrations.csv");
  await dc.saveAs(csv);
  const native = join(tmp, "native.json");
  execFileSync(join(root, "target", "release", "recna"), ["train", "--data", csv, "--reservoir", "200", "--seed", "1",
    "--taught-behavior", "circle left", "--out", native], { cwd: root });
  const [p, n] = [mine, native].map((f) => JSON.parse(readFileSync(f, "utf8")));
  assert.deepEqual([p.version, p.behaviors], [3, ["ee", "ts", "circle left"]]);
  assert.deepEqual(p.reservoir, n.reservoir);
  assert.deepEqual(p.readout, n.readout, "the readout, weight for weight");
  assert.equal(p.training.nmse, n.training.nmse);
  // The trained model drives the third behaviour in the page, and recna eval runs it: it turns left.
  await page.selectOption("#behavior", "2");
  await page.waitForFunction(() => window.recnaStats.behavior_name === "circle left" && window.recnaStats.driver === "recna");
  const meanTurn = (behavior) => {
    const ev = join(tmp, `eval-${behavior}`);
    execFileSync(join(root, "target", "release", "recna"), ["eval", "--model", mine, "--arena", "assets/arenas/e1.json",
      "--behavior", behavior, "--steps", "1000", "--out", ev], { cwd: root });
    const rows = readFileSync(join(ev, "trajectory.csv"), "utf8").trim().split("\n");
    const turn = rows[0].split(",").indexOf("turn");
    const turns = rows.slice(100).map((l) => Number(l.split(",")[turn]));
    return turns.reduce((a, b) => a + b, 0) / turns.length;
  };
  const [taught, ee] = [meanTurn("taught"), meanTurn("ee")];
  console.log(`the page-trained model in E1 (recna eval --behavior): mean turn ${taught.toFixed(2)}° for "circle left" ` +
    `(demonstrated at +15° a step), ${ee.toFixed(2)}° for EE, over 900 steps each`);
  assert.ok(taught > 7 && taught - ee > 5, `mean turn: taught ${taught}, EE ${ee}`);
});

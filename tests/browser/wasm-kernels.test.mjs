// The page's wasm module (web/dist/pkg, built by web/build.sh) in node's V8,
// no browser: its training exports give `recna train`'s bits on one worker
// (both stages in one pass over W: the paired simd128 kernel) and in two
// shares (one state a pass: the one-state kernel), at sizes that leave
// every tail of the kernels' row blocks (4 rows for a pair, 2 for one
// state) and of the 16-lane chunks. The browser tests check 100, 200 and
// 600 units in two workers, and the closed loop at 600.
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "..", "..");
const recna = join(root, "target", "release", "recna");
const pkg = join(root, "web", "dist", "pkg");

test("the wasm training exports give recna train's readout, bit for bit, on one worker and in two shares", async (t) => {
  const tmp = mkdtempSync(join(tmpdir(), "recna-wasm-"));
  t.after(() => rmSync(tmp, { recursive: true, force: true }));
  // Both stages, 1,500 steps each: a short fit that still has both behaviours.
  const csv = join(tmp, "short.csv");
  execFileSync(recna, ["collect", "--arena", "assets/arenas/e1.json", "--seed", "2", "--steps", "1500", "--out", csv], { cwd: root });
  const text = readFileSync(csv, "utf8");
  const m = await import(pathToFileURL(join(pkg, "recna_viewer.js")).href);
  await m.default({ module_or_path: readFileSync(join(pkg, "recna_viewer_bg.wasm")) });
  const d = JSON.parse(m.train_defaults());
  for (const units of [1, 6, 7, 16, 37, 203, 300]) {
    const settings = JSON.stringify({ units, seed: 5, ridge: d.ridge, behavior_scale: d.behavior_scale });
    const one = JSON.parse(JSON.parse(m.train_csv(text, "short.csv", settings, () => {})).model);
    // The page's two workers' calls, here in one module: the data read while
    // the reservoir is drawn, each handed to the other share.
    const samples = m.train_read(text, "short.csv", settings);
    const scale = m.train_draw(settings);
    m.train_begin_scaled(scale, 2, () => {});
    const share = m.train_share_samples(samples, 1, 2, () => {});
    const two = JSON.parse(JSON.parse(m.train_end(share, Uint32Array.from([share.length]))).model);
    const out = join(tmp, `native-${units}.json`);
    execFileSync(recna, ["train", "--data", csv, "--reservoir", String(units), "--seed", "5", "--out", out], { cwd: root, stdio: "ignore" });
    const native = JSON.parse(readFileSync(out, "utf8"));
    for (const [how, model] of [["one worker", one], ["two shares", two]]) {
      assert.deepEqual(model.reservoir, native.reservoir, `${units} units, ${how}: the reservoir`);
      assert.deepEqual(model.readout, native.readout, `${units} units, ${how}: the readout, weight for weight`);
      assert.equal(model.training.nmse, native.training.nmse, `${units} units, ${how}: the NMSE`);
      assert.equal(model.training.data_hash, native.training.data_hash, `${units} units, ${how}: the data's hash`);
    }
  }
});

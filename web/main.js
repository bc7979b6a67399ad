// The page owns the DOM and the controls; the wasm handle owns the run.
import { createEditor, pointerToArena } from "./editor.js";

const params = new URLSearchParams(location.search);
const backend = params.get("backend") || "auto";
// The wasm module: `pkg/` draws on WebGPU only (and is what the workers run:
// they never draw); `pkg-webgl/` adds wgpu's WebGL2 backend (wgpu-core and
// naga, which translate the shaders to GLSL in the page), three times the
// size. The page loads the small one where the browser offers a WebGPU
// adapter and the large one for `?backend=webgl` or when WebGPU fails.
let wasm = null;
async function loadWasm(which) {
  const mod = await import(which === "webgl" ? "./pkg-webgl/recna_viewer.js" : "./pkg/recna_viewer.js");
  await mod.default();
  return mod;
}
// Loads the module for `backend` (see above).
async function pickWasm() {
  const gpu = backend !== "webgl" && navigator.gpu && (await navigator.gpu.requestAdapter().catch(() => null));
  if (!gpu && backend === "webgpu") throw new Error("no WebGPU adapter in this browser (try ?backend=webgl)");
  wasm = await loadWasm(gpu ? "webgpu" : "webgl");
  return gpu ? "webgpu" : "webgl";
}
// Starts the run on the picked module; in "auto", on WebGL2 if WebGPU fails
// to give a surface, an adapter or a device (any other error, a bad model
// file say, is the same on either backend and is shown as it is).
async function startRun(picked, canvas, ...args) {
  try {
    return await wasm.start(canvas, picked, ...args);
  } catch (e) {
    const gpu = /^(cannot draw on the canvas|no \S+ adapter|cannot open the \S+ device)/.test(String(e.message || e));
    if (backend !== "auto" || picked !== "webgpu" || !gpu) throw e;
  }
  // A canvas keeps the first kind of context it gave: WebGL2 needs a new one.
  const fresh = canvas.cloneNode();
  canvas.replaceWith(fresh);
  wasm = await loadWasm("webgl");
  return wasm.start(fresh, "webgl", ...args);
}
const seed = Number(params.get("seed") || 1);
const $ = (id) => document.getElementById(id);
const status = $("status");
let handle = null;
let lastFrame = performance.now();
let fps = 0;
// While a job's workers take every core the browser has (a training on two
// workers on two cores), the page draws BUSY_FPS frames a second, each
// advancing the frames it skipped at the rate before the job, so the run
// keeps its pace and the workers get the cores. In headless Chromium on
// SwiftShader with two cores, drawing every frame, the run fell from about
// 200 to 85 steps/s while the workers trained 600 units on WebGL2, and the
// training took a median 3.55 s against 2.80 s with this (seven pairs,
// alternating; speed log, 2026-12-24).
const BUSY_FPS = 4;
// The frame rate of the frames drawn at the browser's pace (for the run's
// pace), and the one the run follows while the page draws less often (0:
// it draws every frame).
let freeFps = 0;
let paceFps = 0;

function showError(msg) {
  const box = $("error");
  box.textContent = msg;
  box.hidden = false;
  status.textContent = "error: " + msg;
  window.recnaError = msg;
}
// The message lies over the arena: a click on it puts it away (the status
// line keeps it).
$("error").title = "click to dismiss";
$("error").addEventListener("click", () => { $("error").hidden = true; });

async function fetchText(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`cannot load ${url}: HTTP ${r.status}`);
  return r.text();
}

// A link reproduces a run: ?arena=e2 (or ?arena=random&arena-seed=N),
// &model=600-dagger (a shipped model's menu value, or the URL of a model
// file), &seed=3 (the noise seed), &backend=webgl|webgpu. The address bar
// follows the menus, so copying it gives the link.
const isShipped = (v) => [...document.getElementById("model").options].some((o) => o.value === v);
let customModel = params.get("model") && !isShipped(params.get("model")) ? params.get("model") : null;
if (params.get("model") && !customModel) document.getElementById("model").value = params.get("model");
const modelUrl = (choice) => customModel || `models/recna-${choice}.json`;
const arenaUrl = (name) => `arenas/${name}.json`;
if (params.get("arena")) document.getElementById("arena").value = params.get("arena");

function updateUrl() {
  const q = new URLSearchParams(location.search);
  q.set("arena", $("arena").value);
  if ($("arena").value === "random") q.set("arena-seed", $("arena-seed").value);
  else q.delete("arena-seed");
  if (!customModel) q.set("model", $("model").value);
  history.replaceState(null, "", `${location.pathname}?${q}`);
}

// The behaviour selector's options: EE, TS and the taught one, if any.
function refreshBehaviors() {
  const names = JSON.parse(handle.behaviors());
  const select = $("behavior");
  if (select.options.length !== names.length || [...select.options].some((o, i) => o.textContent !== names[i])) {
    select.replaceChildren(...names.map((n, i) => {
      const o = document.createElement("option");
      o.value = String(i);
      o.textContent = n;
      return o;
    }));
  }
}

function refreshStats() {
  if (!handle) return;
  const s = JSON.parse(handle.stats());
  window.recnaStats = s;
  refreshBehaviors();
  if (document.activeElement !== $("behavior")) $("behavior").value = String(s.behavior_index);
  $("switch").textContent = s.behavior === "EE" ? "Switch to TS" : "Switch to EE";
  $("pause").textContent = s.paused ? "Play" : "Pause";
  status.textContent = `step ${s.step} · behaviour ${s.behavior}${s.holding ? " (switch pause)" : ""} · captures ${s.captures} · ` +
    `collisions ${s.collisions} · ${s.units} units · ${s.arena} · ${s.backend} · ${fps.toFixed(0)} fps · trajectory ${s.trajectory_hash}`;
}

function refreshRecordings() {
  if (!handle) return;
  const r = JSON.parse(handle.recordings());
  window.recnaRecordings = r;
  $("record").textContent = r.recording === null ? "● Record" : `■ Stop (${r.recording} steps)`;
  $("download").disabled = r.recordings.length === 0;
  $("train").disabled = r.recordings.length === 0 || busy;
  const body = $("recordings").querySelector("tbody");
  body.replaceChildren(...r.recordings.map((x, i) => {
    const tr = document.createElement("tr");
    const behavior = x.behavior === "taught" ? JSON.parse(handle.behaviors())[2] || "taught" : x.behavior;
    for (const v of [i + 1, x.source, behavior, x.steps, x.captures, x.collisions]) {
      const td = document.createElement("td");
      td.textContent = String(v);
      tr.append(td);
    }
    const del = document.createElement("button");
    del.textContent = "remove";
    del.title = `remove recording ${i + 1}`;
    del.onclick = () => { handle.remove_recording(i); refreshRecordings(); };
    const td = document.createElement("td");
    td.append(del);
    tr.append(td);
    return tr;
  }));
}

// Training and conditioning run in Web Workers (on the WebGPU-only module,
// see above: they never draw); the page keeps stepping and drawing. One job
// at a time; every job has an id, which the worker puts on each message, so
// a late message of an earlier job is never taken for the current one's.
let worker = null;
let jobs = 0;
let busy = false;
const DEMO_CSV = "recna-demonstrations.csv";

// `workers`: how many the job runs on.
function setBusy(on, workers = 0) {
  busy = on;
  paceFps = on && workers >= (navigator.hardwareConcurrency || 1) ? freeFps : 0;
  $("condition").disabled = on;
  refreshRecordings();
}

const newWorker = () => new Worker(new URL("./worker.js", import.meta.url), { type: "module" });

// A job's view: its words in `out`, its progress in `bar` (shown until
// `finish`), and `deliver(done, result)`, which hands the result, the
// seconds since the start and the start (performance.now()) to `done`.
function jobView(bar, out, workers) {
  const say = (text) => { out.textContent = text; };
  setBusy(true, workers);
  bar.value = 0;
  bar.hidden = false;
  const t0 = performance.now();
  const finish = () => { bar.hidden = true; setBusy(false); };
  const deliver = (done, result) => {
    finish();
    try {
      done(result, (performance.now() - t0) / 1000, t0);
    } catch (err) {
      showError(String(err.message || err));
    }
    refreshStats();
  };
  return { say, finish, deliver };
}

// Runs `job` in the worker, showing its progress in `bar` and its words in
// `out`; `done(resultJson, seconds, started)` takes the result.
function runJob(job, bar, out, done) {
  worker ??= newWorker();
  const { say, finish, deliver } = jobView(bar, out, 1);
  const id = ++jobs;
  worker.onmessage = (e) => {
    const m = e.data;
    if (m.id !== id) return;
    if (m.phase) say(`${m.phase}…`);
    else if (m.progress !== undefined) {
      bar.value = m.progress;
      say(`${job.kind === "train" ? "harvesting states" : "conditioning"} ${Math.round(100 * m.progress)} %`);
    } else if (m.error) {
      finish();
      say(`${job.kind === "train" ? "training" : "conditioning"} failed`);
      showError(m.error);
    } else deliver(done, m.result);
  };
  worker.onerror = (e) => {
    finish();
    say("the worker failed");
    showError(`worker: ${e.message || "could not start"}`);
  };
  say("starting the worker…");
  worker.postMessage({ ...job, id });
}

// A training splits its work over two workers where the machine has two
// cores or more: the first reads the recordings while the second draws the
// reservoir, each hands the other what it made (the samples, the scale
// factor), each harvests every other run of the state (a recorded stage),
// and the second posts its share of the normal equations to the first,
// which finishes the fit, with the bits of one worker's (and `recna train`'s).
// `?train-workers=1` keeps it to one worker.
let shareWorker = null;
const TRAIN_WORKERS = params.get("train-workers") === "1" || (navigator.hardwareConcurrency || 1) < 2 ? 1 : 2;

function runTraining(job, bar, out, done) {
  if (TRAIN_WORKERS < 2) {
    runJob(job, bar, out, done);
    return;
  }
  worker ??= newWorker();
  shareWorker ??= newWorker();
  const { say, finish, deliver } = jobView(bar, out, TRAIN_WORKERS);
  // Samples harvested and to harvest, per worker.
  const counts = [[0, 0], [0, 0]];
  const id = ++jobs;
  let waiting = false, share = null, failed = false;
  const fail = (text) => {
    if (failed) return;
    failed = true;
    // The other worker may still be harvesting: stop both (the next job
    // starts fresh ones), which also frees the data they hold.
    for (const w of [worker, shareWorker]) w.terminate();
    worker = shareWorker = null;
    finish();
    say("training failed");
    showError(text);
  };
  const end = () => {
    if (waiting && share && !failed) {
      say("solving the readout…");
      worker.postMessage({ kind: "train-end", id, shares: [share] }, [share.buffer]);
    }
  };
  const progress = (k, m) => {
    counts[k] = [m.done, m.total];
    const total = counts[0][1] + counts[1][1];
    bar.value = total ? (counts[0][0] + counts[1][0]) / total : 0;
    say(`harvesting states on ${TRAIN_WORKERS} workers ${Math.round(100 * bar.value)} %`);
  };
  worker.onmessage = (e) => {
    const m = e.data;
    if (failed || m.id !== id) return;
    if (m.phase) say(`${m.phase}…`);
    else if (m.progress !== undefined) progress(0, m);
    else if (m.error) fail(m.error);
    else if (m.samples) shareWorker.postMessage({ kind: "train-share-samples", id, samples: m.samples, part: 1, parts: TRAIN_WORKERS }, [m.samples.buffer]);
    else if (m.waiting) { waiting = true; end(); }
    else deliver(done, m.result);
  };
  shareWorker.onmessage = (e) => {
    const m = e.data;
    if (failed || m.id !== id) return;
    if (m.progress !== undefined) progress(1, m);
    else if (m.error) fail(m.error);
    else if (m.scale !== undefined) worker.postMessage({ kind: "train-begin-scaled", id, scale: m.scale, parts: TRAIN_WORKERS });
    else if (m.share) { share = m.share; end(); }
  };
  worker.onerror = shareWorker.onerror = (e) => fail(`worker: ${e.message || "could not start"}`);
  say("starting the workers…");
  worker.postMessage({ ...job, id, kind: "train-read" });
  // The reservoir needs only the settings: the CSV stays with the first worker.
  shareWorker.postMessage({ kind: "train-draw", id, settings: job.settings });
}

function trainOnRecordings() {
  const names = JSON.parse(handle.behaviors());
  const settings = {
    units: Number($("train-units").value),
    seed: Number($("train-seed").value),
    ridge: Number($("train-ridge").value),
    behavior_scale: Number($("train-behavior-scale").value),
    taught_behavior: names.length > 2 ? names[2] : null,
  };
  const job = { kind: "train", csv: handle.recordings_csv(), name: DEMO_CSV, settings };
  runTraining(job, $("train-progress"), $("train-status"), (result, seconds, started) => {
    const r = JSON.parse(result);
    const file = JSON.parse(r.model);
    handle.load(r.model, "");
    shippedModel = null;
    const t = file.training;
    window.recnaTrained = { units: settings.units, seconds, started, workers: TRAIN_WORKERS, nmse: t.nmse, checksum: file.reservoir.checksum, warnings: r.warnings };
    $("train-status").textContent = `trained ${settings.units} units in ${seconds.toFixed(1)} s on ${TRAIN_WORKERS} worker${TRAIN_WORKERS > 1 ? "s" : ""} · ${t.samples} samples · ` +
      `NMSE ${t.nmse.toFixed(4)} · checksum ${file.reservoir.checksum} · it drives now` +
      (r.warnings.length ? ` · warning: ${r.warnings.join("; ")}` : "");
  });
}

// The teachers, conditioned anew from naive in the current arena (the page
// starts with a pair conditioned in E1, as recna collect's).
function conditionTeachers() {
  const sum = (xs) => xs.reduce((a, b) => a + b, 0);
  runJob({ kind: "condition", arena: arenaJson, seed }, $("condition-progress"), $("condition-status"), (result, seconds, started) => {
    handle.set_teachers(result);
    const c = JSON.parse(result).curves;
    window.recnaConditioned = { seconds, started, curves: c, arena: window.recnaStats.arena };
    $("condition-status").textContent = `conditioned both teachers in ${window.recnaStats.arena} in ${seconds.toFixed(1)} s ` +
      `(${(c.ee.block_steps * c.ee.collisions.length).toLocaleString("en")} steps each): EE ${sum(c.ee.collisions)} collisions, ` +
      `${sum(c.ee.captures)} target touches; TS ${sum(c.ts.captures)} captures, ${sum(c.ts.collisions)} collisions; they label and drive now`;
  });
}

// The shipped results (docs/results/table.json, one recna reproduce run) for
// the shipped model of this size in this arena, as words, or why there are none.
async function shippedRow(arena) {
  const size = Number(shippedModel);
  if (!shippedModel || !Number.isInteger(size)) return " · shipped results: none for this model (Table III has the paper's pipeline at 100-600 units)";
  try {
    const table = JSON.parse(await fetchText("results/table.json"));
    const row = table.rows.find((x) => x.setting === "recna" && x.size === size && x.arena === arena);
    if (!row) return ` · shipped results: no Table III row for ${size} units in ${arena}`;
    return ` · shipped results (recna reproduce: reservoir seeds 1-${row.runs}, noise seed 1): ${row.correct_percent.toFixed(0)} % correct, ` +
      `${row.captures.toFixed(1)} captures, ${row.collisions.toFixed(1)} collisions a run`;
  } catch (e) {
    return ` · shipped results: ${String(e.message || e)}`;
  }
}

function download(name, text, type = "text/csv") {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function loop(now) {
  if (handle) {
    const since = now - lastFrame;
    if (paceFps && since < 1000 / BUSY_FPS) {
      requestAnimationFrame(loop);
      return;
    }
    try {
      // The frames skipped since the last one drawn (at most two draws'
      // worth: a hidden tab gets no frames, and does not catch up on them).
      handle.frame(paceFps ? Math.max(1, Math.min(Math.round(since * paceFps / 1000), Math.ceil(2 * paceFps / BUSY_FPS))) : 1);
    } catch (e) {
      showError(String(e));
      handle = null;
      return;
    }
    fps = 0.9 * fps + 0.1 * (1000 / Math.max(1, since));
    if (!paceFps) freeFps = 0.9 * freeFps + 0.1 * (1000 / Math.max(1, since));
    lastFrame = now;
    refreshStats();
    // A hook the browser tests set, to follow the frames drawn.
    if (window.recnaOnDraw) window.recnaOnDraw(now);
    if (window.recnaRecordings && window.recnaRecordings.recording !== null) refreshRecordings();
  }
  requestAnimationFrame(loop);
}

// Which shipped model runs ("100".."600", "600-dagger", ...), or null for an
// uploaded or trained one: the evaluation shows the shipped results beside it.
let shippedModel = null;

// The current arena's JSON, for "Download arena" and the editor.
let arenaJson = "";
let editor = null;

// A shipped arena by name, or a generated one ("random": the seed input's).
function arenaText(name) {
  if (name === "random") return wasm.random_arena_json(BigInt(Number($("arena-seed").value) || 0)) + "\n";
  return fetchText(arenaUrl(name));
}

async function reload(what) {
  try {
    const model = what.model ? await fetchText(modelUrl(what.model)) : "";
    const arena = what.arena ? await arenaText(what.arena) : "";
    handle.load(model, arena);
    if (what.model) shippedModel = customModel ? null : what.model;
    if (arena) {
      arenaJson = arena;
      editor.reload();
    }
    updateUrl();
    refreshStats();
  } catch (e) {
    showError(String(e.message || e));
  }
}

function wire() {
  $("switch").onclick = () => { handle.toggle_behavior(); refreshStats(); };
  $("behavior").onchange = (e) => {
    try {
      handle.set_behavior(Number(e.target.value));
    } catch (err) {
      showError(String(err.message || err));
    }
    e.target.blur();
    refreshStats();
  };
  $("add-behavior").onclick = () => {
    const name = $("behavior-name").value.trim();
    try {
      handle.add_behavior(name);
      $("error").hidden = true;
      refreshBehaviors();
      handle.set_behavior(2);
      refreshStats();
    } catch (err) {
      showError(String(err.message || err));
    }
  };
  $("pause").onclick = () => { handle.set_paused(!window.recnaStats.paused); refreshStats(); };
  $("step").onclick = () => { handle.set_paused(true); handle.step_once(); handle.draw(); refreshStats(); };
  $("reset").onclick = () => { handle.reset(); refreshStats(); };
  $("speed").onchange = (e) => handle.set_steps_per_frame(Number(e.target.value));
  $("arena").onchange = (e) => reload({ arena: e.target.value });
  $("random-arena").onclick = () => {
    $("arena-seed").value = String(Number($("arena-seed").value || 0) + ($("arena").value === "random" ? 1 : 0));
    $("arena").value = "random";
    reload({ arena: "random" });
  };
  $("download-arena").onclick = () => download(`${window.recnaStats.arena}.json`, arenaJson, "application/json");
  $("download-model").onclick = () => download(`recna-${window.recnaStats.units}.json`, handle.model_json(), "application/json");
  // A file replaces the arena or the model; the loader's message names the file and field.
  const loadJson = async (f, which) => {
    const text = await f.text();
    try {
      if (which === "arena") handle.load("", text); else handle.load(text, "");
      if (which === "model") shippedModel = null;
      if (which === "arena") {
        arenaJson = text;
        editor.reload();
      }
      $("error").hidden = true;
      refreshStats();
    } catch (e) {
      showError(`${f.name}: ${String(e.message || e)}`);
    }
  };
  const loadFile = (input, which) => {
    const f = input.files[0];
    input.value = "";
    if (f) loadJson(f, which);
  };
  $("upload-arena").onchange = (e) => loadFile(e.target, "arena");
  $("upload-model").onchange = (e) => loadFile(e.target, "model");
  $("model").onchange = (e) => {
    customModel = null; // the menu's model from now on, not the link's file
    reload({ model: e.target.value });
  };
  $("rays").onchange = (e) => handle.set_rays(e.target.checked);
  $("trail").onchange = (e) => handle.set_trail(e.target.checked);
  $("statemap").onchange = (e) => handle.set_state_map(e.target.checked);
  $("heatmap").onchange = (e) => handle.set_heatmap(e.target.checked);
  $("protocol").onchange = (e) => { handle.set_protocol(e.target.checked); refreshStats(); };
  $("teacher").onchange = (e) => handle.set_teacher_drives(e.target.checked);
  $("person").onchange = (e) => {
    handle.set_person_drives(e.target.checked);
    $("view").classList.toggle("driving", e.target.checked); // a finger steers, not scrolls
    refreshStats();
  };
  $("record").onclick = () => {
    if (window.recnaRecordings.recording === null) handle.start_recording(); else handle.stop_recording();
    refreshRecordings();
  };
  $("evaluate").onclick = () => {
    $("evaluation").textContent = "running 20,000 steps…";
    // Let the message paint before the run blocks the page for a second or two.
    setTimeout(() => {
      try {
        const t0 = performance.now();
        const r = JSON.parse(handle.evaluate_protocol());
        const seconds = (performance.now() - t0) / 1000;
        window.recnaEvaluation = { ...r, seconds };
        const phases = r.phases.map((p) => `${p.behavior.toUpperCase()} ${p.captures}c/${p.collisions}x${p.stuck ? " stuck" : ""}`).join(", ");
        $("evaluation").textContent = `${r.arena}, ${window.recnaStats.units} units, seed ${r.seed}: ` +
          `${r.correct ? "correct ✓" : "not correct ✗"} · ${r.captures} captures, ${r.collisions} collisions · phases ${phases} · ` +
          `trajectory ${r.trajectory_hash} (recna eval gives the same) · ${seconds.toFixed(1)} s`;
        shippedRow(r.arena).then((row) => { $("evaluation").textContent += row; });
      } catch (e) {
        showError(String(e.message || e));
      }
    }, 20);
  };
  $("download").onclick = () => download(DEMO_CSV, handle.recordings_csv());
  $("train").onclick = trainOnRecordings;
  editor = createEditor({
    canvas: $("view"),
    overlay: $("overlay"),
    handle: () => handle,
    getArena: () => arenaJson,
    setArena: (text) => { arenaJson = text; refreshStats(); },
    status: $("edit-status"),
  });
  $("edit").onchange = (e) => editor.setOn(e.target.checked);
  $("add-box").onclick = () => editor.addBox();
  $("add-triangle").onclick = () => editor.addTriangle();
  $("add-target").onclick = () => editor.addTarget();
  $("delete-shape").onclick = () => editor.remove();
  $("condition").onclick = conditionTeachers;
  const defaults = JSON.parse(wasm.train_defaults());
  $("train-ridge").value = String(defaults.ridge);
  $("train-behavior-scale").value = String(defaults.behavior_scale);
  const upload = async (file) => {
    try {
      handle.add_recording_csv(await file.text(), file.name);
      $("error").hidden = true;
    } catch (e) {
      showError(String(e.message || e));
    }
    refreshRecordings();
  };
  $("upload").onchange = (e) => { if (e.target.files[0]) upload(e.target.files[0]); e.target.value = ""; };
  window.addEventListener("dragover", (e) => e.preventDefault());
  // A dropped file goes where its kind belongs: a CSV is a recording, a
  // model file (format "recna-model") the model, any other JSON the arena.
  window.addEventListener("drop", async (e) => {
    e.preventDefault();
    const f = e.dataTransfer && e.dataTransfer.files[0];
    if (!f) return;
    if (!/\.json$/i.test(f.name)) {
      upload(f);
      return;
    }
    let kind = "arena";
    try {
      kind = JSON.parse(await f.text()).format === "recna-model" ? "model" : "arena";
    } catch {
      // Not JSON at all: the arena loader says so, naming the file.
    }
    loadJson(f, kind);
  });
  // While you drive, the mouse (or a finger) held down on the arena steers:
  // the robot turns toward the pointer, up to 15° a step.
  const view = $("view");
  const aim = (e) => {
    const [x, y] = pointerToArena(e, view, view, JSON.parse(handle.arena_view()));
    handle.set_person_aim(x, y);
  };
  view.addEventListener("pointerdown", (e) => {
    if (!$("person").checked) return;
    view.setPointerCapture(e.pointerId);
    aim(e);
  });
  view.addEventListener("pointermove", (e) => {
    if ($("person").checked && view.hasPointerCapture(e.pointerId)) aim(e);
  });
  const lift = () => handle.clear_person_aim();
  view.addEventListener("pointerup", lift);
  view.addEventListener("pointercancel", lift);
  const turnKeys = { arrowleft: 15, arrowright: -15 };
  const held = new Set();
  const steer = () => handle.set_person_turn(held.has("arrowleft") ? 15 : held.has("arrowright") ? -15 : 0);
  window.addEventListener("keyup", (e) => {
    const k = e.key.toLowerCase();
    if (k in turnKeys) { held.delete(k); steer(); }
  });
  window.addEventListener("keydown", (e) => {
    const k = e.key.toLowerCase();
    // The arrows steer while you drive (anywhere but in a menu, where they pick).
    if (k in turnKeys && $("person").checked && e.target.tagName !== "SELECT") {
      e.preventDefault();
      held.add(k);
      steer();
      return;
    }
    const typing = e.target.tagName === "SELECT" || (e.target.tagName === "INPUT" && e.target.type !== "checkbox");
    if ((k === "delete" || k === "backspace") && !typing && editor.remove()) {
      e.preventDefault();
      return;
    }
    if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
    if (k === "t") $("switch").click();
    else if (k === " ") { e.preventDefault(); $("pause").click(); }
    else if (k === "s") $("step").click();
    else if (k === "r") $("reset").click();
    else if (k === "d") $("record").click();
  });
}

async function main() {
  try {
    if (params.get("arena-seed")) $("arena-seed").value = params.get("arena-seed");
    const picked = await pickWasm();
    const [model, arena, teacherArena] = await Promise.all([
      fetchText(modelUrl($("model").value)),
      arenaText($("arena").value),
      fetchText(arenaUrl("e1")),
    ]);
    arenaJson = arena;
    handle = await startRun(picked, $("view"), model, arena, teacherArena, seed);
    shippedModel = customModel ? null : $("model").value;
    updateUrl();
    window.recna = handle;
    wire();
    refreshStats();
    refreshRecordings();
    requestAnimationFrame(loop);
  } catch (e) {
    showError(String(e.message || e));
  }
}

main();

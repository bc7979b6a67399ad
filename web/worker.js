// The lab's long jobs off the page's thread, with the page's own wasm module
// (nothing of it draws here). The page posts {kind: "train", csv, name,
// settings} or {kind: "condition", arena, seed}; this posts {phase},
// {progress} (a share of the job, at most every 50 ms) and then {result} (the
// job's JSON) with {seconds}, or {error}.
import init, { train_csv, condition_teachers } from "./pkg/recna_viewer.js";

const ready = init();

self.onmessage = async (e) => {
  const job = e.data;
  try {
    await ready;
    const t0 = performance.now();
    let last = 0;
    const progress = (done, total) => {
      const now = performance.now();
      if (now - last >= 50 || done >= total) {
        last = now;
        self.postMessage({ progress: done / total });
      }
    };
    let result;
    if (job.kind === "train") {
      self.postMessage({ phase: `drawing the ${job.settings.units}-unit reservoir` });
      result = train_csv(job.csv, job.name, JSON.stringify(job.settings), progress);
    } else if (job.kind === "condition") {
      self.postMessage({ phase: "conditioning the teachers" });
      result = condition_teachers(job.arena, job.seed, progress);
    } else {
      throw new Error(`unknown job ${job.kind}`);
    }
    self.postMessage({ result, seconds: (performance.now() - t0) / 1000 });
  } catch (err) {
    self.postMessage({ error: String((err && err.message) || err) });
  }
};

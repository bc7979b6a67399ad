// The lab's long jobs off the page's thread, with the WebGPU-only wasm module
// (pkg/; nothing draws here, so the WebGL2 one is never needed). The page posts one of
//   {kind: "train", csv, name, settings}: a whole training;
//   a training in shares over two workers, the first reading the data while
//   the second draws the reservoir, each posting back what the other needs:
//     {kind: "train-read", csv, name, settings} (first worker): posts
//       {samples} (a Float64Array), then takes
//     {kind: "train-begin-scaled", scale, parts}: harvests share 0, posts
//       {waiting}, and waits for {kind: "train-end", shares} (the other
//       workers' shares, Float64Arrays) to finish it;
//     {kind: "train-draw", settings} (second worker): posts {scale}, then takes
//     {kind: "train-share-samples", samples, part, parts}: posts {share}
//       (a Float64Array);
//   {kind: "condition", arena, seed}.
// This posts {phase}, {progress, done, total} (at most every 50 ms) and then
// {result} (the job's JSON) with {seconds}, {samples}, {scale}, {share},
// {waiting}, or {error}, each with the job's {id}.
import init, { train_csv, train_read, train_draw, train_begin_scaled, train_share_samples, train_end, condition_teachers } from "./pkg/recna_viewer.js";

const ready = init();
// When the training waiting for its shares began.
let begun = null;

self.onmessage = async (e) => {
  const job = e.data;
  const post = (m, transfer) => self.postMessage({ ...m, id: job.id }, transfer || []);
  try {
    await ready;
    const t0 = performance.now();
    let last = 0;
    const progress = (done, total) => {
      const now = performance.now();
      if (now - last >= 50 || done >= total) {
        last = now;
        post({ progress: done / total, done, total });
      }
    };
    const phase = () => post({ phase: `drawing the ${job.settings.units}-unit reservoir` });
    let result;
    if (job.kind === "train") {
      phase();
      result = train_csv(job.csv, job.name, JSON.stringify(job.settings), progress);
    } else if (job.kind === "train-read") {
      // The other worker draws the reservoir meanwhile.
      post({ phase: `reading the recordings while the other worker draws the ${job.settings.units}-unit reservoir` });
      const samples = train_read(job.csv, job.name, JSON.stringify(job.settings));
      begun = t0;
      post({ samples }, [samples.buffer]);
      return;
    } else if (job.kind === "train-begin-scaled") {
      train_begin_scaled(job.scale, job.parts, progress);
      post({ waiting: true });
      return;
    } else if (job.kind === "train-draw") {
      phase();
      post({ scale: train_draw(JSON.stringify(job.settings)) });
      return;
    } else if (job.kind === "train-share-samples") {
      const share = train_share_samples(job.samples, job.part, job.parts, progress);
      post({ share }, [share.buffer]);
      return;
    } else if (job.kind === "train-end") {
      const lengths = Uint32Array.from(job.shares, (s) => s.length);
      const all = new Float64Array(lengths.reduce((a, b) => a + b, 0));
      let at = 0;
      for (const s of job.shares) {
        all.set(s, at);
        at += s.length;
      }
      result = train_end(all, lengths);
      post({ result, seconds: (performance.now() - begun) / 1000 });
      begun = null;
      return;
    } else if (job.kind === "condition") {
      post({ phase: "conditioning the teachers" });
      result = condition_teachers(job.arena, job.seed, progress);
    } else {
      throw new Error(`unknown job ${job.kind}`);
    }
    post({ result, seconds: (performance.now() - t0) / 1000 });
  } catch (err) {
    post({ error: String((err && err.message) || err) });
  }
};

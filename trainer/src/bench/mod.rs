//! `recna bench`: wall-clock figures for the speed targets, as a table, and
//! with `--out DIR` as `bench.json` and `bench.md` (the machine and the
//! commit beside every repetition's time, and the host's steal during each
//! repetition and over the run).

mod floors;
mod process;
mod report;
mod steal;

use anyhow::{Context, Result};
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::episode::Driver;
use recna::protocol::{evaluate, evaluate_many, ProtocolConfig};
use recna::recna::Recna;
use recna::reservoir::{Reservoir, ReservoirParams};
use recna::training::{train, train_reference_f64, TrainParams};
use recna::{Arena, World};
use report::{Report, Target};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// `recna bench`.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchArgs {
    /// Fewer repetitions and sizes (a quick check; no `recna reproduce` row).
    #[arg(long)]
    pub quick: bool,
    /// A folder to write `bench.json` and `bench.md` into (created if needed).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A row's repetitions: each one's seconds, and the host's steal while it
/// ran ([`steal`]; `None` where it could not be read every time).
#[derive(Clone, Debug, Default)]
pub struct Reps {
    /// Seconds, in the order run.
    pub seconds: Vec<f64>,
    /// The steal during each, seconds (all of this machine's CPUs).
    pub steal: Option<Vec<f64>>,
}

impl Reps {
    /// Adds a repetition.
    fn add(&mut self, seconds: f64, steal: Option<f64>) {
        let first = self.seconds.is_empty();
        self.seconds.push(seconds);
        self.steal = match (self.steal.take(), steal) {
            (Some(mut known), Some(s)) => {
                known.push(s);
                Some(known)
            }
            (None, Some(s)) if first => Some(vec![s]),
            _ => None,
        };
    }

    /// The least of the times.
    fn best(&self) -> f64 {
        self.seconds.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The same repetitions, each time divided by `k` (a time per run of
    /// `k`); the steal is the whole repetition's.
    fn per(mut self, k: f64) -> Reps {
        self.seconds.iter_mut().for_each(|s| *s /= k);
        self
    }
}

/// Runs `f` `reps` times: every time (with the steal), and the last value.
fn timed<T>(reps: usize, mut f: impl FnMut() -> T) -> (Reps, T) {
    let mut times = Reps::default();
    let mut last = None;
    for _ in 0..reps {
        let ((seconds, v), steal) = steal::during(|| {
            let t0 = Instant::now();
            // Opaque to the optimiser, so that no measured work is dead code.
            let v = std::hint::black_box(f());
            (t0.elapsed().as_secs_f64(), v)
        });
        times.add(seconds, steal);
        last = Some(v);
    }
    (times, last.expect("reps > 0"))
}

/// A scratch folder for the processes' files, removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `recna bench`.
pub fn run(a: &BenchArgs) -> Result<()> {
    // The output folder first, so that a bad --out fails before minutes of
    // measuring.
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    }
    let quick = a.quick;
    let reps = if quick { 1 } else { 3 };
    let mut table = Report::begin(quick, reps);
    let arena = Arc::new(Arena::load(Path::new("assets/arenas/e1.json"))?);
    table.print_head();
    // The whole commands first, while this process is small (their peak
    // memory is read as `wait4` gives it: [`process::time_recna`]).
    processes(&mut table, reps, quick)?;
    let cfg = CollectConfig::default();
    let (t, c) = timed(reps, || collect(&arena, &cfg));
    let c = c?;
    table.push(
        "collect-e1",
        "collect E1 (2 × 30,000 conditioning + 45,000 recorded steps)",
        t,
        Target::under(2.0),
        String::new(),
    );
    let data = Dataset::from_csv(&c.dataset.to_csv(), "bench")?;
    let sizes: &[usize] = if quick { &[100, 600] } else { &[100, 200, 400, 600, 1000, 2000] };
    for &n in sizes {
        let res = Reservoir::generate(ReservoirParams::recna(n, 1))?;
        let (t, fit) = timed(reps, || train(&res, &data, &TrainParams::default()));
        let (_, report) = fit?;
        let target = match n {
            100 => Target::at_most(0.05),
            600 => Target::at_most(0.5),
            2000 => Target::at_most(4.0),
            _ => None,
        };
        let mut note = format!("NMSE {:.4}", report.nmse);
        if n <= 600 && !quick {
            let (_, r64) = train_reference_f64(&res, &data, &TrainParams::default())?;
            note = format!(
                "NMSE {:.4} (f64 reference {:.4}, diff {:.1e})",
                report.nmse,
                r64.nmse,
                (report.nmse - r64.nmse).abs()
            );
        }
        let what = format!("train n_r = {}, 45,000 samples (harvest + solve)", thousands(n));
        table.push(&format!("train-{n}"), &what, t, target, note);
    }
    let res = Reservoir::generate(ReservoirParams::recna(600, 1))?;
    for frac in [4usize, 2] {
        // The first 1/frac of each stage, so that both behaviours are in.
        let stages: Vec<&[_]> = data.samples.chunk_by(|a, b| a.behavior == b.behavior).collect();
        let part = Dataset { samples: stages.iter().flat_map(|s| s[..s.len() / frac].iter().cloned()).collect() };
        let (t, _) = timed(reps, || train(&res, &part, &TrainParams::default()));
        let samples = part.samples.len();
        table.push(
            &format!("train-600-{samples}"),
            &format!("train n_r = 600, {} samples", thousands(samples)),
            t,
            None,
            String::new(),
        );
    }
    let (readout, _) = train(&res, &data, &TrainParams::default())?;
    for two_threads in [true, false] {
        let (t, _) = timed(reps, || {
            let world = World::new(arena.clone(), Default::default(), 1).expect("arena checked");
            let mut recna = Recna::new(res.clone(), &readout);
            if two_threads {
                recna.use_two_threads();
            }
            evaluate(world, recna, &ProtocolConfig::default(), 1)
        });
        let (id, how, target) = if two_threads {
            ("eval-600", "update on both cores, as `recna eval`", Target::at_most(0.5))
        } else {
            ("eval-600-one-core", "one core", None)
        };
        table.push(id, &format!("eval n_r = 600, 20,000 closed-loop steps, {how}"), t, target, String::new());
    }
    // Four runs of one model in lockstep on one core (noise seeds 1-4), as
    // `reproduce` and `generalize` run a model's arenas: time per run.
    let (t, _) = timed(reps, || {
        let runs = (1..=4)
            .map(|seed| {
                let world = World::new(arena.clone(), Default::default(), seed).expect("arena checked");
                (world, Driver::Recna(Box::new(Recna::new(res.clone(), &readout))), seed)
            })
            .collect();
        evaluate_many(runs, &ProtocolConfig::default())
    });
    table.push(
        "eval-600-lockstep",
        "eval n_r = 600, 20,000 closed-loop steps, four runs in lockstep on one core (per run)",
        t.per(4.0),
        None,
        String::new(),
    );
    let gen_sizes: &[usize] = if quick { &[600] } else { &[600, 1000, 2000] };
    for &n in gen_sizes {
        let (t, res) = timed(reps, || Reservoir::generate(ReservoirParams::recna(n, 1)));
        let res = res?;
        let mut note = "once per model, not training".to_string();
        if !quick {
            // Over draws, not seed 1 alone: one generation of each of seeds
            // 1-8 (a draw whose Arnoldi restarts drift takes a fresh start).
            let mut times = (1..=8)
                .map(|seed| {
                    let (t, drawn) = timed(1, || Reservoir::generate(ReservoirParams::recna(n, seed)));
                    drawn.map(|_| t.seconds[0])
                })
                .collect::<Result<Vec<f64>, _>>()?;
            times.sort_by(f64::total_cmp);
            let median = (times[3] + times[4]) / 2.0;
            let over_seeds = format!("seeds 1-8: median {median:.3} s, slowest {:.3} s", times[7]);
            // The dense reference: the scaled f32 W's spectral radius.
            let w: Vec<f64> = res.w_rows().into_iter().flatten().map(f64::from).collect();
            let t0 = Instant::now();
            let dense = recna::reservoir::spectral_radius_dense(&w, n);
            note = format!(
                "{over_seeds}; seed 1's dense Schur {:.3} s, its spectral radius of the scaled f32 W {dense:.12} (target 0.9)",
                t0.elapsed().as_secs_f64()
            );
        }
        let target = if n == 2000 { Target::under(0.5) } else { None };
        let what = format!("generate n_r = {}, seed 1 (draw + Arnoldi spectral radius)", thousands(n));
        table.push(&format!("generate-{n}"), &what, t, target, note);
    }
    floors::memory(&mut table, reps, quick);
    floors::arithmetic(&mut table, reps)?;
    if let Some(out) = &a.out {
        table.write(out)?;
    }
    Ok(())
}

/// `recna collect` in E1, `recna train` at 600 units on its data and
/// (unless `quick`) `recna reproduce`, as whole processes of this binary,
/// as a user runs them: wall time, CPU time, peak memory.
fn processes(table: &mut Report, reps: usize, quick: bool) -> Result<()> {
    let dir = Scratch(fresh_folder()?);
    let path = |name: &str| dir.0.join(name).to_string_lossy().into_owned();
    let log = path("process.log");
    let mut time = |id: &str, what: &str, args: &[&str], reps: usize, target: Option<Target>| -> Result<()> {
        let mut times = Reps::default();
        let mut took = Vec::with_capacity(reps);
        for _ in 0..reps {
            let (t, steal) = steal::during(|| process::time_recna(args, Path::new(&log)));
            let t = t?;
            times.add(t.seconds, steal);
            took.push(t);
        }
        table.push(id, what, times, target, usage(&took));
        Ok(())
    };
    let data = path("e1.csv");
    time(
        "process-collect-e1",
        "`recna collect --arena assets/arenas/e1.json --out e1.csv`, the whole process",
        &["collect", "--arena", "assets/arenas/e1.json", "--out", &data],
        reps,
        None,
    )?;
    time(
        "process-train-600",
        "`recna train --data e1.csv --reservoir 600 --out m.json`, the whole process (CSV in, model out)",
        &["train", "--data", &data, "--reservoir", "600", "--out", &path("model.json")],
        reps,
        Target::at_most(0.35),
    )?;
    if !quick {
        // The memory rows: the peak at 2,000 units, and with ten data
        // files at once (ten copies of the E1 data: 450,000 samples).
        time(
            "process-train-2000",
            "`recna train --data e1.csv --reservoir 2000 --out m.json`, the whole process (once)",
            &["train", "--data", &data, "--reservoir", "2000", "--out", &path("model-2000.json")],
            1,
            None,
        )?;
        let copies: Vec<String> = (1..=10).map(|k| path(&format!("e1-{k}.csv"))).collect();
        for copy in &copies {
            std::fs::copy(&data, copy).with_context(|| format!("copying {data} to {copy}"))?;
        }
        time(
            "process-train-600-ten-files",
            "`recna train --data d1.csv,...,d10.csv --reservoir 600 --out m.json`, ten copies of e1.csv (450,000 samples), the whole process (once)",
            &["train", "--data", &copies.join(","), "--reservoir", "600", "--out", &path("model-ten.json")],
            1,
            None,
        )?;
        time(
            "process-reproduce",
            "`recna reproduce --out DIR`, the whole process (once)",
            &["reproduce", "--out", &path("reproduce")],
            1,
            Target::at_most(20.0),
        )?;
    }
    Ok(())
}

/// A new folder under the system's temporary folder, never one that was
/// there (a name taken, by another run or anything else, is skipped).
fn fresh_folder() -> Result<PathBuf> {
    let base = std::env::temp_dir();
    for k in 0..1000 {
        let dir = base.join(format!("recna-bench-{}-{k}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).with_context(|| format!("creating {}", dir.display())),
        }
    }
    anyhow::bail!("no free name for a scratch folder in {}", base.display())
}

/// The processes' CPU seconds and peak memory, where known.
fn usage(took: &[process::Took]) -> String {
    let cpu: Option<Vec<String>> = took.iter().map(|t| t.cpu_seconds.map(|c| format!("{c:.2}"))).collect();
    let peak = took.iter().filter_map(|t| t.peak_kib).max();
    let mut parts = Vec::new();
    if let Some(cpu) = cpu {
        parts.push(format!("CPU {} s", cpu.join(", ")));
    }
    if let Some(peak) = peak {
        parts.push(format!("peak resident {} KiB", thousands_u64(peak)));
    }
    parts.join("; ")
}

/// `n` with a comma between thousands (22,500).
fn thousands(n: usize) -> String {
    thousands_u64(n as u64)
}

/// [`thousands`] of a `u64` (1,234,567).
fn thousands_u64(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::Reps;

    #[test]
    fn reps_keep_the_steal_only_while_every_reading_worked() {
        let mut r = Reps::default();
        r.add(1.0, Some(0.0));
        r.add(2.0, Some(0.3));
        assert_eq!((r.seconds.clone(), r.steal.clone()), (vec![1.0, 2.0], Some(vec![0.0, 0.3])));
        let r = r.per(4.0);
        assert_eq!((r.seconds, r.steal), (vec![0.25, 0.5], Some(vec![0.0, 0.3])), "per run: the times alone");
        let mut r = Reps::default();
        r.add(1.0, Some(0.1));
        r.add(1.0, None);
        r.add(1.0, Some(0.1));
        assert_eq!((r.seconds.len(), r.steal), (3, None), "one reading failed: no steal for the row");
        let mut r = Reps::default();
        r.add(1.0, None);
        r.add(1.0, Some(0.1));
        assert_eq!(r.steal, None, "the first reading failed");
    }

    #[test]
    fn thousands_have_commas() {
        assert_eq!(super::thousands(999), "999");
        assert_eq!(super::thousands(22_500), "22,500");
        assert_eq!(super::thousands_u64(1_234_567), "1,234,567");
        assert_eq!(super::thousands_u64(0), "0");
    }
}

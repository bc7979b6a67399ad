//! `recna bench`'s results: its rows as they are measured, printed as a
//! Markdown table, and with `--out` written as `bench.json` and `bench.md`
//! together with the machine and the code that gave them.

use anyhow::{Context, Result};
use recna::io::write_atomic;
use serde::Serialize;
use std::path::Path;

/// A target a row is measured against.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Target {
    /// At most this many seconds (strictly less where `strict`).
    pub seconds: f64,
    /// Whether the target is "under", not "at most".
    pub strict: bool,
}

impl Target {
    /// At most `seconds`.
    pub fn at_most(seconds: f64) -> Option<Target> {
        Some(Target { seconds, strict: false })
    }

    /// Under `seconds`.
    pub fn under(seconds: f64) -> Option<Target> {
        Some(Target { seconds, strict: true })
    }

    fn met_by(self, seconds: f64) -> bool {
        if self.strict {
            seconds < self.seconds
        } else {
            seconds <= self.seconds
        }
    }

    fn markdown(self) -> String {
        format!("{} {} s", if self.strict { "<" } else { "≤" }, self.seconds)
    }
}

/// One measured benchmark.
#[derive(Debug, Serialize)]
pub struct Row {
    /// A stable key (`train-600`), for scripts that compare files.
    pub id: String,
    /// What was measured.
    pub what: String,
    /// The best of `times`, in seconds.
    pub seconds: f64,
    /// Every repetition, in seconds, in the order run.
    pub times: Vec<f64>,
    /// The host's steal during each repetition, seconds, summed over this
    /// machine's CPUs (Linux's `/proc/stat`; where it could be read). For a
    /// row timed per run of several (the lockstep row), the whole
    /// repetition's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steal_seconds: Option<Vec<f64>>,
    /// The target, if the project has one for this row.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<Target>,
    /// Whether the best time meets the target.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub met: Option<bool>,
    /// Accuracy, spread over seeds, memory, rates: what else the row found.
    pub note: String,
}

/// The machine and build a run measured.
#[derive(Debug, Serialize)]
pub struct Machine {
    /// The CPU's model name (`/proc/cpuinfo`), or `unknown`.
    pub cpu: String,
    /// Its family number (`/proc/cpuinfo`; on AMD, 25 is Zen 3 and 26 Zen
    /// 5), where the name alone does not tell the part.
    pub cpu_family: Option<u32>,
    /// Its model number within the family (`/proc/cpuinfo`).
    pub cpu_model: Option<u32>,
    /// Logical cores the process may use.
    pub logical_cores: usize,
    /// The kernels chosen on this CPU ([`recna::reservoir::simd_kernels`]).
    pub kernels: &'static str,
    /// One core's L1 data cache, bytes (Linux's `/sys`), if known.
    pub l1d_bytes: Option<u64>,
    /// One core's L2 cache, bytes (Linux's `/sys`), if known.
    pub l2_bytes: Option<u64>,
    /// CPU 0's L3 cache, bytes, if known (on Zen, its core complex's).
    pub l3_bytes: Option<u64>,
    /// `linux`, `macos`, ...
    pub os: &'static str,
}

impl Machine {
    /// This machine, as far as it can be read.
    pub fn this() -> Machine {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        // CPU 0's value of `key` (the first `key : value` line).
        let field = |key: &str| {
            info.lines()
                .filter_map(|l| l.split_once(':'))
                .find(|(k, _)| k.trim() == key)
                .map(|(_, v)| v.trim().to_string())
        };
        Machine {
            cpu: field("model name").unwrap_or_else(|| "unknown".to_string()),
            cpu_family: field("cpu family").and_then(|v| v.parse().ok()),
            cpu_model: field("model").and_then(|v| v.parse().ok()),
            logical_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            kernels: recna::reservoir::simd_kernels(),
            l1d_bytes: cache_bytes(1),
            l2_bytes: cache_bytes(2),
            l3_bytes: cache_bytes(3),
            os: std::env::consts::OS,
        }
    }
}

/// CPU 0's cache of `level` in bytes (its data cache at level 1), from
/// `/sys/devices/system/cpu`.
pub(super) fn cache_bytes(level: u32) -> Option<u64> {
    let base = Path::new("/sys/devices/system/cpu/cpu0/cache");
    std::fs::read_dir(base).ok()?.flatten().find_map(|entry| {
        let read = |name: &str| std::fs::read_to_string(entry.path().join(name)).ok();
        let is_level = read("level")?.trim().parse::<u32>().ok()? == level;
        let kind = read("type")?;
        if !is_level || !matches!(kind.trim(), "Unified" | "Data") {
            return None;
        }
        parse_size(read("size")?.trim())
    })
}

/// `512K`, `32M` or `1024` (bytes) as bytes.
fn parse_size(s: &str) -> Option<u64> {
    let (digits, scale) = match s.as_bytes().last()? {
        b'K' => (&s[..s.len() - 1], 1 << 10),
        b'M' => (&s[..s.len() - 1], 1 << 20),
        b'G' => (&s[..s.len() - 1], 1 << 30),
        _ => (s, 1),
    };
    digits.parse::<u64>().ok()?.checked_mul(scale)
}

/// The code measured: the version, and the git commit where the working
/// folder is a checkout.
#[derive(Debug, Serialize)]
pub struct Code {
    /// The `recna` version.
    pub version: &'static str,
    /// `git rev-parse HEAD`, if that works here.
    pub commit: Option<String>,
    /// Whether tracked files differ from that commit (`git status`).
    pub modified: Option<bool>,
}

impl Code {
    /// The code in the working folder.
    pub fn here() -> Code {
        let git = |args: &[&str]| {
            let out = std::process::Command::new("git").args(args).output().ok()?;
            out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        };
        let commit = git(&["rev-parse", "HEAD"]);
        let modified = commit
            .as_ref()
            .and_then(|_| git(&["status", "--porcelain", "--untracked-files=no"]))
            .map(|s| !s.is_empty());
        Code { version: env!("CARGO_PKG_VERSION"), commit, modified }
    }
}

/// A whole run of `recna bench`.
#[derive(Debug, Serialize)]
pub struct Report {
    /// The date the run began (UTC, `YYYY-MM-DD`).
    pub date: String,
    /// `--quick`.
    pub quick: bool,
    /// Repetitions of each timed row (the best is reported).
    pub repetitions: usize,
    /// Where it ran.
    pub machine: Machine,
    /// What ran.
    pub code: Code,
    /// The host's steal over the whole run so far (from [`Report::begin`]
    /// to the last [`Report::write`]), seconds, all CPUs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steal_seconds: Option<f64>,
    /// The rows, in the order measured.
    pub rows: Vec<Row>,
    /// The steal counter when the run began (ticks).
    #[serde(skip)]
    steal_at_start: Option<u64>,
}

impl Report {
    /// An empty report for a run beginning now.
    pub fn begin(quick: bool, repetitions: usize) -> Report {
        let days =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() / 86_400);
        Report {
            date: civil_date(days),
            quick,
            repetitions,
            machine: Machine::this(),
            code: Code::here(),
            steal_seconds: None,
            rows: Vec::new(),
            steal_at_start: super::steal::ticks_now(),
        }
    }

    /// Prints the table's head.
    pub fn print_head(&self) {
        println!("{}", self.head());
    }

    fn head(&self) -> String {
        format!("| benchmark | best of {} (s) | target | notes |\n|---|---:|---|---|", self.repetitions)
    }

    /// Adds a row measured `times` (each repetition's seconds, the best
    /// reported, and its steal) and prints it.
    pub fn push(&mut self, id: &str, what: &str, times: super::Reps, target: Option<Target>, note: String) {
        let seconds = times.best();
        let super::Reps { seconds: times, steal } = times;
        let met = target.map(|t| t.met_by(seconds));
        let row =
            Row { id: id.to_string(), what: what.to_string(), seconds, times, steal_seconds: steal, target, met, note };
        println!("{}", markdown_row(&row));
        self.rows.push(row);
    }

    /// The table as Markdown, under a line naming the machine and the code.
    pub fn markdown(&self) -> String {
        let m = &self.machine;
        let l1d = m.l1d_bytes.map(|b| format!(", L1d {} a core", cache_text(b))).unwrap_or_default();
        let caches = match (m.l2_bytes, m.l3_bytes) {
            (Some(l2), Some(l3)) => format!("{l1d}, L2 {} a core, L3 {}", cache_text(l2), cache_text(l3)),
            _ => l1d,
        };
        let commit = match (&self.code.commit, self.code.modified) {
            (Some(c), Some(true)) => format!("commit `{}` with changes", &c[..c.len().min(7)]),
            (Some(c), _) => format!("commit `{}`", &c[..c.len().min(7)]),
            (None, _) => "no git commit".to_string(),
        };
        let part = match (m.cpu_family, m.cpu_model) {
            (Some(f), Some(n)) => format!(" family {f} model {n}"),
            _ => String::new(),
        };
        let steal = self
            .steal_seconds
            .map(|s| format!("; the host's steal over the run {s:.2} s (`/proc/stat`, all CPUs)"))
            .unwrap_or_default();
        let mut md = format!(
            "`recna bench{}` on {} ({}{part}, {} logical cores, {} kernels{caches}), recna {}, {commit}{steal}:\n\n{}\n",
            if self.quick { " --quick" } else { "" },
            self.date,
            m.cpu,
            m.logical_cores,
            m.kernels,
            self.code.version,
            self.head()
        );
        for row in &self.rows {
            md.push_str(&markdown_row(row));
            md.push('\n');
        }
        md
    }

    /// Writes `bench.json` and `bench.md` into `out` (each atomically),
    /// with the steal over the run so far.
    pub fn write(&mut self, out: &Path) -> Result<()> {
        self.steal_seconds = super::steal::seconds_between(self.steal_at_start, super::steal::ticks_now());
        let json = serde_json::to_string_pretty(self).context("serialising the bench report")? + "\n";
        for (name, text) in [("bench.json", json), ("bench.md", self.markdown())] {
            let path = out.join(name);
            write_atomic(&path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
        }
        println!("wrote {} and bench.md", out.join("bench.json").display());
        Ok(())
    }
}

/// One row of the Markdown table. `met` was judged on the unrounded best
/// time, which the table shows to the millisecond.
fn markdown_row(row: &Row) -> String {
    let target = match (row.target, row.met) {
        (Some(t), Some(met)) => format!("{} {}", t.markdown(), if met { "✓" } else { "✗" }),
        _ => String::new(),
    };
    // The steal, where a repetition had a tick of it (10 ms) or more.
    let steal = match &row.steal_seconds {
        Some(s) if s.iter().any(|&v| v >= 0.005) => {
            format!("host steal {} s", s.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", "))
        }
        _ => String::new(),
    };
    let note = [row.note.as_str(), &steal].into_iter().filter(|p| !p.is_empty()).collect::<Vec<_>>().join("; ");
    format!("| {} | {:.3} | {target} | {note} |", row.what, row.seconds)
}

/// A cache's size in MiB or KiB.
fn cache_text(bytes: u64) -> String {
    if bytes >= 1 << 20 && bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{} KiB", bytes >> 10)
    }
}

/// The UTC date `days` after 1970-01-01, as `YYYY-MM-DD` (the proleptic
/// Gregorian calendar; Howard Hinnant's `civil_from_days`).
pub fn civil_date(days: u64) -> String {
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(59), "1970-03-01");
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(11_017), "2000-03-01");
        // 2026-12-24 is day 20,811.
        assert_eq!(civil_date(20_811), "2026-12-24");
    }

    #[test]
    fn cache_sizes() {
        assert_eq!(parse_size("512K"), Some(512 << 10));
        assert_eq!(parse_size("32M"), Some(32 << 20));
        assert_eq!(parse_size("4096"), Some(4096));
        assert_eq!(parse_size("K"), None);
        assert_eq!(parse_size("x1K"), None);
    }

    #[test]
    fn targets_and_rows() {
        let reps = |seconds: &[f64], steal: Option<&[f64]>| super::super::Reps {
            seconds: seconds.to_vec(),
            steal: steal.map(<[f64]>::to_vec),
        };
        let mut r = Report::begin(true, 2);
        r.push("a", "at the bar", reps(&[0.6, 0.5], Some(&[0.0, 0.0])), Target::at_most(0.5), String::new());
        r.push("b", "under the bar", reps(&[0.5], None), Target::under(0.5), String::new());
        r.push("c", "no target", reps(&[1.0, 2.0], Some(&[0.0, 0.31])), None, "n".into());
        r.push("d", "steal alone", reps(&[1.0], Some(&[0.02])), None, String::new());
        assert_eq!((r.rows[0].seconds, r.rows[0].met), (0.5, Some(true)));
        assert_eq!(r.rows[1].met, Some(false));
        assert_eq!(r.rows[2].met, None);
        let md = r.markdown();
        assert!(md.contains("| at the bar | 0.500 | ≤ 0.5 s ✓ |  |"), "{md}");
        assert!(md.contains("| under the bar | 0.500 | < 0.5 s ✗ |  |"), "{md}");
        // The steal shows where a repetition had some (under 5 ms: none).
        assert!(md.contains("| no target | 1.000 |  | n; host steal 0.00, 0.31 s |"), "{md}");
        assert!(md.contains("| steal alone | 1.000 |  | host steal 0.02 s |"), "{md}");
        let json: serde_json::Value = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(json["rows"][2]["times"], serde_json::json!([1.0, 2.0]));
        assert_eq!(json["rows"][2]["steal_seconds"], serde_json::json!([0.0, 0.31]));
        assert!(json["rows"][1].get("steal_seconds").is_none());
        assert!(json["rows"][2].get("met").is_none());
    }
}

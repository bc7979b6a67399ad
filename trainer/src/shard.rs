//! Sweeps over several machines: `--shard K/N` runs a fixed share of a
//! suite's jobs (job i belongs to shard i mod N + 1) and writes their records
//! to `shard-K-of-N.json`; `--merge FILES` checks that the shards come from
//! the same suite (same settings and arenas, every shard once) and hands the
//! records back in job order, so the tables built from them are the bytes an
//! unsharded run writes.

use anyhow::{bail, ensure, Context, Result};
use recna::io::write_atomic;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The flags of a sweep that can be split: `--shard K/N` runs a share of
/// the jobs and writes their records; `--merge FILES` builds the results from
/// all N shard files (given the flags the shards ran with).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ShardArgs {
    /// Run only shard K of N of the jobs (job i, in a fixed order, is shard
    /// i mod N + 1's) and write their records to OUT/shard-K-of-N.json, for a
    /// Slurm job array or GNU parallel; then `--merge` builds the results.
    #[arg(long, value_name = "K/N", value_parser = parse_shard, conflicts_with = "merge")]
    pub shard: Option<Shard>,
    /// Build the results from the shard files of a sharded run (all N of
    /// them; give the flags the shards ran with): the same bytes as one
    /// unsharded run.
    #[arg(long, value_name = "FILES", num_args = 1.., value_delimiter = ',')]
    pub merge: Vec<PathBuf>,
}

/// Shard K of N (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=of.
    pub index: usize,
    /// The number of shards.
    pub of: usize,
}

impl Shard {
    /// The whole suite, unsharded.
    pub const ALL: Shard = Shard { index: 1, of: 1 };

    /// Whether job `i` (0-based, in the suite's fixed job order) is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.of + 1 == self.index
    }

    /// The file a shard's records go to, in the results folder.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.json", self.index, self.of)
    }
}

/// Parses `K/N` with 1 ≤ K ≤ N ≤ 10,000 (clap's value parser).
pub fn parse_shard(s: &str) -> std::result::Result<Shard, String> {
    let err = || format!("`{s}`: expected K/N with 1 <= K <= N <= 10000, e.g. 3/8");
    let (k, n) = s.split_once('/').ok_or_else(err)?;
    let (index, of): (usize, usize) = (k.trim().parse().map_err(|_| err())?, n.trim().parse().map_err(|_| err())?);
    if index == 0 || index > of || of > 10_000 {
        return Err(err());
    }
    Ok(Shard { index, of })
}

/// What a shard file holds: which suite (the fingerprint of its settings),
/// which shard, and each of its jobs' results by job index.
#[derive(Serialize, Deserialize)]
struct ShardFile<T> {
    /// What made it (`recna` and its version).
    made_by: String,
    /// The suite's settings and arenas, as [`fingerprint`] gives them.
    fingerprint: String,
    shard: usize,
    of: usize,
    /// The number of jobs in the whole suite.
    jobs: usize,
    /// (job index, that job's results), in job order.
    results: Vec<(usize, T)>,
}

/// A short, stable hash of a suite's settings (their `Debug` text, with the
/// output folder, shard and merge options left out by the caller) and of the
/// arenas it runs in (their `Debug` text, which shows every float exactly),
/// to tell shards of one suite from another's.
pub fn fingerprint(settings: &str, arenas: &str) -> String {
    let mut h = recna::Fnv1a::default();
    h.write(settings.as_bytes());
    h.write(&[0]);
    h.write(arenas.as_bytes());
    h.hex()
}

/// Writes shard `shard`'s results to `out/shard-K-of-N.json` and returns the path.
pub fn write<T: Serialize>(
    out: &Path,
    shard: Shard,
    fingerprint: &str,
    jobs: usize,
    results: Vec<(usize, T)>,
) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let file = ShardFile {
        made_by: format!("recna {}", env!("CARGO_PKG_VERSION")),
        fingerprint: fingerprint.to_string(),
        shard: shard.index,
        of: shard.of,
        jobs,
        results,
    };
    let path = out.join(shard.file_name());
    write_atomic(&path, serde_json::to_string(&file)?.as_bytes())?;
    Ok(path)
}

/// Reads the shard files, checks that they are every shard of the suite
/// with this fingerprint and job count exactly once, and returns every job's
/// results in job order.
pub fn merge<T: DeserializeOwned>(files: &[PathBuf], fingerprint: &str, jobs: usize) -> Result<Vec<T>> {
    ensure!(!files.is_empty(), "--merge: no shard files given");
    let mut of = None;
    let mut seen: Vec<Option<PathBuf>> = Vec::new();
    let mut slots: Vec<Option<T>> = (0..jobs).map(|_| None).collect();
    for path in files {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading shard file {}", path.display()))?;
        let file: ShardFile<T> = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a shard file of `recna generalize --shard`", path.display()))?;
        ensure!(
            file.fingerprint == fingerprint,
            "{}: made by a suite with other settings or arenas (fingerprint {}; these flags give {fingerprint}); \
             merge with the flags the shards ran with",
            path.display(),
            file.fingerprint
        );
        ensure!(file.jobs == jobs, "{}: field `jobs` = {}, the suite has {jobs}", path.display(), file.jobs);
        let n = *of.get_or_insert(file.of);
        ensure!(
            file.of == n && file.shard >= 1 && file.shard <= n,
            "{}: shard {}/{} does not belong with shards of {n}",
            path.display(),
            file.shard,
            file.of
        );
        seen.resize(n, None);
        if let Some(first) = &seen[file.shard - 1] {
            bail!("shard {}/{n} given twice: {} and {}", file.shard, first.display(), path.display());
        }
        seen[file.shard - 1] = Some(path.clone());
        let shard = Shard { index: file.shard, of: n };
        for (i, result) in file.results {
            ensure!(
                i < jobs && shard.owns(i) && slots[i].is_none(),
                "{}: field `results` holds job {i}, which is not shard {}/{n}'s",
                path.display(),
                file.shard
            );
            slots[i] = Some(result);
        }
    }
    let n = of.expect("at least one file");
    let missing: Vec<String> =
        seen.iter().enumerate().filter(|(_, p)| p.is_none()).map(|(k, _)| format!("{}/{n}", k + 1)).collect();
    ensure!(missing.is_empty(), "--merge: shard {} missing (give every shard-K-of-{n}.json)", missing.join(", "));
    slots
        .into_iter()
        .enumerate()
        .map(|(i, s)| s.with_context(|| format!("--merge: job {i} has no results in its shard file")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_jobs_exactly_once() {
        let shards: Vec<Shard> = (1..=3).map(|k| Shard { index: k, of: 3 }).collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.owns(i)).count(), 1);
        }
        assert!(Shard::ALL.owns(7));
    }

    #[test]
    fn shard_flags_are_checked() {
        assert_eq!(parse_shard("2/5"), Ok(Shard { index: 2, of: 5 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", "1/20000", ""] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn merge_rebuilds_job_order_and_refuses_gaps_and_strangers() {
        let dir = std::env::temp_dir().join(format!("recna-shard-test-{}", std::process::id()));
        let jobs = 5;
        let mut files = Vec::new();
        for k in 1..=2 {
            let shard = Shard { index: k, of: 2 };
            let results: Vec<(usize, String)> =
                (0..jobs).filter(|&i| shard.owns(i)).map(|i| (i, format!("job {i}"))).collect();
            files.push(write(&dir, shard, "abc", jobs, results).unwrap());
        }
        let all: Vec<String> = merge(&files, "abc", jobs).unwrap();
        assert_eq!(all, (0..jobs).map(|i| format!("job {i}")).collect::<Vec<_>>());
        let e = merge::<String>(&files[..1], "abc", jobs).unwrap_err();
        assert!(format!("{e:#}").contains("shard 2/2 missing"), "{e:#}");
        let e = merge::<String>(&files, "other", jobs).unwrap_err();
        assert!(format!("{e:#}").contains("other settings"), "{e:#}");
        let twice = [files[0].clone(), files[0].clone()];
        let e = merge::<String>(&twice, "abc", jobs).unwrap_err();
        assert!(format!("{e:#}").contains("given twice"), "{e:#}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! `recna generalize` end to end: methods side by side, the choice of
//! teacher pair, thread independence, shards and their merge.

mod common;
use common::{assert_clean_failure, recna, scratch, text};

/// A small generalization suite: one validation arena and E2, 60 units,
/// data seed 1.
const SMALL_SUITE: [&str; 11] = [
    "generalize",
    "--set",
    "validation",
    "--arenas",
    "1",
    "--sizes",
    "60",
    "--data-seeds",
    "1",
    "--eval-arenas",
    "assets/arenas/e2.json",
];

/// `--teacher-candidates`: several pairs conditioned for a data seed, each
/// scored by its own protocol runs in the selection arenas (training range
/// only), the best recording the demonstrations; the teachers' row is then
/// the chosen pair's, and the choice does not depend on the thread count.
#[test]
fn generalize_chooses_the_teacher_pair_in_training_arenas() {
    let d = scratch("teacher-choice");
    let run = |threads: &str, candidates: &str, out: &std::path::Path| {
        let mut args = SMALL_SUITE.to_vec();
        // 6,000 steps: long enough for the candidates' scores to differ.
        args.extend(["--reservoir-seeds", "1", "--steps", "6000", "--methods", "teachers"]);
        args.extend(["--teacher-candidates", candidates, "--teacher-select-arenas", "1000-1003"]);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = std::process::Command::new(common::recna_bin())
            .current_dir(common::root())
            .env("RAYON_NUM_THREADS", threads)
            .args(args)
            .output()
            .expect("recna runs");
        assert!(o.status.success(), "{}", text(&o));
        (String::from_utf8_lossy(&o.stdout).to_string(), std::fs::read_to_string(out.join("runs.json")).unwrap())
    };
    let (said, one) = run("1", "3", &d.join("one"));
    let (_, two) = run("2", "3", &d.join("two"));
    assert_eq!(one, two, "the choice does not depend on the thread count");
    // Three candidates scored: (strict, correct) of 4 selection arenas.
    let scores: Vec<(u64, (u64, u64))> = said
        .lines()
        .filter_map(|l| l.trim().strip_prefix("data seed 1: teacher candidate "))
        .map(|l| {
            let (seed, rest) = l.split_once(": ").unwrap();
            let n: Vec<u64> = rest.split(|c: char| !c.is_ascii_digit()).filter_map(|w| w.parse().ok()).collect();
            (seed.parse().unwrap(), (n[0], n[1]))
        })
        .collect();
    assert_eq!(scores.iter().map(|s| s.0).collect::<Vec<_>>(), [1, 1001, 2001], "{said}");
    // The best score, ties to the first, records; its pair drives the
    // teachers' row, which is that candidate's own pair (one candidate,
    // data seed = that seed, gives the same runs when the seed is 1).
    let best = scores.iter().fold(scores[0], |b, s| if s.1 > b.1 { *s } else { b });
    let (_, plain) = run("1", "1", &d.join("plain"));
    assert_eq!(one == plain, best.0 == 1, "the chosen pair ({}) drives the teachers' row: {said}", best.0);
}

/// `recna generalize --methods`: one table row per method and arena, each
/// method's runs driven by what it names (RECNA, a custom controller, the
/// teachers), and the same records on one thread or two.
#[test]
fn generalize_compares_methods_independently_of_threads() {
    let d = scratch("generalize");
    let run = |threads: &str, out: &str| {
        let mut args = SMALL_SUITE.to_vec();
        args.extend(["--reservoir-seeds", "2", "--steps", "1200"]);
        args.extend(["--methods", "one-shot,no-recurrence,linear-inputs,teachers", "--out", out]);
        std::process::Command::new(common::recna_bin())
            .current_dir(common::root())
            .env("RAYON_NUM_THREADS", threads)
            .args(args)
            .output()
            .expect("recna runs")
    };
    let (one, two) = (d.join("one"), d.join("two"));
    for (t, out) in [("1", &one), ("2", &two)] {
        let o = run(t, out.to_str().unwrap());
        assert!(o.status.success(), "{}", text(&o));
    }
    let read = |p: &std::path::Path| std::fs::read_to_string(p.join("runs.json")).unwrap();
    assert_eq!(read(&one), read(&two), "the records do not depend on the thread count");
    let json: serde_json::Value = serde_json::from_str(&read(&one)).unwrap();
    let runs = json["runs"].as_array().unwrap();
    // 4 methods x 2 seeds x 2 arenas.
    assert_eq!(runs.len(), 16);
    for (method, driver) in
        [("one-shot", "recna"), ("no-recurrence", "recna"), ("linear-inputs", "custom"), ("teachers", "teachers")]
    {
        let mine: Vec<_> = runs.iter().filter(|r| r["method"] == method).collect();
        assert_eq!(mine.len(), 4, "{method}");
        assert!(mine.iter().all(|r| r["summary"]["driver"] == driver), "{method} is driven by {driver}");
    }
    let hash = |m: &str| {
        runs.iter().find(|r| r["method"] == m && r["reservoir_seed"] == 1).unwrap()["summary"]["trajectory_hash"]
            .clone()
    };
    assert_ne!(hash("one-shot"), hash("no-recurrence"), "W = 0 drives differently");
    let md = std::fs::read_to_string(one.join("table.md")).unwrap();
    assert!(md.contains("| no-recurrence | 60 | E2 |") && md.contains("| teachers | – | E2 |"), "{md}");
    let bad = recna(&["generalize", "--methods", "mlp3", "--out", d.join("x").to_str().unwrap()]);
    assert_clean_failure(&bad, "an unknown method", "mlp3");
}

/// `recna generalize --shard K/N` then `--merge`: the same tables, records
/// and figure as one unsharded run; a missing shard or one from other
/// settings is refused by name.
#[test]
fn generalize_shards_merge_to_the_unsharded_run() {
    let d = scratch("generalize-shards");
    let suite_with = |steps: &str, extra: &[&str]| {
        let mut args = SMALL_SUITE.to_vec();
        args.extend(["--reservoir-seeds", "3", "--steps", steps, "--methods", "one-shot,teachers"]);
        args.extend_from_slice(extra);
        recna(&args)
    };
    let suite = |extra: &[&str]| suite_with("600", extra);
    let (whole, parts, merged) = (d.join("whole"), d.join("parts"), d.join("merged"));
    let o = suite(&["--out", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for k in ["1/2", "2/2"] {
        let o = suite(&["--shard", k, "--out", parts.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    assert!(!parts.join("table.md").exists(), "a shard writes only its records");
    let (s1, s2) = (parts.join("shard-1-of-2.json"), parts.join("shard-2-of-2.json"));
    let o = suite(&["--merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["table.md", "table.csv", "runs.json", "figures/arena-grid.png"] {
        let (a, b) = (std::fs::read(whole.join(f)).unwrap(), std::fs::read(merged.join(f)).unwrap());
        assert!(a == b, "{f} differs between the unsharded and the merged run");
    }
    let o = suite(&["--merge", s1.to_str().unwrap(), "--out", d.join("x").to_str().unwrap()]);
    assert_clean_failure(&o, "a missing shard", "shard 2/2 missing");
    let both = format!("{},{}", s1.display(), s2.display());
    let o = suite_with("700", &["--merge", &both, "--out", d.join("y").to_str().unwrap()]);
    assert_clean_failure(&o, "shards of other settings", "other settings");
    let o = suite(&["--shard", "3/2", "--out", d.join("z").to_str().unwrap()]);
    assert_clean_failure(&o, "a bad shard", "3/2");
}

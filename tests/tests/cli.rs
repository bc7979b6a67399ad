//! The `recna` command end to end: collect, train, eval, export, reproduce.

mod common;
use common::{assert_clean_failure, recna, scratch, text};

#[test]
fn collect_train_eval_export_end_to_end() {
    let d = scratch("e2e");
    let data = d.join("data.csv");
    let ds = data.to_str().unwrap();
    // A small collection of seed 3 into `out`.
    let collect_to = |out: &str| {
        recna(&[
            "collect",
            "--arena",
            "assets/arenas/e1.json",
            "--seed",
            "3",
            "--steps",
            "2000",
            "--conditioning-steps",
            "5000",
            "--out",
            out,
        ])
    };
    let o = collect_to(ds);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("stage 1 (EE"), "{}", text(&o));
    let csv = std::fs::read_to_string(&data).unwrap();
    assert!(csv.starts_with("step,behavior,d0,"));
    assert_eq!(csv.lines().count(), 1 + 4000);

    // Same seed, same bytes.
    let again = d.join("again.csv");
    let o = collect_to(again.to_str().unwrap());
    assert!(o.status.success());
    assert_eq!(std::fs::read(&data).unwrap(), std::fs::read(&again).unwrap());

    let model = d.join("model.json");
    let ms = model.to_str().unwrap();
    let o = recna(&["train", "--data", ds, "--reservoir", "50", "--seed", "2", "--out", ms]);
    assert!(o.status.success(), "{}", text(&o));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(m["format"], "recna-model");
    assert_eq!(m["readout"][0].as_array().unwrap().len(), 51);
    assert_eq!(m["training"]["samples"], 4000);
    assert_eq!(m["training"]["state_reset_each_stage"], true);
    // The paper-literal alternative: one state through both stages, a
    // different fit of the same reservoir.
    let cont = d.join("continuous.json");
    let args = ["train", "--data", ds, "--reservoir", "50", "--seed", "2", "--continuous-state", "--out"];
    let o = recna(&[&args[..], &[cont.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let c: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&cont).unwrap()).unwrap();
    assert_eq!(c["training"]["state_reset_each_stage"], false);
    assert_eq!(c["reservoir"]["checksum"], m["reservoir"]["checksum"]);
    assert_ne!(c["readout"], m["readout"]);

    let run = d.join("run");
    let o = recna(&[
        "eval",
        "--model",
        ms,
        "--arena",
        "assets/arenas/e1.json",
        "--steps",
        "2400",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    // --steps 2400 with the default switch every 5,000 steps is a single EE phase.
    assert_eq!(s["phases"].as_array().unwrap().len(), 1);
    assert_eq!(s["trajectory_hash"].as_str().unwrap().len(), 16);
    let traj = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("step,x,y,heading,behavior,turn,captured,collided,held,s0,"));
    assert_eq!(traj.lines().count(), 2401);

    let full = d.join("full.json");
    let o = recna(&["export-reservoir", "--model", ms, "--out", full.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&full).unwrap()).unwrap();
    assert_eq!(f["w"].as_array().unwrap().len(), 50);
    assert_eq!(f["w"][0].as_array().unwrap().len(), 50);
    assert_eq!(f["w_in"][0].as_array().unwrap().len(), 35);
    assert_eq!(f["bias"].as_array().unwrap().len(), 50);
    assert_eq!(f["readout"][0].as_array().unwrap().len(), 51);
}

/// A small `recna reproduce`: [`SMALL_REPRODUCE`] with `extra` flags.
fn small_reproduce(extra: &[&str]) -> std::process::Output {
    let mut args = SMALL_REPRODUCE.to_vec();
    args.extend_from_slice(extra);
    recna(&args)
}

const SMALL_REPRODUCE: [&str; 11] = [
    "reproduce",
    "--sizes",
    "20,40",
    "--runs",
    "2",
    "--stage-steps",
    "1500",
    "--conditioning-steps",
    "3000",
    "--eval-steps",
    "1200",
];

#[test]
fn small_reproduce_end_to_end() {
    let d = scratch("reproduce");
    let o = small_reproduce(&["--out", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let md = std::fs::read_to_string(d.join("table.md")).unwrap();
    assert!(md.contains("| RECNA | E1 | 20 |"), "{md}");
    assert!(md.contains("| RECNA | E2 | 40 |"), "{md}");
    assert!(md.contains("paper's behaviour column"), "{md}");
    let csv = std::fs::read_to_string(d.join("table.csv")).unwrap();
    assert!(csv.starts_with("setting,arena,n_r,runs,nmse"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("table.json")).unwrap()).unwrap();
    assert!(md.contains("plain least squares"), "{md}");
    assert!(md.contains("one state through both stages"), "{md}");
    assert!(md.contains("behaviour column ±3 (density 0.5)"), "{md}");
    // 2 sizes x 2 runs in E1, the largest also in E2 and E3, and three
    // ablations of the largest (2 runs x 3 arenas each).
    assert_eq!(json["runs"].as_array().unwrap().len(), 2 + 2 * 3 + 3 * 2 * 3);
    assert!(d.join("model-40.json").exists());
    for fig in ["fig5-e1", "fig6-states", "fig7-e2", "fig8-outputs", "teacher-curves"] {
        for ext in ["svg", "png"] {
            let f = d.join("figures").join(format!("{fig}.{ext}"));
            assert!(std::fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false), "{} written", f.display());
        }
    }

    // Three shards, then a merge: the same runs, trajectories and figures
    // as the unsharded run (only the measured training times differ).
    let (parts, merged) = (scratch("reproduce-shards"), scratch("reproduce-merged"));
    for k in ["1/3", "2/3", "3/3"] {
        let o = small_reproduce(&["--shard", k, "--out", parts.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let files: Vec<String> =
        (1..=3).map(|k| parts.join(format!("shard-{k}-of-3.json")).display().to_string()).collect();
    let o = small_reproduce(&["--merge", &files.join(","), "--out", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let runs = |dir: &std::path::Path| -> Vec<serde_json::Value> {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("table.json")).unwrap()).unwrap();
        let mut runs = json["runs"].as_array().unwrap().clone();
        runs.iter_mut().for_each(|r| {
            r.as_object_mut().unwrap().remove("train_seconds");
        });
        runs
    };
    assert_eq!(runs(&d), runs(&merged), "the merged runs are the unsharded run's");
    for f in ["trajectory-recna-40-e2.csv", "trajectory-recna-20-e1.csv", "figures/fig5-e1.svg", "data.csv"] {
        assert!(std::fs::read(d.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(), "{f} differs");
    }
    let model = |dir: &std::path::Path| -> serde_json::Value {
        let mut m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("model-40.json")).unwrap()).unwrap();
        // The time is measured; the data file is each shard's own copy
        // (same data_hash) unless the shards share the results folder.
        let t = m["training"].as_object_mut().unwrap();
        t.remove("seconds");
        t.remove("data_files");
        m
    };
    assert_eq!(model(&d), model(&merged), "the merged run saves the same models");
    // Trained with the ablations of its reservoir (one draw, one harvest for
    // RECNA's and plain least squares' ridges), the saved model is still
    // the one `recna train` fits on the same data.
    let alone = d.join("alone-40.json");
    let data = d.join("data.csv");
    let o = recna(&[
        "train",
        "--data",
        data.to_str().unwrap(),
        "--reservoir",
        "40",
        "--seed",
        "1",
        "--out",
        alone.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let fitted = |path: &std::path::Path| -> serde_json::Value {
        let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let t = m["training"].as_object_mut().unwrap();
        t.remove("seconds");
        t.remove("demo_arenas");
        m
    };
    assert_eq!(fitted(&d.join("model-40.json")), fitted(&alone), "reproduce's model is recna train's");
    let o = small_reproduce(&["--merge", &files[..2].join(","), "--out", scratch("reproduce-gap").to_str().unwrap()]);
    assert_clean_failure(&o, "a missing shard", "shard 3/3 missing");
}

/// Demonstrations from a second arena: collected with teachers conditioned
/// there, appended to the training arena's, and named in the table; `train`
/// takes several data files the same way.
#[test]
fn extra_demonstration_arenas_are_appended() {
    let d = scratch("extra-demos");
    let o = recna(&[
        "reproduce",
        "--out",
        d.to_str().unwrap(),
        "--sizes",
        "20",
        "--runs",
        "1",
        "--stage-steps",
        "1000",
        "--conditioning-steps",
        "2000",
        "--eval-steps",
        "600",
        "--no-paper-rows",
        "--general-arenas",
        "assets/arenas/e2.json",
        "--extra-demo-arenas",
        "assets/arenas/e3.json",
        "--behavior-scale",
        "3",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("extra demonstrations in E3-pillars"), "{}", text(&o));
    let md = std::fs::read_to_string(d.join("table.md")).unwrap();
    assert!(md.contains("trained on demonstrations in E1+E3-pillars"), "{md}");
    assert!(md.contains("behaviour column ±3"), "{md}");
    let data = d.join("data.csv");
    assert_eq!(std::fs::read_to_string(&data).unwrap().lines().count(), 1 + 4 * 1000);
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("model-20.json")).unwrap()).unwrap();
    assert_eq!(model["version"], 2);
    assert_eq!(model["training"]["demo_arenas"], serde_json::json!(["E1", "E3-pillars"]));
    assert_eq!(model["training"]["data_files"], serde_json::json!([data.display().to_string()]));
    assert_eq!(model["training"]["samples"], 4000);

    let (ds, out) = (data.to_str().unwrap(), d.join("twice.json"));
    let o = recna(&["train", "--data", ds, "--data", ds, "--reservoir", "20", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let twice: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(twice["training"]["samples"], 8000);
    assert_eq!(twice["training"]["data_files"], serde_json::json!([ds, ds]));
    assert_eq!(twice["training"]["demo_arenas"], serde_json::json!([]));
}

/// The shipped models do what `docs/results` says of their seed-1 runs: the
/// 600-unit model is correct in E1, the extension's model in E1 and in E2,
/// the default pipeline's model (DAgger, the chosen teacher pair) in E1 and
/// E3 (in E2 it is not: README, "Methods").
#[test]
fn shipped_models_behave_as_documented() {
    let d = scratch("shipped");
    let runs = [
        ("recna-600", "e1"),
        ("recna-600-e1e3", "e1"),
        ("recna-600-e1e3", "e2"),
        ("recna-600-dagger", "e1"),
        ("recna-600-dagger", "e3"),
    ];
    for (model, arena) in runs {
        let out = d.join(format!("{model}-{arena}"));
        let o = recna(&[
            "eval",
            "--model",
            &format!("assets/models/{model}.json"),
            "--arena",
            &format!("assets/arenas/{arena}.json"),
            "--seed",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["correct"], true, "{model} in {arena}: {s}");
        if (model, arena) == ("recna-600-dagger", "e3") {
            assert_eq!(s["strict"], true, "{model} in {arena}: {s}");
        }
    }
    // What the README says of the DAgger model in E2: not correct (seed 1).
    let out = d.join("dagger-e2");
    let args = ["eval", "--model", "assets/models/recna-600-dagger.json", "--arena", "assets/arenas/e2.json"];
    let o = recna(&[&args[..], &["--seed", "1", "--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["correct"], false, "README: the DAgger model misses E2's targets with seed 1: {s}");
}

/// `recna eval --teacher`: the conditioned teacher pair through the same
/// protocol, the same two files; a run needs a model or `--teacher`.
#[test]
fn eval_runs_the_teacher_pair_through_the_protocol() {
    let d = scratch("eval-teacher");
    let run = d.join("run");
    let args = ["eval", "--teacher", "--arena", "assets/arenas/e2.json", "--steps", "5400", "--seed", "2", "--out"];
    let o = recna(&[&args[..], &[run.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("conditioning the teachers in E1"), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["driver"], "teachers");
    assert_eq!(s["arena"], "E2");
    assert!(s["probe_units"].is_null());
    assert_eq!(s["phases"].as_array().unwrap().len(), 2, "5,400 steps: an EE phase and part of a TS phase");
    let traj = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    assert_eq!(traj.lines().count(), 5401);
    // The pause after the switch at 5,000 holds the robot; no reservoir states.
    let held = traj.lines().nth(5001).unwrap();
    assert!(held.ends_with(",1,,,,,,"), "{held}");
    // Same seed, same run.
    let again = d.join("again");
    assert!(recna(&[&args[..], &[again.to_str().unwrap()]].concat()).status.success());
    assert_eq!(
        std::fs::read(run.join("trajectory.csv")).unwrap(),
        std::fs::read(again.join("trajectory.csv")).unwrap()
    );
    let o = recna(&["eval", "--arena", "assets/arenas/e1.json", "--out", run.to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("--model"), "{}", text(&o));
}

#[test]
fn generated_arena_is_written_deterministically_and_evaluates() {
    let d = scratch("arena");
    let x = d.join("x.json");
    let xs = x.to_str().unwrap();
    let o = recna(&["arena", "--seed", "3", "--out", xs]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("gen-3: 240 x 180 d.u. room"), "{}", text(&o));
    let a: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&x).unwrap()).unwrap();
    assert_eq!(a["name"], "gen-3");
    assert_eq!(a["targets"].as_array().unwrap().len(), 2);
    // Same seed, same bytes; another seed, another arena.
    let again = d.join("again.json");
    assert!(recna(&["arena", "--seed", "3", "--out", again.to_str().unwrap()]).status.success());
    assert_eq!(std::fs::read(&x).unwrap(), std::fs::read(&again).unwrap());
    let other = d.join("other.json");
    assert!(recna(&["arena", "--seed", "4", "--out", other.to_str().unwrap()]).status.success());
    assert_ne!(std::fs::read(&x).unwrap(), std::fs::read(&other).unwrap());

    let run = d.join("run");
    let o = recna(&[
        "eval",
        "--model",
        "assets/models/recna-100.json",
        "--arena",
        xs,
        "--steps",
        "500",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let traj = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    assert_eq!(traj.lines().count(), 501);

    // A room too small for the corridor is refused, naming the flag.
    let o = recna(&["arena", "--seed", "3", "--out", xs, "--size", "60x180"]);
    assert_clean_failure(&o, "--size 60x180", "--size: generator config: `width_du` 60 d.u. is too small");
}

/// `recna fit` is the default pipeline in one command; with no DAgger round
/// and the data seed's own teacher pair it is the paper's one-shot pipeline,
/// and the model it writes for the shipped settings drives exactly as the
/// shipped model does.
#[test]
fn fit_retrains_the_shipped_model() {
    let d = scratch("fit");
    let model = d.join("m.json");
    let o = recna(&[
        "fit",
        "--arena",
        "assets/arenas/e1.json",
        "--reservoir",
        "100",
        "--seed",
        "1",
        "--dagger-rounds",
        "0",
        "--teacher-candidates",
        "1",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let hash = |m: &str, out: &str| {
        let dir = d.join(out);
        let o = recna(&[
            "eval",
            "--model",
            m,
            "--arena",
            "assets/arenas/e1.json",
            "--steps",
            "6000",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        s["trajectory_hash"].as_str().unwrap().to_string()
    };
    assert_eq!(hash(model.to_str().unwrap(), "fitted"), hash("assets/models/recna-100.json", "shipped"));
}

/// `recna fit --dagger-rounds`: each round adds RECNA's own states, labelled
/// by the teachers, to the data the readout is fitted on; by default the
/// teacher pair is the best of 5 in the training arenas, and the file says
/// which.
#[test]
fn fit_with_dagger_rounds_grows_the_data() {
    let d = scratch("dagger");
    let model = d.join("m.json");
    let args = ["fit", "--arena", "assets/arenas/e1.json", "--reservoir", "40", "--dagger-rounds", "2", "--out"];
    let o = recna(&[&args[..], &[model.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("DAgger round 2"), "{}", text(&o));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    // 45,000 recorded samples and two protocol runs of 20,000 steps less
    // their 3 x 15 held steps.
    assert_eq!(m["training"]["samples"], 45_000 + 2 * (20_000 - 45));
    // The file says how its data grew (10 start poses: the default).
    assert_eq!(m["training"]["dagger"], serde_json::json!({ "rounds": 2, "starts": 10 }));
    // ... and which teacher pair recorded and labelled it: five candidates
    // scored in arenas 1000-1009, each printed; the chosen one recorded.
    let choice = &m["training"]["teacher_choice"];
    assert_eq!(choice["data_seed"], 1);
    assert_eq!(choice["candidates"], 5);
    assert_eq!(choice["select_arenas"], serde_json::json!([1000, 1009]));
    let chosen = choice["collect_seed"].as_u64().unwrap();
    let said = text(&o);
    let scored: Vec<&str> = said.lines().filter(|l| l.contains("data seed 1: teacher candidate")).collect();
    assert_eq!(scored.len(), 5, "{said}");
    assert!(scored.iter().any(|l| l.contains(&format!("candidate {chosen}: ")) && l.ends_with("(chosen)")), "{said}");
    assert!(said.contains(&format!("recording 2 x 22500 steps (collect seed {chosen})")), "{said}");
    // Beyond the paper: a round in a generated training arena, from three
    // start poses, with the data seed's own pair (no choice, no record); a
    // validation or test arena is refused.
    let args = ["fit", "--arena", "assets/arenas/e1.json", "--reservoir", "40", "--dagger-rounds", "1"];
    let more = [
        "--dagger-arenas",
        "1000",
        "--dagger-starts",
        "3",
        "--teacher-candidates",
        "1",
        "--out",
        model.to_str().unwrap(),
    ];
    let o = recna(&[&args[..], &more[..]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let name = recna::arena::generate::generate(1000, &Default::default()).unwrap().name;
    assert!(text(&o).contains(&format!("DAgger round 1 (in {name})")), "{}", text(&o));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(m["training"]["samples"], 45_000 + (20_000 - 45));
    assert_eq!(m["training"]["dagger"], serde_json::json!({ "rounds": 1, "starts": 3, "arenas": [1000] }));
    assert!(m["training"].get("teacher_choice").is_none(), "{}", m["training"]);
    assert!(text(&o).contains("(collect seed 1)"), "{}", text(&o));
    let o = recna(&[&args[..], &["--dagger-arenas", "2005", "--out", model.to_str().unwrap()][..]].concat());
    assert!(!o.status.success() && text(&o).contains("2005 is not a training arena"), "{}", text(&o));
}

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

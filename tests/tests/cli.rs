//! The `recna` command end to end: collect, train, fit, eval, export, arena,
//! reproduce (the generalization suite: `generalize.rs`).

mod common;
use common::{assert_clean_failure, read_json, recna, scratch, text};

#[test]
fn collect_train_eval_export_end_to_end() {
    let d = scratch("e2e");
    let data = d.join("data.csv");
    let ds = data.to_str().unwrap();
    // A small collection of seed 3 into `out`, with `extra` flags.
    let collect_to = |out: &str, extra: &[&str]| {
        let args = ["collect", "--arena", "assets/arenas/e1.json", "--seed", "3", "--steps", "2000"];
        recna(&[&args[..], &["--conditioning-steps", "5000"], extra, &["--out", out]].concat())
    };
    let o = collect_to(ds, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("stage 1 (EE"), "{}", text(&o));
    let csv = std::fs::read_to_string(&data).unwrap();
    assert!(csv.starts_with("step,behavior,d0,"));
    assert_eq!(csv.lines().count(), 1 + 4000);

    // Same seed, same bytes.
    let again = d.join("again.csv");
    let o = collect_to(again.to_str().unwrap(), &[]);
    assert!(o.status.success());
    assert_eq!(std::fs::read(&data).unwrap(), std::fs::read(&again).unwrap());
    // The teachers before the gate and the generalization (the flags at 0)
    // record something else.
    let before = d.join("before.csv");
    let bs = before.to_str().unwrap();
    let o = collect_to(bs, &["--attraction-gate", "0", "--explore-generalization", "0"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_ne!(std::fs::read(&data).unwrap(), std::fs::read(&before).unwrap());

    let model = d.join("model.json");
    let ms = model.to_str().unwrap();
    let o = recna(&["train", "--data", ds, "--reservoir", "50", "--seed", "2", "--out", ms]);
    assert!(o.status.success(), "{}", text(&o));
    let m: serde_json::Value = read_json(&model);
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
    let c: serde_json::Value = read_json(&cont);
    assert_eq!(c["training"]["state_reset_each_stage"], false);
    assert_eq!(c["reservoir"]["checksum"], m["reservoir"]["checksum"]);
    assert_ne!(c["readout"], m["readout"]);
    // The CSV carries the touch sensor, so `recna train` can fit the contact
    // input too (beyond the paper; off unless asked): the same readout of
    // the states, and its weight, which `export-reservoir` writes.
    assert!(csv.lines().next().unwrap().ends_with(",collided,blocked,contact"), "{}", csv.lines().next().unwrap());
    let touched = d.join("touched.json");
    let args = ["train", "--data", ds, "--reservoir", "50", "--seed", "2", "--contact-after", "2", "--out"];
    let o = recna(&[&args[..], &[touched.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let t: serde_json::Value = read_json(&touched);
    assert_eq!(t["readout"], m["readout"]);
    assert_eq!(t["contact_input"]["after_steps"], 2);
    let export = d.join("touched-full.json");
    let o = recna(&["export-reservoir", "--model", touched.to_str().unwrap(), "--out", export.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read_json(&export)["contact_input"], t["contact_input"]);
    // A file from before the touch columns trains the same readout; asked
    // for a contact input, it warns that the input's weight is 0.
    let old = d.join("before-touch.csv");
    let cut: String = csv.lines().map(|l| format!("{}\n", l.rsplitn(3, ',').nth(2).unwrap())).collect();
    std::fs::write(&old, cut).unwrap();
    let from_old = d.join("from-old.json");
    let args = ["train", "--data", old.to_str().unwrap(), "--reservoir", "50", "--seed", "2", "--contact-after", "30"];
    let o = recna(&[&args[..], &["--out", from_old.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("warning") && text(&o).contains("contact input's weight will be 0"), "{}", text(&o));
    let f: serde_json::Value = read_json(&from_old);
    assert_eq!(f["readout"], m["readout"]);
    assert_eq!(f["contact_input"]["weight"], 0.0);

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
    let s: serde_json::Value = read_json(run.join("summary.json"));
    // --steps 2400 with the default switch every 5,000 steps is a single EE phase.
    assert_eq!(s["phases"].as_array().unwrap().len(), 1);
    assert_eq!(s["trajectory_hash"].as_str().unwrap().len(), 16);
    let traj = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("step,x,y,heading,behavior,turn,captured,collided,held,s0,"));
    assert_eq!(traj.lines().count(), 2401);

    let full = d.join("full.json");
    let o = recna(&["export-reservoir", "--model", ms, "--out", full.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let f: serde_json::Value = read_json(&full);
    assert_eq!(f["w"].as_array().unwrap().len(), 50);
    assert_eq!(f["w"][0].as_array().unwrap().len(), 50);
    assert_eq!(f["w_in"][0].as_array().unwrap().len(), 35);
    assert_eq!(f["bias"].as_array().unwrap().len(), 50);
    assert_eq!(f["readout"][0].as_array().unwrap().len(), 51);
    assert_eq!(f["target_input"], 1.0, "recna train keeps the paper's colour code");
    assert_eq!((f["distance_cap"].as_f64(), f["proximity"].as_f64()), (Some(1.0), Some(0.0)), "and the reading itself");
    let m: serde_json::Value = read_json(ms);
    assert!(m["training"].get("output_gain").is_none(), "recna train keeps the paper's readout: {}", m["training"]);
    assert!(m.get("contact_input").is_none(), "and reads no contact input");
    assert!(f.get("contact_input").is_none());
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
    "5600",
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
    let json: serde_json::Value = read_json(d.join("table.json"));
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
        let json: serde_json::Value = read_json(dir.join("table.json"));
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
        let mut m: serde_json::Value = read_json(dir.join("model-40.json"));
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
        let mut m: serde_json::Value = read_json(path);
        let t = m["training"].as_object_mut().unwrap();
        t.remove("seconds");
        t.remove("demo_arenas");
        m
    };
    assert_eq!(fitted(&d.join("model-40.json")), fitted(&alone), "reproduce's model is recna train's");
    // The ablations share RECNA's passes over W (the behaviour column's
    // input weights alone differ; the one-state fit is harvested beside it)
    // and its lockstep evaluation: each run is still the run of the model
    // `recna train` fits with that flag, driven alone by `recna eval` (5,600
    // steps: into the first TS phase, where the behaviour column counts).
    let table: serde_json::Value = read_json(d.join("table.json"));
    for (flag, setting) in
        [("--paper-behavior-column", "paper-behaviour-column"), ("--continuous-state", "continuous-state")]
    {
        let model = d.join(format!("{setting}-40.json"));
        let o = recna(
            &["train", "--data", data.to_str().unwrap(), "--reservoir", "40", "--seed", "2", flag]
                .into_iter()
                .chain(["--out", model.to_str().unwrap()])
                .collect::<Vec<_>>(),
        );
        assert!(o.status.success(), "{}", text(&o));
        for arena in ["e1", "e2"] {
            let ev = d.join(format!("eval-{setting}-{arena}"));
            let path = format!("assets/arenas/{arena}.json");
            let o = recna(&[
                "eval",
                "--model",
                model.to_str().unwrap(),
                "--arena",
                &path,
                "--seed",
                "2",
                "--steps",
                "5600",
                "--out",
                ev.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o));
            let alone: serde_json::Value = read_json(ev.join("summary.json"));
            let name = alone["arena"].as_str().unwrap().to_string();
            let run = table["runs"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| {
                    r["setting"] == setting
                        && r["size"] == 40
                        && r["reservoir_seed"] == 2
                        && r["arena"] == name.as_str()
                })
                .unwrap_or_else(|| panic!("{setting} in {name}"));
            assert_eq!(run["summary"]["trajectory_hash"], alone["trajectory_hash"], "{setting} in {name}");
        }
    }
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
    let model: serde_json::Value = read_json(d.join("model-20.json"));
    assert_eq!(model["version"], 2);
    assert_eq!(model["training"]["demo_arenas"], serde_json::json!(["E1", "E3-pillars"]));
    assert_eq!(model["training"]["data_files"], serde_json::json!([data.display().to_string()]));
    assert_eq!(model["training"]["samples"], 4000);

    let (ds, out) = (data.to_str().unwrap(), d.join("twice.json"));
    let o = recna(&["train", "--data", ds, "--data", ds, "--reservoir", "20", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let twice: serde_json::Value = read_json(&out);
    assert_eq!(twice["training"]["samples"], 8000);
    assert_eq!(twice["training"]["data_files"], serde_json::json!([ds, ds]));
    assert_eq!(twice["training"]["demo_arenas"], serde_json::json!([]));
}

/// The shipped models do what the README says of their seed-1 runs: the
/// default pipeline's model (DAgger, the chosen teacher pair, targets read at
/// 4, the proximity coding, the contact input and the gain) is strict in E1
/// and E3 and misses E2's second TS phase; the paper's one-shot 600-unit
/// model is stuck in E1's first EE phase.
#[test]
fn shipped_models_behave_as_documented() {
    let d = scratch("shipped");
    let summary = |model: &str, arena: &str| {
        let out = d.join(format!("{model}-{arena}"));
        let m = format!("assets/models/{model}.json");
        let a = format!("assets/arenas/{arena}.json");
        let o = recna(&["eval", "--model", &m, "--arena", &a, "--seed", "1", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        read_json(out.join("summary.json"))
    };
    // README ("Methods"): the default pipeline's model, with seed 1, is
    // correct in E1 and E3 without a collision; in E2 it misses the targets
    // for the whole second TS phase (as 5 of the test row's 30 E2 runs do).
    for arena in ["e1", "e3"] {
        let s = summary("recna-600-dagger", arena);
        assert_eq!((&s["correct"], &s["strict"]), (&true.into(), &true.into()), "README: {arena} with seed 1: {s}");
        assert_eq!(s["collisions"], 0, "README: {arena} with seed 1: {s}");
    }
    let s = summary("recna-600-dagger", "e2");
    assert_eq!((&s["correct"], &s["collisions"]), (&false.into(), &0.into()), "README: E2 with seed 1: {s}");
    let ts: Vec<u64> = s["phases"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["behavior"] == "ts")
        .map(|p| p["captures"].as_u64().unwrap())
        .collect();
    assert_eq!((ts[0] > 0, ts[1]), (true, 0), "README: E2's second TS phase without a capture: {s}");
    // README (Results): the paper's one-shot fit of data seed 1 with the
    // teachers of 2026-12-21 gets stuck against a wall in the first EE phase
    // in E1, and captures in both TS phases.
    let s = summary("recna-600", "e1");
    assert_eq!(s["correct"], false, "{s}");
    let phases = s["phases"].as_array().unwrap();
    assert_eq!((phases[0]["behavior"].as_str(), phases[0]["stuck"].as_bool()), (Some("ee"), Some(true)), "{s}");
    assert!(phases.iter().filter(|p| p["behavior"] == "ts").all(|p| p["captures"].as_u64() >= Some(1)), "{s}");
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
    let s: serde_json::Value = read_json(run.join("summary.json"));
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
    let a: serde_json::Value = read_json(&x);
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
        "--target-input",
        "1",
        "--distance-cap",
        "1",
        "--output-gain",
        "1",
        "--contact-after",
        "0",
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
        let s: serde_json::Value = read_json(dir.join("summary.json"));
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
    let m: serde_json::Value = read_json(&model);
    // 45,000 recorded samples and two protocol runs of 20,000 steps less
    // their 3 x 15 held steps.
    assert_eq!(m["training"]["samples"], 45_000 + 2 * (20_000 - 45));
    // The file says how its data grew (10 start poses: the default).
    assert_eq!(m["training"]["dagger"], serde_json::json!({ "rounds": 2, "starts": 10 }));
    // The pipeline reads targets at 4 (`recna train`: the paper's 1, no field).
    assert_eq!(m["reservoir"]["params"]["target_input"], 4.0);
    // ... and multiplies the solved readout by 1.5 (`recna train`: 1, no field).
    assert_eq!(m["training"]["output_gain"], 1.5);
    // ... and reads distances in the proximity coding (`recna train`: the
    // reading itself, no field) ...
    assert_eq!(m["reservoir"]["params"]["proximity"], 0.02);
    assert!(m["reservoir"]["params"].get("distance_cap").is_none(), "no cap with the proximity coding");
    // ... and reads the contact input after 2 blocked steps, with a finite
    // weight fitted (`recna train`: none).
    assert_eq!(m["contact_input"]["after_steps"], 2);
    assert!(m["contact_input"]["weight"].as_f64().is_some_and(f64::is_finite), "{}", m["contact_input"]);
    // ... of the side the blocked streak began with (`recna train`: the last
    // step's, no field).
    assert_eq!(m["contact_input"]["side"], "streak");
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
        "--target-input",
        "2.5",
        "--output-gain",
        "2",
        "--contact-after",
        "5",
        "--out",
        model.to_str().unwrap(),
    ];
    let o = recna(&[&args[..], &more[..]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let name = recna::arena::generate::generate(1000, &Default::default()).unwrap().name;
    assert!(text(&o).contains(&format!("DAgger round 1 (in {name})")), "{}", text(&o));
    let m: serde_json::Value = read_json(&model);
    assert_eq!(m["training"]["samples"], 45_000 + (20_000 - 45));
    assert_eq!(m["training"]["dagger"], serde_json::json!({ "rounds": 1, "starts": 3, "arenas": [1000] }));
    assert!(m["training"].get("teacher_choice").is_none(), "{}", m["training"]);
    assert_eq!(m["reservoir"]["params"]["target_input"], 2.5);
    assert_eq!(m["training"]["output_gain"], 2.0);
    assert_eq!(m["contact_input"]["after_steps"], 5);
    assert!(text(&o).contains("(collect seed 1)"), "{}", text(&o));
    let o = recna(&[&args[..], &["--dagger-arenas", "2005", "--out", model.to_str().unwrap()][..]].concat());
    assert!(!o.status.success() && text(&o).contains("2005 is not a training arena"), "{}", text(&o));
}

/// `recna bench --quick --out DIR` writes every row it prints as JSON and
/// Markdown, with the machine and the code, and each row's best time is the
/// least of its repetitions and is judged against its target. (Correctness,
/// not speed: the times depend on the machine and what runs beside.)
#[test]
fn bench_writes_its_rows_with_the_machine() {
    let d = scratch("bench");
    let out = d.join("speed");
    let o = recna(&["bench", "--quick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let report = read_json(out.join("bench.json"));
    assert_eq!(report["quick"], true);
    assert_eq!(report["repetitions"], 1);
    let kernels = report["machine"]["kernels"].as_str().unwrap();
    assert!(["avx512", "avx2", "portable"].contains(&kernels), "{kernels}");
    assert!(report["machine"]["logical_cores"].as_u64().unwrap() >= 1);
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        // /proc/cpuinfo names every x86 part's family and model.
        let (family, model) = (&report["machine"]["cpu_family"], &report["machine"]["cpu_model"]);
        assert!(family.is_u64() && model.is_u64(), "{family} {model}");
    }
    // Where /sys names the L2, it names the L1 data cache too.
    if report["machine"]["l2_bytes"].is_u64() {
        assert!(report["machine"]["l1d_bytes"].as_u64().is_some_and(|b| b >= 4096), "{}", report["machine"]);
    }
    assert_eq!(report["code"]["version"], env!("CARGO_PKG_VERSION"));
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    if cfg!(target_os = "linux") {
        let steal = report["steal_seconds"].as_f64().unwrap_or_else(|| panic!("no steal: {}", report["machine"]));
        assert!(steal.is_finite() && steal >= 0.0 && md.contains("the host's steal over the run"), "{steal}");
    }
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    let rows = report["rows"].as_array().unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r["id"].as_str().unwrap()).collect();
    for id in [
        "process-collect-e1",
        "process-train-600",
        "collect-e1",
        "train-100",
        "train-600",
        "eval-600",
        "eval-600-lockstep",
        "generate-600",
        "memory-w-600",
        "arithmetic-pair-600",
    ] {
        assert!(ids.contains(&id), "no row {id} in {ids:?}");
    }
    // --quick leaves out the long processes: `recna reproduce`, and training
    // at 2,000 units or on ten files.
    for id in ["process-reproduce", "process-train-2000", "process-train-600-ten-files"] {
        assert!(!ids.contains(&id), "{id} in --quick");
    }
    for row in rows {
        let times: Vec<f64> = row["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
        let best = row["seconds"].as_f64().unwrap();
        assert_eq!(times.len(), 1, "{row}");
        assert!(best.is_finite() && best > 0.0 && best == times[0], "{row}");
        if cfg!(target_os = "linux") {
            // The host's steal during each repetition, from /proc/stat.
            let steal = row["steal_seconds"].as_array().unwrap_or_else(|| panic!("no steal in {row}"));
            assert_eq!(steal.len(), times.len(), "{row}");
            assert!(steal.iter().all(|s| s.as_f64().is_some_and(|s| s.is_finite() && s >= 0.0)), "{row}");
        }
        if let Some(target) = row.get("target") {
            let bar = target["seconds"].as_f64().unwrap();
            let met = if target["strict"].as_bool().unwrap() { best < bar } else { best <= bar };
            assert_eq!(row["met"].as_bool(), Some(met), "{row}");
        }
        let what = row["what"].as_str().unwrap();
        assert!(md.contains(what) && printed.contains(what), "{what} missing from bench.md or the output");
    }
    // The whole process's own peak memory (the bench leaves out a figure no
    // higher than its own peak): a 600-unit training on 45,000 samples holds
    // tens of MB.
    let train = rows.iter().find(|r| r["id"] == "process-train-600").unwrap();
    let note = train["note"].as_str().unwrap();
    if cfg!(target_os = "linux") {
        let kib: u64 = note
            .split("peak resident ")
            .nth(1)
            .and_then(|rest| rest.split(" KiB").next())
            .map(|n| n.replace(',', "").parse().unwrap())
            .unwrap_or_else(|| panic!("no peak in {note}"));
        assert!(kib > 10_000, "{note}");
        assert!(note.contains("CPU "), "{note}");
    }
}

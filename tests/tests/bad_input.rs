//! Bad input gets a clear error naming the file and field, a non-zero exit,
//! no panic, and leaves existing outputs alone.

mod common;
use common::{read_json, recna, scratch};

fn fails_with(args: &[&str], needle: &str) {
    fails_with_all(args, &[needle]);
}

/// One run that must fail with every one of `needles` in its message.
fn fails_with_all(args: &[&str], needles: &[&str]) {
    let o = recna(args);
    for needle in needles {
        common::assert_clean_failure(&o, &format!("{args:?}"), needle);
    }
}

#[test]
fn missing_and_malformed_arenas() {
    let d = scratch("bad-arena");
    let out = d.join("x.csv");
    let o = out.to_str().unwrap();
    fails_with(&["collect", "--arena", "no/such/arena.json", "--out", o], "no/such/arena.json");
    let bad = d.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"name": "x", "start": {"x": 1, "y": 1, "heading_deg": 0}, "obstacles": [], "targets": [], "extra": 1}"#,
    )
    .unwrap();
    fails_with(&["collect", "--arena", bad.to_str().unwrap(), "--out", o], "unknown field `extra`");
    assert!(!out.exists(), "nothing written on failure");
}

/// A change to a model's JSON.
type Edit = Box<dyn Fn(&mut serde_json::Value)>;

#[test]
fn bad_models_are_refused_by_field() {
    let d = scratch("bad-model");
    let data = d.join("data.csv");
    let model = d.join("m.json");
    small_data(&data);
    assert!(recna(&["train", "--data", data.to_str().unwrap(), "--reservoir", "16", "--out", model.to_str().unwrap()])
        .status
        .success());
    let good = std::fs::read_to_string(&model).unwrap();
    let v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(|v| v["version"] = 99.into()), "version"),
        (Box::new(|v| v["reservoir"]["checksum"] = "0000000000000000".into()), "checksum"),
        (Box::new(|v| v["reservoir"]["params"]["size"] = 17.into()), "readout[0]"),
        (Box::new(|v| v["readout"][0][3] = serde_json::Value::Null), "readout"),
        (Box::new(|v| v["reservoir"]["params"]["leak_rate"] = 2.0.into()), "leak_rate"),
        (Box::new(|v| v["format"] = "something-else".into()), "format"),
        // Settings the matrices do not show are covered by the checksum too.
        (Box::new(|v| v["reservoir"]["params"]["leak_rate"] = 0.5.into()), "reservoir.checksum"),
        (Box::new(|v| v["reservoir"]["params"]["spectral_radius"] = 0.8.into()), "reservoir.checksum"),
        (Box::new(|v| v["training"]["arena"] = "E1".into()), "training.arena"),
    ];
    let out = d.join("run");
    for (k, (edit, needle)) in cases.iter().enumerate() {
        let mut m = v.clone();
        edit(&mut m);
        let p = d.join(format!("bad{k}.json"));
        std::fs::write(&p, m.to_string()).unwrap();
        // The message names both the file and the field.
        let args = [
            "eval",
            "--model",
            p.to_str().unwrap(),
            "--arena",
            "assets/arenas/e1.json",
            "--out",
            out.to_str().unwrap(),
        ];
        fails_with_all(&args, &[needle, p.to_str().unwrap()]);
    }
    std::fs::write(d.join("trunc.json"), &good[..good.len() / 2]).unwrap();
    fails_with(
        &[
            "eval",
            "--model",
            d.join("trunc.json").to_str().unwrap(),
            "--arena",
            "assets/arenas/e1.json",
            "--out",
            out.to_str().unwrap(),
        ],
        "line",
    );
    fails_with(
        &["eval", "--model", "missing.json", "--arena", "assets/arenas/e1.json", "--out", out.to_str().unwrap()],
        "missing.json",
    );
}

#[test]
fn malformed_data_and_flags() {
    let d = scratch("bad-data");
    let data = d.join("data.csv");
    let model = d.join("m.json");
    std::fs::write(&model, "keep me").unwrap();
    std::fs::write(&data, "step,behavior\n1,0\n").unwrap();
    fails_with(
        &["train", "--data", data.to_str().unwrap(), "--reservoir", "10", "--out", model.to_str().unwrap()],
        "header",
    );
    assert_eq!(std::fs::read_to_string(&model).unwrap(), "keep me", "a failed run leaves existing files alone");
    fails_with(&["train", "--data", data.to_str().unwrap(), "--reservoir", "ten", "--out", "m.json"], "invalid value");
    fails_with(&["train", "--data", data.to_str().unwrap(), "--reservoir", "0", "--out", "m.json"], "");
    fails_with(&["frobnicate"], "unrecognized subcommand");
    let e1 = "assets/arenas/e1.json";
    fails_with(&["collect", "--arena", e1, "--turn-noise", "NaN", "--out", "d.csv"], "--turn-noise");
    fails_with(&["generalize", "--turn-noise=-1", "--out", "g"], "--turn-noise");
    fails_with(&["collect", "--arena", e1, "--attraction-gate=-1", "--out", "d.csv"], "--attraction-gate");
    fails_with(&["teachers", "--explore-generalization", "inf", "--out", "t"], "--explore-generalization");
    fails_with(&["reproduce", "--approach-range", "2", "--out", "t"], "--approach-range");
    fails_with(&["fit", "--arena", e1, "--dagger-starts", "0", "--out", "m.json"], "--dagger-starts: 1 to 1,000");
    fails_with(&["generalize", "--dagger-rounds", "21", "--out", "g"], "--dagger-rounds: at most 20");
    fails_with(&["generalize", "--teacher-candidates", "0", "--out", "g"], "--teacher-candidates");
    fails_with(
        &["fit", "--arena", e1, "--teacher-candidates", "21", "--out", "m.json"],
        "--teacher-candidates: 1 to 20",
    );
    fails_with(
        &["fit", "--arena", e1, "--teacher-select-arenas", "3000-3009", "--out", "m.json"],
        "never the validation",
    );
    fails_with(&["generalize", "--teacher-select-arenas", "2000-2009", "--out", "g"], "never the validation");
    fails_with(&["generalize", "--teacher-select-arenas", "1009-1000", "--out", "g"], "--teacher-select-arenas");
    fails_with(&["fit", "--arena", e1, "--target-input", "NaN", "--out", "m.json"], "`target_input` = NaN");
    fails_with(&["generalize", "--target-input=0", "--out", "g"], "`target_input` = 0");
    fails_with(&["fit", "--arena", e1, "--distance-cap", "1.5", "--out", "m.json"], "`distance_cap` = 1.5");
    fails_with(&["train", "--data", "d.csv", "--distance-cap", "0", "--out", "m.json"], "`distance_cap` = 0");
    fails_with(&["generalize", "--distance-cap=NaN", "--out", "g"], "`distance_cap` = NaN");
    fails_with(&["fit", "--arena", e1, "--proximity", "2", "--out", "m.json"], "`proximity` = 2");
    fails_with(&["train", "--data", "d.csv", "--proximity=-0.1", "--out", "m.json"], "`proximity` = -0.1");
    fails_with(&["generalize", "--proximity", "0.05", "--distance-cap", "0.35", "--out", "g"], "`distance_cap` = 0.35");
    fails_with(&["fit", "--arena", e1, "--output-gain", "NaN", "--out", "m.json"], "output_gain = NaN");
    fails_with(&["generalize", "--output-gain=0", "--out", "g"], "output_gain = 0");
    fails_with(&["train", "--data", "d.csv", "--output-gain", "x", "--out", "m.json"], "--output-gain");
    fails_with(&["fit", "--arena", e1, "--contact-after=-1", "--out", "m.json"], "--contact-after");
    fails_with(&["generalize", "--contact-after=x", "--out", "g"], "--contact-after");
}

/// Collects a small data file into `path`.
fn small_data(path: &std::path::Path) {
    let o = recna(&[
        "collect",
        "--arena",
        "assets/arenas/e1.json",
        "--steps",
        "300",
        "--conditioning-steps",
        "500",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::text(&o));
}

#[cfg(unix)]
#[test]
fn outputs_through_links_and_to_special_files() {
    let d = scratch("out-links");
    let real = d.join("real.csv");
    std::fs::write(&real, "old").unwrap();
    let link = d.join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    // A temp of a killed run (no process has this pid) is cleaned up.
    let stale = d.join(".real.csv.tmp4294967295");
    std::fs::write(&stale, "left over").unwrap();
    small_data(&link);
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link stays a link");
    assert!(std::fs::read_to_string(&real).unwrap().starts_with("step,behavior"), "the link's target is written");
    assert!(!stale.exists(), "the stale temporary file is removed");

    // A FIFO is refused, and stays a FIFO (no writer: writing into it would hang).
    let fifo = d.join("fifo.csv");
    if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        let args = ["collect", "--arena", "assets/arenas/e1.json", "--steps", "50", "--conditioning-steps", "50"];
        fails_with_all(&[&args[..], &["--out", fifo.to_str().unwrap()]].concat(), &["fifo.csv", "not a regular file"]);
        use std::os::unix::fs::FileTypeExt as _;
        assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    }
}

#[cfg(target_os = "linux")]
#[test]
fn endless_inputs_stop_at_their_limit() {
    let d = scratch("endless");
    let out = d.join("run");
    let args = ["eval", "--model", "/dev/zero", "--arena", "assets/arenas/e1.json", "--out", out.to_str().unwrap()];
    fails_with_all(&args, &["/dev/zero", "64 MiB"]);
    let model = d.join("m.json");
    std::fs::write(&model, "keep me").unwrap();
    fails_with_all(
        &["train", "--data", "/dev/zero", "--reservoir", "10", "--out", model.to_str().unwrap()],
        &["/dev/zero", "256 MiB"],
    );
    assert_eq!(std::fs::read_to_string(&model).unwrap(), "keep me");
}

#[test]
fn huge_step_and_run_counts_are_refused_before_allocating() {
    let d = scratch("huge");
    let out = d.join("x.csv");
    let o = out.to_str().unwrap();
    let collect = ["collect", "--arena", "assets/arenas/e1.json", "--out", o, "--steps"];
    fails_with_all(&[&collect[..], &["1000000000000"]].concat(), &["--steps", "memory"]);
    fails_with_all(&[&collect[..], &["18446744073709551615"]].concat(), &["--steps", "memory"]);
    assert!(!out.exists());
    let run = d.join("run");
    let eval = ["eval", "--model", "assets/models/recna-100.json", "--arena", "assets/arenas/e1.json"];
    fails_with_all(
        &[&eval[..], &["--out", run.to_str().unwrap(), "--steps", "1000000000000000"]].concat(),
        &["--steps", "memory"],
    );
    let res = d.join("res");
    let rs = res.to_str().unwrap();
    fails_with_all(&["reproduce", "--out", rs, "--runs", "18446744073709551615"], &["--runs", "memory"]);
    fails_with_all(&["reproduce", "--out", rs, "--eval-steps", "0"], &["--eval-steps"]);
    fails_with_all(&["reproduce", "--out", rs, "--eval-steps", "1000000000000000"], &["--eval-steps", "memory"]);
    assert!(!res.exists(), "refused before anything is written");
}

/// Rewrites the data rows of a collected CSV with `edit(fields)`.
fn edit_rows(from: &std::path::Path, to: &std::path::Path, edit: impl Fn(&mut Vec<String>) -> bool) {
    let text = std::fs::read_to_string(from).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let mut fields: Vec<String> = line.split(',').map(String::from).collect();
        if edit(&mut fields) {
            out.push_str(&fields.join(","));
            out.push('\n');
        }
    }
    std::fs::write(to, out).unwrap();
}

#[test]
fn data_that_cannot_train_a_model() {
    let d = scratch("untrainable");
    let data = d.join("data.csv");
    small_data(&data);
    let model = d.join("m.json");
    std::fs::write(&model, "keep me").unwrap();
    // The turn is column 2 + 17 + 17.
    let constant = d.join("constant.csv");
    edit_rows(&data, &constant, |f| {
        f[36] = "0.000000".into();
        true
    });
    let train = |data: &std::path::Path, out: &std::path::Path| {
        recna(&["train", "--data", data.to_str().unwrap(), "--reservoir", "10", "--out", out.to_str().unwrap()])
    };
    let o = train(&constant, &model);
    for needle in ["constant.csv", "turn", "variance"] {
        common::assert_clean_failure(&o, "constant turn", needle);
    }
    let single = d.join("single.csv");
    edit_rows(&data, &single, |f| f[0] == "0" && f[1] == "0");
    common::assert_clean_failure(&train(&single, &model), "one row", "variance");
    assert_eq!(std::fs::read_to_string(&model).unwrap(), "keep me", "no model is written");

    // Doubtful data trains, with warnings on stderr.
    let doubtful = d.join("doubtful.csv");
    edit_rows(&data, &doubtful, |f| {
        if f[0] == "5" {
            f[36] = "40.000000".into();
        }
        f[1] == "0"
    });
    let o = train(&doubtful, &d.join("ok.json"));
    assert!(o.status.success(), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("warning") && err.contains("outside ±15"), "{err}");
    assert!(err.contains("one behaviour only"), "{err}");
    let few = ["train", "--data", doubtful.to_str().unwrap(), "--reservoir", "500", "--out"];
    let o = recna(&[&few[..], &[d.join("few.json").to_str().unwrap()]].concat());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("fewer than the reservoir's 500 units"),
        "{}",
        common::text(&o)
    );
}

/// A third behaviour (rows with `behavior` 2) needs a name; behaviour 3 does
/// not exist; a named one trains a version 3 model that `recna eval
/// --behavior taught` runs, and only such a model.
#[test]
fn a_taught_behaviour_is_named_or_refused() {
    let d = scratch("taught");
    let data = d.join("data.csv");
    small_data(&data);
    let three = d.join("three.csv");
    let text = std::fs::read_to_string(&data).unwrap();
    let mut out = text.clone();
    for line in text.lines().skip(1).take(200) {
        let mut f: Vec<&str> = line.split(',').collect();
        f[1] = "2";
        out.push_str(&f.join(","));
        out.push('\n');
    }
    std::fs::write(&three, out).unwrap();
    let model = d.join("m.json");
    let train = |extra: &[&str]| {
        let mut args =
            vec!["train", "--data", three.to_str().unwrap(), "--reservoir", "20", "--out", model.to_str().unwrap()];
        args.extend_from_slice(extra);
        recna(&args)
    };
    common::assert_clean_failure(&train(&[]), "unnamed behaviour 2", "--taught-behavior");
    common::assert_clean_failure(&train(&["--taught-behavior", "ts"]), "a taken name", "taken");
    let o = train(&["--taught-behavior", "circle left"]);
    assert!(o.status.success(), "{}", common::text(&o));
    let file: serde_json::Value = read_json(&model);
    assert_eq!(file["version"], 3);
    assert_eq!(file["behaviors"], serde_json::json!(["ee", "ts", "circle left"]));
    let e1 = "assets/arenas/e1.json";
    let ev = d.join("eval");
    let eval_taught = |model: &str| {
        recna(&[
            "eval",
            "--model",
            model,
            "--arena",
            e1,
            "--behavior",
            "taught",
            "--steps",
            "100",
            "--out",
            ev.to_str().unwrap(),
        ])
    };
    let o = eval_taught(model.to_str().unwrap());
    assert!(o.status.success(), "{}", common::text(&o));
    let o = eval_taught("assets/models/recna-100.json");
    common::assert_clean_failure(&o, "a two-behaviour model", "no taught behaviour");
    let four = d.join("four.csv");
    edit_rows(&data, &four, |f| {
        f[1] = "3".into();
        true
    });
    common::assert_clean_failure(
        &train(&["--data", four.to_str().unwrap()]),
        "behaviour 3",
        "is not 0 (EE), 1 (TS) or 2",
    );
}

#[test]
fn bench_refuses_an_output_folder_that_is_a_file_before_measuring() {
    let d = scratch("bench-out");
    let file = d.join("speed");
    std::fs::write(&file, "kept").unwrap();
    let o = recna(&["bench", "--quick", "--out", file.to_str().unwrap()]);
    common::assert_clean_failure(&o, "bench --out FILE", file.to_str().unwrap());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "kept");
    // Refused before measuring anything: not one row printed.
    assert!(!String::from_utf8_lossy(&o.stdout).contains("| benchmark"), "{}", common::text(&o));
}

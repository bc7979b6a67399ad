//! Bad input gets a clear error naming the file and field, a non-zero exit,
//! no panic, and leaves existing outputs alone.

mod common;
use common::{recna, scratch};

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
    assert!(recna(&[
        "collect",
        "--arena",
        "assets/arenas/e1.json",
        "--steps",
        "300",
        "--conditioning-steps",
        "500",
        "--out",
        data.to_str().unwrap()
    ])
    .status
    .success());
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
}

//! `recna-viewer shot` end to end, and its bad input: a clear message and a
//! non-zero exit, never a panic or a black frame.

mod common;
use common::{scratch, text, viewer};

#[test]
fn shot_writes_a_deterministic_png() {
    let d = scratch("shot");
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    for p in [&a, &b] {
        let o = viewer(&[
            "shot",
            "--model",
            "assets/models/recna-100.json",
            "--steps",
            "500",
            "--behavior",
            "ts",
            "--size",
            "320x180",
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("320x180"), "{}", text(&o));
    }
    let (size, px) = recna_viewer::offscreen::read_png(&a).unwrap();
    assert_eq!(size, (320, 180));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same run, same bytes");
    let distinct: std::collections::HashSet<&[u8]> = px.chunks(4).collect();
    assert!(distinct.len() > 10, "not a blank frame");
}

fn fails_with(args: &[&str], needle: &str) {
    common::assert_clean_failure(&viewer(args), &format!("{args:?}"), needle);
}

#[test]
fn bad_input_is_a_clear_error() {
    let d = scratch("viewer-bad");
    let out = d.join("x.png");
    let o = out.to_str().unwrap();
    fails_with(&["shot", "--model", "no/model.json", "--out", o], "no/model.json");
    fails_with(&["shot", "--arena", "no/arena.json", "--out", o], "no/arena.json");
    let bad = d.join("bad-model.json");
    std::fs::write(&bad, "{\"format\": \"recna-model\"}").unwrap();
    fails_with(&["shot", "--model", bad.to_str().unwrap(), "--out", o], "missing field");
    fails_with(&["shot", "--size", "10x10000", "--out", o], "16..=8192");
    fails_with(&["shot", "--behavior", "xx", "--out", o], "unknown behavior");
    assert!(!out.exists(), "nothing written on failure");
}

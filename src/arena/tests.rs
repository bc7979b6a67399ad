use super::*;

const SQUARE: &str = r#"{
  "name": "square",
  "start": {"x": 50, "y": 50, "heading_deg": 0},
  "obstacles": [
    {"box": {"min": [-5, -5], "max": [105, 0]}},
    {"box": {"min": [-5, 100], "max": [105, 105]}},
    {"box": {"min": [-5, 0], "max": [0, 100]}},
    {"box": {"min": [100, 0], "max": [105, 100]}}
  ],
  "targets": [{"disc": {"center": [80, 80], "radius": 5}}]
}"#;

fn with(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(SQUARE).unwrap();
    edit(&mut v);
    v.to_string()
}

#[test]
fn a_valid_arena_loads_with_its_bounds() {
    let a = Arena::from_json(SQUARE, "square.json").unwrap();
    assert_eq!(a.segments.len(), 16);
    assert_eq!(a.bounds_min, Vec2::new(-5.0, -5.0));
    assert_eq!(a.bounds_max, Vec2::new(105.0, 105.0));
    a.check_start_clearance(3.0).unwrap();
}

#[test]
fn shipped_arenas_load() {
    for name in ["e1", "e2", "e3"] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/arenas/{name}.json"));
        let a = Arena::load(&path).unwrap_or_else(|e| panic!("{e}"));
        a.check_start_clearance(crate::robot::RobotConfig::default().radius_du).unwrap();
        assert_eq!(a.targets.len(), 2, "{name}");
    }
}

fn err(text: &str) -> String {
    Arena::from_json(text, "bad.json").unwrap_err().to_string()
}

#[test]
fn unknown_field_is_named() {
    let e = err(&with(|v| v["colour"] = "red".into()));
    assert!(e.contains("bad.json") && e.contains("unknown field `colour`"), "{e}");
}

#[test]
fn missing_start_is_named() {
    let e = err(&with(|v| {
        v.as_object_mut().unwrap().remove("start");
    }));
    assert!(e.contains("missing field `start`"), "{e}");
}

#[test]
fn no_targets_is_refused() {
    let e = err(&with(|v| v["targets"] = serde_json::json!([])));
    assert!(e.contains("`targets` is empty"), "{e}");
}

#[test]
fn start_inside_an_obstacle_is_refused() {
    let e = err(&with(|v| v["start"] = serde_json::json!({"x": 102, "y": 50, "heading_deg": 0})));
    assert!(e.contains("obstacles[3]"), "{e}");
}

#[test]
fn start_touching_a_wall_is_refused() {
    let text = with(|v| v["start"] = serde_json::json!({"x": 1.5, "y": 50, "heading_deg": 0}));
    let a = Arena::from_json(&text, "bad.json").unwrap();
    let e = a.check_start_clearance(3.0).unwrap_err().to_string();
    assert!(e.contains("overlaps `obstacles[2]`"), "{e}");
}

#[test]
fn degenerate_and_non_finite_geometry_is_named() {
    let e = err(&with(|v| v["obstacles"][1] = serde_json::json!({"box": {"min": [5, 5], "max": [5, 9]}})));
    assert!(e.contains("obstacles[1].box") && e.contains("degenerate"), "{e}");
    let e = err(&with(|v| v["obstacles"][0] = serde_json::json!({"segment": [[1, 1], [1, 1]]})));
    assert!(e.contains("obstacles[0].segment"), "{e}");
    let e = err(&with(|v| v["obstacles"][0] = serde_json::json!({"polygon": [[0, 0], [1, 1], [2, 2]]})));
    assert!(e.contains("no area"), "{e}");
    let e = err(&with(|v| v["targets"][0] = serde_json::json!({"disc": {"center": [10, 10], "radius": -1}})));
    assert!(e.contains("targets[0].disc.radius"), "{e}");
    // JSON has no NaN, but a huge literal overflows to infinity.
    let e = err(&SQUARE.replace("\"x\": 50", "\"x\": 1e999"));
    assert!(e.contains("start.x") || e.contains("bad.json"), "{e}");
}

#[test]
fn malformed_json_reports_line_and_column() {
    let e = err("{\n  \"name\": \"x\",\n  oops\n}");
    assert!(e.contains("line 3"), "{e}");
}

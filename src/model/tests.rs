use super::*;
use crate::training::{FitReport, Readout, TrainParams};

fn model() -> Model {
    model_with(ReservoirParams::recna(20, 2))
}

fn model_with(params: ReservoirParams) -> Model {
    let reservoir = Reservoir::generate(params).unwrap();
    let weights: Vec<f64> = (0..21).map(|k| f64::from(k) / 100.0).collect();
    let fit = FitReport { samples: 10, nmse: 0.5, ridge_used: 0.1 };
    let source = TrainingSource { data_files: vec!["a.csv".into(), "b.csv".into()], demo_arenas: vec![] };
    Model::trained(reservoir, Readout::of_states(weights), &fit, &TrainParams::default(), source, 0.1, "00".into())
}

fn edited(edit: impl Fn(&mut serde_json::Value)) -> Result<Model, ModelError> {
    let mut v: serde_json::Value = serde_json::from_str(&model().to_json()).unwrap();
    edit(&mut v);
    Model::from_json(&v.to_string(), "m.json")
}

#[test]
fn version_2_round_trips_with_its_data_files() {
    let m = model();
    assert_eq!(m.file.version, VERSION);
    let back = Model::from_json(&m.to_json(), "m.json").unwrap();
    assert_eq!(back.file, m.file);
    assert_eq!(back.file.training.data_files.as_deref(), Some(&["a.csv".to_string(), "b.csv".to_string()][..]));
    assert!(!m.to_json().contains("\"arena\""), "version 2 has no `training.arena`");
}

#[test]
fn every_setting_that_shapes_a_run_is_checked() {
    for (field, value) in [("leak_rate", 0.5), ("spectral_radius", 0.8), ("input_value", 0.25)] {
        let e = edited(|v| v["reservoir"]["params"][field] = value.into()).unwrap_err();
        assert!(matches!(e, ModelError::Checksum { .. }), "{field}: {e}");
        assert!(e.to_string().contains("reservoir.checksum"), "{e}");
    }
    let e = edited(|v| v["reservoir"]["scale_factor"] = 0.05.into()).unwrap_err();
    assert!(matches!(e, ModelError::Checksum { .. }), "{e}");
}

/// A reservoir setting whose paper value leaves the field out of the file
/// (and the checksum as before the field): `params` sets it to `value`, which
/// is written, read back and covered by the checksum; each of `bad` is refused
/// naming the field.
fn optional_setting_is_written_only_when_set_and_checked(
    field: &str,
    params: ReservoirParams,
    read: fn(&ReservoirParams) -> f64,
    bad: &[f64],
) {
    let paper = model();
    assert!(!paper.to_json().contains(field), "the paper's {field}: no field");
    let m = model_with(params);
    assert_ne!(m.reservoir.settings_checksum(), paper.reservoir.settings_checksum());
    let json = m.to_json();
    let back = Model::from_json(&json, "m.json").unwrap();
    assert_eq!(read(&back.reservoir.params), read(&params));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["reservoir"]["params"].as_object_mut().unwrap().remove(field);
    let e = Model::from_json(&v.to_string(), "m.json").unwrap_err();
    assert!(matches!(e, ModelError::Checksum { .. }), "a file cannot drop its {field}: {e}");
    for &b in bad {
        let e = edited(|v| v["reservoir"]["params"][field] = b.into()).unwrap_err();
        assert!(e.to_string().contains(field), "{field} = {b}: {e}");
    }
}

#[test]
fn the_target_input_is_written_only_when_not_the_papers_and_checked() {
    let params = ReservoirParams { target_input: 4.0, ..ReservoirParams::recna(20, 2) };
    optional_setting_is_written_only_when_set_and_checked("target_input", params, |p| p.target_input, &[-1.0]);
}

#[test]
fn the_distance_cap_is_written_only_when_set_and_checked() {
    let params = ReservoirParams { distance_cap: 0.35, ..ReservoirParams::recna(20, 2) };
    optional_setting_is_written_only_when_set_and_checked(
        "distance_cap",
        params,
        |p| p.distance_cap,
        &[0.0, 1.5, -0.2],
    );
}

#[test]
fn the_proximity_length_is_written_only_when_set_and_checked() {
    let params = ReservoirParams { proximity: 0.05, ..ReservoirParams::recna(20, 2) };
    optional_setting_is_written_only_when_set_and_checked("proximity", params, |p| p.proximity, &[-0.05, 1.5]);
    // A proximity coding reads no cap: a file with both is refused by name.
    let both = ReservoirParams { distance_cap: 0.35, ..params };
    assert_eq!(both.validate().unwrap_err().field, "distance_cap");
    // Its value under another key (the cap's, read bare) fails the checksum.
    let json = model_with(ReservoirParams { proximity: 0.35, ..params }).to_json();
    let moved = json.replace("\"proximity\": 0.35", "\"distance_cap\": 0.35");
    assert_ne!(moved, json);
    let e = Model::from_json(&moved, "m.json").unwrap_err();
    assert!(matches!(e, ModelError::Checksum { .. }), "{e}");
}

#[test]
fn the_output_gain_is_written_only_when_not_the_papers_and_checked() {
    assert!(!model().to_json().contains("output_gain"), "the paper's readout leaves it out");
    let reservoir = Reservoir::generate(ReservoirParams::recna(20, 2)).unwrap();
    let fit = FitReport { samples: 10, nmse: 0.5, ridge_used: 0.1 };
    let train = TrainParams { output_gain: 1.5, ..TrainParams::default() };
    let weights: Vec<f64> = (0..21).map(|k| f64::from(k) / 100.0).collect();
    let m = Model::trained(
        reservoir,
        Readout::of_states(weights),
        &fit,
        &train,
        TrainingSource::default(),
        0.1,
        "00".into(),
    );
    let back = Model::from_json(&m.to_json(), "m.json").unwrap();
    assert_eq!(back.file.training.output_gain, Some(1.5));
    for bad in [0.0, -1.0, 11.0] {
        let e = edited(|v| v["training"]["output_gain"] = bad.into()).unwrap_err();
        assert!(e.to_string().contains("training.output_gain"), "{bad}: {e}");
    }
    let e = edited(|v| v["training"]["output_gain"] = "1.5".into()).unwrap_err();
    assert!(e.to_string().contains("output_gain"), "a string: {e}");
}

#[test]
fn each_version_has_its_own_training_fields() {
    let e = edited(|v| v["training"]["arena"] = "E1".into()).unwrap_err();
    assert!(e.to_string().contains("training.arena"), "{e}");
    let e = edited(|v| {
        v["training"].as_object_mut().unwrap().remove("data_files");
    })
    .unwrap_err();
    assert!(e.to_string().contains("training.data_files"), "{e}");
    let e = edited(|v| v["version"] = 1.into()).unwrap_err();
    assert!(e.to_string().contains("version 1"), "{e}");
    let e = edited(|v| v["version"] = 3.into()).unwrap_err();
    assert!(e.to_string().contains("version 3 expects"), "version 3 needs its third behaviour: {e}");
}

/// Version 1 files (the models shipped before version 2, kept as a fixture)
/// load by version 1's rules: the checksum covers the matrices,
/// `training.arena` names the data.
#[test]
fn version_1_files_still_load() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let m = Model::load(&root.join("tests/fixtures/recna-100-v1.json")).unwrap();
    assert_eq!(m.file.version, 1);
    assert!(m.file.training.arena.is_some());
    assert_eq!(m.file.reservoir.checksum, m.reservoir.checksum());
    // Written again, it becomes version 2 only through `Model::trained`;
    // its own JSON stays version 1 and loads again.
    assert_eq!(Model::from_json(&m.to_json(), "again").unwrap().file, m.file);
    // Its checksum covers the matrices only, so it may not state a target
    // input or a distance cap other than the paper's; nor may it hold any
    // other field that came after it. Each is refused by name.
    type Edit = fn(&mut serde_json::Value);
    let later: [(&str, Edit); 7] = [
        ("reservoir.params.target_input", |v| v["reservoir"]["params"]["target_input"] = 4.0.into()),
        ("reservoir.params.distance_cap", |v| v["reservoir"]["params"]["distance_cap"] = 0.35.into()),
        ("reservoir.params.proximity", |v| v["reservoir"]["params"]["proximity"] = 0.05.into()),
        ("training.output_gain", |v| v["training"]["output_gain"] = 1.5.into()),
        ("contact_input", |v| v["contact_input"] = serde_json::json!({ "after_steps": 30, "weight": -0.5 })),
        ("training.dagger", |v| v["training"]["dagger"] = serde_json::json!({ "rounds": 5, "starts": 10 })),
        ("training.teacher_choice", |v| {
            v["training"]["teacher_choice"] =
                serde_json::json!({ "data_seed": 1, "candidates": 5, "select_arenas": [1000, 1009], "collect_seed": 1 })
        }),
    ];
    for (field, edit) in later {
        let mut v: serde_json::Value = serde_json::from_str(&m.to_json()).unwrap();
        edit(&mut v);
        let e = Model::from_json(&v.to_string(), "v1.json").unwrap_err().to_string();
        assert!(e.contains(field) && e.contains("the file says version 1"), "{field}: {e}");
    }
}

#[test]
fn a_failed_fit_is_not_written() {
    let mut m = model();
    m.file.training.nmse = f64::NAN;
    let dir = std::env::temp_dir().join(format!("recna-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.json");
    let e = m.save(&p).unwrap_err();
    assert!(matches!(e, ModelError::NotFinite { .. }), "{e}");
    assert!(!p.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(target_os = "linux")]
#[test]
fn an_endless_model_file_is_refused_at_the_limit() {
    let e = Model::load(std::path::Path::new("/dev/zero")).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("/dev/zero") && m.contains("64 MiB"), "{m}");
}

#[test]
fn a_taught_behaviour_makes_version_3_and_round_trips() {
    let m = model().with_taught_behavior(Some("follow the left wall")).unwrap();
    assert_eq!((m.file.version, m.behavior_name(2)), (VERSION_TAUGHT, Some("follow the left wall")));
    let back = Model::from_json(&m.to_json(), "m.json").unwrap();
    assert_eq!(back.file, m.file);
    // Without one the file stays version 2, as before.
    let two = back.with_taught_behavior(None).unwrap();
    assert_eq!((two.file.version, two.file.behaviors.len()), (VERSION, 2));
    for bad in ["", "  ", "ts", "EE", "a/b", &"x".repeat(41)] {
        assert!(model().with_taught_behavior(Some(bad)).is_err(), "`{bad}` was taken as a name");
    }
}

#[test]
fn behaviours_must_fit_the_version() {
    let e = edited(|v| v["behaviors"] = serde_json::json!(["ee", "ts", "circle"])).unwrap_err();
    assert!(e.to_string().contains("`behaviors`"), "a third name in a version 2 file: {e}");
    let e = edited(|v| {
        v["version"] = 3.into();
        v["behaviors"] = serde_json::json!(["ee", "ts"]);
    })
    .unwrap_err();
    assert!(e.to_string().contains("version 3 expects"), "{e}");
    let e = edited(|v| {
        v["version"] = 3.into();
        v["behaviors"] = serde_json::json!(["ee", "ts", "no/slash"]);
    })
    .unwrap_err();
    assert!(e.to_string().contains("behaviors[2]"), "{e}");
    let e = edited(|v| v["version"] = 4.into()).unwrap_err();
    assert!(e.to_string().contains("versions 1 to 3"), "{e}");
}

/// `training.teacher_choice` records which of several teacher pairs
/// recorded the data (absent with no choice), round-trips, and is checked:
/// 2 to 20 candidates, the chosen collect seed one of them, an ordered range
/// of training arenas, versions 2 and 3 only, no unknown fields.
#[test]
fn teacher_choice_is_recorded_and_checked() {
    assert!(!model().to_json().contains("teacher_choice"), "no choice, no record");
    let mut m = model();
    m.file.training.teacher_choice =
        Some(TeacherChoiceInfo { data_seed: 2, candidates: 5, select_arenas: [1000, 1009], collect_seed: 4002 });
    assert_eq!(Model::from_json(&m.to_json(), "m.json").unwrap().file, m.file);
    let with = |choice: serde_json::Value| {
        edited(move |v| v["training"]["teacher_choice"] = choice.clone()).unwrap_err().to_string()
    };
    let ok = |collect: u64| serde_json::json!({ "data_seed": 2, "candidates": 5, "select_arenas": [1000, 1009], "collect_seed": collect });
    assert!(edited(|v| v["training"]["teacher_choice"] = ok(1002)).is_ok());
    for bad in [5002, 1003, 1, 3] {
        let e = with(ok(bad));
        assert!(e.contains("training.teacher_choice") && e.contains(&format!("collect_seed = {bad}")), "{e}");
    }
    let mut one = ok(2);
    one["candidates"] = 1.into();
    let e = with(one);
    assert!(e.contains("training.teacher_choice") && e.contains("candidates = 1"), "{e}");
    let mut many = ok(2);
    many["candidates"] = 21.into();
    assert!(with(many).contains("candidates = 21"));
    let mut backwards = ok(2);
    backwards["select_arenas"] = serde_json::json!([1009, 1000]);
    assert!(with(backwards).contains("first seed is above the last"));
    let mut on_test = ok(2);
    on_test["select_arenas"] = serde_json::json!([3000, 3019]);
    let e = with(on_test);
    assert!(e.contains("training.teacher_choice") && e.contains("never the validation"), "{e}");
    let mut extra = ok(2);
    extra["scores"] = serde_json::json!([]);
    assert!(with(extra).contains("scores"), "unknown fields are refused");
    // In a version 1 file: `version_1_files_still_load`.
}

/// `training.dagger` records a fit's DAgger rounds (absent for a plain fit),
/// round-trips, and is checked: at least one round and one start pose,
/// versions 2 and 3 only, no unknown fields.
#[test]
fn dagger_rounds_are_recorded_and_checked() {
    assert!(!model().to_json().contains("dagger"), "a plain fit has no `training.dagger`");
    let mut m = model();
    m.file.training.dagger = Some(DaggerInfo { rounds: 5, starts: 10, arenas: vec![] });
    let json = m.to_json();
    assert!(json.contains("\"dagger\": {") && !json.contains("\"arenas\""), "{json}");
    assert_eq!(Model::from_json(&json, "m.json").unwrap().file, m.file);
    m.file.training.dagger = Some(DaggerInfo { rounds: 1, starts: 3, arenas: vec![1000, 1004] });
    assert_eq!(Model::from_json(&m.to_json(), "m.json").unwrap().file, m.file);
    let with = |dagger: serde_json::Value| {
        let dagger = dagger.clone();
        edited(move |v| v["training"]["dagger"] = dagger.clone()).unwrap_err().to_string()
    };
    let e = with(serde_json::json!({ "rounds": 0, "starts": 10 }));
    assert!(e.contains("training.dagger") && e.contains("rounds = 0"), "{e}");
    let e = with(serde_json::json!({ "rounds": 2, "starts": 0 }));
    assert!(e.contains("training.dagger") && e.contains("starts = 0"), "{e}");
    let e = with(serde_json::json!({ "rounds": 2, "starts": 1, "poses": 3 }));
    assert!(e.contains("poses"), "unknown fields are refused: {e}");
    // In a version 1 file: `version_1_files_still_load`.
}

/// `m` with its readout reading `contact` as well.
fn with_contact(m: &Model, contact: crate::training::ContactWeight) -> Model {
    let readout = Readout { weights: m.readout.weights.clone(), contact: Some(contact) };
    let fit = FitReport { samples: 10, nmse: 0.5, ridge_used: 0.1 };
    Model::trained(
        m.reservoir.clone(),
        readout,
        &fit,
        &TrainParams::default(),
        TrainingSource::default(),
        0.1,
        "00".into(),
    )
}

/// A readout with a contact input writes it, reads it back and runs it: the
/// turn moves by weight × side once the robot has been blocked K steps in a
/// row, and not before; a K of 0, a weight that is not a number or an
/// unknown field are refused by name (a version 1 file with one:
/// `version_1_files_still_load`).
#[test]
fn the_contact_input_round_trips_runs_and_is_checked() {
    use crate::controller::{Behavior, Controller};
    use crate::recna::Recna;
    use crate::robot::{ContactSide, Hit, SensorFrame, Touch, N_SENSORS};
    use crate::training::ContactWeight;
    assert!(!model().to_json().contains("contact_input"), "the paper's readout leaves it out");
    let m = model();
    let contact = ContactWeight { after_steps: 3, weight: -0.25, side: ContactSide::Step };
    let with = with_contact(&m, contact);
    let back = Model::from_json(&with.to_json(), "m.json").unwrap();
    assert_eq!(back.readout.contact, Some(contact));
    assert_eq!(back.file.contact_input, Some(contact));
    let frame = |blocked_steps: u32| SensorFrame {
        distance: [0.5; N_SENSORS],
        hit: [Hit::Nothing; N_SENSORS],
        touch: Touch { blocked_steps, side: i8::from(blocked_steps > 0), streak_side: i8::from(blocked_steps > 0) },
    };
    for blocked in [0, 2, 3, 40] {
        let (mut plain, mut touched) =
            (Recna::new(m.reservoir.clone(), &m.readout), Recna::new(back.reservoir.clone(), &back.readout));
        let (a, b) = (plain.act(&frame(blocked), Behavior::Ee), touched.act(&frame(blocked), Behavior::Ee));
        let shift = if blocked >= 3 { -0.25f32 } else { 0.0 };
        assert_eq!(touched.last_output() as f32, plain.last_output() as f32 + shift, "blocked {blocked}");
        assert!((b - a - f64::from(shift) * 15.0).abs() < 1e-5, "blocked {blocked}: {a} {b}");
    }
    let edited_contact = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&with.to_json()).unwrap();
        edit(&mut v);
        Model::from_json(&v.to_string(), "m.json").map(|_| ()).unwrap_err().to_string()
    };
    assert!(edited_contact(&|v| v["contact_input"]["after_steps"] = 0.into()).contains("contact_input.after_steps"));
    assert!(edited_contact(&|v| v["contact_input"]["weight"] = "x".into()).contains("contact_input"));
    let e = edited_contact(&|v| v["contact_input"]["k"] = 1.into());
    assert!(e.contains("contact_input") && e.contains("unknown field"), "{e}");
    assert!(!with.to_json().contains("\"side\""), "the last step's side is the default, left out");
    let e = edited_contact(&|v| v["contact_input"]["side"] = "first".into());
    assert!(e.contains("contact_input") && e.contains("first"), "{e}");
}

/// A contact input that reads the streak's first side writes `"side":
/// "streak"`, reads it back, and in a corner whose last contact is on the
/// other side turns by the streak's side, where the default turns by the
/// last step's.
#[test]
fn a_streak_side_contact_input_reads_the_streaks_first_side() {
    use crate::controller::{Behavior, Controller};
    use crate::recna::Recna;
    use crate::robot::{ContactSide, Hit, SensorFrame, Touch, N_SENSORS};
    use crate::training::ContactWeight;
    let m = model();
    let with_side = |side| {
        let file = with_contact(&m, ContactWeight { after_steps: 3, weight: -0.25, side }).to_json();
        (Model::from_json(&file, "m.json").unwrap(), file)
    };
    let (streak, file) = with_side(ContactSide::Streak);
    assert!(file.contains("\"side\": \"streak\""), "{file}");
    assert_eq!(streak.readout.contact.map(|c| c.side), Some(ContactSide::Streak));
    let (step, _) = with_side(ContactSide::Step);
    // Blocked 5 steps: the streak began on the left, the last contact is on the right.
    let frame = SensorFrame {
        distance: [0.5; N_SENSORS],
        hit: [Hit::Nothing; N_SENSORS],
        touch: Touch { blocked_steps: 5, side: -1, streak_side: 1 },
    };
    let run = |m: &Model| Recna::new(m.reservoir.clone(), &m.readout).act(&frame, Behavior::Ee);
    let plain = Recna::new(m.reservoir.clone(), &m.readout).act(&frame, Behavior::Ee);
    assert!((run(&streak) - plain - (-0.25 * 15.0)).abs() < 1e-4, "the streak's side, +1");
    assert!((run(&step) - plain - (0.25 * 15.0)).abs() < 1e-4, "the last step's side, -1");
}

use super::*;
use recna::model::Model;
use std::path::PathBuf;
use std::sync::Arc;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The teachers conditioned in E1 with seed 1, once for all the tests.
fn teachers() -> recna::controller::TeacherPair {
    static PAIR: std::sync::OnceLock<recna::controller::TeacherPair> = std::sync::OnceLock::new();
    PAIR.get_or_init(|| {
        let e1 = Arc::new(recna::Arena::load(&root().join("assets/arenas/e1.json")).unwrap());
        crate::app::conditioned_teachers(&e1, 1).unwrap()
    })
    .clone()
}

fn app() -> App {
    let model = Model::load(&root().join("assets/models/recna-100.json")).unwrap();
    let e1 = Arc::new(recna::Arena::load(&root().join("assets/arenas/e1.json")).unwrap());
    App::with_teachers(model, e1, teachers(), 1).unwrap()
}

#[test]
fn scene_holds_arena_robot_rays_and_plots() {
    let mut a = app();
    for _ in 0..300 {
        a.step();
    }
    let s = build(&a, (960, 540));
    let discs: Vec<_> =
        s.arena.iter().filter(|p| matches!(p, Primitive::Disc { colour, .. } if *colour == ROBOT)).collect();
    assert_eq!(discs.len(), 1, "one robot");
    let targets = s.arena.iter().filter(|p| matches!(p, Primitive::Disc { colour, .. } if *colour == TARGET)).count();
    assert_eq!(targets, a.world().targets_present().iter().filter(|&&p| p).count());
    let rays = s.arena.iter().filter(|p| matches!(p, Primitive::Segment { width, .. } if *width == 0.5)).count();
    assert_eq!(rays, 17);
    let plots = s.overlay.iter().filter(|p| matches!(p, Primitive::Polyline { .. })).count();
    assert_eq!(plots, 6 + 1 + 1, "six states, the turn, the behaviour input");
    assert!(s.labels.iter().any(|l| l.text.contains("step 300")));
    a.show_rays = false;
    a.show_trail = false;
    let s = build(&a, (960, 540));
    assert!(!s.arena.iter().any(|p| matches!(p, Primitive::Polyline { .. })), "trail off");
    assert!(!s.arena.iter().any(|p| matches!(p, Primitive::Segment { width, .. } if *width == 0.5)), "rays off");
}

#[test]
fn switch_pauses_and_colours_the_trail() {
    let mut a = app();
    for _ in 0..100 {
        a.step();
    }
    let before = a.world().pose();
    a.switch_behavior();
    for _ in 0..15 {
        a.step();
    }
    assert_eq!(a.world().pose(), before, "the 15-step pause holds the robot");
    for _ in 0..50 {
        a.step();
    }
    assert_ne!(a.world().pose(), before);
    let s = build(&a, (800, 450));
    let colours: Vec<Rgba> = s
        .arena
        .iter()
        .filter_map(|p| if let Primitive::Polyline { colour, .. } = p { Some(*colour) } else { None })
        .collect();
    assert_eq!(colours, vec![EE_TRAIL, TS_TRAIL]);
    let switch_lines =
        s.overlay.iter().filter(|p| matches!(p, Primitive::Segment { colour, .. } if *colour == SWITCH_LINE)).count();
    assert_eq!(switch_lines, 8, "one switch line in each of the 8 plots");
}

#[test]
fn arena_maps_into_its_viewport_with_aspect_kept() {
    let a = app();
    let s = build(&a, (960, 540));
    let v = s.arena_viewport;
    let (lo, hi) = s.arena_bounds;
    let p0 = s.to_pixels(lo);
    let p1 = s.to_pixels(hi);
    assert!((p0[0] - v.x).abs() < 1e-3 && (p0[1] - (v.y + v.h)).abs() < 1e-3);
    assert!((p1[0] - (v.x + v.w)).abs() < 1e-3 && (p1[1] - v.y).abs() < 1e-3);
    let aspect = (hi[0] - lo[0]) / (hi[1] - lo[1]);
    assert!((v.w / v.h - aspect).abs() < 1e-3);
}

/// The viewer's run is `recna eval`'s run: same model, arena and seed give
/// the same trajectory hash after the paper's protocol.
#[test]
fn protocol_run_matches_recna_eval() {
    use recna::protocol::{evaluate, ProtocolConfig};
    let mut a = app();
    a.set_protocol(true);
    a.reset();
    let steps = 10_200;
    for _ in 0..steps {
        a.step();
    }
    let model = Model::load(&root().join("assets/models/recna-100.json")).unwrap();
    let e1 = Arc::new(recna::Arena::load(&root().join("assets/arenas/e1.json")).unwrap());
    let world = recna::World::new(e1, Default::default(), 1).unwrap();
    let recna = recna::recna::Recna::new(model.reservoir.clone(), &model.readout);
    let run = evaluate(world, recna, &ProtocolConfig { steps, ..Default::default() }, 1);
    assert_eq!(a.trajectory_hash(), run.summary.trajectory_hash);
    assert_eq!(a.world().captures(), run.summary.captures);
}

/// A person at the keyboard drives while recording: the recording holds
/// exactly the executed turns, labelled with the selected behaviour, not the
/// pause after a switch, and its CSV is what `recna train` reads.
#[test]
fn a_person_drives_and_the_recording_is_a_collect_csv() {
    let mut a = app();
    a.person = true;
    a.start_recording();
    a.person_turn_deg = 15.0;
    for _ in 0..40 {
        a.step();
    }
    a.person_turn_deg = -40.0; // clamped by the robot
    for _ in 0..40 {
        a.step();
    }
    a.switch_behavior();
    for _ in 0..(recna::episode::SWITCH_PAUSE_STEPS + 20) {
        a.step();
    }
    a.stop_recording();
    assert_eq!(a.recordings.len(), 1);
    let rec = &a.recordings[0];
    assert_eq!(rec.source, "person");
    assert_eq!(rec.behavior(), "mixed");
    assert_eq!(rec.samples.len(), 100, "held steps are not recorded");
    assert!(rec.samples[..40].iter().all(|s| s.turn_deg == 15.0 && s.behavior == 0));
    assert!(rec.samples[40..80].iter().all(|s| s.turn_deg == -15.0));
    assert!(rec.samples[80..].iter().all(|s| s.behavior == 1));
    // A second, teacher-driven recording; both in one CSV, steps numbered on.
    a.person = false;
    a.set_driver(crate::app::DriverKind::Teacher);
    a.start_recording();
    for _ in 0..30 {
        a.step();
    }
    a.start_recording(); // finishes the first
    a.stop_recording(); // empty: dropped
    assert_eq!(a.recordings.len(), 2);
    assert_eq!(a.recordings[1].source, "teacher");
    let csv = crate::app::recordings_csv(&a.recordings);
    let data = recna::dataset::Dataset::from_csv(&csv, "recordings").unwrap();
    assert_eq!(data.samples.len(), 130);
    assert!(data.samples.iter().enumerate().all(|(k, s)| s.step == k as u64));
}

/// Steering with the pointer: held at a point, the robot turns toward it at
/// most 15° a step, so it ends heading for the point (and the recording
/// holds those turns); lifted, the keyboard's turn steers again.
#[test]
fn a_person_steers_toward_the_pointer() {
    let mut a = app();
    a.person = true;
    a.start_recording();
    let pose = a.world().pose();
    // A point behind the robot's left shoulder: a full-rate left turn first.
    let behind_left = pose.position.plus(recna::geometry::Vec2::from_angle(pose.heading_rad + 2.5).scale(40.0));
    a.person_aim = Some(behind_left);
    assert_eq!(a.turn_toward(behind_left), 15.0);
    a.step();
    for _ in 0..20 {
        a.step();
    }
    let rec_turns: Vec<f64> = a.recording.as_ref().unwrap().samples.iter().map(|s| s.turn_deg).collect();
    assert_eq!(rec_turns[0], 15.0);
    assert!(rec_turns.iter().all(|t| (-15.0..=15.0).contains(t)));
    // Ten 15° turns cover the 143° to the point; then it heads for it.
    let pose = a.world().pose();
    let v = behind_left.minus(pose.position);
    let off = recna::world::wrap_angle(v.y.atan2(v.x) - pose.heading_rad).to_degrees();
    assert!(off.abs() < 15.0, "heading {off}° off the pointer after 21 steps");
    assert!(rec_turns[15..].iter().all(|t| t.abs() < 15.0), "small corrections once aimed: {rec_turns:?}");
    // Lifted: the keyboard's turn (here none) again.
    a.person_aim = None;
    a.person_turn_deg = -15.0;
    a.step();
    assert_eq!(a.recording.as_ref().unwrap().samples.last().unwrap().turn_deg, -15.0);
}

/// The state map: off by default (the goldens' layout); on, it keeps the
/// last 600 states, and the behaviour input puts EE and TS states in
/// different regions of the first two principal components.
#[test]
fn the_state_map_separates_the_behaviours() {
    let mut a = app();
    assert!(!a.show_state_map);
    for _ in 0..50 {
        a.step();
    }
    assert!(a.state_map.is_empty(), "nothing kept while off");
    a.show_state_map = true;
    for _ in 0..300 {
        a.step();
    }
    a.switch_behavior();
    for _ in 0..300 {
        a.step();
    }
    assert_eq!(a.state_map.len(), crate::state_map::WINDOW);
    let points = a.state_map.points();
    let centre = |b: Behavior| {
        let mine: Vec<_> = points.iter().filter(|(_, x)| *x == b).map(|(p, _)| *p).collect();
        let n = mine.len() as f64;
        (mine.iter().map(|p| p[0]).sum::<f64>() / n, mine.iter().map(|p| p[1]).sum::<f64>() / n, mine.len())
    };
    let (ee, ts) = (centre(Behavior::Ee), centre(Behavior::Ts));
    assert!(ee.2 > 200 && ts.2 > 200, "both behaviours in the window: {} EE, {} TS", ee.2, ts.2);
    let spread = points.iter().map(|(p, _)| p[0].abs()).fold(0.0, f64::max);
    assert!(
        (ee.0 - ts.0).abs() > 0.5 * spread,
        "PC1 separates EE ({:.2}) from TS ({:.2}), spread {spread:.2}",
        ee.0,
        ts.0
    );
    let s = build(&a, (960, 540));
    let dots = s.overlay.iter().filter(|p| matches!(p, Primitive::Disc { radius, .. } if *radius == 1.6)).count();
    assert_eq!(dots, crate::state_map::WINDOW, "one dot a state");
    assert!(s.labels.iter().any(|l| l.text.starts_with("state map")));
}

/// The header says how long the robot has stood blocked when the model's
/// readout has a contact input, and says nothing of it otherwise.
#[test]
fn the_header_shows_the_blocked_count_for_a_contact_input() {
    let header = |contact: Option<recna::training::ContactWeight>| {
        let mut model = Model::load(&root().join("assets/models/recna-100.json")).unwrap();
        model.readout.contact = contact;
        let e1 = Arc::new(recna::Arena::load(&root().join("assets/arenas/e1.json")).unwrap());
        let mut a = App::with_teachers(model, e1, teachers(), 1).unwrap();
        // Driven straight ahead by hand until it stands against a wall.
        a.person = true;
        let mut steps = 0;
        while a.frame().touch.blocked_steps < 5 {
            a.step();
            steps += 1;
            assert!(steps < 5_000, "never blocked");
        }
        let labels = build(&a, (960, 540)).labels;
        labels.into_iter().find(|l| l.text.starts_with("step ")).expect("the header").text
    };
    let contact =
        recna::training::ContactWeight { after_steps: 30, weight: -0.5, side: recna::robot::ContactSide::Step };
    let with = header(Some(contact));
    assert!(with.ends_with("   blocked 5 (contact input from 30)"), "{with}");
    let without = header(None);
    assert!(!without.contains("blocked"), "{without}");
}

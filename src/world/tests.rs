use super::*;
use crate::robot::{sensor_bearing_deg, N_SENSORS};

fn square() -> Arc<Arena> {
    let text = r#"{
      "name": "square",
      "start": {"x": 50, "y": 50, "heading_deg": 0},
      "obstacles": [
        {"box": {"min": [-5, -5], "max": [105, 0]}},
        {"box": {"min": [-5, 100], "max": [105, 105]}},
        {"box": {"min": [-5, 0], "max": [0, 100]}},
        {"box": {"min": [100, 0], "max": [105, 100]}}
      ],
      "targets": [{"disc": {"center": [80, 20], "radius": 5}}, {"disc": {"center": [20, 80], "radius": 5}}]
    }"#;
    Arc::new(Arena::from_json(text, "square").unwrap())
}

fn noiseless() -> RobotConfig {
    RobotConfig { noise_std: 0.0, ..Default::default() }
}

#[test]
fn readings_are_exact_distances_from_the_body() {
    let w = World::new(square(), noiseless(), 1).unwrap();
    let f = w.sense_exact();
    // Straight ahead (+x): the wall at x = 100 is 50 away; minus the body radius 3.
    assert_eq!(f.distance[8], (50.0 - 3.0) / 300.0);
    assert_eq!(f.hit[8], Hit::Obstacle);
    // Left (+y) and right (-y) walls.
    assert!((f.distance[16] - 47.0 / 300.0).abs() < 1e-12);
    assert!((f.distance[0] - 47.0 / 300.0).abs() < 1e-12);
    // 45 degrees to the right hits the target at (80, 20): the ray passes its centre.
    let i = (0..N_SENSORS).find(|&i| sensor_bearing_deg(i) == -45.0).unwrap();
    let centre = (30.0f64 * 30.0 * 2.0).sqrt();
    assert_eq!(f.hit[i], Hit::Target);
    assert!((f.distance[i] - (centre - 5.0 - 3.0) / 300.0).abs() < 1e-12);
}

#[test]
fn readings_saturate_beyond_range() {
    let cfg = RobotConfig { sensor_range_du: 20.0, noise_std: 0.0, ..Default::default() };
    let w = World::new(square(), cfg, 1).unwrap();
    let f = w.sense_exact();
    assert!(f.distance.iter().all(|&d| d == 1.0));
    assert!(f.hit.iter().all(|&h| h == Hit::Nothing));
}

#[test]
fn mirrored_arena_gives_mirrored_readings() {
    let a = square();
    let m = Arc::new(a.mirrored_x(50.0));
    let w = World::new(a, noiseless(), 1).unwrap();
    let wm = World::new(m, noiseless(), 1).unwrap();
    let (f, fm) = (w.sense_exact(), wm.sense_exact());
    for i in 0..N_SENSORS {
        // Mirroring in x = 50 turns heading 0 into 180 and swaps left and right.
        let j = N_SENSORS - 1 - i;
        assert!((f.distance[i] - fm.distance[j]).abs() < 1e-9, "sensor {i}: {} vs {}", f.distance[i], fm.distance[j]);
        assert_eq!(f.hit[i], fm.hit[j]);
    }
}

#[test]
fn random_controller_never_leaves_the_free_space() {
    let mut w = World::new(square(), RobotConfig::default(), 9).unwrap();
    let mut rng = crate::rng::Rng::seed_from_u64(4);
    for _ in 0..100_000 {
        let f = w.sense();
        assert!(f.distance.iter().all(|d| (0.0..=1.0).contains(d)));
        w.step(30.0 * (rng.uniform() - 0.5) + 10.0);
        let p = w.pose().position;
        assert!(w.arena().obstacle_distance(p) >= w.config().radius_du, "body overlaps at {p:?}");
        assert!(!w.arena().inside_obstacle(p));
    }
    assert!(w.collisions() > 0, "the random walk should have hit walls");
}

#[test]
fn a_collision_is_counted_once_per_contact() {
    let a = square();
    let mut w = World::new(a, noiseless(), 1).unwrap();
    // Drive straight at the wall at x = 100: 47 d.u. at 0.28 a step.
    let mut first = None;
    for t in 0..400 {
        let o = w.step(0.0);
        if o.collided && first.is_none() {
            first = Some(t);
        }
    }
    assert_eq!(w.collisions(), 1, "pushing against the wall is one contact");
    assert!(w.in_contact());
    assert!(first.unwrap() >= 167 && first.unwrap() <= 169, "{first:?}");
    // Turn round (still touching while facing the wall), drive off, turn
    // back and drive in again: a second contact.
    for _ in 0..12 {
        w.step(15.0);
    }
    assert_eq!(w.collisions(), 1);
    for _ in 0..50 {
        w.step(0.0);
    }
    assert!(!w.in_contact());
    for _ in 0..12 {
        w.step(15.0);
    }
    for _ in 0..200 {
        w.step(0.0);
    }
    assert_eq!(w.collisions(), 2);
}

#[test]
fn capture_removes_the_target_and_puts_the_other_back() {
    let a = square();
    let pose = Pose { position: Vec2::new(60.0, 20.0), heading_rad: 0.0 };
    let mut w = World::new(a, noiseless(), 1).unwrap().with_pose(pose).unwrap();
    let mut captured_at = None;
    for t in 0..100 {
        if w.step(0.0).captured {
            captured_at = Some(t);
            break;
        }
    }
    // From x = 60 the body (radius 3) touches the disc (edge at 75) after 12 d.u.
    assert!(captured_at.is_some());
    assert_eq!(w.targets_present(), &[false, true]);
    assert_eq!(w.captures(), 1);
    // Teleport next to the second target: capturing it restores the first.
    let mut w =
        w.with_pose(Pose { position: Vec2::new(20.0, 70.0), heading_rad: std::f64::consts::FRAC_PI_2 }).unwrap();
    while !w.step(0.0).captured {}
    assert_eq!(w.targets_present(), &[true, false]);
    assert_eq!(w.captures(), 2);
}

#[test]
fn hold_does_not_move_and_turns_are_clamped() {
    let mut w = World::new(square(), noiseless(), 1).unwrap();
    let p0 = w.pose();
    for _ in 0..15 {
        w.hold();
    }
    assert_eq!(w.pose(), p0);
    assert_eq!(w.steps(), 15);
    w.step(90.0);
    assert!((w.pose().heading_rad - 15f64.to_radians()).abs() < 1e-12);
    w.step(f64::NAN);
    assert!((w.pose().heading_rad - 15f64.to_radians()).abs() < 1e-12);
}

#[test]
fn same_seed_same_noise_bits() {
    let mut a = World::new(square(), RobotConfig::default(), 5).unwrap();
    let mut b = World::new(square(), RobotConfig::default(), 5).unwrap();
    for _ in 0..1000 {
        let (fa, fb) = (a.sense(), b.sense());
        for i in 0..N_SENSORS {
            assert_eq!(fa.distance[i].to_bits(), fb.distance[i].to_bits());
        }
        a.step(3.0);
        b.step(3.0);
    }
}

/// The touch sensor counts the blocked steps in a row and gives the side of
/// the contact; a step that moves, or a new pose, clears it.
#[test]
fn the_touch_sensor_counts_blocked_steps_and_names_the_side() {
    use crate::robot::{ContactSide, Touch};
    // 3.2 d.u. from the wall at x = 100 (body radius 3, steps of 0.28).
    let at = |heading_deg: f64| Pose { position: Vec2::new(96.8, 50.0), heading_rad: heading_deg.to_radians() };
    for (heading, side) in [(10.0, -1), (-10.0, 1)] {
        // Facing left of the wall's normal, the wall is on the right.
        let mut w = World::new(square(), noiseless(), 1).unwrap().with_pose(at(heading)).unwrap();
        assert_eq!(w.sense_exact().touch, Touch::default());
        for k in 1..=3 {
            assert!(w.step(0.0).blocked);
            assert_eq!(w.sense_exact().touch, Touch { blocked_steps: k, side, streak_side: side }, "heading {heading}");
        }
        let t = w.sense().touch;
        let c = |k| t.contact_input(k, ContactSide::Step);
        assert_eq!((c(3), c(4), c(0)), (f32::from(side), 0.0, 0.0));
        // Turning away until a step moves clears it.
        let turn = -15.0 * f64::from(side);
        while w.step(turn).blocked {}
        assert_eq!(w.sense_exact().touch, Touch::default());
        // So does a new pose.
        let mut w = World::new(square(), noiseless(), 1).unwrap().with_pose(at(heading)).unwrap();
        assert!(w.step(0.0).blocked && w.step(0.0).blocked);
        assert_eq!(w.sense_exact().touch.blocked_steps, 2);
        let w = w.with_pose(at(heading)).unwrap();
        assert_eq!(w.sense_exact().touch, Touch::default());
    }
}

/// Pressed into a corner, the last step's contact flips from one wall to the
/// other as the robot turns back and forth; the streak's first side holds
/// until a step moves.
#[test]
fn in_a_corner_the_streaks_first_side_holds_while_the_last_one_flips() {
    use crate::robot::{ContactSide, Touch};
    // 3.1 d.u. from the walls at x = 100 and y = 100, facing 55° (up and to
    // the right, nearer the top wall's normal): the top wall is on the left.
    let pose = Pose { position: Vec2::new(96.9, 96.9), heading_rad: 55f64.to_radians() };
    let mut w = World::new(square(), noiseless(), 1).unwrap().with_pose(pose).unwrap();
    let mut sides = Vec::new();
    for turn in [0.0, -20.0, 20.0, -20.0] {
        assert!(w.step(turn).blocked, "turn {turn}");
        let t = w.sense_exact().touch;
        assert_eq!(t.streak_side, 1, "the streak began against the top wall: {t:?}");
        assert_eq!(t.contact_input(1, ContactSide::Streak), 1.0);
        assert_eq!(t.contact_input(1, ContactSide::Step), f32::from(t.side));
        sides.push(t.side);
    }
    assert_eq!(sides, [1, -1, 1, -1], "the last contact flips between the walls");
    // Turning away until a step moves clears it; the next streak starts anew.
    while w.step(-15.0).blocked {}
    assert_eq!(w.sense_exact().touch, Touch::default());
}

use super::*;

/// A frame with an obstacle `d` reading units away on the sensors in
/// `sensors` and nothing elsewhere.
fn frame_with(sensors: std::ops::Range<usize>, d: f64, hit: Hit) -> SensorFrame {
    let mut f = SensorFrame { distance: [1.0; N_SENSORS], hit: [Hit::Nothing; N_SENSORS] };
    for i in sensors {
        f.distance[i] = d;
        f.hit[i] = hit;
    }
    f
}

fn contact(bearing_deg: f64) -> StepOutcome {
    StepOutcome {
        collided: true,
        blocked: true,
        contact_bearing_rad: Some(bearing_deg.to_radians()),
        ..Default::default()
    }
}

/// Nothing maps readings to turns innately: a naive teacher goes straight
/// whatever it sees, walls and targets at any range, on either side.
#[test]
fn naive_teacher_goes_straight_whatever_it_sees() {
    for drive in [Drive::Explore, Drive::SeekTargets] {
        let mut t = Teacher::naive(drive, TeacherParams::default());
        assert!(t.weights.iter().all(|&w| w == 0.0));
        for hit in [Hit::Obstacle, Hit::Target] {
            for range in [0..3, 7..10, 14..17] {
                for d in [0.0, 0.01, 0.1, 0.5] {
                    assert_eq!(t.act(&frame_with(range.clone(), d, hit)), 0.0, "{drive:?} {hit:?} {range:?} {d}");
                }
            }
        }
    }
}

/// The innate reflex: a contact on the left turns the robot right at full
/// rate for `reflex_steps` steps, then the (naive) robot goes straight.
#[test]
fn contact_reflex_turns_away_then_stops() {
    let p = TeacherParams::default();
    let mut t = Teacher::naive(Drive::Explore, p).frozen();
    let f = frame_with(0..0, 1.0, Hit::Nothing);
    t.act(&f);
    t.observe(&contact(30.0));
    for _ in 0..p.reflex_steps {
        assert_eq!(t.act(&f), -p.reflex_turn_deg);
    }
    assert_eq!(t.act(&f), 0.0);
    t.observe(&contact(-30.0));
    assert_eq!(t.act(&f), p.reflex_turn_deg);
}

/// Conditioning: after a collision with a wall seen on the left, the wall
/// drives the motor units to the right (the unconditioned response's
/// direction) and the learned response turns right on seeing it; a frozen
/// teacher does not learn.
#[test]
fn a_collision_conditions_the_features_seen_before_it() {
    let p = TeacherParams::default();
    let mut t = Teacher::naive(Drive::Explore, p);
    let open = frame_with(0..0, 1.0, Hit::Nothing);
    let wall_left = frame_with(12..17, 0.0, Hit::Obstacle);
    for _ in 0..200 {
        t.act(&open);
    }
    for _ in 0..40 {
        t.act(&wall_left);
    }
    let mut frozen = t.clone().frozen();
    let before = frozen.weights.clone();
    frozen.observe(&contact(45.0));
    assert_eq!(frozen.weights, before, "a frozen teacher learned");
    t.observe(&contact(45.0));
    // Away from a contact at +45° is -45°: unit 4 (sensor bearing -45°).
    let w = |j: usize, k: usize| t.weights[j * N_FEATURES + k];
    assert!(w(4, 14) > 0.0, "near-blue left → unit -45° did not grow");
    assert_eq!(w(12, 14), 0.0, "the unit towards the contact grew");
    assert_eq!(w(4, 2), 0.0, "a feature not seen grew");
    assert!(t.weights.iter().all(|&w| (0.0..=1.0).contains(&w)));
    t.reset_state();
    for _ in 0..p.reflex_steps + 20 {
        t.act(&open);
    }
    let mut turn = 0.0;
    for _ in 0..40 {
        turn = t.act(&wall_left);
    }
    assert!(turn < 0.0, "the conditioned teacher turned {turn} at a wall on its left");
}

/// A target contact is aversive for EE (its features turn it away) and
/// appetitive for TS (its features turn it towards the target).
#[test]
fn target_contact_means_opposite_things_to_the_two_drives() {
    let yellow_left = frame_with(11..14, 0.2, Hit::Target);
    let open = frame_with(0..0, 1.0, Hit::Nothing);
    let mut turns = Vec::new();
    for drive in [Drive::Explore, Drive::SeekTargets] {
        let mut t = Teacher::naive(drive, TeacherParams::default());
        for _ in 0..200 {
            t.act(&open);
        }
        for _ in 0..10 {
            t.act(&yellow_left);
        }
        t.observe(&StepOutcome { captured: true, capture_bearing_rad: Some(40f64.to_radians()), ..Default::default() });
        let mut t = t.frozen();
        for _ in 0..10 {
            t.act(&open);
        }
        let mut turn = 0.0;
        for _ in 0..10 {
            turn = t.act(&yellow_left);
        }
        turns.push(turn);
    }
    assert!(turns[0] < 0.0 && turns[1] > 0.0, "EE then TS turns {turns:?}");
}

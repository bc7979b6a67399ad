use super::*;
use crate::arena::Arena;
use crate::collect::{condition, CollectConfig};
use crate::reservoir::{Reservoir, ReservoirParams};
use crate::teacher::Drive;
use crate::training::Readout;
use std::sync::Arc;

fn e1() -> Arc<Arena> {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/arenas/e1.json");
    Arc::new(Arena::load(&p).unwrap())
}

fn world(seed: u64) -> World {
    World::new(e1(), Default::default(), seed).unwrap()
}

/// A controller that always asks for the same turn.
struct Constant(f64);

impl Controller for Constant {
    fn act(&mut self, _: &SensorFrame, _: Behavior) -> f64 {
        self.0
    }
}

fn small_recna() -> Recna {
    let reservoir = Reservoir::generate(ReservoirParams::recna(40, 5)).unwrap();
    let weights: Vec<f64> = (0..=40).map(|i| ((i * 13 % 7) as f64 - 3.0) / 40.0).collect();
    Recna::new(reservoir, &Readout::of_states(weights))
}

fn teachers() -> TeacherPair {
    let cfg = CollectConfig { conditioning_steps: 3_000, ..Default::default() };
    TeacherPair {
        ee: condition(&e1(), Drive::Explore, &cfg).unwrap().0,
        ts: condition(&e1(), Drive::SeekTargets, &cfg).unwrap().0,
    }
}

#[test]
fn the_alternating_schedule_is_the_papers_protocol() {
    let mut s = Schedule::alternating(Behavior::Ee, 100, 15);
    let steps: Vec<(Behavior, bool)> = (0..400).map(|t| s.begin_step(t)).collect();
    for (t, &(b, held)) in steps.iter().enumerate() {
        let expect = if (t / 100) % 2 == 0 { Behavior::Ee } else { Behavior::Ts };
        assert_eq!(b, expect, "behaviour at {t}");
        assert_eq!(held, t >= 100 && t % 100 < 15, "held at {t}");
    }
}

#[test]
fn a_switch_on_demand_holds_the_robot_for_the_pause() {
    let mut e = Episode::new(world(1), Driver::Custom(Box::new(Constant(2.0))), Schedule::on_demand(Behavior::Ee));
    for _ in 0..10 {
        assert!(!e.step().held);
    }
    assert!(!e.schedule_mut().request(Behavior::Ee), "asking for the selected behaviour is no switch");
    assert!(e.schedule_mut().request(Behavior::Ts));
    let rows: Vec<StepRow> = (0..SWITCH_PAUSE_STEPS + 1).map(|_| e.step()).collect();
    for r in &rows[..SWITCH_PAUSE_STEPS] {
        assert!(r.held);
        assert_eq!(r.behavior, Behavior::Ts);
        assert_eq!(r.turn_deg, 0.0);
        assert_eq!(r.pose, rows[0].pose, "the robot stays still while held");
    }
    assert!(!rows[SWITCH_PAUSE_STEPS].held);
    assert!(Schedule::single(Behavior::Ts).clone().request(Behavior::Ee));
    let mut single = Schedule::single(Behavior::Ts);
    single.request(Behavior::Ee);
    assert!(!single.holding(), "a single-behaviour schedule has no pause");
}

#[test]
fn the_applied_turn_is_clamped_and_a_non_finite_command_is_no_turn() {
    for (command, applied) in [(40.0, 15.0), (-40.0, -15.0), (7.5, 7.5), (f64::NAN, 0.0), (f64::INFINITY, 0.0)] {
        let mut e = Episode::new(world(1), Driver::Custom(Box::new(Constant(command))), Schedule::single(Behavior::Ee));
        let before = e.world().pose().heading_rad;
        let row = e.step();
        assert_eq!(row.turn_deg, applied, "command {command}");
        let turned = crate::world::wrap_angle(e.world().pose().heading_rad - before).to_degrees();
        assert!((turned - applied).abs() < 1e-9, "command {command}: turned {turned}");
    }
}

#[test]
fn a_replay_plays_its_turns_on_moving_steps_then_goes_straight() {
    let turns = vec![5.0, -5.0, 10.0];
    let mut e = Episode::new(world(2), Driver::Replay(Replay::new(turns.clone())), Schedule::on_demand(Behavior::Ee));
    assert_eq!(e.step().turn_deg, 5.0);
    e.schedule_mut().request(Behavior::Ts);
    for _ in 0..SWITCH_PAUSE_STEPS {
        assert!(e.step().held);
    }
    assert_eq!(e.step().turn_deg, -5.0, "a held step does not use up a turn");
    assert_eq!(e.step().turn_deg, 10.0);
    assert_eq!(e.step().turn_deg, 0.0);
    match e.driver() {
        Driver::Replay(r) => assert_eq!(r.remaining(), 0),
        d => panic!("driver {d:?}"),
    }
}

/// The label mode: the labeller is asked on every frame but never moves the
/// robot, so the run is the run without it, and the labels are what the
/// labeller would have done.
#[test]
fn a_labeller_is_asked_but_does_not_move_the_robot() {
    let steps = 3_000;
    let cfg = crate::protocol::ProtocolConfig { steps, switch_every: 1_000, ..Default::default() };
    let mut alone = Episode::new(world(3), Driver::Recna(Box::new(small_recna())), cfg.schedule());
    let mut labelled = Episode::new(world(3), Driver::Recna(Box::new(small_recna())), cfg.schedule())
        .with_labeller(Driver::Teachers(Box::new(teachers())));
    let mut pair = teachers();
    let mut moved = 0;
    for _ in 0..steps {
        let a = alone.step();
        let (b, outcome) = labelled.step_outcome();
        assert_eq!((a.pose, a.turn_deg, a.probes), (b.pose, b.turn_deg, b.probes));
        assert_eq!(a.label_deg, None);
        let label = b.label_deg.expect("a labelled row has a label");
        if b.held {
            assert_eq!(label, 0.0);
        } else {
            // The same teacher, fed the same frames and outcomes, says the same.
            let expect = pair.act(&b.frame, b.behavior).clamp(-15.0, 15.0);
            assert_eq!(label, expect, "step {}", b.step);
            moved += 1;
        }
        if !b.held {
            pair.observe(&outcome);
        }
    }
    assert_eq!(alone.trajectory_hash(), labelled.trajectory_hash());
    assert!(moved > 2_900);
    // Swapped, the teachers drive and RECNA labels (the viewer's toggle).
    labelled.swap_driver_and_labeller();
    assert!(matches!(labelled.driver(), Driver::Teachers(_)));
    assert!(labelled.recna().is_some(), "the reservoir is still there, labelling");
    let row = labelled.step();
    assert!(row.probes.is_some());
}

#[test]
fn restart_gives_the_same_run_again() {
    let cfg = crate::protocol::ProtocolConfig { steps: 2_000, switch_every: 700, ..Default::default() };
    let mut e = Episode::new(world(4), Driver::Recna(Box::new(small_recna())), cfg.schedule());
    let first: Vec<StepRow> = (0..2_000).map(|_| e.step()).collect();
    let hash = e.trajectory_hash();
    e.restart(world(4), cfg.schedule());
    let again: Vec<StepRow> = (0..2_000).map(|_| e.step()).collect();
    assert_eq!(first, again);
    assert_eq!(hash, e.trajectory_hash());
}

/// A person's turn (the keyboard) is executed instead of the driver's: the
/// run is a replay of those turns, and the driver's state still follows the
/// robot (RECNA's reservoir runs on the same frames).
#[test]
fn an_overriding_turn_is_executed_and_the_driver_rides_along() {
    let turns: Vec<f64> = (0..400).map(|k| if (k / 50) % 2 == 0 { 15.0 } else { -7.5 }).collect();
    let mut person = Episode::new(world(4), Driver::Recna(Box::new(small_recna())), Schedule::on_demand(Behavior::Ee));
    let mut replay =
        Episode::new(world(4), Driver::Replay(Replay::new(turns.clone())), Schedule::on_demand(Behavior::Ee));
    let mut alone = Episode::new(world(4), Driver::Recna(Box::new(small_recna())), Schedule::on_demand(Behavior::Ee));
    let mut differs = false;
    for &t in &turns {
        let (a, b) = (person.step_with_turn(t), replay.step());
        assert_eq!((a.pose, a.turn_deg, a.collided, a.captured), (b.pose, b.turn_deg, b.collided, b.captured));
        differs |= alone.step().pose != a.pose;
    }
    assert_eq!(person.trajectory_hash(), replay.trajectory_hash());
    assert!(differs, "the person, not RECNA, steered");
    let row = person.step_with_turn(40.0);
    assert_eq!(row.turn_deg, 15.0, "clamped like any command");
    assert!(row.probes.is_some(), "the reservoir ran on the frames");
}

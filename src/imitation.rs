//! Imitation that corrects its own mistakes (DAgger: Ross, Gordon and
//! Bagnell, 2011). RECNA drives the robot; the teacher pair, asked on every
//! frame through the runner's label mode, says what it would have done; the
//! labelled frames join the demonstrations and the readout is fitted again.
//! The states RECNA visits and the teachers never did (against a wall, off
//! their loop) get the teachers' answer, contact reflexes included.

use crate::arena::ArenaError;
use crate::collect::random_free_pose;
use crate::controller::TeacherPair;
use crate::dataset::Sample;
use crate::episode::{Driver, Episode};
use crate::protocol::ProtocolConfig;
use crate::recna::Recna;
use crate::rng::{streams, Rng};
use crate::world::World;

/// Where a rollout starts: from the world's pose only (`poses` 1, the
/// paper's single start), or from `poses` poses, the world's and then
/// random free ones ([`random_free_pose`]: anywhere reachable, any heading,
/// so often facing a wall close by), each driven for an equal stretch of the
/// protocol. The random poses are drawn from `seed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RolloutStarts {
    /// Start poses of the rollout (at least 1).
    pub poses: usize,
    /// The seed of the random poses.
    pub seed: u64,
}

impl RolloutStarts {
    /// One start: the world's pose.
    pub const SINGLE: RolloutStarts = RolloutStarts { poses: 1, seed: 0 };
}

/// Runs `recna` through the protocol `cfg` in `world` with `teachers`
/// labelling, and returns the moving steps as samples whose turn is the
/// teachers' label (held steps are left out). `first_step` numbers the
/// samples. With several `starts`, the robot is moved to a new random pose
/// at equal intervals (RECNA's state and the schedule run on); this fails
/// only when the arena has no free reachable pose.
pub fn labelled_rollout(
    world: World,
    recna: Recna,
    teachers: TeacherPair,
    cfg: &ProtocolConfig,
    first_step: u64,
    starts: RolloutStarts,
) -> Result<Vec<Sample>, ArenaError> {
    let (arena, robot) = (world.arena().clone(), *world.config());
    let mut poses = Rng::stream(starts.seed, streams::ROLLOUT_STARTS);
    let stretch = cfg.steps.div_ceil(starts.poses.max(1)).max(1);
    let mut episode = Episode::new(world, Driver::Recna(Box::new(recna)), cfg.schedule())
        .with_labeller(Driver::Teachers(Box::new(teachers)));
    let mut out = Vec::with_capacity(cfg.steps);
    for k in 0..cfg.steps {
        if k > 0 && k % stretch == 0 {
            episode.place(random_free_pose(&arena, &robot, &mut poses)?)?;
        }
        let row = episode.step();
        let Some(label) = row.label_deg else { continue };
        if row.held {
            continue;
        }
        out.push(row.sample(first_step + row.step as u64, label));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arena::Arena;
    use crate::collect::{collect, CollectConfig};
    use crate::reservoir::{Reservoir, ReservoirParams};
    use crate::training::{train, TrainParams};
    use std::sync::Arc;

    /// The labels are the teachers' answers on RECNA's own states: the
    /// samples follow RECNA's trajectory, carry the behaviour of their
    /// phase, and skip the held steps.
    #[test]
    fn a_rollout_labels_the_states_recna_visits() {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/arenas/e1.json");
        let e1 = Arc::new(Arena::load(&p).unwrap());
        let c =
            collect(&e1, &CollectConfig { steps_per_stage: 3_000, conditioning_steps: 6_000, ..Default::default() })
                .unwrap();
        let reservoir = Reservoir::generate(ReservoirParams::recna(60, 2)).unwrap();
        let (readout, _) = train(&reservoir, &c.dataset, &TrainParams::default()).unwrap();
        let cfg = ProtocolConfig { steps: 4_000, switch_every: 2_000, ..Default::default() };
        let teachers = TeacherPair { ee: c.ee_teacher.clone(), ts: c.ts_teacher.clone() };
        let world = World::new(e1.clone(), Default::default(), 5).unwrap();
        let samples = labelled_rollout(
            world.clone(),
            Recna::new(reservoir.clone(), &readout),
            teachers.clone(),
            &cfg,
            100,
            RolloutStarts::SINGLE,
        )
        .unwrap();
        assert_eq!(samples.len(), 4_000 - cfg.pause_steps, "every moving step, no held one");
        assert_eq!(samples[0].step, 100);
        assert!(samples.iter().take(2_000).all(|s| s.behavior == 0));
        assert!(samples.iter().skip(2_000).all(|s| s.behavior == 1));
        assert!(samples.iter().all(|s| s.turn_deg.abs() <= 15.0));
        // The positions are RECNA's own run, not the teachers'.
        let run = crate::protocol::evaluate(world.clone(), Recna::new(reservoir.clone(), &readout), &cfg, 5);
        let moving: Vec<_> = run.trajectory.iter().filter(|r| !r.held).collect();
        assert!(samples.iter().zip(&moving).all(|(s, r)| (s.x, s.y) == (r.x, r.y)));
        // And the labels are not RECNA's turns.
        assert!(samples.iter().zip(&moving).any(|(s, r)| (s.turn_deg - r.turn_deg).abs() > 1.0));
        // Four starts: moved to a random pose at steps 1,000, 2,000 and 3,000
        // (a jump no step makes), the same poses from the same seed.
        let starts = RolloutStarts { poses: 4, seed: 9 };
        let rollout = |starts| {
            let recna = Recna::new(reservoir.clone(), &readout);
            labelled_rollout(world.clone(), recna, teachers.clone(), &cfg, 100, starts).unwrap()
        };
        let moved = rollout(starts);
        assert_eq!(moved.len(), samples.len());
        let step_du = world.config().speed_du;
        let jumps: Vec<u64> = moved
            .windows(2)
            .filter(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y) > 2.0 * step_du)
            .map(|w| w[1].step)
            .collect();
        assert_eq!(jumps.len(), 3, "{jumps:?}");
        assert!(moved[..900] == samples[..900], "the first stretch is the single-start rollout's");
        assert!(rollout(starts) == moved, "the same poses from the same seed");
        assert!(rollout(RolloutStarts { seed: 10, ..starts }) != moved, "other poses from another seed");
    }
}

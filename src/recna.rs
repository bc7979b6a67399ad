//! RECNA: the reservoir controller. The reservoir runs on the 35 inputs
//! (17 distances, 17 colour codes, the behaviour input) and the linear
//! readout gives the turn (eq. 4): y = W_out [x; 1], clamped to [-1, 1] and
//! scaled by 15°.

use crate::controller::{Behavior, Controller};
use crate::inputs::InputCoding;
use crate::reservoir::{Reservoir, N_INPUTS};
use crate::rng::Rng;
use crate::robot::{ContactSide, SensorFrame};
use crate::split_update::SplitUpdate;
use crate::training::Readout;

/// The output's scale: the readout is trained on turn / 15°, and its output
/// clamped to [-1, 1] and multiplied back (the robot's turn limit).
pub const TURN_SCALE_DEG: f64 = 15.0;

/// Number of reservoir units shown in plots and trajectories (Fig. 6).
pub const N_PROBES: usize = 6;

/// A trained reservoir driving the robot.
#[derive(Clone, Debug)]
pub struct Recna {
    reservoir: Reservoir,
    readout: Vec<f32>,
    bias: f32,
    /// The contact input's K and weight, if the readout reads one.
    contact: Option<(u32, f32)>,
    /// Which side the contact input reads.
    contact_side: ContactSide,
    /// The contact input of the frame last stepped on.
    contact_now: f32,
    state: Vec<f32>,
    scratch: Vec<f32>,
    probes: [usize; N_PROBES],
    last_output: f64,
    two_threads: TwoThreads,
}

/// The optional helper thread of the state update. A clone runs on one
/// thread (the same bits), and can be given its own helper.
#[derive(Debug, Default)]
struct TwoThreads(Option<SplitUpdate>);

impl Clone for TwoThreads {
    fn clone(&self) -> Self {
        TwoThreads(None)
    }
}

/// The input vector for a frame and behaviour, read in `coding`
/// ([`crate::reservoir::ReservoirParams::input_coding`]).
pub fn input_vector(frame: &SensorFrame, behavior: Behavior, coding: InputCoding) -> [f32; N_INPUTS] {
    crate::inputs::input_vector(&frame.distance, &frame.colour_codes(), behavior.input(), coding)
}

/// Six distinct units chosen by a seeded draw (the same for a given
/// reservoir seed everywhere).
pub fn probe_units(size: usize, seed: u64) -> [usize; N_PROBES] {
    let mut rng = Rng::stream(seed, crate::rng::streams::PROBES);
    let mut chosen = [0usize; N_PROBES];
    let mut k = 0;
    while k < N_PROBES.min(size) {
        let c = (rng.next_u64() % size as u64) as usize;
        if !chosen[..k].contains(&c) {
            chosen[k] = c;
            k += 1;
        }
    }
    chosen
}

impl Recna {
    /// RECNA with `reservoir` and its fitted `readout` (n_r weights, then
    /// the bias: at least n_r + 1 entries; and the contact input's weight,
    /// if any; rounded to `f32`), at x(0) = 0.
    /// The probed units are drawn from the reservoir's seed
    /// ([`probe_units`]).
    pub fn new(reservoir: Reservoir, readout: &Readout) -> Recna {
        let n = reservoir.size();
        let probes = probe_units(n, reservoir.params.seed);
        Recna {
            readout: readout.weights[..n].iter().map(|&w| w as f32).collect(),
            bias: readout.weights[n] as f32,
            contact: readout.contact.map(|c| (c.after_steps, c.weight as f32)),
            contact_side: readout.contact.map_or(ContactSide::Step, |c| c.side),
            contact_now: 0.0,
            state: reservoir.zero_state(),
            scratch: Vec::new(),
            probes,
            reservoir,
            last_output: 0.0,
            two_threads: TwoThreads(None),
        }
    }

    /// Splits the state update over two threads from now on (see
    /// [`crate::split_update`]: for runs that keep stepping and leave a core
    /// free), where the machine has two cores and the reservoir
    /// [`SPLIT_UNITS_FROM`](crate::two_threads::SPLIT_UNITS_FROM) units or
    /// more; returns whether it did. The states are the same bits either way;
    /// if the helper thread panics, the next step panics.
    pub fn use_two_threads(&mut self) -> bool {
        use crate::two_threads::{two_cores_available, SPLIT_UNITS_FROM};
        if self.two_threads.0.is_none() && self.reservoir.size() >= SPLIT_UNITS_FROM && two_cores_available() {
            self.two_threads.0 = Some(SplitUpdate::new(&self.reservoir));
        }
        self.two_threads.0.is_some()
    }

    /// The reservoir it runs (W, W_in, the bias and their parameters).
    pub fn reservoir(&self) -> &Reservoir {
        &self.reservoir
    }

    /// Back to x(0) = 0.
    pub fn reset(&mut self) {
        self.state = self.reservoir.zero_state();
        self.contact_now = 0.0;
        self.last_output = 0.0;
    }

    /// The reservoir state x(t) (length n_r).
    pub fn state(&self) -> &[f32] {
        &self.state[..self.reservoir.size()]
    }

    /// The probed units' indices.
    pub fn probes(&self) -> [usize; N_PROBES] {
        self.probes
    }

    /// The probed units' current values.
    pub fn probe_values(&self) -> [f32; N_PROBES] {
        self.probes.map(|i| self.state[i])
    }

    /// The readout's contact input, K (blocked steps in a row) and weight,
    /// if it reads one.
    pub fn contact_input(&self) -> Option<(u32, f32)> {
        self.contact
    }

    /// The raw readout output of the last step (before clamping).
    pub fn last_output(&self) -> f64 {
        self.last_output
    }

    fn step(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        let u = input_vector(frame, behavior, self.reservoir.params.input_coding());
        self.read_contact(frame);
        match &mut self.two_threads.0 {
            Some(split) => split.update(&self.reservoir, &mut self.state, &u),
            None => self.reservoir.update(&mut self.state, &u, &mut self.scratch),
        }
        self.output()
    }

    /// Whether `other` runs the same W ([`Reservoir::shares_w`]: a model
    /// in several arenas, readouts of one reservoir, or a reservoir whose
    /// input weights alone differ, such as the paper's behaviour column on
    /// RECNA's draw), so that their state updates can share a pass over W.
    pub fn shares_w(&self, other: &Recna) -> bool {
        self.reservoir.shares_w(&other.reservoir)
    }

    /// One step of two RECNAs on the same W (see [`Recna::shares_w`]; their
    /// input weights, readouts and states may differ), each on its own frame
    /// and behaviour: both state updates in one pass over W, the same bits as
    /// stepping each alone. Returns the two turns.
    ///
    /// Panics if the W differ.
    pub fn step_pair(pair: [&mut Recna; 2], inputs: [(&SensorFrame, Behavior); 2]) -> [f64; 2] {
        Self::step_together(pair, inputs, |r, x, u, out, scratch| {
            r[0].update_rows_pair(r, x, u, 0..r[0].size(), out, scratch)
        })
    }

    /// [`Recna::step_pair`] for four RECNAs on one W.
    pub fn step_quad(quad: [&mut Recna; 4], inputs: [(&SensorFrame, Behavior); 4]) -> [f64; 4] {
        Self::step_together(quad, inputs, |r, x, u, out, scratch| {
            r[0].update_rows_quad(r, x, u, 0..r[0].size(), out, scratch)
        })
    }

    /// [`Recna::step_pair`] for three RECNAs on one W: the four-state
    /// pass over W with the third state twice (the pass is bound by reading
    /// W, so the spare state costs little; its copy is dropped).
    pub fn step_triple(triple: [&mut Recna; 3], inputs: [(&SensorFrame, Behavior); 3]) -> [f64; 3] {
        Self::step_together(triple, inputs, |r, x, u, out, scratch| {
            let n = r[0].size();
            let (spare, scratch) = scratch.split_at_mut(n);
            let [o0, o1, o2] = out;
            let fin = [r[0], r[1], r[2], r[2]];
            r[0].update_rows_quad(
                fin,
                [x[0], x[1], x[2], x[2]],
                [u[0], u[1], u[2], u[2]],
                0..n,
                [o0, o1, o2, spare],
                scratch,
            );
        })
    }

    /// One step of `S` RECNAs on one W, their states updated together by
    /// `update` (their reservoirs, the states, the inputs, the next states,
    /// `(S + 2) n` values of scratch).
    fn step_together<const S: usize>(
        mut group: [&mut Recna; S],
        inputs: [(&SensorFrame, Behavior); S],
        update: impl FnOnce([&Reservoir; S], [&[f32]; S], [&[f32; N_INPUTS]; S], [&mut [f32]; S], &mut [f32]),
    ) -> [f64; S] {
        assert!(group.iter().all(|r| r.shares_w(group[0])), "Recna::step_together: the runs have different W");
        for (r, (frame, _)) in group.iter_mut().zip(&inputs) {
            r.read_contact(frame);
        }
        // Each run reads its sensors in its own reservoir's coding.
        let u: [[f32; N_INPUTS]; S] = std::array::from_fn(|k| {
            let (frame, behavior) = inputs[k];
            input_vector(frame, behavior, group[k].reservoir.params.input_coding())
        });
        let n = group[0].reservoir.size();
        let mut scratch = std::mem::take(&mut group[0].scratch);
        if scratch.len() < (2 * S + 2) * n {
            scratch.resize((2 * S + 2) * n, 0.0);
        }
        let (next, rest) = scratch.split_at_mut(S * n);
        {
            let mut parts = next.chunks_exact_mut(n);
            let out: [&mut [f32]; S] = std::array::from_fn(|_| parts.next().expect("S parts of n"));
            let x: [&[f32]; S] = std::array::from_fn(|k| group[k].state.as_slice());
            update(std::array::from_fn(|k| &group[k].reservoir), x, std::array::from_fn(|k| &u[k]), out, rest);
        }
        for (r, x) in group.iter_mut().zip(next.chunks_exact(n)) {
            r.state[..n].copy_from_slice(x);
        }
        group[0].scratch = scratch;
        group.map(|r| r.output())
    }

    /// Takes the contact input of `frame` for the next output.
    fn read_contact(&mut self, frame: &SensorFrame) {
        if let Some((after_steps, _)) = self.contact {
            self.contact_now = frame.touch.contact_input(after_steps, self.contact_side);
        }
    }

    /// The readout on the current state (eq. 4; with the contact input's
    /// term where it has one), clamped and scaled to degrees; keeps the raw
    /// value.
    fn output(&mut self) -> f64 {
        let mut acc = [0.0f32; 8];
        let n = self.reservoir.size();
        for (w, x) in self.readout.chunks(8).zip(self.state[..n].chunks(8)) {
            for k in 0..w.len() {
                acc[k] += w[k] * x[k];
            }
        }
        let mut y = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + self.bias;
        if let Some((_, weight)) = self.contact {
            y += self.contact_now * weight;
        }
        self.last_output = f64::from(y);
        f64::from(y).clamp(-1.0, 1.0) * TURN_SCALE_DEG
    }
}

impl Controller for Recna {
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        self.step(frame, behavior)
    }
}

//! The echo state network's fixed part (the paper's eq. 3): a random
//! recurrent matrix W scaled to a spectral radius, sparse ternary input and
//! bias weights, and the tanh state update
//! x(t+1) = (1 - a) x(t) + a tanh(W x(t) + W_in u(t) + b), with leak a = 1 in
//! the paper.
//!
//! Generation is portable: one seeded ChaCha stream and `libm`'s Box-Muller
//! draw the same `f64` numbers everywhere; the spectral radius comes from a
//! real Schur decomposition (nalgebra), and the scale factor it yields is
//! stored with a model, so a reader rebuilds the same `f32` matrices bit for
//! bit without redoing the eigenvalue problem. The state update sums in a
//! fixed layout of 16 lanes, whatever SIMD width the machine has, and never
//! fuses multiply and add, so native and wasm states are identical.

use crate::activation::tanh_f32;
use crate::rng::Rng;
use crate::Fnv1a;
use serde::{Deserialize, Serialize};

pub use crate::inputs::{BEHAVIOR_INPUT, N_INPUTS};
/// Lanes of the fixed accumulator layout.
const LANES: usize = 16;
/// Units a block of the update's input term, whose sums stay in registers:
/// four AVX-512 registers or eight AVX2 ones, so that their chains of
/// additions overlap; eight of wasm's 128-bit registers (a browser's x86-64
/// code has sixteen).
#[cfg(not(target_arch = "wasm32"))]
const FINISH_BLOCK: usize = 64;
#[cfg(target_arch = "wasm32")]
const FINISH_BLOCK: usize = 32;

mod matvec;
use matvec::{matvec, matvec_pair, matvec_quad};

/// Hyper-parameters of a reservoir (checked by [`ReservoirParams::validate`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReservoirParams {
    /// Number of reservoir units n_r.
    pub size: usize,
    /// Seed of the reservoir's random stream.
    pub seed: u64,
    /// Target spectral radius of W (the paper: 0.9).
    pub spectral_radius: f64,
    /// Magnitude of the non-zero input and bias weights (the paper: 0.2).
    pub input_value: f64,
    /// Probability of each sign for an input or bias weight (the paper: 0.1
    /// for -v and 0.1 for +v, so 80 % zeros).
    pub input_probability: f64,
    /// Magnitude of the behaviour input's weights.
    pub behavior_scale: f64,
    /// Fraction of non-zero weights in the behaviour input's column (half of
    /// each sign).
    pub behavior_density: f64,
    /// Leak rate a in (0, 1] (the paper: 1, no leak).
    pub leak_rate: f64,
    /// The input a colour sensor gives when it sees a target (obstacles read
    /// −1 and nothing 0 whatever it is): the paper's code is 1
    /// ([`crate::inputs::PAPER_TARGET_INPUT`], the default here and in model
    /// files that do not name it); `recna fit`'s pipeline reads targets at
    /// 4 (chosen on the validation arenas: README, "Methods").
    #[serde(default = "paper_target_input", skip_serializing_if = "is_paper_target_input")]
    pub target_input: f64,
    /// The largest distance input (beyond the paper): a reading above it
    /// (0 is touching, 1 nothing within 300 d.u.) reads as it, so that a
    /// wall farther off than any in the training arena reads as the
    /// farthest there. 1, no cap, is the paper's coding (the default here
    /// and in model files that do not name it); `recna fit`'s pipeline
    /// capped at [`crate::inputs::PIPELINE_DISTANCE_CAP`] before it read
    /// distances in the proximity coding (README, "Methods").
    #[serde(default = "paper_distance_cap", skip_serializing_if = "is_paper_distance_cap")]
    pub distance_cap: f64,
    /// The proximity coding's length λ (beyond the paper): a distance input
    /// reads exp(−d / λ), 1 touching and near 0 far off, the form of the
    /// teachers' own near-obstacle features (λ = 0.05,
    /// [`crate::inputs::TEACHER_PROXIMITY`]). 0, the paper's coding (the
    /// default here and in model files that do not name it), reads d. With
    /// λ > 0 the distance cap must be 1: the coding reads no cap.
    #[serde(default, skip_serializing_if = "is_paper_proximity")]
    pub proximity: f64,
}

/// Whether `v` is the paper's coding (no proximity), bit for bit: a model
/// file with it is written as before the field existed.
pub(crate) fn is_paper_proximity(v: &f64) -> bool {
    v.to_bits() == crate::inputs::PAPER_PROXIMITY.to_bits()
}

fn paper_distance_cap() -> f64 {
    crate::inputs::PAPER_DISTANCE_CAP
}

/// Whether `v` is the paper's distance cap (none), bit for bit: a model file
/// with it is written as before the field existed.
pub(crate) fn is_paper_distance_cap(v: &f64) -> bool {
    v.to_bits() == crate::inputs::PAPER_DISTANCE_CAP.to_bits()
}

fn paper_target_input() -> f64 {
    crate::inputs::PAPER_TARGET_INPUT
}

/// Whether `v` is the paper's target input, bit for bit: a model file with it
/// is written as before the field existed (no field, the same checksum).
pub(crate) fn is_paper_target_input(v: &f64) -> bool {
    v.to_bits() == crate::inputs::PAPER_TARGET_INPUT.to_bits()
}

/// RECNA's default ([`ReservoirParams::recna`]) at 600 units, seed 1: the
/// one place the CLI's defaults come from.
impl Default for ReservoirParams {
    fn default() -> Self {
        Self::recna(600, 1)
    }
}

impl ReservoirParams {
    /// The paper's setting: the behaviour column drawn like the others.
    pub fn paper(size: usize, seed: u64) -> Self {
        Self {
            size,
            seed,
            spectral_radius: 0.9,
            input_value: 0.2,
            input_probability: 0.1,
            behavior_scale: 0.2,
            behavior_density: 0.2,
            leak_rate: 1.0,
            target_input: crate::inputs::PAPER_TARGET_INPUT,
            distance_cap: crate::inputs::PAPER_DISTANCE_CAP,
            proximity: crate::inputs::PAPER_PROXIMITY,
        }
    }

    /// How a reservoir of these parameters reads its sensors.
    pub fn input_coding(&self) -> crate::inputs::InputCoding {
        crate::inputs::InputCoding {
            target_input: self.target_input,
            distance_cap: self.distance_cap,
            proximity: self.proximity,
        }
    }

    /// RECNA's default: the paper's, with a stronger and denser behaviour
    /// column, ±3 on half of the units (see README, "Results").
    pub fn recna(size: usize, seed: u64) -> Self {
        Self { behavior_scale: 3.0, behavior_density: 0.5, ..Self::paper(size, seed) }
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = |ok: bool, field: &'static str, value: f64, rule: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(ParamError { field, value, rule })
            }
        };
        check((1..=10_000).contains(&self.size), "size", self.size as f64, "an integer in 1..=10000")?;
        let sr = self.spectral_radius;
        check(sr.is_finite() && sr >= 0.0, "spectral_radius", sr, "non-negative and finite (0: no recurrent weights)")?;
        let v = self.input_value;
        check(v.is_finite() && v >= 0.0, "input_value", v, "non-negative and finite")?;
        let p = self.input_probability;
        check(p.is_finite() && (0.0..=0.5).contains(&p), "input_probability", p, "in [0, 0.5]")?;
        let bs = self.behavior_scale;
        check(bs.is_finite() && bs >= 0.0, "behavior_scale", bs, "non-negative and finite")?;
        let bd = self.behavior_density;
        check(bd.is_finite() && (0.0..=1.0).contains(&bd), "behavior_density", bd, "in [0, 1]")?;
        let a = self.leak_rate;
        check(a.is_finite() && a > 0.0 && a <= 1.0, "leak_rate", a, "in (0, 1]")?;
        let t = self.target_input;
        check(t.is_finite() && t > 0.0 && t <= 100.0, "target_input", t, "in (0, 100]")?;
        let c = self.distance_cap;
        check(c.is_finite() && c > 0.0 && c <= 1.0, "distance_cap", c, "in (0, 1] (1: no cap)")?;
        let l = self.proximity;
        let in_range = l.is_finite() && (0.0..=1.0).contains(&l) && l.is_sign_positive();
        check(in_range, "proximity", l, "in [0, 1] (0: the reading itself)")?;
        check(l == 0.0 || is_paper_distance_cap(&c), "distance_cap", c, "1 (no cap) when `proximity` is set")?;
        Ok(())
    }
}

/// A hyper-parameter outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("reservoir parameter `{field}` = {value} must be {rule}")]
pub struct ParamError {
    /// The parameter's field name.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub rule: &'static str,
}

/// The instruction set the kernels use on this CPU: `avx512` or `avx2`
/// (chosen at run time on x86-64), `simd128` (wasm built with it) or
/// `portable`. Every choice gives the same bits; only the speed differs.
pub fn simd_kernels() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return "avx2";
        }
    }
    if cfg!(all(target_arch = "wasm32", target_feature = "simd128")) {
        "simd128"
    } else {
        "portable"
    }
}

/// A method that runs its portable body compiled for the widest SIMD the CPU
/// has (AVX-512, AVX2, or the target's baseline, as on wasm): the body's
/// element-wise loops vectorise across units, which changes no unit's
/// arithmetic, so every variant gives the same bits.
macro_rules! simd_dispatch {
    (
        $(#[$doc:meta])*
        $vis:vis fn $name:ident / $avx512:ident / $avx2:ident => $portable:ident($($arg:ident: $ty:ty),* $(,)?)
    ) => {
        $(#[$doc])*
        $vis fn $name(&self, $($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F, checked just above.
                    return unsafe { self.$avx512($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2, checked just above.
                    return unsafe { self.$avx2($($arg),*) };
                }
            }
            self.$portable($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f")]
        fn $avx512(&self, $($arg: $ty),*) {
            self.$portable($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2(&self, $($arg: $ty),*) {
            self.$portable($($arg),*)
        }
    };
}

/// [`LANES`] floats on a 64-byte boundary (one cache line, one AVX-512
/// register).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Line([f32; LANES]);

/// A shared, read-only matrix of padded rows stored in [`Line`]s, so that
/// every row (a multiple of [`LANES`] floats) starts on a cache line and no
/// SIMD load of it straddles two. As a plain `Arc<[f32]>` it started 16
/// bytes (the counts) past wherever the allocator put it, so from one
/// process to the next its loads straddled lines or not; off a line, the
/// paired W x at 600 units ran about 12 % slower (`docs/speed-log.md`).
#[derive(Clone, Debug)]
struct Lines(std::sync::Arc<[Line]>);

impl std::ops::Deref for Lines {
    type Target = [f32];

    fn deref(&self) -> &[f32] {
        let lines: &[Line] = &self.0;
        // SAFETY: a `Line` is `LANES` f32s and nothing else (`repr(C)`, size
        // 64 = 16 × 4, so no padding), so `lines` is `LANES * lines.len()`
        // initialised, suitably aligned f32s, borrowed for as long as `self`.
        unsafe { std::slice::from_raw_parts(lines.as_ptr().cast::<f32>(), lines.len() * LANES) }
    }
}

/// A generated reservoir.
#[derive(Clone, Debug)]
pub struct Reservoir {
    /// The hyper-parameters it was drawn from (with the seed).
    pub params: ReservoirParams,
    /// The factor W's raw N(0, 1) draw was multiplied by.
    pub scale_factor: f64,
    /// Row stride of the padded matrices (size rounded up to 16).
    stride: usize,
    /// W, row-major, `size` rows of `stride` (zero padding), each row on a
    /// cache line; shared by the clones (never written after the draw), so
    /// that runs of one model in lockstep read one copy from the cache.
    w: Lines,
    /// W_in, row-major, `size` rows of `N_INPUTS`.
    w_in: Vec<f32>,
    /// W_in column-major (`N_INPUTS` columns of `size`), for the update.
    w_in_cols: Vec<f32>,
    bias: Vec<f32>,
}

/// Draws an input weight: -v or +v with probability `p` each, else 0.
fn ternary(rng: &mut Rng, v: f64, p: f64) -> f64 {
    let u = rng.uniform();
    if u < p {
        -v
    } else if u < 2.0 * p {
        v
    } else {
        0.0
    }
}

/// The raw draw: W from N(0, 1) (f64, row-major), then W_in, then b.
fn draw(params: &ReservoirParams) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = params.size;
    let mut rng = Rng::stream(params.seed, crate::rng::streams::RESERVOIR);
    let mut w = vec![0.0; n * n];
    rng.fill_normal(&mut w);
    let mut w_in = Vec::with_capacity(n * N_INPUTS);
    for _ in 0..n {
        for k in 0..N_INPUTS {
            w_in.push(if k == BEHAVIOR_INPUT {
                ternary(&mut rng, params.behavior_scale, params.behavior_density / 2.0)
            } else {
                ternary(&mut rng, params.input_value, params.input_probability)
            });
        }
    }
    let bias = (0..n).map(|_| ternary(&mut rng, params.input_value, params.input_probability)).collect();
    (w, w_in, bias)
}

pub use crate::spectral::{spectral_radius, spectral_radius_dense};

impl Reservoir {
    /// Draws a reservoir and scales W to the target spectral radius.
    pub fn generate(params: ReservoirParams) -> Result<Reservoir, ParamError> {
        params.validate()?;
        let (w, w_in, bias) = draw(&params);
        if params.spectral_radius == 0.0 {
            // No recurrent weights: x(n) = tanh(W_in u(n) + b), a memoryless
            // random-feature map (the paper's comparisons, "W = 0").
            return Ok(Self::assemble(params, 0.0, w, w_in, bias));
        }
        let rho = spectral_radius(&w, params.size);
        if !(rho.is_finite() && rho > 0.0) {
            return Err(ParamError {
                field: "size",
                value: params.size as f64,
                rule: "large enough for a non-zero spectral radius",
            });
        }
        Ok(Self::assemble(params, params.spectral_radius / rho, w, w_in, bias))
    }

    /// Rebuilds a reservoir from its parameters and a stored scale factor.
    pub fn with_scale(params: ReservoirParams, scale_factor: f64) -> Result<Reservoir, ParamError> {
        params.validate()?;
        // Zero only for a reservoir without recurrent weights (spectral radius 0).
        let ok =
            scale_factor.is_finite() && (scale_factor > 0.0 || params.spectral_radius == 0.0 && scale_factor == 0.0);
        if !ok {
            return Err(ParamError {
                field: "scale_factor",
                value: scale_factor,
                rule: "positive and finite (0 only with spectral_radius 0)",
            });
        }
        let (w, w_in, bias) = draw(&params);
        Ok(Self::assemble(params, scale_factor, w, w_in, bias))
    }

    fn assemble(params: ReservoirParams, scale_factor: f64, w: Vec<f64>, w_in: Vec<f64>, bias: Vec<f64>) -> Reservoir {
        let n = params.size;
        let stride = n.div_ceil(LANES) * LANES;
        let lines_a_row = stride / LANES;
        // Line k holds columns 16 (k mod lines_a_row) .. + 16 of row
        // k / lines_a_row, zero past column n - 1 (collected in place: a
        // mapped range has a known length).
        let w_lines = (0..n * lines_a_row)
            .map(|k| {
                let (i, j0) = (k / lines_a_row, (k % lines_a_row) * LANES);
                Line(std::array::from_fn(|d| if j0 + d < n { (w[i * n + j0 + d] * scale_factor) as f32 } else { 0.0 }))
            })
            .collect();
        let w_in: Vec<f32> = w_in.iter().map(|&v| v as f32).collect();
        let w_in_cols =
            (0..N_INPUTS).flat_map(|k| (0..n).map(move |i| (i, k))).map(|(i, k)| w_in[i * N_INPUTS + k]).collect();
        Reservoir {
            params,
            scale_factor,
            stride,
            w: Lines(w_lines),
            w_in,
            w_in_cols,
            bias: bias.iter().map(|&v| v as f32).collect(),
        }
    }

    /// The number of units, n_r.
    pub fn size(&self) -> usize {
        self.params.size
    }

    /// FNV-1a over the bits of W, W_in and b (row-major, unpadded).
    pub fn checksum(&self) -> String {
        self.matrix_hash().hex()
    }

    /// [`Reservoir::checksum`]'s hash carried on over every parameter and
    /// the scale factor, in the order of [`ReservoirParams`]' fields (size
    /// and seed as little-endian `u64`, the others as `f64` bits). The
    /// matrices do not show the leak rate or the target spectral radius (the
    /// stored scale factor decides W); this covers them too, so a model file
    /// cannot misstate a setting that shapes its runs (model format 2).
    pub fn settings_checksum(&self) -> String {
        let mut h = self.matrix_hash();
        let p = &self.params;
        h.write(&(p.size as u64).to_le_bytes());
        h.write(&p.seed.to_le_bytes());
        for v in [
            p.spectral_radius,
            p.input_value,
            p.input_probability,
            p.behavior_scale,
            p.behavior_density,
            p.leak_rate,
            self.scale_factor,
        ] {
            h.write_f64(v);
        }
        // After the rest, and only when it is not the paper's 1, so that
        // every file written before the field existed keeps its checksum.
        if !is_paper_target_input(&p.target_input) {
            h.write_f64(p.target_input);
        }
        // Likewise, after the target input, only when there is a cap.
        if !is_paper_distance_cap(&p.distance_cap) {
            h.write_f64(p.distance_cap);
        }
        // And the proximity length after the cap, only when there is one,
        // after its name: the two fields before it are hashed bare (as files
        // written before it have them), so a value moved from one key to the
        // other would hash the same; the name keeps this one from passing
        // for either.
        if !is_paper_proximity(&p.proximity) {
            h.write(b"proximity");
            h.write_f64(p.proximity);
        }
        h.hex()
    }

    fn matrix_hash(&self) -> Fnv1a {
        let mut h = Fnv1a::default();
        let n = self.size();
        for i in 0..n {
            h.write_f32s(&self.w[i * self.stride..i * self.stride + n]);
        }
        h.write_f32s(&self.w_in);
        h.write_f32s(&self.bias);
        h
    }

    /// W as rows (for export).
    pub fn w_rows(&self) -> Vec<Vec<f32>> {
        let n = self.size();
        (0..n).map(|i| self.w[i * self.stride..i * self.stride + n].to_vec()).collect()
    }

    /// W_in as rows of `N_INPUTS` (for export).
    pub fn w_in_rows(&self) -> Vec<Vec<f32>> {
        self.w_in.chunks(N_INPUTS).map(<[f32]>::to_vec).collect()
    }

    /// The bias vector b (length n_r).
    pub fn bias(&self) -> &[f32] {
        &self.bias
    }

    /// Whether `other` has this reservoir's W, bit for bit: the same size,
    /// seed and target spectral radius (W is the stream's first draw, so the
    /// input weights' settings do not move it) and the same scale factor.
    /// Their input weights, bias coding and leak may differ: the paper's
    /// behaviour column drawn on RECNA's reservoir is such a pair.
    pub fn shares_w(&self, other: &Reservoir) -> bool {
        let (a, b) = (&self.params, &other.params);
        a.size == b.size
            && a.seed == b.seed
            && a.spectral_radius.to_bits() == b.spectral_radius.to_bits()
            && self.scale_factor.to_bits() == other.scale_factor.to_bits()
    }

    /// This reservoir reading `other`'s copy of W (which must be the same
    /// bits: [`Reservoir::shares_w`]), so that the two hold one W between
    /// them and runs of both in lockstep read one copy from the cache.
    ///
    /// Panics if the W differ.
    pub fn reading_w_of(mut self, other: &Reservoir) -> Reservoir {
        assert!(self.shares_w(other), "Reservoir::reading_w_of: another W");
        debug_assert!(self.w[..] == other.w[..]);
        self.w = other.w.clone();
        self
    }

    /// A zero state (x(0) = 0), padded to the stride.
    pub fn zero_state(&self) -> Vec<f32> {
        vec![0.0; self.stride]
    }

    /// One state update in place: `x` (length `stride`, padding zero) becomes
    /// x(t+1) for input `u`. `scratch` holds the pre-activations.
    pub fn update(&self, x: &mut [f32], u: &[f32; N_INPUTS], scratch: &mut Vec<f32>) {
        let n = self.size();
        if scratch.len() < 2 * n {
            scratch.resize(2 * n, 0.0);
        }
        let (out, rest) = scratch.split_at_mut(n);
        self.update_rows(x, u, 0..n, out, rest);
        x[..n].copy_from_slice(out);
    }

    simd_dispatch! {
        /// Units `rows` of the next state: `out[k]` becomes x_{rows.start + k}(t+1)
        /// for the state `x` (length `stride`) and input `u`; `scratch` holds at
        /// least `rows.len()` values. The arithmetic of each unit is the same
        /// whatever the range, so splitting the units over threads changes no bit.
        pub fn update_rows / update_rows_avx512 / update_rows_avx2 => update_rows_portable(
            x: &[f32],
            u: &[f32; N_INPUTS],
            rows: std::ops::Range<usize>,
            out: &mut [f32],
            scratch: &mut [f32],
        )
    }

    #[inline(always)]
    fn update_rows_portable(
        &self,
        x: &[f32],
        u: &[f32; N_INPUTS],
        rows: std::ops::Range<usize>,
        out: &mut [f32],
        scratch: &mut [f32],
    ) {
        let m = rows.len();
        let pre = &mut scratch[..m];
        matvec(&self.w[rows.start * self.stride..], self.stride, m, x, pre);
        self.finish_rows(pre, x, u, rows, out);
    }

    simd_dispatch! {
        /// Units `rows` of the next states of two sequences at once, reading W's
        /// rows once for both (the harvest is bound by that read). W x is this
        /// reservoir's; the input term, bias, tanh and leak of state k are
        /// `finish[k]`'s, a reservoir with the same W ([`Reservoir::shares_w`]:
        /// itself, or one whose input weights differ). Each column's arithmetic
        /// is exactly [`Reservoir::update_rows`]'s on `finish[k]`, so the states
        /// are the same bits as two separate updates; `scratch` holds at least
        /// `2 * rows.len()` values.
        pub fn update_rows_pair / update_rows_pair_avx512 / update_rows_pair_avx2 => update_rows_pair_portable(
            finish: [&Reservoir; 2],
            x: [&[f32]; 2],
            u: [&[f32; N_INPUTS]; 2],
            rows: std::ops::Range<usize>,
            out: [&mut [f32]; 2],
            scratch: &mut [f32],
        )
    }

    #[inline(always)]
    fn update_rows_pair_portable(
        &self,
        finish: [&Reservoir; 2],
        x: [&[f32]; 2],
        u: [&[f32; N_INPUTS]; 2],
        rows: std::ops::Range<usize>,
        out: [&mut [f32]; 2],
        scratch: &mut [f32],
    ) {
        debug_assert!(finish.iter().all(|f| f.shares_w(self)), "update_rows_pair: a lane with another W");
        let m = rows.len();
        let (pre0, pre1) = scratch[..2 * m].split_at_mut(m);
        matvec_pair(&self.w[rows.start * self.stride..], self.stride, m, x, [&mut *pre0, &mut *pre1]);
        let [out0, out1] = out;
        finish[0].finish_rows(pre0, x[0], u[0], rows.clone(), out0);
        finish[1].finish_rows(pre1, x[1], u[1], rows, out1);
    }

    simd_dispatch! {
        /// Units `rows` of the next states of four sequences at once (runs of
        /// one W in lockstep), reading W's rows once for all four; state k is
        /// finished by `finish[k]` as in [`Reservoir::update_rows_pair`]. Each
        /// state's arithmetic is exactly [`Reservoir::update_rows`]'s on
        /// `finish[k]`; `scratch` holds at least `4 * rows.len()` values.
        pub fn update_rows_quad / update_rows_quad_avx512 / update_rows_quad_avx2 => update_rows_quad_portable(
            finish: [&Reservoir; 4],
            x: [&[f32]; 4],
            u: [&[f32; N_INPUTS]; 4],
            rows: std::ops::Range<usize>,
            out: [&mut [f32]; 4],
            scratch: &mut [f32],
        )
    }

    #[inline(always)]
    fn update_rows_quad_portable(
        &self,
        finish: [&Reservoir; 4],
        x: [&[f32]; 4],
        u: [&[f32; N_INPUTS]; 4],
        rows: std::ops::Range<usize>,
        out: [&mut [f32]; 4],
        scratch: &mut [f32],
    ) {
        debug_assert!(finish.iter().all(|f| f.shares_w(self)), "update_rows_quad: a lane with another W");
        let m = rows.len();
        let (p01, p23) = scratch[..4 * m].split_at_mut(2 * m);
        let (p0, p1) = p01.split_at_mut(m);
        let (p2, p3) = p23.split_at_mut(m);
        matvec_quad(&self.w[rows.start * self.stride..], self.stride, m, x, [&mut *p0, &mut *p1, &mut *p2, &mut *p3]);
        for ((((pre, o), xk), uk), fin) in [p0, p1, p2, p3].into_iter().zip(out).zip(x).zip(u).zip(finish) {
            fin.finish_rows(pre, xk, uk, rows.clone(), o);
        }
    }

    /// The rest of an update once `pre` holds W x for units `rows`: adds the
    /// input term and the bias, applies tanh and the leak. The input term is
    /// summed in blocks of units held in registers and parked in `out`.
    #[inline(always)]
    fn finish_rows(&self, pre: &[f32], x: &[f32], u: &[f32; N_INPUTS], rows: std::ops::Range<usize>, out: &mut [f32]) {
        let m = rows.len();
        let out = &mut out[..m];
        let mut k = 0;
        while m - k >= FINISH_BLOCK {
            k += self.input_term::<FINISH_BLOCK>(u, rows.start, k, out);
        }
        while m - k >= LANES {
            k += self.input_term::<LANES>(u, rows.start, k, out);
        }
        if k < m && m >= LANES {
            // The last units in a block that overlaps the one before: a
            // unit's term summed twice is the same bits twice.
            self.input_term::<LANES>(u, rows.start, m - LANES, out);
        } else {
            while k < m {
                k += self.input_term::<1>(u, rows.start, k, out);
            }
        }
        let a = self.params.leak_rate as f32;
        let bias = &self.bias[rows.clone()];
        if a == 1.0 {
            for ((o, p), b) in out.iter_mut().zip(pre).zip(bias) {
                *o = tanh_f32(*p + (*o + *b));
            }
        } else {
            for (((o, p), b), xi) in out.iter_mut().zip(pre).zip(bias).zip(&x[rows]) {
                *o = (1.0 - a) * *xi + a * tanh_f32(*p + (*o + *b));
            }
        }
    }

    /// The input term of units `first + k .. first + k + B`, W_in u summed
    /// over the inputs in order from 0, into `out[k..k + B]`; returns `B`.
    #[inline(always)]
    fn input_term<const B: usize>(&self, u: &[f32; N_INPUTS], first: usize, k: usize, out: &mut [f32]) -> usize {
        let n = self.size();
        let mut term = [0.0f32; B];
        for (col, &uk) in self.w_in_cols.chunks_exact(n).zip(u) {
            let col: &[f32; B] = col[first + k..first + k + B].try_into().expect("a block of units");
            for (s, w) in term.iter_mut().zip(col) {
                *s += w * uk;
            }
        }
        out[k..k + B].copy_from_slice(&term);
        B
    }
}

#[cfg(test)]
mod tests;

//! RECNA core: the SINAR-style robot simulator, the INASY conditioning
//! teachers, the echo state network controller (RECNA) with its least-squares
//! readout, and the paper's experiment protocol. No GPU, window or browser
//! code lives here, and everything builds for `wasm32-unknown-unknown`.

#![warn(missing_docs)]

pub mod activation;
pub mod arena;
pub mod baselines;
pub mod collect;
pub mod controller;
pub mod dataset;
pub mod episode;
pub mod geometry;
pub mod harvest;
pub mod imitation;
pub mod inputs;
pub mod io;
pub mod model;
pub mod protocol;
pub mod recna;
pub mod reservoir;
pub mod rng;
pub mod robot;
pub mod spectral;
pub mod split_update;
pub mod teacher;
pub mod training;
pub mod two_threads;
pub mod world;

pub use arena::Arena;
pub use controller::{Behavior, Controller};
pub use world::World;

/// Parses JSON, reporting (line, column, message) with the path of the
/// offending field (e.g. `readout[0][3]: invalid type: null`).
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, (usize, usize, String)> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = if path == "." { inner.to_string() } else { format!("field `{path}`: {inner}") };
        (inner.line(), inner.column(), msg)
    })?;
    // Only whitespace may follow the value.
    de.end().map_err(|e| (e.line(), e.column(), format!("text after the JSON value: {e}")))?;
    Ok(value)
}

/// A 64-bit FNV-1a hasher, the project's fingerprint for reservoirs,
/// datasets and trajectories.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds `bytes`, one at a time (xor, then multiply by the FNV prime).
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds each value's bit pattern, little-endian, so `-0.0` and `0.0`
    /// (and NaN payloads) hash differently.
    pub fn write_f32s(&mut self, xs: &[f32]) {
        for x in xs {
            self.write(&x.to_bits().to_le_bytes());
        }
    }

    /// Feeds the value's bit pattern, little-endian.
    pub fn write_f64(&mut self, x: f64) {
        self.write(&x.to_bits().to_le_bytes());
    }

    /// The hash of everything fed so far (the hasher stays usable).
    pub fn finish(&self) -> u64 {
        self.0
    }

    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

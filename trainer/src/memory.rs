//! How much memory a request may use, checked before allocating: a flag
//! such as `--steps 1000000000000` is refused with what it would need,
//! instead of aborting on allocation (or overflowing a size).
//!
//! The limit is the memory the system reports available (`MemAvailable` in
//! `/proc/meminfo`), or [`FALLBACK_LIMIT_BYTES`] where that cannot be read.
//! The estimates are upper bounds of what the data structures hold per
//! element (the in-memory row plus its CSV text).

use anyhow::{bail, Result};
use recna::io::human_bytes;

/// The limit where `/proc/meminfo` cannot be read (not Linux).
pub const FALLBACK_LIMIT_BYTES: u64 = 4 << 30;

/// Bytes of a data CSV row (measured: about 255).
pub const DATA_CSV_ROW_BYTES: u64 = 320;

/// Bytes of a trajectory CSV row (measured: about 110).
pub const TRAJECTORY_CSV_ROW_BYTES: u64 = 160;

/// The memory a request may use, and where that figure comes from.
pub fn limit() -> (u64, &'static str) {
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        kib.checked_mul(1024)
    });
    match available {
        Some(bytes) => (bytes, "the memory available (MemAvailable in /proc/meminfo)"),
        None => (FALLBACK_LIMIT_BYTES, "the fixed limit for systems without /proc/meminfo"),
    }
}

/// What a request needs: terms of `count` × `bytes_each`, each named by the
/// flag that sets its count.
#[derive(Debug, Default)]
pub struct Need {
    terms: Vec<(String, Option<u64>)>,
}

impl Need {
    /// Adds `count` elements of `bytes_each` bytes, set by `flag`.
    pub fn add(mut self, flag: &str, count: u64, bytes_each: u64) -> Self {
        self.terms.push((flag.into(), count.checked_mul(bytes_each)));
        self
    }

    /// The total, `None` when it overflows 64 bits.
    fn total(&self) -> Option<u64> {
        self.terms.iter().try_fold(0u64, |sum, (_, t)| sum.checked_add((*t)?))
    }

    /// Fails when the total exceeds `limit_bytes`, naming the flag whose
    /// term is largest (an overflowing term is the largest).
    pub fn check_against(&self, limit_bytes: u64, limit_is: &str) -> Result<()> {
        let Some((flag, term)) = self.terms.iter().max_by_key(|(_, t)| t.unwrap_or(u64::MAX)) else {
            return Ok(());
        };
        match (self.total(), term) {
            (Some(t), _) if t <= limit_bytes => Ok(()),
            (Some(t), Some(term)) => bail!(
                "{flag}: this request needs about {} of memory ({} for {flag} alone), more than {} ({}); ask for fewer steps, runs or units",
                human_bytes(t),
                human_bytes(*term),
                human_bytes(limit_bytes),
                limit_is
            ),
            _ => bail!(
                "{flag}: this request needs more than 16 EiB of memory (the size overflows 64 bits), more than {} ({}); ask for fewer steps, runs or units",
                human_bytes(limit_bytes),
                limit_is
            ),
        }
    }

    /// [`Need::check_against`] the system's [`limit`].
    pub fn check(&self) -> Result<()> {
        let (bytes, what) = limit();
        self.check_against(bytes, what)
    }
}

/// `usize` as `u64` (saturating on a hypothetical 128-bit target).
pub fn count(n: usize) -> u64 {
    u64::try_from(n).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_requests_pass_and_large_ones_name_their_flag() {
        assert!(Need::default().add("--steps", 1000, 500).check_against(1 << 20, "test").is_ok());
        let e = Need::default().add("--steps", 1 << 40, 500).check_against(1 << 30, "test").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("--steps") && m.contains("1 GiB"), "{m}");
        let e = Need::default().add("--runs", u64::MAX, 2).check_against(u64::MAX, "test").unwrap_err();
        assert!(e.to_string().contains("overflows"), "{e}");
        let e = Need::default().add("--a", 10, 1).add("--b", u64::MAX / 2, 1).add("--c", u64::MAX / 2 + 2, 1);
        let m = e.check_against(u64::MAX, "test").unwrap_err().to_string();
        assert!(m.starts_with("--c:") && m.contains("overflows"), "{m}");
        let m = Need::default().add("--a", 0, 1).add("--b", 1 << 30, 4).check_against(1 << 30, "test");
        assert!(m.unwrap_err().to_string().starts_with("--b: this request needs about 4 GiB"));
    }

    #[test]
    fn the_system_limit_is_positive() {
        assert!(limit().0 > 0);
    }
}

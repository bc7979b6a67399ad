//! The time the hypervisor took from this machine's CPUs (Linux's "steal",
//! from `/proc/stat`), while a repetition ran or over a whole run. On a
//! shared virtual machine it is one reason a repetition is slower than the
//! next: the two-core updates wait at every step for a core the host has
//! paused.

/// The steal so far, in the kernel's clock ticks (10 ms each at the usual
/// 100 a second), summed over this machine's CPUs (the aggregate `cpu` line
/// of `/proc/stat`), where it can be read.
pub fn ticks_now() -> Option<u64> {
    steal_ticks(&std::fs::read_to_string("/proc/stat").ok()?)
}

/// The steal between two readings of [`ticks_now`], in seconds (whole
/// ticks, so 0.01 s steps at 100 a second), where both were read.
pub fn seconds_between(before: Option<u64>, after: Option<u64>) -> Option<f64> {
    let ticks = after?.saturating_sub(before?);
    Some(ticks as f64 / ticks_per_second()?)
}

/// The steal field (the eighth number) of the aggregate `cpu` line.
fn steal_ticks(stat: &str) -> Option<u64> {
    let line = stat.lines().find(|l| l.split_whitespace().next() == Some("cpu"))?;
    line.split_whitespace().nth(8)?.parse().ok()
}

/// The unit of `/proc/stat`'s times (`USER_HZ`).
#[cfg(unix)]
fn ticks_per_second() -> Option<f64> {
    // SAFETY: `sysconf` reads a configuration value; it has no
    // preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (hz > 0).then_some(hz as f64)
}

#[cfg(not(unix))]
fn ticks_per_second() -> Option<f64> {
    None
}

/// Runs `f`: its value, and the steal while it ran (where readable before
/// and after).
pub fn during<T>(f: impl FnOnce() -> T) -> (T, Option<f64>) {
    let before = ticks_now();
    let v = f();
    (v, seconds_between(before, ticks_now()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_steal_is_the_aggregate_lines_eighth_number() {
        let stat = "cpu  1229273 72794 103717 401929 3101 0 1081 15270 0 0\n\
                    cpu0 602467 33103 49040 220502 768 0 381 7326 0 0\n\
                    cpu1 626806 39690 54677 181426 2333 0 700 7944 0 0\nintr 1 2\n";
        assert_eq!(steal_ticks(stat), Some(15270));
        // Per-CPU lines alone, or too few fields (a kernel before 2.6.11):
        // unknown, not another field.
        assert_eq!(steal_ticks("cpu0 1 2 3 4 5 6 7 8 0 0\n"), None);
        assert_eq!(steal_ticks("cpu  1 2 3 4 5 6 7\n"), None);
        assert_eq!(steal_ticks("cpu  1 2 3 4 5 6 7 x\n"), None);
    }

    #[test]
    fn seconds_between_readings_are_whole_ticks() {
        if let Some(hz) = ticks_per_second() {
            assert_eq!(seconds_between(Some(15_270), Some(15_753)), Some(483.0 / hz));
            // A counter that went back (it never should) gives no negative time.
            assert_eq!(seconds_between(Some(10), Some(9)), Some(0.0));
        }
        assert_eq!(seconds_between(None, Some(9)), None);
        assert_eq!(seconds_between(Some(9), None), None);
    }

    #[test]
    fn during_gives_the_value_and_a_steal_that_is_never_negative() {
        let (v, steal) = during(|| 41 + 1);
        assert_eq!(v, 42);
        if cfg!(target_os = "linux") {
            assert!(steal.is_some_and(|s| s.is_finite() && s >= 0.0), "{steal:?}");
        }
    }
}

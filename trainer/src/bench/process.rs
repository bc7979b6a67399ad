//! `recna` timed as a whole process, as a user meets it: wall time, CPU
//! time and peak resident memory of one run of this binary.

use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// What one process took.
#[derive(Clone, Copy, Debug)]
pub struct Took {
    /// Wall-clock seconds, from spawning to reaping it.
    pub seconds: f64,
    /// User and system CPU seconds (Unix).
    pub cpu_seconds: Option<f64>,
    /// Peak resident set, bytes (Unix), where it can be told from this
    /// process's own.
    pub peak_bytes: Option<u64>,
}

/// This process's own peak resident set so far (Linux's `VmHWM`), bytes.
fn own_peak_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kib: u64 = status.lines().find(|l| l.starts_with("VmHWM:"))?.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Runs this `recna` binary with `args` in the working folder, its output
/// to `log` (kept, to read if it fails), and times it.
///
/// The child's peak memory is `wait4`'s, which counts the memory of the
/// process it was spawned from until it called `exec` (Rust spawns with
/// `vfork`, so that is this process's peak): a peak no higher than this
/// process's own is not the child's, and is left unknown. So time
/// processes before allocating much.
pub fn time_recna(args: &[&str], log: &Path) -> Result<Took> {
    let exe = std::env::current_exe().context("finding the recna binary to time")?;
    let log_file = std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
    let err_file = log_file.try_clone().with_context(|| format!("opening {}", log.display()))?;
    let own_peak = own_peak_bytes();
    let t0 = Instant::now();
    let child = Command::new(&exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(log_file)
        .stderr(err_file)
        .spawn()
        .with_context(|| format!("running {}", exe.display()))?;
    let (ok, cpu_seconds, peak_bytes) = reap(child)?;
    let seconds = t0.elapsed().as_secs_f64();
    if !ok {
        let said = std::fs::read_to_string(log).unwrap_or_default();
        bail!("`recna {}` failed: {}", args.join(" "), said.trim());
    }
    let peak_bytes = peak_bytes.filter(|&p| own_peak.is_some_and(|own| p > own));
    Ok(Took { seconds, cpu_seconds, peak_bytes })
}

/// Waits for `child`: whether it exited with status 0, its CPU seconds and
/// its peak resident bytes (from `wait4`'s resource usage of that child alone).
#[cfg(unix)]
fn reap(child: std::process::Child) -> Result<(bool, Option<f64>, Option<u64>)> {
    let pid = libc::pid_t::try_from(child.id()).context("a process id out of range")?;
    let mut status: libc::c_int = 0;
    // SAFETY: `rusage` is plain old data, for which all zero bits are valid.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: `pid` is our own unreaped child (std has not waited for it),
        // and both pointers are to live locals of the right types.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
        if r == pid {
            break;
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e).context("waiting for the timed process");
        }
    }
    // `std::process::Child` neither waits nor kills when dropped.
    drop(child);
    let ok = libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0;
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cpu = secs(usage.ru_utime) + secs(usage.ru_stime);
    // Linux reports kilobytes, macOS bytes.
    let unit = if cfg!(target_os = "macos") { 1 } else { 1024 };
    let peak = u64::try_from(usage.ru_maxrss).ok().map(|m| m.saturating_mul(unit));
    Ok((ok, Some(cpu), peak))
}

#[cfg(not(unix))]
fn reap(mut child: std::process::Child) -> Result<(bool, Option<f64>, Option<u64>)> {
    let status = child.wait().context("waiting for the timed process")?;
    Ok((status.success(), None, None))
}

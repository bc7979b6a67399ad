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
    /// Peak resident set in KiB, the unit of `/usr/bin/time -f %M` (Linux),
    /// where it can be told from this process's own.
    pub peak_kib: Option<u64>,
}

/// This process's own peak resident set so far (Linux's `VmHWM`), KiB.
fn own_peak_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status.lines().find(|l| l.starts_with("VmHWM:"))?.split_whitespace().nth(1)?.parse().ok()
}

/// How a process ended, from `wait4`'s status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ended {
    /// It exited with this status.
    Exited(i32),
    /// A signal ended it.
    Signal(i32),
}

/// Runs this `recna` binary with `args` in the working folder, its output
/// to `log` (kept, to read if it fails), and times it.
///
/// The child's peak memory is `wait4`'s. On Linux that counts the address
/// space the child had until it called `exec`, which is this process's
/// (std spawns through `posix_spawn`, a vfork): a peak no higher than this
/// process's own peak after the child ended is not the child's, and is left
/// unknown. So time processes before allocating much.
pub fn time_recna(args: &[&str], log: &Path) -> Result<Took> {
    let exe = std::env::current_exe().context("finding the recna binary to time")?;
    let log_file = std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
    let err_file = log_file.try_clone().with_context(|| format!("opening {}", log.display()))?;
    let t0 = Instant::now();
    let child = Command::new(&exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(log_file)
        .stderr(err_file)
        .spawn()
        .with_context(|| format!("running {}", exe.display()))?;
    let (ended, cpu_seconds, peak_kib) = reap(child)?;
    let seconds = t0.elapsed().as_secs_f64();
    if ended != Ended::Exited(0) {
        let said = std::fs::read_to_string(log).unwrap_or_default();
        let lines: Vec<&str> = said.trim().lines().collect();
        let last = lines[lines.len().saturating_sub(20)..].join("\n");
        let how = match ended {
            Ended::Exited(code) => format!("exit status {code}"),
            Ended::Signal(signal) => format!("ended by signal {signal}"),
        };
        bail!("`recna {}` failed ({how}; its output is in {}):\n{last}", args.join(" "), log.display());
    }
    // This process's peak never falls, and nothing here allocated while the
    // child ran: read after the child, it bounds what the child inherited.
    let own = own_peak_kib();
    let peak_kib = peak_kib.filter(|&p| own.is_some_and(|own| p > own));
    Ok(Took { seconds, cpu_seconds, peak_kib })
}

/// Waits for `child`: how it ended, its CPU seconds and its peak resident
/// KiB (from `wait4`'s resource usage of that child alone; Linux's unit).
#[cfg(unix)]
fn reap(child: std::process::Child) -> Result<(Ended, Option<f64>, Option<u64>)> {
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
    let ended = if libc::WIFSIGNALED(status) {
        Ended::Signal(libc::WTERMSIG(status))
    } else {
        Ended::Exited(libc::WEXITSTATUS(status))
    };
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cpu = secs(usage.ru_utime) + secs(usage.ru_stime);
    Ok((ended, Some(cpu), u64::try_from(usage.ru_maxrss).ok()))
}

#[cfg(not(unix))]
fn reap(mut child: std::process::Child) -> Result<(Ended, Option<f64>, Option<u64>)> {
    let status = child.wait().context("waiting for the timed process")?;
    Ok((Ended::Exited(status.code().unwrap_or(-1)), None, None))
}

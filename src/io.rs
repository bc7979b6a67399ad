//! Reading and writing the project's files safely: reads capped at a
//! documented size, so a wrong path (`/dev/zero`, a huge file) ends with a
//! message instead of exhausting memory; atomic writes that never leave half
//! a file, never replace a symbolic link by a plain file, and never write
//! through a FIFO or a device.

use std::fs::{File, OpenOptions};
use std::io::{self, Read as _, Write as _};
use std::path::{Path, PathBuf};

/// The largest model file read (a model stores its reservoir as parameters,
/// so even 10,000 units make a file of about 250 KB; 64 MiB leaves room for
/// hand-edited, indented files).
pub const MODEL_LIMIT_BYTES: u64 = 64 << 20;

/// The largest data (CSV) file read: about a million rows, 23 times the
/// paper's 45,000 (a row is about 255 bytes; the paper's data is 11 MB).
pub const DATA_LIMIT_BYTES: u64 = 256 << 20;

/// Writes a size in bytes for a person (`64 MiB`).
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} bytes")
    } else if v.fract() == 0.0 {
        format!("{v:.0} {}", UNITS[u])
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Reads a UTF-8 text file of at most `limit` bytes. A longer file (or an
/// endless one, such as `/dev/zero`) is an [`io::ErrorKind::InvalidData`]
/// error saying so after reading `limit + 1` bytes, never more.
pub fn read_text_capped(path: &Path, limit: u64) -> io::Result<String> {
    let file = File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("the file is larger than the limit of {} for this kind of file", human_bytes(limit)),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()))
    })
}

/// Symbolic links followed before giving up (as Linux's `ELOOP`).
const MAX_LINKS: usize = 40;

/// The file a write to `path` lands in: `path` itself, or, through any
/// chain of symbolic links, the last link's target (which need not exist).
fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p)?;
                p = if target.is_absolute() { target } else { p.parent().unwrap_or(Path::new("")).join(target) };
            }
            Ok(_) => return Ok(p),
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(p),
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::other(format!("more than {MAX_LINKS} symbolic links to follow")))
}

/// Whether process `pid` is alive; `None` where that cannot be told (no
/// `/proc`).
fn process_alive(pid: u32) -> Option<bool> {
    if !cfg!(target_os = "linux") || !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// Removes `.NAME.tmp<pid>` files beside `target` left by runs that were
/// killed mid-write (their process is gone). Best effort: nothing here can
/// fail the write.
fn remove_stale_temps(dir: &Path, name: &str) {
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else { continue };
        let Ok(pid) = rest.parse::<u32>() else { continue };
        if pid != std::process::id() && process_alive(pid) == Some(false) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Writes `bytes` to `path` atomically: to a new temporary file
/// `.NAME.tmp<pid>` beside the file (created exclusively), then renamed over
/// it, so a reader never sees half a file and a failed write loses nothing
/// that was there.
///
/// A symbolic link is followed: its target is written and the link stays.
/// An existing target that is not a regular file (a FIFO, a device, a
/// folder) is refused. An existing file's permissions are kept. Temporary
/// files of killed runs beside the target are removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let target = resolve_links(path)?;
    let permissions = match std::fs::metadata(&target) {
        Ok(m) if m.is_file() => Some(m.permissions()),
        Ok(m) => {
            let what = if m.is_dir() { "a folder" } else { "not a regular file (a FIFO, socket or device)" };
            let through =
                if target == path { String::new() } else { format!(" (the link's target {})", target.display()) };
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("the output{through} is {what}; refusing to replace it"),
            ));
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(e),
    };
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    remove_stale_temps(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let open = || OpenOptions::new().write(true).create_new(true).open(&tmp);
    let f = match open() {
        // Our own pid: a leftover of an earlier process with the same id
        // (ids are reused), or of a failed write of ours that could not
        // remove it. Nothing else writes it.
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(&tmp)?;
            open()?
        }
        other => other?,
    };
    let result = write_and_close(f, bytes, permissions).and_then(|()| std::fs::rename(&tmp, &target));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `f`, sets its permissions, syncs it, and closes it (by
/// taking it), so the rename that follows moves a complete, closed file.
fn write_and_close(mut f: File, bytes: &[u8], permissions: Option<std::fs::Permissions>) -> io::Result<()> {
    f.write_all(bytes)?;
    if let Some(p) = permissions {
        f.set_permissions(p)?;
    }
    f.sync_all()
}

#[cfg(test)]
mod tests;

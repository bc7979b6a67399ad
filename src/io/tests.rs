use super::*;

/// A scratch folder, removed when the test passes (kept when it fails).
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("recna-io-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

#[test]
fn capped_read_stops_at_the_limit() {
    let d = scratch("cap");
    let p = d.join("f.txt");
    std::fs::write(&p, "0123456789").unwrap();
    assert_eq!(read_text_capped(&p, 10).unwrap(), "0123456789");
    let e = read_text_capped(&p, 9).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidData);
    assert!(e.to_string().contains("9 bytes"), "{e}");
}

#[cfg(target_os = "linux")]
#[test]
fn capped_read_of_an_endless_file_ends() {
    let e = read_text_capped(Path::new("/dev/zero"), 1 << 20).unwrap_err();
    assert!(e.to_string().contains("1 MiB"), "{e}");
}

#[test]
fn human_sizes() {
    assert_eq!(human_bytes(512), "512 bytes");
    assert_eq!(human_bytes(MODEL_LIMIT_BYTES), "64 MiB");
    assert_eq!(human_bytes(DATA_LIMIT_BYTES), "256 MiB");
    assert_eq!(human_bytes(3 << 30), "3 GiB");
    assert_eq!(human_bytes(1536), "1.5 KiB");
}

#[test]
fn atomic_write_replaces_and_leaves_no_temp() {
    let d = scratch("replace");
    let p = d.join("out.txt");
    write_atomic(&p, b"one").unwrap();
    write_atomic(&p, b"two").unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
    let names: Vec<_> = std::fs::read_dir(&*d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.txt")]);
}

#[cfg(unix)]
#[test]
fn atomic_write_through_a_link_writes_its_target() {
    let d = scratch("link");
    let real = d.join("real.txt");
    std::fs::write(&real, "old").unwrap();
    let link = d.join("link.txt");
    std::os::unix::fs::symlink("real.txt", &link).unwrap();
    write_atomic(&link, b"new").unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link stays a link");
    assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
    // A dangling link creates its target.
    let dangling = d.join("dangling.txt");
    std::os::unix::fs::symlink("created.txt", &dangling).unwrap();
    write_atomic(&dangling, b"made").unwrap();
    assert_eq!(std::fs::read_to_string(d.join("created.txt")).unwrap(), "made");
}

#[cfg(unix)]
#[test]
fn atomic_write_keeps_permissions() {
    use std::os::unix::fs::PermissionsExt as _;
    let d = scratch("perm");
    let p = d.join("f.txt");
    std::fs::write(&p, "x").unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
    write_atomic(&p, b"y").unwrap();
    assert_eq!(std::fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o640);
}

#[cfg(target_os = "linux")]
#[test]
fn atomic_write_refuses_devices_and_folders() {
    let e = write_atomic(Path::new("/dev/null"), b"x").unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    let d = scratch("dir");
    let e = write_atomic(&d, b"x").unwrap_err();
    assert!(e.to_string().contains("folder"), "{e}");
}

#[cfg(target_os = "linux")]
#[test]
fn stale_temps_of_dead_processes_are_removed() {
    let d = scratch("stale");
    // A pid above the kernel's maximum (4194304) belongs to no process.
    let stale = d.join(".out.txt.tmp4294967295");
    let mine = d.join(format!(".out.txt.tmp{}", std::process::id()));
    let other = d.join(".other.txt.tmp4294967295");
    for p in [&stale, &mine, &other] {
        std::fs::write(p, "left over").unwrap();
    }
    write_atomic(&d.join("out.txt"), b"fresh").unwrap();
    assert!(!stale.exists(), "a dead run's temp is removed");
    assert!(!mine.exists(), "a temp with our own pid is reused, then renamed");
    assert!(other.exists(), "another file's temp is left alone");
    assert_eq!(std::fs::read_to_string(d.join("out.txt")).unwrap(), "fresh");
}

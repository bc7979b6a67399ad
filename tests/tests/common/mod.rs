//! Helpers for the system tests: the project's binaries and scratch folders.
#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

/// Builds `bin` of `package` (same profile as the tests) and returns its path.
fn build_bin(package: &str, bin: &str) -> PathBuf {
    let release = cfg!(not(debug_assertions));
    let mut cmd = Command::new(env!("CARGO"));
    cmd.current_dir(root()).args(["build", "-q", "-p", package, "--bin", bin]);
    if release {
        cmd.arg("--release");
    }
    let status = cmd.status().expect("cargo runs");
    assert!(status.success(), "building {bin} failed");
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root().join("target"));
    target.join(if release { "release" } else { "debug" }).join(bin)
}

/// The `recna` binary, built once if needed.
pub fn recna_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| build_bin("recna-trainer", "recna"))
}

/// The `recna-viewer` binary, built once if needed.
pub fn viewer_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| build_bin("recna-viewer", "recna-viewer"))
}

/// Runs `recna` with `args` from the workspace root.
pub fn recna(args: &[&str]) -> Output {
    Command::new(recna_bin()).current_dir(root()).args(args).output().expect("recna runs")
}

/// Runs `recna-viewer` with `args` from the workspace root.
pub fn viewer(args: &[&str]) -> Output {
    Command::new(viewer_bin()).current_dir(root()).args(args).output().expect("recna-viewer runs")
}

/// A JSON file a command wrote (a summary, a table, a model), parsed.
pub fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A fresh scratch folder for one test, removed when the test passes (a
/// failed test's folder stays, to look at).
pub fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("recna-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    Scratch(d)
}

/// See [`scratch`].
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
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

/// Asserts that `o` failed cleanly: a non-zero exit, no panic, and a message
/// containing `needle`.
pub fn assert_clean_failure(o: &Output, what: &str, needle: &str) {
    let t = text(o);
    assert!(!o.status.success(), "expected failure for {what}: {t}");
    assert!(!t.contains("panicked"), "panic for {what}: {t}");
    assert!(t.contains(needle), "expected `{needle}` for {what}, got: {t}");
}

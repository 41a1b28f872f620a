//! Helpers shared by the end-to-end CLI tests (each test binary uses a subset).
#![allow(dead_code)]

use std::path::PathBuf;

/// The `diffsweep` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_diffsweep");

/// A fresh temporary directory, removed with everything in it when dropped.
/// `.0` is its path.
pub struct Dir(pub PathBuf, tempfile::TempDir);

impl Dir {
    pub fn new(tag: &str) -> Self {
        let t = tempfile::Builder::new()
            .prefix(&format!("diffsweep-{tag}-"))
            .tempdir()
            .unwrap();
        Dir(t.path().to_path_buf(), t)
    }

    /// Write `text` to `name` inside the directory and return its path.
    pub fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

//! SIGINT and SIGTERM during `diffsweep run` (and `compare`, `sensitivity`):
//! remove the partial files and exit 130 or 143 with one line on stderr
//! saying what was kept.
//!
//! [`install`] starts a thread that waits for the signals (signal-hook's
//! iterator: the signal handler itself only wakes the thread). On a signal
//! that thread takes the [`Cleanup`] lock, removes every path registered
//! there (the checkpoint directory, a temporary trace file), prints the line
//! and ends the process with `_exit`, without waiting for the pipeline: a
//! backend call on a large chunk cannot delay the exit, and nothing can be
//! renamed onto an output path afterwards, because every file creation and
//! rename that the cleanup must know about happens while holding the same
//! lock ([`lock`]). Once the outputs are committed they are recorded as
//! kept, and a late signal only reports them.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, OnceLock};

use anyhow::Result;
use indicatif::ProgressBar;

/// What an interrupt must remove, and what it may keep.
#[derive(Default)]
pub struct Cleanup {
    /// Removed on an interrupt (files, or directories with their contents).
    remove: Vec<PathBuf>,
    /// The outputs being written, as the user gave them.
    outputs: Vec<PathBuf>,
    /// The outputs committed (complete): kept on an interrupt.
    kept: Vec<PathBuf>,
    /// Cleared before the line is printed.
    bar: Option<ProgressBar>,
    /// The command writes separate files one after the other (`compare`,
    /// `sensitivity`): an interrupt removes the one being written only.
    writes_files: bool,
}

impl Cleanup {
    /// Remove `path` (file or directory) if the run is interrupted.
    pub fn remove_on_interrupt(&mut self, path: &Path) {
        self.remove.push(path.to_path_buf());
    }

    /// No longer remove `path` on an interrupt.
    pub fn forget(&mut self, path: &Path) {
        self.remove.retain(|p| p != path);
    }

    /// The outputs of the run being written (named in the interrupt line).
    pub fn set_outputs(&mut self, outputs: Vec<PathBuf>) {
        self.outputs = outputs;
        self.kept.clear();
    }

    /// `path` is complete at its output path: kept on an interrupt.
    pub fn kept(&mut self, path: &Path) {
        self.kept.push(path.to_path_buf());
    }

    /// The command writes separate files, each renamed into place when
    /// finished (the interrupt line says so).
    pub fn set_writes_files(&mut self) {
        self.writes_files = true;
    }

    pub fn set_bar(&mut self, bar: Option<ProgressBar>) {
        self.bar = bar;
    }

    /// The line printed on an interrupt by `signal` (after the cleanup).
    fn line(&self, signal: &str) -> String {
        let list = |ps: &[PathBuf]| {
            ps.iter()
                .map(|p| format!("`{}`", p.display()))
                .collect::<Vec<_>>()
                .join(" and ")
        };
        if self.writes_files {
            format!(
                "diffsweep: interrupted by {signal}; removed the file being written (the files finished before it are complete)"
            )
        } else if !self.kept.is_empty() {
            format!(
                "diffsweep: interrupted by {signal} after the run completed; kept {}",
                list(&self.kept)
            )
        } else if !self.outputs.is_empty() {
            format!(
                "diffsweep: interrupted by {signal}; removed the partial results and their checkpoint, nothing was written to {}",
                list(&self.outputs)
            )
        } else {
            format!("diffsweep: interrupted by {signal} before any output was written")
        }
    }

    /// Remove every registered path (best effort: an interrupt must end).
    fn remove_all(&mut self) {
        for p in self.remove.drain(..) {
            if let Err(e) = remove_path(&p) {
                let _ = writeln!(
                    std::io::stderr(),
                    "diffsweep: could not remove `{}`: {e}",
                    p.display()
                );
            }
        }
    }
}

/// Remove a file, or a directory with its contents (a link itself, not
/// what it points to); nothing there is not an error.
pub fn remove_path(p: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(p),
        Ok(_) => std::fs::remove_file(p),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

static CLEANUP: OnceLock<Mutex<Cleanup>> = OnceLock::new();

/// The cleanup registry, locked. Hold it while creating or renaming a file
/// that an interrupt must remove or may keep, so that the cleanup sees a
/// consistent state.
pub fn lock() -> MutexGuard<'static, Cleanup> {
    CLEANUP
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

/// Catch SIGINT and SIGTERM for the rest of the process (once; later calls
/// do nothing).
pub fn install() -> Result<()> {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    if INSTALLED.get().is_some() {
        return Ok(());
    }
    install_handler()?;
    let _ = INSTALLED.set(());
    Ok(())
}

#[cfg(unix)]
fn install_handler() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("diffsweep-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                let mut c = lock();
                if let Some(bar) = c.bar.take() {
                    bar.finish_and_clear();
                }
                c.remove_all();
                // Not eprintln!: a closed stderr must not stop the exit.
                let _ = writeln!(std::io::stderr(), "{}", c.line(name));
                // The lock stays held: nothing is created or renamed any more.
                signal_hook::low_level::exit(128 + sig);
            }
        })?;
    Ok(())
}

#[cfg(not(unix))]
fn install_handler() -> Result<()> {
    Ok(())
}

//! The output options `compare` and `sensitivity` share: the Markdown
//! report, the JSON document and the plot directory, and the rules they are
//! written by (those of `run`'s outputs, docs/cli.md): an existing file is
//! replaced only with `--force`, and only a regular file; never an input of
//! the command; each file appears whole (written beside its target, then
//! renamed onto it) or not at all.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::output::{interrupt, OutputExists, OutputTarget};

/// Where `compare` and `sensitivity` write their report, JSON and plots
/// (flattened into each command's options).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct OutputArgs {
    /// Write a Markdown report here, with the plots embedded (plots go to
    /// `--plots`, or to `<report stem>_plots/` beside the report).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,

    /// Write the results as JSON here (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,

    /// Write the plots (PNG and SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,

    /// Replace an existing report or JSON file, and plot files in a plot
    /// directory that already holds files.
    #[arg(long)]
    pub force: bool,
}

impl OutputArgs {
    /// The directory the plots go to: `--plots`, else the report's default
    /// ([`crate::compare::render::default_plot_dir`]); None without either.
    pub fn plot_dir(&self) -> Option<PathBuf> {
        match (&self.plots, &self.report) {
            (Some(d), _) => Some(d.clone()),
            (None, Some(r)) => Some(super::render::default_plot_dir(r)),
            (None, None) => None,
        }
    }

    /// Refuse, before anything is read or written, an output that may not be
    /// written as asked (exit 2): a report or JSON file that exists (without
    /// `--force`) or is not a regular file, one that is one of `inputs`, the
    /// report and the JSON naming the same file, or a plot directory that
    /// already holds files (without `--force`).
    pub fn check_writable(&self, inputs: &[PathBuf]) -> anyhow::Result<()> {
        let mut targets: Vec<OutputTarget> = Vec::new();
        for path in [&self.report, &self.json].into_iter().flatten() {
            if path.as_os_str() == "-" {
                continue;
            }
            let t = OutputTarget::resolve(path)?;
            t.check_not_input(inputs)?;
            t.check_replaceable(self.force)?;
            if let Some(other) = targets.iter().find(|o| o.same_file(&t)) {
                return Err(crate::output::target::refused(format!(
                    "`{}` and `{}` are the same file; give the report and the JSON different paths",
                    other.given.display(),
                    t.given.display()
                )));
            }
            targets.push(t);
        }
        match self.plot_dir() {
            Some(dir) if !self.force && holds_files(&dir) => Err(OutputExists(dir).into()),
            _ => Ok(()),
        }
    }

    /// Write `json` (a newline is added) to `--json`, if given.
    pub fn write_json(&self, json: String) -> anyhow::Result<()> {
        match &self.json {
            Some(path) => write_text(path, &(json + "\n"), "JSON"),
            None => Ok(()),
        }
    }
}

/// Whether `dir` is a directory with at least one entry.
fn holds_files(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some())
}

/// From here on SIGINT and SIGTERM remove the file being written and exit
/// 130 or 143 (the files finished before it stay).
pub fn catch_interrupts() -> anyhow::Result<()> {
    interrupt::install()?;
    interrupt::lock().set_writes_files();
    Ok(())
}

/// Write `text` to `path`, or to standard output for `-`; `what` names it in
/// the error. The file appears whole or not at all ([`write_via_temp`]; its
/// replacement was allowed by [`OutputArgs::check_writable`]).
pub fn write_text(path: &Path, text: &str, what: &str) -> anyhow::Result<()> {
    if path.as_os_str() == "-" {
        return crate::cli::print_stdout(text);
    }
    let context = || format!("writing {what} to {}", path.display());
    write_via_temp(path, |tmp| Ok(std::fs::write(tmp, text)?)).with_context(context)
}

/// Write the file `path` by `write`, which writes the file at the path it
/// is given: a hidden temporary beside `path` with the same extension (so a
/// plotting backend picks the same format), removed if the command is
/// interrupted, and renamed onto `path` when `write` succeeds.
pub fn write_via_temp(
    path: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let target = OutputTarget::resolve(path)?;
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = {
        let mut c = interrupt::lock();
        let prefix = target.hidden_name(".").to_string_lossy().into_owned();
        let tmp =
            crate::output::target::temp_file_in(target.dir(), &prefix, &format!(".partial{ext}"))?;
        c.remove_on_interrupt(tmp.path());
        tmp
    };
    let tmp_path = tmp.path().to_path_buf();
    let written = write(&tmp_path);
    let mut c = interrupt::lock();
    c.forget(&tmp_path);
    written?;
    tmp.persist(&target.path).map_err(|e| e.error)?;
    Ok(())
}

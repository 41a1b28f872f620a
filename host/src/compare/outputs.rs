//! The output options `compare` and `sensitivity` share: the Markdown
//! report, the JSON document and the plot directory.

use std::path::{Path, PathBuf};

use anyhow::Context;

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

    /// Write `json` (a newline is added) to `--json`, if given.
    pub fn write_json(&self, json: String) -> anyhow::Result<()> {
        match &self.json {
            Some(path) => write_text(path, &(json + "\n"), "JSON"),
            None => Ok(()),
        }
    }
}

/// Write `text` to `path`, or to standard output for `-`; `what` names it in
/// the error.
pub fn write_text(path: &Path, text: &str, what: &str) -> anyhow::Result<()> {
    if path.as_os_str() == "-" {
        return crate::cli::print_stdout(text);
    }
    std::fs::write(path, text).with_context(|| format!("writing {what} to {}", path.display()))
}

//! Where an output file goes, and whether it may go there.
//!
//! An output path is resolved once, before anything is simulated: a symbolic
//! link at the path is followed (the file it points to is what gets
//! replaced; the link stays), otherwise the directory is made canonical and
//! the file name kept. The checks that follow compare these resolved paths
//! and, for files that exist, their device and inode numbers, so the same
//! file spelled two ways (`out.parquet`, `./out.parquet`, a link, a hard
//! link) is recognised:
//!
//! - only a regular file is ever replaced (never a FIFO, device node,
//!   socket or directory), and only with `--force`;
//! - never a file the run reads (the sweep file, a vehicle file, a
//!   drive-cycle CSV);
//! - the results and the traces must be different files.

use std::ffi::OsStr;
use std::fs::{self, FileType};
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use anyhow::Result;

/// The output path exists and `--force` was not given (exit 2).
#[derive(Debug)]
pub struct OutputExists(pub PathBuf);

impl std::fmt::Display for OutputExists {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` already exists; pass --force to overwrite it (it was left untouched)",
            self.0.display()
        )
    }
}

impl std::error::Error for OutputExists {}

crate::message_error!(
    /// An output that may not be written as asked: not a regular file, an
    /// input of the run, the other output, a checkpoint that is in the way or
    /// does not match (exit 2; nothing was written).
    OutputRefused
);

pub(crate) fn refused(msg: impl Into<String>) -> anyhow::Error {
    OutputRefused(msg.into()).into()
}

/// Device and inode: the identity of an existing file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileId {
    dev: u64,
    ino: u64,
}

impl FileId {
    #[cfg(unix)]
    fn of(md: &fs::Metadata) -> Option<Self> {
        use std::os::unix::fs::MetadataExt;
        Some(FileId {
            dev: md.dev(),
            ino: md.ino(),
        })
    }

    #[cfg(not(unix))]
    fn of(_md: &fs::Metadata) -> Option<Self> {
        None
    }

    /// The identity of the file at `path` (links followed), if it exists.
    pub fn of_path(path: &Path) -> Option<Self> {
        fs::metadata(path).ok().and_then(|m| Self::of(&m))
    }
}

/// A finished file's identity and content stamp (device, inode, length,
/// modification time): a rename keeps it, so a checkpoint recognises the
/// traces file it renamed into place before the run was killed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileStamp {
    dev: u64,
    ino: u64,
    len: u64,
    mtime_s: i64,
    mtime_ns: i64,
}

impl FileStamp {
    #[cfg(unix)]
    pub fn of(md: &fs::Metadata) -> Option<Self> {
        use std::os::unix::fs::MetadataExt;
        Some(FileStamp {
            dev: md.dev(),
            ino: md.ino(),
            len: md.len(),
            mtime_s: md.mtime(),
            mtime_ns: md.mtime_nsec(),
        })
    }

    #[cfg(not(unix))]
    pub fn of(_md: &fs::Metadata) -> Option<Self> {
        None
    }
}

/// A temporary file in `dir` named `prefix…suffix`, with the default
/// permissions of a new file (0666 less the umask; tempfile's own default is
/// 0600), to be renamed onto an output.
pub fn temp_file_in(
    dir: &Path,
    prefix: &str,
    suffix: &str,
) -> std::io::Result<tempfile::NamedTempFile> {
    let mut b = tempfile::Builder::new();
    b.prefix(prefix).suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir)
}

/// A resolved output path.
#[derive(Clone, Debug)]
pub struct OutputTarget {
    /// The path as the user gave it (every message names this one).
    pub given: PathBuf,
    /// Where the file is written: the canonical directory and the file
    /// name, or the canonical target of a symbolic link at `given`.
    pub path: PathBuf,
    /// `given` is a symbolic link (to `path`).
    pub via_link: bool,
    /// What exists at `path` now (None: nothing).
    existing: Option<(FileType, Option<FileId>)>,
}

impl OutputTarget {
    /// Resolve `given` (nothing is created). Errors (exit 2) when its
    /// directory does not exist, or it is a dangling link or names no file.
    pub fn resolve(given: &Path) -> Result<Self> {
        let show = given.display();
        let (path, via_link) = match fs::symlink_metadata(given) {
            Ok(m) if m.file_type().is_symlink() => {
                let real = fs::canonicalize(given).map_err(|e| {
                    refused(format!(
                        "`{show}` is a symbolic link whose target cannot be resolved ({e}); remove the link or choose another output path"
                    ))
                })?;
                (real, true)
            }
            Ok(_) => (Self::in_canonical_dir(given)?, false),
            Err(e) if e.kind() == ErrorKind::NotFound => (Self::in_canonical_dir(given)?, false),
            Err(e) => return Err(refused(format!("cannot examine `{show}`: {e}"))),
        };
        Ok(OutputTarget {
            given: given.to_path_buf(),
            existing: existing_at(&path),
            path,
            via_link,
        })
    }

    /// The canonical directory of `given` joined with its file name.
    fn in_canonical_dir(given: &Path) -> Result<PathBuf> {
        let show = given.display();
        let name = match given.file_name() {
            Some(n) if !given.as_os_str().to_string_lossy().ends_with('/') => n,
            _ => {
                return Err(refused(format!(
                    "`{show}` does not name a file; give the path of the file to write"
                )))
            }
        };
        let parent = match given.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let dir = fs::canonicalize(parent).map_err(|e| {
            refused(format!(
                "cannot write `{show}`: its directory `{}` cannot be used ({e})",
                parent.display()
            ))
        })?;
        if !dir.is_dir() {
            return Err(refused(format!(
                "cannot write `{show}`: `{}` is not a directory",
                parent.display()
            )));
        }
        Ok(dir.join(name))
    }

    /// The directory the file is written in (canonical).
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("/"))
    }

    /// The file name at [`Self::path`].
    pub fn file_name(&self) -> &OsStr {
        self.path.file_name().unwrap_or(OsStr::new("output"))
    }

    /// `.NAME` + `suffix`, NAME the output's file name: the hidden files
    /// beside it (checkpoint directory, temporary files) are named so.
    pub fn hidden_name(&self, suffix: &str) -> std::ffi::OsString {
        let mut name = std::ffi::OsString::from(".");
        name.push(self.file_name());
        name.push(suffix);
        name
    }

    /// Something exists at the path now.
    pub fn exists(&self) -> bool {
        self.existing.is_some()
    }

    /// The stamp of the regular file at the path now, if there is one.
    pub fn stamp(&self) -> Option<FileStamp> {
        fs::metadata(&self.path)
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| FileStamp::of(&m))
    }

    /// The path holds one of the files `own` stamps (a traces file the
    /// run's checkpoint renamed into place), which its resume may replace.
    pub fn is_one_of(&self, own: &[FileStamp]) -> bool {
        self.stamp().is_some_and(|s| own.contains(&s))
    }

    /// What is at the path, re-read from the file system (for the last
    /// check just before the finished file is renamed onto it).
    pub fn refresh(&self) -> Self {
        OutputTarget {
            existing: existing_at(&self.path),
            ..self.clone()
        }
    }

    /// Files `.NAME.*.partial` beside the output: temporary files of runs
    /// killed while writing it (by an older diffsweep, or while the traces
    /// were being assembled).
    pub fn stale_partials(&self) -> Vec<PathBuf> {
        let prefix = self.hidden_name(".").to_string_lossy().into_owned();
        let Ok(entries) = fs::read_dir(self.dir()) else {
            return Vec::new();
        };
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(&prefix) && n.ends_with(".partial")
            })
            .map(|e| e.path())
            .collect();
        found.sort();
        found
    }

    /// Refuse anything but a regular file, and an existing one without
    /// `force`.
    pub fn check_replaceable(&self, force: bool) -> Result<()> {
        let Some((kind, _)) = self.existing else {
            return Ok(());
        };
        if !kind.is_file() {
            let link = if self.via_link {
                format!(" (a symbolic link to `{}`)", self.path.display())
            } else {
                String::new()
            };
            return Err(refused(format!(
                "`{}`{link} is {}, not a regular file; diffsweep only ever replaces regular files, even with --force",
                self.given.display(),
                describe(kind)
            )));
        }
        if !force {
            return Err(OutputExists(self.given.clone()).into());
        }
        Ok(())
    }

    /// Refuse a path that is one of the run's input files.
    pub fn check_not_input(&self, inputs: &[PathBuf]) -> Result<()> {
        let Some((_, Some(id))) = self.existing else {
            return Ok(());
        };
        for input in inputs {
            if FileId::of_path(input) == Some(id) {
                let what = if input == &self.given {
                    String::new()
                } else {
                    format!(" (`{}`)", input.display())
                };
                return Err(refused(format!(
                    "`{}` is an input of this run{what}; choose another output path (it was left untouched)",
                    self.given.display(),
                )));
            }
        }
        Ok(())
    }

    /// Both name the same file (however spelled; also before it exists).
    pub fn same_file(&self, other: &OutputTarget) -> bool {
        if self.path == other.path {
            return true;
        }
        match (self.existing, other.existing) {
            (Some((_, Some(a))), Some((_, Some(b)))) => a == b,
            _ => false,
        }
    }
}

/// What exists at `path` (links followed): its type and identity.
fn existing_at(path: &Path) -> Option<(FileType, Option<FileId>)> {
    fs::metadata(path)
        .ok()
        .map(|m| (m.file_type(), FileId::of(&m)))
}

/// "a FIFO (named pipe)", "a directory", ...
fn describe(kind: FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// The resolved outputs of a run: results, and traces if asked for.
#[derive(Clone, Debug)]
pub struct Targets {
    pub results: OutputTarget,
    pub traces: Option<OutputTarget>,
}

/// Resolve and check both outputs of a run before anything is simulated:
/// each must be replaceable (a regular file, and only with `force`), none
/// may be an input, and results and traces must be different files. On a
/// `resume`, a traces file that the checkpoint renamed into place before
/// the run was killed is the run's own and may be replaced.
pub fn check_targets(
    out: &Path,
    trace_out: Option<&Path>,
    force: bool,
    resume: bool,
    inputs: &[PathBuf],
) -> Result<Targets> {
    let results = OutputTarget::resolve(out)?;
    let traces = trace_out.map(OutputTarget::resolve).transpose()?;
    if let Some(t) = &traces {
        if t.same_file(&results) {
            return Err(refused(format!(
                "--trace-out `{}` and --out `{}` are the same file; the traces need a file of their own",
                t.given.display(),
                results.given.display()
            )));
        }
    }
    results.check_not_input(inputs)?;
    results.check_replaceable(force)?;
    if let Some(t) = &traces {
        t.check_not_input(inputs)?;
        let own = resume && t.is_one_of(&super::checkpoint::own_traces(&results));
        t.check_replaceable(force || own)?;
    }
    Ok(Targets { results, traces })
}

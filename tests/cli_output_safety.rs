//! Output safety of `diffsweep run`, end to end against the binary:
//! `--force` replaces only regular files (never a FIFO, device node, socket
//! or directory) and never an input of the run; results and traces must be
//! different files however they are spelled (checked before anything is
//! simulated); symbolic links are followed; output files get the default
//! permissions (umask); errors name the user's path. Linux (root for the
//! device node).

#![cfg(unix)]

use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{diffsweep_in, names, stderr, Dir, BIN};

const SWEEP: &str = concat!(
    "seed = 3\nsamples = 4\n",
    sweep_part!(launch "0.05"),
    "[layouts]\n",
    sweep_part!(awd),
    sweep_part!(vary_mass),
);

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    diffsweep_in(dir, &[args, &["--backend", "cpu", "--quiet"]].concat())
}

/// `run s.toml --out OUT --trace 0 --trace-out TRACE_OUT`, with `--force`
/// if `force`.
fn traced_run<'a>(out: &'a str, trace_out: &'a str, force: bool) -> Vec<&'a str> {
    let mut args = vec![
        "run",
        "s.toml",
        "--out",
        out,
        "--trace",
        "0",
        "--trace-out",
        trace_out,
    ];
    if force {
        args.push("--force");
    }
    args
}

fn assert_refused(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    assert_eq!(err.lines().count(), 1, "one error line: {err}");
}

fn is_parquet(p: &Path) -> bool {
    let b = std::fs::read(p).unwrap();
    b.len() > 8 && &b[..4] == b"PAR1" && &b[b.len() - 4..] == b"PAR1"
}

fn sh(cmd: &str) {
    let st = Command::new("sh").args(["-c", cmd]).status().unwrap();
    assert!(st.success(), "{cmd}");
}

/// Whether a file type is of a kind.
type IsKind = fn(&std::fs::FileType) -> bool;

/// A FIFO, a character device like /dev/null (made in the temp dir), a
/// directory and a socket at the output path: refused with and without
/// --force, as results and as traces, and left as they were.
#[test]
fn only_regular_files_are_ever_replaced() {
    let d = Dir::new("nodes");
    d.file("s.toml", SWEEP);
    let fifo = d.0.join("fifo");
    sh(&format!("mkfifo '{}'", fifo.display()));
    let null = d.0.join("null");
    sh(&format!("mknod '{}' c 1 3", null.display()));
    let dir = d.0.join("adir");
    std::fs::create_dir(&dir).unwrap();
    let sock = d.0.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let before = names(&d.0);
    let cases: [(&PathBuf, &str, IsKind); 4] = [
        (&fifo, "a FIFO", |t| t.is_fifo()),
        (&null, "a character device", |t| t.is_char_device()),
        (&dir, "a directory", |t| t.is_dir()),
        (&sock, "a socket", |t| t.is_socket()),
    ];
    for (path, what, still) in cases {
        for force in [false, true] {
            let mut args = vec!["run", "s.toml", "--out", s(path)];
            if force {
                args.push("--force");
            }
            let o = run_in(&d.0, &args);
            assert_refused(&o, what);
            assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
            // As the trace output too.
            let args = traced_run("r.parquet", s(path), force);
            assert_refused(&run_in(&d.0, &args), what);
            let t = std::fs::symlink_metadata(path).unwrap().file_type();
            assert!(still(&t), "{} was replaced", path.display());
        }
    }
    // A link to the FIFO is followed, and refused the same way.
    std::os::unix::fs::symlink(&fifo, d.0.join("to_fifo")).unwrap();
    let o = run_in(&d.0, &["run", "s.toml", "--out", "to_fifo", "--force"]);
    assert_refused(&o, "a FIFO");
    let mut after = names(&d.0);
    after.retain(|n| n != "to_fifo");
    assert_eq!(after, before, "nothing was created");
}

fn vehicle_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("reference/presets/suv.toml")).unwrap()
}

/// The sweep file, the vehicle file and the drive-cycle CSV it names are
/// never written over, however spelled, with or without --force.
#[test]
fn inputs_of_the_run_are_never_outputs() {
    let d = Dir::new("inputs");
    d.file("v.toml", &vehicle_text());
    d.file("c.csv", "time_s,speed_mps\n0,0\n0.05,1.0\n");
    let sweep = r#"seed = 1
samples = 2
vehicle = "v.toml"
[maneuver]
kind = "drive_cycle"
cycle = "c.csv"
[vary]
"vehicle.mass_kg" = { uniform = [1900.0, 2100.0] }
"#;
    d.file("s.toml", sweep);
    std::os::unix::fs::symlink("v.toml", d.0.join("link_v")).unwrap();
    std::fs::hard_link(d.0.join("c.csv"), d.0.join("hard_c")).unwrap();
    let originals: Vec<(String, Vec<u8>)> = ["s.toml", "v.toml", "c.csv"]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(d.0.join(n)).unwrap()))
        .collect();
    for out in ["s.toml", "./s.toml", "v.toml", "link_v", "c.csv", "hard_c"] {
        for force in [false, true] {
            let mut args = vec!["run", "s.toml", "--out", out];
            if force {
                args.push("--force");
            }
            assert_refused(&run_in(&d.0, &args), "an input of this run");
            let args = traced_run("r.parquet", out, force);
            assert_refused(&run_in(&d.0, &args), "an input of this run");
        }
    }
    // The sweep file given by another path, the output by its own.
    let sub = d.0.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let o = run_in(&sub, &["run", "../s.toml", "--out", "../s.toml", "--force"]);
    assert_refused(&o, "an input of this run");
    for (n, bytes) in &originals {
        assert_eq!(&std::fs::read(d.0.join(n)).unwrap(), bytes, "{n} changed");
    }
    assert!(!d.0.join("r.parquet").exists());
    // The same sweep runs fine to a real output.
    let o = run_in(&d.0, &["run", "s.toml", "--out", "r.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Results and traces the same file spelled two ways (relative and `./`,
/// absolute, a symbolic link, a hard link): refused before simulating, with
/// and without --force, whether or not the file exists.
#[test]
fn results_and_traces_must_be_different_files() {
    let d = Dir::new("spellings");
    // A sweep long enough that simulating it would be noticed.
    d.file("s.toml", &SWEEP.replace("samples = 4", "samples = 400000"));
    let abs = d.0.join("out.parquet");
    let abs = abs.to_str().unwrap();
    let pairs = [
        ("out.parquet", "./out.parquet"),
        ("out.parquet", abs),
        ("./out.parquet", "link"),
        ("hard", "out.parquet"),
        ("sub/../out.parquet", "out.parquet"),
    ];
    std::fs::create_dir(d.0.join("sub")).unwrap();
    for exists in [false, true] {
        if exists {
            std::fs::write(d.0.join("out.parquet"), "precious").unwrap();
            std::os::unix::fs::symlink("out.parquet", d.0.join("link")).unwrap();
            std::fs::hard_link(d.0.join("out.parquet"), d.0.join("hard")).unwrap();
        }
        for (out, trace) in pairs {
            if !exists && (trace == "link" || out == "hard") {
                continue;
            }
            for force in [false, true] {
                let args = traced_run(out, trace, force);
                let t0 = std::time::Instant::now();
                let o = run_in(&d.0, &args);
                assert_refused(&o, "are the same file");
                assert!(
                    t0.elapsed().as_secs_f64() < 5.0,
                    "refused only after {:?}",
                    t0.elapsed()
                );
                let present = names(&d.0);
                if exists {
                    assert_eq!(
                        std::fs::read_to_string(d.0.join("out.parquet")).unwrap(),
                        "precious"
                    );
                    assert_eq!(present, ["hard", "link", "out.parquet", "s.toml", "sub"]);
                } else {
                    assert_eq!(present, ["s.toml", "sub"]);
                }
            }
        }
    }
}

/// A symbolic link at the output path is followed: the file it points to
/// is replaced (with --force) and the link stays; a dangling link is refused.
#[test]
fn symbolic_links_are_followed() {
    let d = Dir::new("links");
    d.file("s.toml", SWEEP);
    std::fs::create_dir(d.0.join("real")).unwrap();
    d.file("real/r.parquet", "old");
    std::os::unix::fs::symlink("real/r.parquet", d.0.join("r.parquet")).unwrap();
    let o = run_in(&d.0, &["run", "s.toml", "--out", "r.parquet"]);
    assert_refused(&o, "already exists");
    let o = run_in(&d.0, &["run", "s.toml", "--out", "r.parquet", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let link = std::fs::symlink_metadata(d.0.join("r.parquet")).unwrap();
    assert!(link.file_type().is_symlink(), "the link stays a link");
    assert!(is_parquet(&d.0.join("real/r.parquet")));
    assert_eq!(names(&d.0.join("real")), ["r.parquet"]);
    std::os::unix::fs::symlink("missing/x.parquet", d.0.join("dangling")).unwrap();
    let o = run_in(&d.0, &["run", "s.toml", "--out", "dangling", "--force"]);
    assert_refused(&o, "symbolic link");
}

/// Run `cmd` with `sh -c` in `dir` and assert that it succeeds.
fn sh_succeeds(dir: &Path, cmd: &str) {
    let o = Command::new("sh")
        .current_dir(dir)
        .args(["-c", cmd])
        .output()
        .unwrap();
    assert!(o.status.success(), "{cmd}: {}", stderr(&o));
}

/// Output files get 0666 less the umask (as any new file would), not the
/// 0600 of a temporary file.
#[test]
fn output_permissions_follow_the_umask() {
    let d = Dir::new("umask");
    d.file("s.toml", SWEEP);
    for (umask, mode) in [("022", 0o644), ("077", 0o600), ("002", 0o664)] {
        sh_succeeds(
            &d.0,
            &format!("umask {umask}; exec '{BIN}' run s.toml --out r{umask}.parquet --trace 0 --trace-out t{umask}.parquet --backend cpu --quiet"),
        );
        // compare's report and plots follow the same rule.
        sh_succeeds(
            &d.0,
            &format!("umask {umask}; exec '{BIN}' compare r{umask}.parquet --quiet --resamples 200 --report c{umask}.md --plots p{umask}"),
        );
        let plot = std::fs::read_dir(d.0.join(format!("p{umask}")))
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path();
        let plot = plot
            .strip_prefix(&d.0)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        for f in [
            format!("r{umask}.parquet"),
            format!("t{umask}.parquet"),
            format!("c{umask}.md"),
            plot,
        ] {
            let m = std::fs::metadata(d.0.join(&f)).unwrap();
            assert_eq!(
                m.permissions().mode() & 0o777,
                mode,
                "{f} under umask {umask}: {:o}",
                m.mode()
            );
        }
    }
}

/// The run failed, and its error names `path` as given and no temporary file.
fn assert_fails_naming(o: &Output, path: &str) {
    let err = stderr(o);
    assert_ne!(o.status.code(), Some(0), "{err}");
    assert!(err.contains(&format!("`{path}`")), "{err}");
    assert!(
        !err.contains(".partial") && !err.contains(".tmp"),
        "a temporary name in: {err}"
    );
}

/// Errors about an output name the path as the user gave it, never a
/// temporary or checkpoint file; nothing is left behind.
#[test]
fn output_errors_name_the_users_path() {
    let d = Dir::new("errors");
    d.file("s.toml", SWEEP);
    let o = run_in(&d.0, &["run", "s.toml", "--out", "nodir/r.parquet"]);
    assert_refused(&o, "`nodir/r.parquet`");
    let o = run_in(&d.0, &["run", "s.toml", "--out", "s.toml/r.parquet"]);
    assert_refused(&o, "`s.toml/r.parquet`");
    // /proc accepts no new files: the run fails when it creates its files.
    let o = run_in(
        &d.0,
        &["run", "s.toml", "--out", "/proc/diffsweep-r.parquet"],
    );
    assert_fails_naming(&o, "/proc/diffsweep-r.parquet");
    // The same for the traces.
    let args = traced_run("r.parquet", "/proc/diffsweep-t.parquet", false);
    assert_fails_naming(&run_in(&d.0, &args), "/proc/diffsweep-t.parquet");
    assert_eq!(names(&d.0), ["s.toml"]);
}

/// A `.NAME.*.partial` file beside an output (left by a run killed while
/// writing it, e.g. by an older diffsweep) is reported, not ignored.
#[test]
fn stale_partial_files_are_reported() {
    let d = Dir::new("stale");
    d.file("s.toml", SWEEP);
    d.file(".r.parquet.x1Y2z3.partial", "half a file");
    let o = diffsweep_in(
        &d.0,
        &["run", "s.toml", "--out", "r.parquet", "--backend", "cpu"],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(".r.parquet.x1Y2z3.partial` is the partial file of an interrupted run"),
        "{err}"
    );
    assert!(is_parquet(&d.0.join("r.parquet")));
}

/// `compare`'s report, JSON and plots follow the same rules as `run`'s
/// outputs: an existing file is kept without `--force` (exit 2, nothing
/// written, checked before the results are read), only a regular file is
/// replaced, an input is never an output, the report and the JSON are
/// different files, and a plot directory that holds files needs `--force`.
#[test]
fn compare_outputs_are_never_overwritten_without_force() {
    let d = dir_with_results("compare_outputs");
    let compare = |extra: &[&str]| {
        let args = [
            &["compare", "r.parquet", "--quiet", "--resamples", "200"],
            extra,
        ]
        .concat();
        diffsweep_in(&d.0, &args)
    };
    d.file("old.md", "mine\n");
    d.file("old.json", "mine\n");
    for (flag, path) in [("--report", "old.md"), ("--json", "old.json")] {
        let o = compare(&[flag, path]);
        assert_refused(&o, &format!("`{path}` already exists; pass --force"));
        assert_eq!(std::fs::read_to_string(d.0.join(path)).unwrap(), "mine\n");
    }
    assert!(!d.0.join("old_plots").exists(), "nothing was drawn");
    // The results file itself, however spelled, is never an output.
    for spelled in ["r.parquet", "./r.parquet"] {
        let o = compare(&["--json", spelled, "--force"]);
        assert_refused(&o, "is an input of this run");
        assert!(is_parquet(&d.0.join("r.parquet")));
    }
    let o = compare(&["--report", "same", "--json", "./same", "--plots", "p"]);
    assert_refused(&o, "are the same file");
    // Also when the two are hard links of one file.
    d.file("a.md", "mine\n");
    std::fs::hard_link(d.0.join("a.md"), d.0.join("b.json")).unwrap();
    let o = compare(&[
        "--report", "a.md", "--json", "b.json", "--plots", "p", "--force",
    ]);
    assert_refused(&o, "are the same file");
    assert_eq!(std::fs::read_to_string(d.0.join("a.md")).unwrap(), "mine\n");
    std::fs::create_dir(d.0.join("adir")).unwrap();
    assert_refused(
        &compare(&["--json", "adir", "--force"]),
        "not a regular file",
    );
    // A plot directory that already holds files.
    std::fs::create_dir(d.0.join("plots")).unwrap();
    d.file("plots/keep.txt", "mine\n");
    assert_refused(&compare(&["--plots", "plots"]), "`plots` already exists");
    let before = names(&d.0);
    let o = compare(&[
        "--report", "old.md", "--json", "old.json", "--plots", "plots", "--force",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::read_to_string(d.0.join("old.md"))
        .unwrap()
        .starts_with('#'));
    assert!(std::fs::read_to_string(d.0.join("old.json"))
        .unwrap()
        .starts_with('{'));
    assert!(std::fs::read_dir(d.0.join("plots")).unwrap().count() > 1);
    assert_eq!(
        names(&d.0),
        before,
        "no temporary file is left beside the outputs"
    );
}

/// A test directory holding the sweep `s.toml` and its results `r.parquet`.
fn dir_with_results(tag: &str) -> Dir {
    let d = Dir::new(tag);
    d.file("s.toml", SWEEP);
    let o = run_in(&d.0, &["run", "s.toml", "--out", "r.parquet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    d
}

/// Whether `p` is a whole plot file: a PNG up to its IEND chunk, an SVG up
/// to its closing tag.
fn is_whole_plot(p: &Path) -> bool {
    let b = std::fs::read(p).unwrap();
    match p.extension().and_then(|e| e.to_str()) {
        Some("png") => b.starts_with(b"\x89PNG") && b.ends_with(b"IEND\xae\x42\x60\x82"),
        Some("svg") => String::from_utf8_lossy(&b).trim_end().ends_with("</svg>"),
        _ => false,
    }
}

/// SIGINT while `compare` draws its plots (at several moments): exit 130,
/// one line saying the file being written was removed, no temporary file
/// left anywhere, and every plot file that is there is whole.
#[test]
fn an_interrupted_compare_leaves_only_whole_files() {
    let d = dir_with_results("compare_interrupt");
    let plots = d.0.join("p");
    let mut interrupted = 0;
    for wanted in [1, 4, 9] {
        let _ = std::fs::remove_dir_all(&plots);
        let mut child = Command::new(BIN)
            .current_dir(&d.0)
            .args(["compare", "r.parquet", "--quiet", "--report", "rep.md"])
            .args(["--plots", "p", "--resamples", "200"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        let count = || std::fs::read_dir(&plots).map_or(0, |e| e.count());
        while count() < wanted && child.try_wait().unwrap().is_none() {
            assert!(t0.elapsed().as_secs() < 60, "compare hung");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let st = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let o = child.wait_with_output().unwrap();
        if o.status.code() == Some(130) {
            interrupted += 1;
            assert!(
                stderr(&o).contains("removed the file being written"),
                "{}",
                stderr(&o)
            );
            assert!(!d.0.join("rep.md").exists(), "the report comes last");
        } else {
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            std::fs::remove_file(d.0.join("rep.md")).unwrap();
        }
        for e in std::fs::read_dir(&plots).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            assert!(!name.starts_with('.'), "temporary file {name} left");
            assert!(is_whole_plot(&p), "{} is not a whole plot", p.display());
        }
        assert_eq!(names(&d.0), ["p", "r.parquet", "s.toml"], "after {wanted}");
    }
    assert!(
        interrupted >= 2,
        "only {interrupted} of 3 interrupts came before the end"
    );
}

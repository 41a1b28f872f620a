//! Interrupted runs, end to end against the binary: SIGINT and SIGTERM
//! remove every partial file and exit 130 / 143; SIGKILL leaves a checkpoint
//! that `--resume` continues to exactly the rows (and traces) of an
//! uninterrupted run; a resume against another sweep, seed, sample count,
//! id range, trace options or checkpoint interval is refused; a stale
//! checkpoint is reported; two runs on one output cannot interleave. Linux.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{diffsweep_in, names, parquet_rows, stderr, Dir, BIN};

/// 1200 variants of a 0.2 s launch (about a second on two cores).
const SWEEP: &str = concat!(
    "seed = 3\nsamples = 600\nsampler = \"lhs\"\n",
    sweep_part!(launch "0.2"),
    "[layouts]\n",
    sweep_part!(awd),
    sweep_part!(rwd),
    sweep_part!(vary_mass),
);

const CKPT: &str = ".r.parquet.diffsweep-checkpoint";

/// The run's arguments: results, traces of a few variants, 50 ids per part.
fn args(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "run",
        "s.toml",
        "--out",
        "r.parquet",
        "--trace",
        "3,100-104,1150",
        "--trace-out",
        "t.parquet",
        "--trace-every",
        "5",
        "--checkpoint-rows",
        "50",
        "--backend",
        "cpu",
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn without_checkpoint_rows(mut v: Vec<String>) -> Vec<String> {
    let i = v.iter().position(|a| a == "--checkpoint-rows").unwrap();
    v.drain(i..i + 2);
    v
}

fn spawn(dir: &Path, args: &[String]) -> Child {
    Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

/// Completed results parts in the checkpoint.
fn parts_done(dir: &Path) -> usize {
    std::fs::read_dir(dir.join(CKPT)).map_or(0, |es| {
        es.filter_map(|e| e.ok())
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with("results-") && n.ends_with(".parquet")
            })
            .count()
    })
}

fn in_checkpoint(dir: &Path, prefix: &str) -> bool {
    std::fs::read_dir(dir.join(CKPT)).is_ok_and(|es| {
        es.filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
    })
}

/// Poll until `cond` holds; false if the child ended first.
fn wait_for(child: &mut Child, cond: impl Fn() -> bool, poll: Duration) -> bool {
    let t0 = Instant::now();
    loop {
        if cond() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the run hung");
        std::thread::sleep(poll);
    }
}

/// The uninterrupted run's results and traces, read back.
struct Reference {
    results: Vec<Vec<String>>,
    traces: Vec<Vec<String>>,
    wall: Duration,
}

fn reference() -> Reference {
    let d = Dir::new("resume-ref");
    d.file("s.toml", SWEEP);
    let t0 = Instant::now();
    let o = diffsweep_in(&d.0, &args(&[]));
    let wall = t0.elapsed();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(names(&d.0), ["r.parquet", "s.toml", "t.parquet"]);
    let r = Reference {
        results: parquet_rows(&d.0.join("r.parquet")),
        traces: parquet_rows(&d.0.join("t.parquet")),
        wall,
    };
    assert_eq!(r.results.len(), 1200);
    // 0.2 s at 1 ms = 200 steps; rows at 0, 5, ..., 195 and the last: 41 per variant.
    assert_eq!(r.traces.len(), 7 * 41);
    r
}

fn assert_same_as(dir: &Path, r: &Reference, what: &str) {
    assert!(
        parquet_rows(&dir.join("r.parquet")) == r.results,
        "{what}: the results differ from an uninterrupted run"
    );
    assert!(
        parquet_rows(&dir.join("t.parquet")) == r.traces,
        "{what}: the traces differ from an uninterrupted run"
    );
}

/// A small xorshift generator: the kill points are reproducible from the
/// printed seed (DIFFSWEEP_TEST_SEED overrides it).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// SIGKILL at 10 random moments of a multi-part run (startup, mid-run,
/// assembly; within the first 60 % of an uninterrupted run's time, as a
/// later run may be faster), then `--resume`: the results and the traces are row for row
/// those of an uninterrupted run, every time, and nothing is left over.
#[test]
fn sigkill_at_random_points_then_resume_gives_the_uninterrupted_rows() {
    let r = reference();
    let seed: u64 = std::env::var("DIFFSWEEP_TEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_261_217);
    println!(
        "kill points seeded with {seed} (set DIFFSWEEP_TEST_SEED to replay); uninterrupted run {:?}",
        r.wall
    );
    let mut rng = Rng(seed | 1);
    let d = Dir::new("resume-kill");
    d.file("s.toml", SWEEP);
    let mut killed_midway = 0;
    for i in 0..10 {
        let at = r.wall.mul_f64(0.02 + 0.6 * rng.unit());
        let mut child = spawn(&d.0, &args(&[]));
        std::thread::sleep(at);
        let finished = child.try_wait().unwrap().is_some();
        child.kill().unwrap();
        child.wait().unwrap();
        let done = parts_done(&d.0);
        println!("kill {i} at {at:?}: {done} parts done, finished first: {finished}");
        if d.0.join("r.parquet").exists() {
            // Killed after the output was renamed into place: it is
            // complete. (Its checkpoint may still be there if the kill came
            // before it was removed; then resume it once more.)
            assert_same_as(&d.0, &r, &format!("kill {i}, complete"));
            std::fs::remove_file(d.0.join("r.parquet")).unwrap();
            std::fs::remove_file(d.0.join("t.parquet")).unwrap();
        } else {
            // (The traces may be in place already: a kill between the
            // traces' rename and the results' leaves them, and the resume
            // replaces them as its own.)
            killed_midway += 1;
        }
        if !d.0.join("r.parquet").exists() {
            // Half the resumes take the checkpoint interval from the checkpoint.
            let a = if i % 2 == 0 {
                args(&["--resume"])
            } else {
                without_checkpoint_rows(args(&["--resume"]))
            };
            let o = diffsweep_in(&d.0, &a);
            assert!(o.status.success(), "resume {i}: {}", stderr(&o));
        }
        assert_same_as(&d.0, &r, &format!("kill {i}"));
        assert_eq!(
            names(&d.0),
            ["r.parquet", "s.toml", "t.parquet"],
            "kill {i}"
        );
        std::fs::remove_file(d.0.join("r.parquet")).unwrap();
        std::fs::remove_file(d.0.join("t.parquet")).unwrap();
    }
    assert!(
        killed_midway >= 5,
        "only {killed_midway} of 10 kills came before the run ended"
    );
}

/// Killed between the traces' rename and the results' (the kill point
/// `traces-renamed`): the traces are in place without results; `--resume`
/// replaces them as its own file and gives the uninterrupted rows. A file
/// written there by someone else in the meantime (same bytes, but not the
/// file the run renamed) is refused and left untouched.
#[test]
fn resume_after_a_kill_between_the_traces_and_the_results_rename() {
    let r = reference();
    let d = Dir::new("resume-between");
    d.file("s.toml", SWEEP);
    let kill_between = |d: &Dir| {
        let o = Command::new(BIN)
            .current_dir(&d.0)
            .args(args(&[]))
            .env("DIFFSWEEP_KILL_AT", "traces-renamed")
            .output()
            .unwrap();
        assert!(!o.status.success(), "the kill point was not reached");
        assert!(d.0.join("t.parquet").exists() && !d.0.join("r.parquet").exists());
    };
    kill_between(&d);
    let o = diffsweep_in(&d.0, &args(&["--resume"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_as(&d.0, &r, "resume over its own traces");
    assert_eq!(names(&d.0), ["r.parquet", "s.toml", "t.parquet"]);
    std::fs::remove_file(d.0.join("r.parquet")).unwrap();

    // Someone else's file at --trace-out: a copy of the run's own.
    std::fs::remove_file(d.0.join("t.parquet")).unwrap();
    kill_between(&d);
    let theirs = std::fs::read(d.0.join("t.parquet")).unwrap();
    std::fs::remove_file(d.0.join("t.parquet")).unwrap();
    std::fs::write(d.0.join("t.parquet"), &theirs).unwrap();
    let o = diffsweep_in(&d.0, &args(&["--resume"]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("t.parquet"), "{}", stderr(&o));
    assert_eq!(std::fs::read(d.0.join("t.parquet")).unwrap(), theirs);
    assert!(!d.0.join("r.parquet").exists());
    // With --force the checkpoint's parts are still used and the file replaced.
    let o = diffsweep_in(&d.0, &args(&["--resume", "--force"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_as(&d.0, &r, "resume --force over another traces file");
}

/// SIGINT and SIGTERM before the first part, mid-run and (when it can be
/// caught) during the final assembly: exit 130 / 143, one line saying
/// nothing was written, and no file left at all.
#[test]
fn sigint_and_sigterm_remove_every_partial_file() {
    let d = Dir::new("resume-int");
    d.file("s.toml", SWEEP);
    for (sig, code) in [("-INT", 130), ("-TERM", 143)] {
        // Before the first part: one part of all ids, so none is complete
        // until the end.
        // (ten times the variants, so that it cannot end first).
        let a =
            without_checkpoint_rows(args(&["--checkpoint-rows", "100000", "--samples", "6000"]));
        let mut child = spawn(&d.0, &a);
        let dir = d.0.clone();
        assert!(wait_for(
            &mut child,
            || dir.join(CKPT).join("manifest.json").exists(),
            Duration::from_millis(5)
        ));
        std::thread::sleep(Duration::from_millis(50));
        check_interrupted(child, sig, code, &d.0, "before the first part");

        // Mid-run: some parts are complete.
        let mut child = spawn(&d.0, &args(&[]));
        let dir = d.0.clone();
        assert!(wait_for(
            &mut child,
            || parts_done(&dir) >= 3,
            Duration::from_millis(5)
        ));
        check_interrupted(child, sig, code, &d.0, "mid-run");

        // During the assembly of the output from the parts.
        let mut hit = false;
        for _ in 0..5 {
            let mut child = spawn(&d.0, &args(&[]));
            let dir = d.0.clone();
            if wait_for(
                &mut child,
                || in_checkpoint(&dir, "final-results."),
                Duration::from_micros(200),
            ) {
                signal(&child, sig);
                let o = child.wait_with_output().unwrap();
                let err = stderr(&o);
                if o.status.code() == Some(code) && !err.contains("after the run completed") {
                    hit = true;
                    assert_interrupt_line(&o, sig);
                    assert_eq!(names(&d.0), ["s.toml"], "during the assembly");
                    break;
                }
                // The renames came first: the outputs are complete, and a
                // late signal says they were kept.
                if o.status.code() == Some(code) {
                    assert!(err.contains("kept `t.parquet` and `r.parquet`"), "{err}");
                } else {
                    assert!(o.status.success(), "{err}");
                }
                assert_eq!(names(&d.0), ["r.parquet", "s.toml", "t.parquet"]);
            } else {
                assert!(child.wait().unwrap().success());
            }
            std::fs::remove_file(d.0.join("r.parquet")).unwrap();
            std::fs::remove_file(d.0.join("t.parquet")).unwrap();
        }
        println!("{sig} during the assembly caught: {hit}");
    }
}

fn assert_interrupt_line(o: &Output, sig: &str) {
    let err = stderr(o);
    let name = format!("SIG{}", &sig[1..]);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(&format!("interrupted by {name}"))
            && err.contains("nothing was written to `r.parquet`"),
        "{err}"
    );
}

fn check_interrupted(child: Child, sig: &str, code: i32, dir: &Path, when: &str) {
    let t0 = Instant::now();
    signal(&child, sig);
    let o = child.wait_with_output().unwrap();
    assert!(
        t0.elapsed() < Duration::from_secs(2),
        "{when}: took {:?} to exit",
        t0.elapsed()
    );
    assert_eq!(o.status.code(), Some(code), "{when}: {}", stderr(&o));
    assert_interrupt_line(&o, sig);
    assert_eq!(names(dir), ["s.toml"], "{when}: files left behind");
}

/// Kill a run once a few parts are complete, leaving its checkpoint.
fn leave_checkpoint(dir: &Path) {
    let mut child = spawn(dir, &args(&[]));
    let d = dir.to_path_buf();
    assert!(wait_for(
        &mut child,
        || parts_done(&d) >= 3,
        Duration::from_millis(5)
    ));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(dir.join(CKPT).exists());
}

/// `--resume` with the original options is refused: exit 2, `reason` in stderr.
fn assert_resume_refused(dir: &Path, reason: &str) {
    let o = diffsweep_in(dir, &args(&["--resume"]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(reason), "{}", stderr(&o));
}

fn checkpoint_files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir.join(CKPT))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    v.sort();
    v
}

/// A resume is refused (exit 2, with the reason, checkpoint untouched) when
/// the sweep file, the seed, the samples, the ids, the trace options, the
/// checkpoint interval or the diffsweep version changed; a run without
/// --resume reports the stale checkpoint; the original options then resume
/// to the uninterrupted rows,
/// and --force discards a checkpoint.
#[test]
fn resume_is_refused_when_the_run_changed_and_stale_checkpoints_are_reported() {
    let r = reference();
    let d = Dir::new("resume-refuse");
    d.file("s.toml", SWEEP);
    leave_checkpoint(&d.0);
    let before = checkpoint_files(&d.0);

    let o = diffsweep_in(&d.0, &args(&[]));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("checkpoint of an unfinished run")
            && err.contains("continue it with --resume or discard it with --force"),
        "{err}"
    );

    let cases: [(Vec<String>, &str); 6] = [
        (args(&["--resume", "--seed", "4"]), "the seed was 3, now 4"),
        (
            args(&["--resume", "--samples", "601"]),
            "the samples were 600, now 601",
        ),
        (
            args(&["--resume", "--ids", "0..1199"]),
            "the ids were 0..1200, now 0..1199",
        ),
        (
            {
                let mut a = args(&["--resume"]);
                let i = a.iter().position(|x| x == "--trace-every").unwrap();
                a[i + 1] = "4".into();
                a
            },
            "the trace options",
        ),
        (
            without_checkpoint_rows(args(&["--resume", "--checkpoint-rows", "7"])),
            "--checkpoint-rows was 50, now 7",
        ),
        (
            without_checkpoint_rows(args(&["--resume"]))
                .into_iter()
                .filter(|a| a != "--trace" && a != "3,100-104,1150")
                .filter(|a| a != "--trace-out" && a != "t.parquet")
                .collect(),
            "the trace options",
        ),
    ];
    for (a, reason) in &cases {
        let o = diffsweep_in(&d.0, a);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(
            err.contains("cannot resume `r.parquet`") && err.contains(reason),
            "expected `{reason}`: {err}"
        );
    }
    // An edited sweep file (a comment is enough).
    d.file("s.toml", &format!("{SWEEP}# edited\n"));
    assert_resume_refused(&d.0, "the sweep file's text changed");
    d.file("s.toml", SWEEP);
    // A checkpoint written by another diffsweep version.
    let manifest = d.0.join(CKPT).join("manifest.json");
    let original = std::fs::read_to_string(&manifest).unwrap();
    let version = format!("\"version\": \"{}\"", env!("CARGO_PKG_VERSION"));
    assert!(original.contains(&version), "{original}");
    std::fs::write(
        &manifest,
        original.replace(&version, "\"version\": \"0.0.1\""),
    )
    .unwrap();
    assert_resume_refused(&d.0, "it was written by diffsweep 0.0.1");
    std::fs::write(&manifest, original).unwrap();
    // The refusals left the checkpoint as it was, but for the lock's pid.
    let after = checkpoint_files(&d.0);
    let strip = |v: &[(PathBuf, Vec<u8>)]| -> Vec<(PathBuf, Vec<u8>)> {
        v.iter()
            .filter(|(p, _)| !p.ends_with("lock"))
            .cloned()
            .collect()
    };
    assert!(
        strip(&after) == strip(&before),
        "a refusal changed the checkpoint"
    );

    // The same options resume it.
    let o = diffsweep_in(&d.0, &without_checkpoint_rows(args(&["--resume"]))[..]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_as(&d.0, &r, "resumed after refusals");
    assert_eq!(names(&d.0), ["r.parquet", "s.toml", "t.parquet"]);

    // --force without --resume discards a checkpoint and starts over.
    std::fs::remove_file(d.0.join("r.parquet")).unwrap();
    std::fs::remove_file(d.0.join("t.parquet")).unwrap();
    leave_checkpoint(&d.0);
    let mut a = args(&["--force"]);
    a.retain(|x| x != "--quiet");
    let o = diffsweep_in(&d.0, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("discarded the checkpoint of an unfinished run"),
        "{}",
        stderr(&o)
    );
    assert_same_as(&d.0, &r, "after --force");
    assert_eq!(names(&d.0), ["r.parquet", "s.toml", "t.parquet"]);
}

/// While a run writes an output, a second run on the same output (spelled
/// otherwise) is refused and does not disturb it.
#[test]
fn two_runs_on_one_output_cannot_interleave() {
    let d = Dir::new("resume-lock");
    d.file("s.toml", SWEEP);
    // Long enough to be still running when the second one starts.
    let mut first = spawn(&d.0, &args(&["--samples", "20000"]));
    let dir = d.0.clone();
    assert!(wait_for(
        &mut first,
        || dir.join(CKPT).join("manifest.json").exists(),
        Duration::from_millis(2)
    ));
    let mut a = args(&["--resume", "--samples", "20000"]);
    let i = a.iter().position(|x| x == "r.parquet").unwrap();
    a[i] = "./r.parquet".into();
    let i = a.iter().position(|x| x == "t.parquet").unwrap();
    a[i] = "t2.parquet".into();
    let o = diffsweep_in(&d.0, &a);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another diffsweep run"), "{err}");
    assert!(first.try_wait().unwrap().is_none(), "the first run ended");
    check_interrupted(first, "-INT", 130, &d.0, "the first run");
}

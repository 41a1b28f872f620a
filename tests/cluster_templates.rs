//! The cluster templates of docs/cluster.md, checked: the page shows each
//! file of docs/cluster/ as it is; the Kubernetes Indexed Job validates
//! against the Job schema (tests/py/check_k8s_job.py, kubernetes-validate,
//! strict) and its container arguments, run once per completion index with
//! `JOB_COMPLETION_INDEX` set, give the dataset of a full run; the Slurm
//! batch scripts, run as array tasks would run them (the Slurm variables
//! set; tests/slurm/run.sh submits the CPU one to a real Slurm), do too,
//! on the CPU and (lavapipe) on the GPU.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
mod shards_common;
use common::{parquet_rows, Dir};
use shards_common::*;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn read(path: &str) -> String {
    std::fs::read_to_string(repo(path)).unwrap()
}

#[test]
fn the_cluster_page_shows_each_template_as_it_is() {
    let page = read("docs/cluster.md");
    for (file, lang) in [
        ("docs/cluster/slurm-cpu.sbatch", "bash"),
        ("docs/cluster/slurm-gpu.sbatch", "bash"),
        ("docs/cluster/job.yaml", "yaml"),
    ] {
        let block = format!("```{lang}\n{}```\n", read(file));
        assert!(
            page.contains(&block),
            "docs/cluster.md does not show {file} as it is (copy the file into its code block)"
        );
        let o = Command::new("bash")
            .args(["-n"])
            .arg(repo(file))
            .output()
            .unwrap();
        assert!(
            lang != "bash" || o.status.success(),
            "{file}: {}",
            out_err(&o).1
        );
    }
}

/// The Job's validation and what the test needs of it.
fn validated_job(py: &str) -> serde_json::Value {
    let job = repo("docs/cluster/job.yaml");
    let what = "docs/cluster/job.yaml is not a valid Job";
    serde_json::from_str(&python_check(py, "check_k8s_job.py", &[job], what)).unwrap()
}

#[test]
fn the_indexed_job_is_a_valid_job_whose_pods_build_the_dataset() {
    let Some(py) = common::python_or_skip(
        "the_indexed_job_is_a_valid_job_whose_pods_build_the_dataset",
        "kubernetes_validate, yaml",
        "kubernetes-validate",
        "kubernetes-validate",
    ) else {
        return;
    };
    let job = validated_job(&py);
    assert_eq!(job["kind"], "Job");
    assert_eq!(job["completion_mode"], "Indexed");
    let completions = job["completions"].as_u64().unwrap();
    assert_eq!(job["command"], serde_json::json!(["diffsweep"]));
    let mut args: Vec<String> = job["args"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap().to_string())
        .collect();
    let at = |args: &[String], flag: &str| args.iter().position(|a| a == flag).unwrap() + 1;
    assert_eq!(
        args[at(&args, "--shard")],
        format!("auto/{completions}"),
        "N must equal the completions"
    );
    // Each pod's arguments, with this test's sweep and folder for the volume's.
    let (d, want) = sweep_and_full_rows("k8s-job");
    assert_eq!(args[0], "run");
    args[1] = "s.toml".into();
    let out = at(&args, "--out");
    args[out] = "ds".into();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    for k in 0..completions {
        let err = run_ok(&d.0, &args, &[("JOB_COMPLETION_INDEX", &k.to_string())]);
        assert!(
            err.contains(&format!(
                "shard {k}/{completions} from JOB_COMPLETION_INDEX={k}, N from --shard auto/{completions}"
            )),
            "{err}"
        );
    }
    assert_eq!(parts(&d.0.join("ds")).len() as u64, completions);
    assert!(dataset_rows(&d.0.join("ds")) == want);
}

/// Where lavapipe may put its runtime files.
fn xdg() -> String {
    std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into())
}

/// Run `script` as the tasks of a `--array=0-(n-1)` would, in `dir`.
fn run_array(dir: &Path, script: &str, n: u64, extra: &[&str]) {
    for k in 0..n {
        let o = Command::new("bash")
            .current_dir(dir)
            .arg(repo(script))
            .args(["s.toml", "ds"])
            .args(extra)
            .env_remove("SHARDS")
            .env_remove("JOB_COMPLETION_INDEX")
            .env("DIFFSWEEP", BIN)
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", n.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_MAX", (n - 1).to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .env("XDG_RUNTIME_DIR", xdg())
            .output()
            .unwrap();
        let (_, err) = out_err(&o);
        assert!(o.status.success(), "{script}, task {k}: {err}");
        assert!(
            err.contains(&format!("shard {k}/{n} from SLURM_ARRAY_TASK_ID={k}")),
            "{err}"
        );
    }
}

#[test]
fn the_slurm_scripts_build_the_dataset_of_a_full_run() {
    let (d, want) = sweep_and_full_rows("slurm-scripts");
    run_array(
        &d.0,
        "docs/cluster/slurm-cpu.sbatch",
        3,
        &["--checkpoint-rows", "10"],
    );
    assert!(dataset_rows(&d.0.join("ds")) == want, "slurm-cpu.sbatch");
    // Rerunning the whole array computes nothing again.
    let before: Vec<Vec<u8>> = parts(&d.0.join("ds"))
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    run_array(&d.0, "docs/cluster/slurm-cpu.sbatch", 3, &[]);
    let after: Vec<Vec<u8>> = parts(&d.0.join("ds"))
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(before == after);

    // The GPU script on lavapipe: its shards are the rows of a full GPU run.
    let g = Dir::new("slurm-gpu");
    g.file("s.toml", SWEEP);
    let full_gpu = full_run_on(&g.0, "gpu", &[("XDG_RUNTIME_DIR", &xdg())]);
    run_array(&g.0, "docs/cluster/slurm-gpu.sbatch", 3, &[]);
    assert!(
        dataset_rows(&g.0.join("ds")) == parquet_rows(&full_gpu),
        "slurm-gpu.sbatch: the shards differ from a full GPU run"
    );
}

//! The shipped recipes (examples/ci, examples/slurm, examples/k8s) run as their schedulers
//! would run them: the commands they contain, with the environment each sets (the array
//! index of Slurm, the completion index of an Indexed Job), and tracksim on the PATH where
//! the recipe's build step puts it. The sharded sweeps' merged tables must equal an
//! unsharded sweep's.

#![cfg(unix)]

mod common;

use common::scratch;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn yaml(path: &str) -> Vec<Value> {
    let text = std::fs::read_to_string(root().join(path)).unwrap();
    serde_saphyr::from_multiple(&text).unwrap()
}

/// `dir/bin/tracksim`, a link to the binary under test.
fn install(bin: &Path) {
    std::fs::create_dir_all(bin).unwrap();
    let link = bin.join("tracksim");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_tracksim"), link).unwrap();
}

fn path_with(bin: &Path) -> String {
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

/// A copy of the repository's worlds in `dir`, where a CI job's checkout would have them.
fn checkout(dir: &Path) {
    std::fs::create_dir_all(dir.join("worlds")).unwrap();
    for e in std::fs::read_dir(root().join("worlds")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join("worlds").join(p.file_name().unwrap())).unwrap();
    }
}

fn sh(shell: &str, script: &str, dir: &Path, env: &[(&str, String)]) {
    let o = Command::new(shell)
        .args(["-c", script])
        .current_dir(dir)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{script}\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn junit_cases(path: &Path) -> Vec<junit_parser::TestCase> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let report = junit_parser::from_reader(file).unwrap();
    report.suites.into_iter().flat_map(|s| s.cases).collect()
}

/// The suite both CI recipes run: 6 worlds × seeds 0–3 × 2 plants, all passing.
fn assert_suite_report(junit: &Path, logs: &Path) {
    let cases = junit_cases(junit);
    assert_eq!(cases.len(), 48);
    assert!(cases.iter().all(|c| c.status.is_success()), "{cases:?}");
    assert_eq!(std::fs::read_dir(logs).unwrap().count(), 48);
}

#[test]
fn the_github_actions_recipe_checks_the_suite_and_publishes_its_junit() {
    let doc = &yaml("examples/ci/github-actions.yml")[0];
    let steps = doc["jobs"]["navigation"]["steps"].as_array().unwrap();
    let run = |name: &str| -> &str {
        steps
            .iter()
            .find(|s| s["name"] == name)
            .and_then(|s| s["run"].as_str())
            .unwrap_or_else(|| panic!("no step {name}"))
    };
    // The build step installs into $HOME/.local, which the suite's step puts on the PATH.
    assert!(run("Build tracksim").contains("--root \"$HOME/.local\""));
    let dir = scratch("recipes", "github");
    checkout(&dir);
    install(&dir.join("home/.local/bin"));
    sh(
        "bash",
        &format!("set -e\n{}", run("Navigation suite")),
        &dir,
        &[("HOME", dir.join("home").display().to_string())],
    );
    let publish = steps
        .iter()
        .find(|s| {
            s["uses"]
                .as_str()
                .is_some_and(|u| u.starts_with("mikepenz/action-junit-report"))
        })
        .unwrap();
    assert_eq!(publish["if"], "always()");
    let report = dir.join(publish["with"]["report_paths"].as_str().unwrap());
    let upload = steps
        .iter()
        .find(|s| {
            s["uses"]
                .as_str()
                .is_some_and(|u| u.starts_with("actions/upload-artifact"))
        })
        .unwrap();
    assert_suite_report(&report, &dir.join(upload["with"]["path"].as_str().unwrap()));
}

#[test]
fn the_gitlab_recipe_checks_the_suite_and_reports_its_junit() {
    let doc = &yaml("examples/ci/gitlab-ci.yml")[0];
    let job = &doc["navigation"];
    let script: Vec<&str> = job["script"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    assert!(
        script[0].starts_with("cargo install") && script[0].contains("$CI_PROJECT_DIR/.tracksim")
    );
    let dir = scratch("recipes", "gitlab");
    checkout(&dir);
    install(&dir.join(".tracksim/bin"));
    sh(
        "bash",
        &format!("set -e\n{}", script[1..].join("\n")),
        &dir,
        &[("CI_PROJECT_DIR", dir.display().to_string())],
    );
    assert_eq!(job["artifacts"]["when"], "always");
    let report = dir.join(job["artifacts"]["reports"]["junit"].as_str().unwrap());
    let logs = job["artifacts"]["paths"][0].as_str().unwrap();
    assert_suite_report(&report, &dir.join(logs));
}

/// The value of `NAME="…"` in a shell script.
fn shell_value(script: &str, name: &str) -> String {
    let line = script
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{name}=\"")))
        .unwrap_or_else(|| panic!("no {name}= line"));
    line.trim_end_matches('"').to_string()
}

/// An unsharded sweep of `grid` (a sweep's arguments) in `out`; its table.
fn unsharded(grid: &str, out: &Path, bin: &Path) -> String {
    sh(
        "sh",
        &format!("tracksim sweep {grid} --out '{}'", out.display()),
        out.parent().unwrap(),
        &[("PATH", path_with(bin))],
    );
    std::fs::read_to_string(out.join("table.csv")).unwrap()
}

#[test]
fn the_slurm_array_then_merge_gives_the_unsharded_table() {
    let sweep = std::fs::read_to_string(root().join("examples/slurm/sweep.sbatch")).unwrap();
    let array = sweep
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .unwrap();
    let (first, last) = array.split_once('-').unwrap();
    let (first, last): (u32, u32) = (first.parse().unwrap(), last.parse().unwrap());
    let dir = scratch("recipes", "slurm");
    let bin = dir.join("bin");
    install(&bin);
    for task in first..=last {
        // As Slurm runs each array task: the script under bash, in the submit directory.
        sh(
            "bash",
            &sweep,
            &dir,
            &[
                ("PATH", path_with(&bin)),
                ("SLURM_SUBMIT_DIR", dir.display().to_string()),
                ("SLURM_ARRAY_TASK_ID", task.to_string()),
                ("SLURM_ARRAY_TASK_MIN", first.to_string()),
                ("SLURM_ARRAY_TASK_MAX", last.to_string()),
                ("SLURM_CPUS_PER_TASK", "1".into()),
            ],
        );
    }
    let merge = std::fs::read_to_string(root().join("examples/slurm/merge.sbatch")).unwrap();
    sh(
        "bash",
        &merge,
        &dir,
        &[
            ("PATH", path_with(&bin)),
            ("SLURM_SUBMIT_DIR", dir.display().to_string()),
        ],
    );
    let merged = std::fs::read_to_string(dir.join("sweep-circle/merged/table.csv")).unwrap();
    let whole = unsharded(&shell_value(&sweep, "GRID"), &dir.join("unsharded"), &bin);
    assert_eq!(merged, whole);
    assert!(merged.lines().count() > 4, "{merged}");
    // Every shard ran some points: the array split the grid.
    for task in first..=last {
        let points = dir.join(format!("sweep-circle/shard-{task}/points"));
        assert!(std::fs::read_dir(&points).unwrap().count() > 0, "{task}");
    }
}

fn env_of(container: &Value) -> Vec<(String, String)> {
    container["env"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["name"].as_str().unwrap().to_string(),
                e["value"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// A container's `command` + `args` (`sh -c SCRIPT`): its script.
fn script_of(container: &Value) -> String {
    let command: Vec<&str> = container["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(command, ["sh", "-c"]);
    container["args"][0].as_str().unwrap().to_string()
}

#[test]
fn the_kubernetes_indexed_job_then_merge_gives_the_unsharded_table() {
    let docs = yaml("examples/k8s/sweep-indexed-job.yaml");
    let job = |step: &str| {
        docs.iter()
            .find(|d| d["metadata"]["labels"]["step"] == step)
            .unwrap_or_else(|| panic!("no {step} job"))
    };
    let shards = job("shards");
    assert_eq!(shards["kind"], "Job");
    assert_eq!(shards["spec"]["completionMode"], "Indexed");
    let completions = shards["spec"]["completions"].as_u64().unwrap();
    let container = &shards["spec"]["template"]["spec"]["containers"][0];
    let dir = scratch("recipes", "k8s");
    let bin = dir.join("bin");
    install(&bin);
    // The shared volume, here: OUT under the scratch directory instead of /results.
    let mount = container["volumeMounts"][0]["mountPath"].as_str().unwrap();
    let local = |env: Vec<(String, String)>| -> Vec<(String, String)> {
        env.into_iter()
            .map(|(k, v)| {
                let v = v.replace(mount, &dir.join("results").display().to_string());
                (k, v)
            })
            .collect()
    };
    let env = local(env_of(container));
    for index in 0..completions {
        let mut vars: Vec<(&str, String)> =
            env.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        vars.push(("JOB_COMPLETION_INDEX", index.to_string()));
        vars.push(("PATH", path_with(&bin)));
        sh("sh", &script_of(container), &dir, &vars);
    }
    let merge = &job("merge")["spec"]["template"]["spec"]["containers"][0];
    let mut vars: Vec<(&str, String)> = Vec::new();
    let merge_env = local(env_of(merge));
    vars.extend(merge_env.iter().map(|(k, v)| (k.as_str(), v.clone())));
    vars.push(("PATH", path_with(&bin)));
    sh("sh", &script_of(merge), &dir, &vars);
    let out = &merge_env.iter().find(|(k, _)| k == "OUT").unwrap().1;
    let merged = std::fs::read_to_string(Path::new(out).join("merged/table.csv")).unwrap();
    let grid = &env.iter().find(|(k, _)| k == "GRID").unwrap().1;
    let whole = unsharded(grid, &dir.join("unsharded"), &bin);
    assert_eq!(merged, whole);
    assert!(merged.lines().count() > 4, "{merged}");
}

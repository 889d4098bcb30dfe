//! The Slurm backend: one job array for the runs of a sweep not yet complete.
//!
//! The sweep folder (on a filesystem the nodes share) gets the plan and a
//! self-contained sbatch script, `slurm/<name>-<n>.sbatch`, whose array
//! indices are the runs' positions in plan.json; each task runs
//! `rlsweep run <out>/plan.json --run <id> --out <out>`. Slurm schedules;
//! rlsweep only submits (`sbatch`), follows (`squeue`) and cancels nothing. A
//! task that fails or is cancelled leaves its run incomplete, so submitting
//! the same sweep again sends exactly the missing runs.

use crate::exec::short;
use crate::spec::sweep::{PlannedRun, Sweep};
use crate::store::{self, RunState};
use crate::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// What to ask Slurm for.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (Slurm's formats: `MM`, `HH:MM:SS`, `D-HH` …), per task.
    pub time: Option<String>,
    /// `--cpus-per-task`; each run uses that many libtorch threads.
    pub cpus_per_task: usize,
    /// `--mem` per task (e.g. `2G`).
    pub mem: Option<String>,
    /// At most this many tasks at once (the array's `%K`).
    pub max_parallel: Option<usize>,
    /// Further sbatch options, each written as one `#SBATCH` line.
    pub sbatch_args: Vec<String>,
    /// Submit and return the job id without following it.
    pub no_wait: bool,
    /// Write and print the script, submit nothing.
    pub dry_run: bool,
}

/// What a Slurm sweep did.
#[derive(Debug, Clone)]
pub enum Submitted {
    /// Nothing was missing.
    NothingToDo,
    /// `--dry-run`: the script's path.
    DryRun(PathBuf),
    /// Submitted; with `--no-wait` the array was not followed.
    Job { id: String, runs: usize, followed: bool },
}

/// Array indices (positions in the plan) of the runs to submit.
pub fn missing(sweep: &Sweep, out: &Path) -> Vec<usize> {
    (0..sweep.runs.len()).filter(|&i| !store::is_complete(out, &sweep.runs[i].id)).collect()
}

/// Slurm's array syntax for sorted indices: ranges collapsed (`0-3,7,9-10`).
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        while i + 1 < indices.len() && indices[i + 1] == indices[i] + 1 {
            i += 1;
        }
        parts.push(if indices[i] == start { start.to_string() } else { format!("{start}-{}", indices[i]) });
        i += 1;
    }
    parts.join(",")
}

/// Quotes a word for bash (single quotes).
fn quote(word: &str) -> String {
    if !word.is_empty() && word.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:@%+,".contains(c)) {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// The sbatch script for `indices` of the plan in `out` (an absolute path).
pub fn script(sweep: &Sweep, out: &Path, rlsweep: &Path, indices: &[usize], options: &Options) -> String {
    let mut s = String::new();
    let out_s = out.display().to_string();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(s, "# rlsweep sweep `{}`: {} run(s) as one Slurm job array.", sweep.name, indices.len());
    let _ = writeln!(s, "# Array index = the run's position in {out_s}/plan.json; each task trains that one run");
    let _ = writeln!(s, "# into {out_s}/runs/<id>/ (a run already complete there is not redone).");
    let _ = writeln!(s, "# Submit it by hand with `sbatch <this file>`: runs already complete exit at once.");
    let mut array = array_spec(indices);
    if let Some(k) = options.max_parallel {
        let _ = write!(array, "%{k}");
    }
    let _ = writeln!(s, "#SBATCH --job-name=rlsweep-{}", sweep.name);
    let _ = writeln!(s, "#SBATCH --array={array}");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", options.cpus_per_task.max(1));
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --output={out_s}/slurm/%A_%a.log");
    for (flag, value) in [("partition", &options.partition), ("time", &options.time), ("mem", &options.mem)] {
        if let Some(v) = value {
            let _ = writeln!(s, "#SBATCH --{flag}={v}");
        }
    }
    for arg in &options.sbatch_args {
        let _ = writeln!(s, "#SBATCH {arg}");
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "RLSWEEP={}", quote(&rlsweep.display().to_string()));
    let _ = writeln!(s, "OUT={}", quote(&out_s));
    let _ = writeln!(s, "RUN_IDS=(");
    for &i in indices {
        let run: &PlannedRun = &sweep.runs[i];
        let _ = writeln!(s, "  [{i}]={}  # {} seed {}", run.id, run.config.replace('\n', " "), run.seed);
    }
    let _ = writeln!(s, ")");
    let _ = writeln!(
        s,
        "exec \"$RLSWEEP\" run \"$OUT/plan.json\" --run \"${{RUN_IDS[$SLURM_ARRAY_TASK_ID]}}\" --out \"$OUT\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    s
}

/// In a task of rlsweep's sbatch script (`RLSWEEP_REQUEUE=1`), asks Slurm to
/// requeue this array task (`scontrol requeue <array>_<index>`): called after
/// the time-limit warning made the run checkpoint, so the task continues there.
pub fn requeue_this_task() {
    if std::env::var_os("RLSWEEP_REQUEUE").is_none_or(|v| v != "1") {
        return;
    }
    let task = match (std::env::var("SLURM_ARRAY_JOB_ID"), std::env::var("SLURM_ARRAY_TASK_ID")) {
        (Ok(array), Ok(index)) => format!("{array}_{index}"),
        _ => match std::env::var("SLURM_JOB_ID") {
            Ok(job) => job,
            Err(_) => return,
        },
    };
    match slurm_command("scontrol", &["requeue", &task]) {
        Ok(o) if o.status.success() => eprintln!("rlsweep: requeued Slurm task {task}"),
        Ok(o) => eprintln!("rlsweep: `scontrol requeue {task}` failed: {}", String::from_utf8_lossy(&o.stderr).trim()),
        Err(e) => eprintln!("rlsweep: cannot requeue {task}: {e}"),
    }
}

fn slurm_command(program: &str, args: &[&str]) -> Result<std::process::Output, Error> {
    Command::new(program).args(args).output().map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => Error::Slurm {
            message: format!(
                "`{program}` is not on PATH: the Slurm backend needs Slurm's client commands (sbatch, squeue) on this machine. \
                 Run on a login node of the cluster, or install slurm-client and point SLURM_CONF at the cluster's slurm.conf."
            ),
        },
        _ => Error::Slurm { message: format!("cannot run `{program}`: {source}") },
    })
}

/// Writes the plan and the script into `out`, and submits the array (unless
/// `--dry-run`); follows it to the end unless `--no-wait`.
pub fn sweep(sweep: &Sweep, source: &str, out: &Path, options: &Options) -> Result<Submitted, Error> {
    std::fs::create_dir_all(out).map_err(|e| not_writable(out, e))?;
    let out = std::fs::canonicalize(out).map_err(|e| not_writable(out, e))?;
    store::prepare_sweep_dir(&out, sweep, source).map_err(|e| match e {
        Error::Io { path, source } => not_writable(&path, source),
        other => other,
    })?;
    let indices = missing(sweep, &out);
    if indices.is_empty() {
        return Ok(Submitted::NothingToDo);
    }
    let rlsweep =
        std::env::current_exe().map_err(|e| Error::Slurm { message: format!("cannot locate rlsweep: {e}") })?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| not_writable(&dir, e))?;
    let n = std::fs::read_dir(&dir)
        .map(|d| d.flatten().filter(|e| e.path().extension().is_some_and(|x| x == "sbatch")).count())
        .unwrap_or(0);
    let path = dir.join(format!("{}-{}.sbatch", sweep.name, n + 1));
    let text = script(sweep, &out, &rlsweep, &indices, options);
    store::write_atomic(&path, text.as_bytes()).map_err(|e| match e {
        Error::Io { path, source } => not_writable(&path, source),
        other => other,
    })?;
    if options.dry_run {
        print!("{text}");
        return Ok(Submitted::DryRun(path));
    }
    let path_s = path.display().to_string();
    let submitted = slurm_command("sbatch", &["--parsable", &path_s])?;
    if !submitted.status.success() {
        return Err(Error::Slurm {
            message: format!(
                "sbatch rejected the job array ({}): {}. The script is {path_s}; check --partition, --time and --mem against `sinfo`.",
                submitted.status,
                String::from_utf8_lossy(&submitted.stderr).trim()
            ),
        });
    }
    let stdout = String::from_utf8_lossy(&submitted.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_owned();
    eprintln!("rlsweep: submitted Slurm job array {id}: {} run(s), script {path_s}", indices.len());
    if options.no_wait {
        return Ok(Submitted::Job { id, runs: indices.len(), followed: false });
    }
    follow(sweep, &out, &id, &indices)?;
    Ok(Submitted::Job { id, runs: indices.len(), followed: true })
}

fn not_writable(path: &Path, source: std::io::Error) -> Error {
    Error::Slurm {
        message: format!(
            "the output folder is not writable ({}: {source}); the Slurm backend needs a folder every node can write, given with --out",
            path.display()
        ),
    }
}

/// Tasks of array `job` that squeue still lists (pending or running), or
/// `None` once the job has left the queue.
fn queued(job: &str) -> Result<Option<(usize, usize)>, Error> {
    let o = slurm_command("squeue", &["--noheader", "--array", "--jobs", job, "--format=%i %t"])?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        // squeue fails on a job id it no longer knows: the array is over.
        if err.contains("Invalid job id") {
            return Ok(None);
        }
        return Err(Error::Slurm { message: format!("squeue failed: {}", err.trim()) });
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let (mut pending, mut running) = (0, 0);
    for line in text.lines() {
        match line.split_whitespace().nth(1) {
            Some("PD") => pending += 1,
            Some(_) => running += 1,
            None => {}
        }
    }
    Ok((pending + running > 0).then_some((pending, running)))
}

/// Polls squeue until the array has left the queue, printing progress when it changes.
fn follow(sweep: &Sweep, out: &Path, job: &str, indices: &[usize]) -> Result<(), Error> {
    let started = Instant::now();
    let mut last = String::new();
    loop {
        let queue = queued(job)?;
        let states: Vec<RunState> = indices.iter().map(|&i| store::run_state(out, &sweep.runs[i].id)).collect();
        let done = states.iter().filter(|s| **s == RunState::Done).count();
        let failed = states.iter().filter(|s| **s == RunState::Failed).count();
        let line = match queue {
            Some((pending, running)) => format!(
                "job {job}: {done}/{} done, {failed} failed, {running} running, {pending} pending",
                indices.len()
            ),
            None => format!("job {job} ended: {done}/{} done, {failed} failed", indices.len()),
        };
        if line != last {
            eprintln!("rlsweep: [{:>6.0} s] {line}", started.elapsed().as_secs_f64());
            last = line;
        }
        if queue.is_none() {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(1000));
    }
}

/// After the array: the runs of `sweep` still not complete in `out`, as listing lines.
pub fn incomplete(sweep: &Sweep, out: &Path) -> Vec<String> {
    sweep
        .runs
        .iter()
        .filter_map(|r| {
            let state = match store::run_state(out, &r.id) {
                RunState::Done => return None,
                RunState::Failed => store::read_info(out, &r.id)
                    .and_then(|i| i.reason)
                    .map_or("failed".to_owned(), |reason| format!("failed: {reason}")),
                RunState::Corrupt => "corrupt".to_owned(),
                RunState::Abandoned { checkpoint: Some(e) } => {
                    format!("not complete: checkpoint after episode {e} (task cancelled or killed? the next sweep resumes it)")
                }
                RunState::Abandoned { checkpoint: None } | RunState::Running | RunState::Todo => {
                    "not complete (task cancelled or killed?)".to_owned()
                }
            };
            Some(format!("  {}  {} seed {}: {state}", short(&r.id), r.config, r.seed))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_collapse_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(array_spec(&[5]), "5");
        assert_eq!(array_spec(&[]), "");
    }

    #[test]
    fn the_script_maps_plan_indices_to_run_ids() {
        let sweep =
            crate::spec::sweep::parse_sweep("name: t\nseeds: 4\nparams: {episodes: 1}\n", Path::new("t.yaml")).unwrap();
        let options = Options {
            cpus_per_task: 1,
            max_parallel: Some(2),
            partition: Some("debug".into()),
            sbatch_args: vec!["--account=lab".into()],
            ..Options::default()
        };
        let s = script(&sweep, Path::new("/shared/out dir"), Path::new("/opt/rlsweep"), &[1, 3], &options);
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.contains("#SBATCH --array=1,3%2\n"), "{s}");
        assert!(s.contains("#SBATCH --partition=debug\n") && s.contains("#SBATCH --account=lab\n"), "{s}");
        assert!(s.contains(&format!("  [3]={}  # t seed 3\n", sweep.runs[3].id)), "{s}");
        assert!(!s.contains(&sweep.runs[0].id), "only the missing runs");
        assert!(s.contains("OUT='/shared/out dir'\n"), "{s}");
    }
}

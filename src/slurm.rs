//! The Slurm backend: one job array for the runs of a sweep not yet complete.
//!
//! The sweep folder (on a filesystem the nodes share) gets the plan and a
//! self-contained sbatch script, `slurm/<name>-<n>.sbatch`, whose array
//! indices are the runs' positions in plan.json; each task runs
//! `rlsweep run <out>/plan.json --run <id> --out <out>`. Slurm schedules;
//! rlsweep only submits (`sbatch`), follows (`squeue`) and cancels nothing. A
//! task that fails or is cancelled leaves its run incomplete (with its last
//! checkpoint), so submitting the same sweep again sends exactly the missing
//! runs, and they resume.
//!
//! Time limits: the script asks for SIGUSR1 `signal_before` seconds before a
//! task's limit (`--signal=B:USR1@…`; rlsweep is the batch shell, by `exec`).
//! The run checkpoints at the end of its episode and requeues its own task
//! (`scontrol requeue <array>_<index>`, allowed by `--requeue`), which
//! continues from the checkpoint. Slurm checks limits every 30 s and sends the
//! warning once the end is within `signal_before` + 30 s, so `signal_before`
//! only has to exceed an episode's duration; a warning lost before rlsweep
//! listens leaves the task to be ended at its limit (SIGTERM: it checkpoints)
//! and resumed by the next sweep.
//!
//! A plan with more runs than the cluster's `MaxArraySize` allows goes out as
//! several arrays (`<name>-<n>-<part>.sbatch`), each indexed from 0 by position
//! minus its first position.

use crate::spec::short_id;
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
    /// `--cpus-per-task` (a run trains on one core).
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
    /// Seconds before the time limit at which Slurm warns a task (SIGUSR1) so
    /// it checkpoints and requeues itself.
    pub signal_before: u32,
    /// Largest array index + 1 (Slurm's `MaxArraySize`); `None`: ask `scontrol`.
    pub max_array_size: Option<usize>,
}

/// Default of [`Options::signal_before`]: two minutes, more than an episode
/// of the study's runs takes plus Slurm's up-to-a-minute signal resolution.
pub const SIGNAL_BEFORE: u32 = 120;

/// What a Slurm sweep did.
#[derive(Debug, Clone)]
pub enum Submitted {
    /// Nothing was missing.
    NothingToDo,
    /// `--dry-run`: the scripts' paths (one per array).
    DryRun(Vec<PathBuf>),
    /// Submitted (job ids, one per array); with `--no-wait` they were not followed.
    Job { ids: Vec<String>, runs: usize, followed: bool },
}

/// One job array of a sweep: plan positions `offset + i` for each array index `i`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Array {
    /// The plan position of array index 0.
    pub offset: usize,
    /// Array indices (positions minus `offset`), sorted.
    pub indices: Vec<usize>,
}

/// Splits sorted plan positions into arrays whose indices stay below `max_array_size`.
pub fn arrays(positions: &[usize], max_array_size: usize) -> Vec<Array> {
    let max = max_array_size.max(1);
    let mut out: Vec<Array> = Vec::new();
    for &p in positions {
        let offset = p / max * max;
        match out.last_mut() {
            Some(a) if a.offset == offset => a.indices.push(p - offset),
            _ => out.push(Array { offset, indices: vec![p - offset] }),
        }
    }
    out
}

/// The cluster's `MaxArraySize` (`scontrol show config`; Slurm's default 1001 if unreadable).
pub fn max_array_size() -> usize {
    const DEFAULT: usize = 1001;
    let Ok(o) = slurm_command("scontrol", &["show", "config"]) else { return DEFAULT };
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .find_map(|l| {
            let (key, value) = l.split_once('=')?;
            (key.trim() == "MaxArraySize").then(|| value.trim().parse().ok())?
        })
        .unwrap_or(DEFAULT)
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

/// The sbatch script for one array of the plan in `out` (an absolute path).
pub fn script(sweep: &Sweep, out: &Path, rlsweep: &Path, array: &Array, options: &Options) -> String {
    let mut s = String::new();
    let out_s = out.display().to_string();
    let indices = &array.indices;
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(s, "# rlsweep sweep `{}`: {} run(s) as one Slurm job array.", sweep.name, indices.len());
    let _ = writeln!(
        s,
        "# Array index + {} = the run's position in {out_s}/plan.json; each task trains that one run",
        array.offset
    );
    let _ = writeln!(s, "# into {out_s}/runs/<id>/ (a run already complete there is not redone).");
    let _ = writeln!(s, "# Submit it by hand with `sbatch <this file>`: runs already complete exit at once.");
    let _ = writeln!(
        s,
        "# {}s before the time limit Slurm sends SIGUSR1: the run checkpoints and requeues its task.",
        options.signal_before
    );
    let mut array_text = array_spec(indices);
    if let Some(k) = options.max_parallel {
        let _ = write!(array_text, "%{k}");
    }
    let _ = writeln!(s, "#SBATCH --job-name=rlsweep-{}", sweep.name);
    let _ = writeln!(s, "#SBATCH --array={array_text}");
    let _ = writeln!(s, "#SBATCH --requeue");
    let _ = writeln!(s, "#SBATCH --signal=B:USR1@{}", options.signal_before);
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", options.cpus_per_task.max(1));
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --output={out_s}/slurm/%A_%a.log");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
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
    let _ = writeln!(s, "export RLSWEEP_REQUEUE=1");
    // Until rlsweep installs its handler, an early warning must not kill the task
    // (SIGUSR1's default action); an ignored signal stays ignored across exec.
    let _ = writeln!(s, "trap '' USR1");
    let _ = writeln!(s, "RUN_IDS=(");
    for &i in indices {
        let run: &PlannedRun = &sweep.runs[array.offset + i];
        let _ = writeln!(s, "  [{i}]={}  # {} seed {}", run.id, run.config.replace('\n', " "), run.seed);
    }
    let _ = writeln!(s, ")");
    let _ = writeln!(
        s,
        "exec \"$RLSWEEP\" run \"$OUT/plan.json\" --run \"${{RUN_IDS[$SLURM_ARRAY_TASK_ID]}}\" --out \"$OUT\""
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
    let _lock = store::lock_sweep(&out)?;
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
        .map(|d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "sbatch"))
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let rest = name.strip_prefix(&format!("{}-", sweep.name))?;
                    rest.split(['-', '.']).next()?.parse::<usize>().ok()
                })
                .max()
                .unwrap_or(0)
        })
        .unwrap_or(0);
    let max = options.max_array_size.unwrap_or_else(max_array_size);
    let parts = arrays(&indices, max);
    let mut scripts = Vec::new();
    for (k, array) in parts.iter().enumerate() {
        let name = if parts.len() == 1 {
            format!("{}-{}.sbatch", sweep.name, n + 1)
        } else {
            format!("{}-{}-{}.sbatch", sweep.name, n + 1, k + 1)
        };
        let path = dir.join(name);
        let text = script(sweep, &out, &rlsweep, array, options);
        store::write_atomic(&path, text.as_bytes()).map_err(|e| match e {
            Error::Io { path, source } => not_writable(&path, source),
            other => other,
        })?;
        scripts.push((path, text));
    }
    if options.dry_run {
        if scripts.len() > 1 {
            eprintln!("rlsweep: {} runs exceed MaxArraySize {max}: {} job arrays", indices.len(), scripts.len());
        }
        for (path, text) in &scripts {
            if scripts.len() > 1 {
                println!("# ---- {}", path.display());
            }
            print!("{text}");
        }
        return Ok(Submitted::DryRun(scripts.into_iter().map(|(p, _)| p).collect()));
    }
    let mut ids = Vec::new();
    for ((path, _), array) in scripts.iter().zip(&parts) {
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
        eprintln!("rlsweep: submitted Slurm job array {id}: {} run(s), script {path_s}", array.indices.len());
        ids.push(id);
    }
    if options.no_wait {
        return Ok(Submitted::Job { ids, runs: indices.len(), followed: false });
    }
    follow(sweep, &out, &ids, &indices)?;
    Ok(Submitted::Job { ids, runs: indices.len(), followed: true })
}

fn not_writable(path: &Path, source: std::io::Error) -> Error {
    Error::Slurm {
        message: format!(
            "the output folder is not writable ({}: {source}); the Slurm backend needs a folder every node can write, given with --out",
            path.display()
        ),
    }
}

/// Tasks of the arrays `jobs` that squeue still lists (pending, running),
/// or `None` once they have all left the queue.
fn queued(jobs: &[String]) -> Result<Option<(usize, usize)>, Error> {
    let (mut pending, mut running) = (0, 0);
    // One query per array: squeue refuses a whole list if one id has expired.
    for job in jobs {
        let o = slurm_command("squeue", &["--noheader", "--array", "--jobs", job, "--format=%i %t"])?;
        if !o.status.success() {
            let err = String::from_utf8_lossy(&o.stderr);
            // squeue fails on a job id it no longer knows: that array is over.
            if err.contains("Invalid job id") {
                continue;
            }
            return Err(Error::Slurm { message: format!("squeue failed: {}", err.trim()) });
        }
        for line in String::from_utf8_lossy(&o.stdout).lines() {
            match line.split_whitespace().nth(1) {
                Some("PD") => pending += 1,
                Some(_) => running += 1,
                None => {}
            }
        }
    }
    Ok((pending + running > 0).then_some((pending, running)))
}

/// Polls squeue until the arrays have left the queue, printing progress when it changes.
fn follow(sweep: &Sweep, out: &Path, jobs: &[String], indices: &[usize]) -> Result<(), Error> {
    let started = Instant::now();
    let mut last = String::new();
    let job = jobs.join(",");
    loop {
        let queue = queued(jobs)?;
        let states: Vec<RunState> = indices.iter().map(|&i| store::run_state(out, &sweep.runs[i].id)).collect();
        let done = states.iter().filter(|s| matches!(s, RunState::Done(_))).count();
        let failed = states.iter().filter(|s| matches!(s, RunState::Failed(_))).count();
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
                RunState::Done(_) => return None,
                RunState::Failed(info) => info.reason.map_or("failed".to_owned(), |reason| format!("failed: {reason}")),
                RunState::Corrupt(_) => "corrupt".to_owned(),
                RunState::Abandoned { checkpoint: Some(e) } => {
                    format!("not complete: checkpoint after episode {e} (task cancelled or killed? the next sweep resumes it)")
                }
                RunState::Abandoned { checkpoint: None } | RunState::Running | RunState::Todo => {
                    "not complete (task cancelled or killed?)".to_owned()
                }
            };
            Some(format!("  {}  {} seed {}: {state}", short_id(&r.id), r.config, r.seed))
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
            signal_before: SIGNAL_BEFORE,
            max_parallel: Some(2),
            partition: Some("debug".into()),
            sbatch_args: vec!["--account=lab".into()],
            ..Options::default()
        };
        let array = Array { offset: 0, indices: vec![1, 3] };
        let s = script(&sweep, Path::new("/shared/out dir"), Path::new("/opt/rlsweep"), &array, &options);
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.contains("#SBATCH --array=1,3%2\n"), "{s}");
        assert!(s.contains("#SBATCH --partition=debug\n") && s.contains("#SBATCH --account=lab\n"), "{s}");
        assert!(s.contains(&format!("  [3]={}  # t seed 3\n", sweep.runs[3].id)), "{s}");
        assert!(!s.contains(&sweep.runs[0].id), "only the missing runs");
        assert!(s.contains("OUT='/shared/out dir'\n"), "{s}");
        assert!(s.contains("#SBATCH --requeue\n") && s.contains("#SBATCH --signal=B:USR1@120\n"), "{s}");
        assert!(s.contains("\nexport RLSWEEP_REQUEUE=1\n") && s.contains("\nexec \"$RLSWEEP\" run "), "{s}");
    }

    #[test]
    fn plans_beyond_max_array_size_split_into_arrays_indexed_from_zero() {
        let parts = arrays(&[0, 3, 9, 10, 11, 25], 10);
        assert_eq!(
            parts,
            [
                Array { offset: 0, indices: vec![0, 3, 9] },
                Array { offset: 10, indices: vec![0, 1] },
                Array { offset: 20, indices: vec![5] },
            ]
        );
        assert_eq!(arrays(&[0, 1, 2], 1001), [Array { offset: 0, indices: vec![0, 1, 2] }]);
        // Each array's script maps its own indices to the right runs.
        let sweep = crate::spec::sweep::parse_sweep("name: t\nseeds: 12\nparams: {episodes: 1}\n", Path::new("t.yaml"))
            .unwrap();
        let options = Options { cpus_per_task: 1, signal_before: SIGNAL_BEFORE, ..Options::default() };
        let s = script(&sweep, Path::new("/o"), Path::new("/r"), &parts[1], &options);
        assert!(s.contains("#SBATCH --array=0-1\n"), "{s}");
        assert!(s.contains(&format!("  [0]={}  # t seed 10\n", sweep.runs[10].id)), "{s}");
        assert!(s.contains(&format!("  [1]={}  # t seed 11\n", sweep.runs[11].id)), "{s}");
    }
}

//! Running a program: its working folder, its process, its end.

use super::{normalise, template, Format, ProgramSpec, LOG_FILE, LOG_TAIL_LINES, WORK_DIR};
use crate::spec::RunSpec;
use crate::train::{Control, Ended, Progress, RunResult};
use crate::Error;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// How long a program has to exit after SIGTERM before it is killed.
const GRACE: Duration = Duration::from_secs(5);
/// How often the metrics of a running program are read for the progress display.
const POLL: Duration = Duration::from_secs(2);

/// Runs `program` as the run `spec` and normalises what it logged.
///
/// The working folder is `work/` in the run's in-flight folder (a temporary
/// folder without one, as `verify` runs), moved into the run folder with the
/// run's files; a program stopped by a signal is terminated and starts afresh
/// next time. A non-zero exit, a signal or the
/// timeout makes the run failed, keeping every episode it logged.
pub fn run(
    spec: &RunSpec,
    program: &ProgramSpec,
    mut progress: impl FnMut(Progress),
    control: Control<'_>,
) -> Result<Ended, Error> {
    let scratch;
    let dir = match control.checkpoints {
        Some(dir) => dir,
        None => {
            scratch = tempfile::tempdir().map_err(|source| Error::Io { path: std::env::temp_dir(), source })?;
            scratch.path()
        }
    };
    let work = dir.join(WORK_DIR);
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    if work.exists() {
        fs::remove_dir_all(&work).map_err(io(&work))?;
    }
    fs::create_dir_all(&work).map_err(io(&work))?;
    let work = work.canonicalize().map_err(io(&work))?;
    if let Err(why) = copy_inputs(program, &work) {
        return Ok(Ended::Finished(failed(why)));
    }

    let mut values: BTreeMap<String, String> =
        program.params.iter().map(|(k, v)| (k.clone(), template::text(v))).collect();
    values.insert("seed".into(), spec.seed.to_string());
    let exe = std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_else(|_| "rlsweep".into());
    values.insert("rlsweep".into(), exe);
    let mut command: Vec<String> = program.command.iter().map(|a| template::fill(a, &values)).collect();
    // A relative program path names a file of the working folder (an input).
    if command[0].contains('/') && Path::new(&command[0]).is_relative() {
        command[0] = work.join(&command[0]).display().to_string();
    }

    let log_path = dir.join(LOG_FILE);
    let log = File::create(&log_path).map_err(io(&log_path))?;
    let log_err = log.try_clone().map_err(io(&log_path))?;
    let mut start = Command::new(&command[0]);
    start
        .args(&command[1..])
        .current_dir(&work)
        .env("RLSWEEP_RUN_DIR", &work)
        .env("RLSWEEP_SEED", spec.seed.to_string())
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log_err)
        // Its own process group: a stop or a timeout reaches the program's children too.
        .process_group(0);
    let mut child = match spawn_past_busy_text(&mut start) {
        Ok(child) => child,
        Err(e) => return Ok(Ended::Finished(failed(format!("cannot start `{}`: {e}", command[0])))),
    };
    let started = Instant::now();
    let timeout = program.timeout_s.map(Duration::from_secs_f64);
    let (mut next_poll, mut shown) = (started + POLL, 0);
    let (status, ended_by) = loop {
        if let Some(status) = child.try_wait().map_err(io(&work))? {
            break (status, None);
        }
        if Instant::now() >= next_poll {
            // What it has logged so far, for the display; unreadable files (half written) wait for the next look.
            if let Ok((so_far, _)) = read_metrics(program, &work, false) {
                report_progress(&so_far, &mut shown, &mut progress);
            }
            next_poll = Instant::now() + POLL;
        }
        let why = if control.stop.load(Ordering::SeqCst) {
            Some(Stop::Signal)
        } else if timeout.is_some_and(|t| started.elapsed() >= t) {
            Some(Stop::Timeout)
        } else {
            None
        };
        if let Some(why) = why {
            break (terminate(&mut child).map_err(io(&work))?, Some(why));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let log = fs::read(&log_path).ok().map(|b| String::from_utf8_lossy(&b).into_owned());
    if ended_by == Some(Stop::Signal) {
        return Ok(Ended::Stopped { episode: 0, checkpoint: None });
    }
    let exit_problem = match (ended_by, status.code(), status.signal()) {
        (Some(_), ..) => Some(format!("timed out after {}", humantime::format_duration(timeout.unwrap_or_default()))),
        (None, Some(0), _) => None,
        (None, Some(code), _) => Some(format!("the program exited with status {code}")),
        (None, None, Some(signal)) => Some(format!("the program was killed by signal {signal}")),
        (None, None, None) => Some("the program ended abnormally".to_owned()),
    };
    let (mut result, notes) = match read_metrics(program, &work, exit_problem.is_none()) {
        Ok(read) => read,
        // The exit problem, set below, says why.
        Err(_) if exit_problem.is_some() => (failed(String::new()), Vec::new()),
        Err(why) => (failed(why), Vec::new()),
    };
    if let Some(problem) = exit_problem {
        let tail = log.as_deref().map(tail).unwrap_or_default();
        result.failure = Some(format!("{problem}; the end of {LOG_FILE}:\n{tail}"));
    }
    // What the readers left out is recorded with the run, after the program's own output.
    result.log = match (log, notes.is_empty()) {
        (log, true) => log,
        (log, false) => Some(format!("{}\nrlsweep: {}\n", log.unwrap_or_default(), notes.join("\nrlsweep: "))),
    };
    report_progress(&result, &mut shown, &mut progress);
    Ok(Ended::Finished(result))
}

/// Tells `progress` of the episodes past the `shown` one (a program's
/// episode count is not known ahead: `episodes` is 0).
fn report_progress(result: &RunResult, shown: &mut usize, progress: &mut impl FnMut(Progress)) {
    if let Some(last) = result.episodes.last().filter(|e| e.episode > *shown) {
        *shown = last.episode;
        let test_mean = result.tests.last().filter(|t| t.episode == last.episode).map(|t| t.mean);
        progress(Progress { episode: last.episode, episodes: 0, last_return: last.ret, test_mean, updates: None });
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Signal,
    Timeout,
}

fn failed(reason: String) -> RunResult {
    RunResult { failure: Some(reason), ..RunResult::default() }
}

/// SIGTERM to the program's group, SIGKILL after [`GRACE`]; its exit status.
fn terminate(child: &mut std::process::Child) -> std::io::Result<std::process::ExitStatus> {
    let group = -(child.id() as i32);
    // SAFETY: kill(2) with a process group id; no memory is shared.
    unsafe { libc::kill(group, libc::SIGTERM) };
    let deadline = Instant::now() + GRACE;
    while Instant::now() < deadline {
        if let Some(status) = child.try_wait()? {
            return Ok(status);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // SAFETY: as above.
    unsafe { libc::kill(group, libc::SIGKILL) };
    child.wait()
}

/// The last [`LOG_TAIL_LINES`] lines of a log.
fn tail(log: &str) -> String {
    let lines: Vec<&str> = log.lines().collect();
    lines[lines.len().saturating_sub(LOG_TAIL_LINES)..].join("\n")
}

/// How long a start refused with "text file busy" is retried, in total.
const BUSY_TEXT_PATIENCE: Duration = Duration::from_secs(5);

/// Spawns `command`, retrying while the kernel says its executable is busy
/// (ETXTBSY). A script just copied into the working folder is still open for
/// writing in any child another worker thread forked before the copy was
/// closed, until that child execs; the refusal lasts no longer than that.
fn spawn_past_busy_text(command: &mut Command) -> std::io::Result<std::process::Child> {
    let since = Instant::now();
    let mut wait = Duration::from_millis(5);
    loop {
        match command.spawn() {
            Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy && since.elapsed() < BUSY_TEXT_PATIENCE => {
                std::thread::sleep(wait);
                wait = (wait * 2).min(Duration::from_millis(200));
            }
            spawned => return spawned,
        }
    }
}

/// Copies each input into the working folder, checking it still has the
/// content the run id was computed from.
fn copy_inputs(program: &ProgramSpec, work: &Path) -> Result<(), String> {
    let base = program.source_dir.clone().unwrap_or_default();
    for (name, sha) in &program.inputs {
        let from = base.join(name);
        let bytes = fs::read(&from).map_err(|e| format!("cannot read input {}: {e}", from.display()))?;
        if crate::store::sha256_hex(&bytes) != *sha {
            return Err(format!(
                "input {} changed since the sweep was planned (its SHA-256 is in the run id); run the sweep again to plan new runs",
                from.display()
            ));
        }
        let to = work.join(name);
        if let Some(parent) = to.parent() {
            fs::create_dir_all(parent).map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        fs::write(&to, &bytes).map_err(|e| format!("cannot write {}: {e}", to.display()))?;
        let mode = fs::metadata(&from).map(|m| std::os::unix::fs::PermissionsExt::mode(&m.permissions()));
        if let Ok(mode) = mode {
            let _ = fs::set_permissions(&to, std::os::unix::fs::PermissionsExt::from_mode(mode));
        }
    }
    Ok(())
}

/// Reads the metric files the program left in `work` into run records, with
/// what the readers left out and why. `strict`: every mapped metric must be
/// there (the program completed).
fn read_metrics(program: &ProgramSpec, work: &Path, strict: bool) -> Result<(RunResult, Vec<String>), String> {
    let m = &program.metrics;
    let mut points = normalise::Points::default();
    let test_metrics: Vec<(&str, &str)> =
        m.columns.iter().filter(|(k, _)| k.starts_with("test_")).map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let all: Vec<(&str, &str)> = m.columns.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let (main, tests_apart): (Vec<(&str, &str)>, Option<&str>) = match &m.test_path {
        Some(p) if m.format != Format::Tensorboard => {
            (all.iter().copied().filter(|(k, _)| !k.starts_with("test_")).collect(), Some(p.as_str()))
        }
        _ => (all.clone(), None),
    };
    let mut groups = vec![(m.path.as_str(), main, true)];
    if let Some(p) = tests_apart {
        groups.push((p, test_metrics, strict));
    }
    for (pattern, wanted, required) in groups {
        let files = glob(work, pattern);
        if files.is_empty() && !required {
            continue;
        }
        if files.is_empty() {
            return Err(format!("no file in the working folder matches `{pattern}`"));
        }
        for file in &files {
            match m.format {
                Format::Csv => super::csv_reader::read(file, m.x_column(), &wanted, &mut points)?,
                Format::Jsonl => super::jsonl_reader::read(file, m.x_column(), &wanted, strict, &mut points)?,
                Format::Tensorboard => super::tfevents::read(file, &wanted, &mut points)?,
            }
        }
        if m.format == Format::Tensorboard && strict {
            for (metric, tag) in &wanted {
                if points.get(metric).is_empty() {
                    let tags: Vec<&str> = points.tags.iter().map(String::as_str).collect();
                    return Err(format!(
                        "no scalar tagged `{tag}` ({metric}) in {pattern}; its tags: {}",
                        tags.join(", ")
                    ));
                }
            }
        }
    }
    let mut result = normalise::records(&points, m)?;
    if result.failure.is_none() && points.notes.iter().any(|n| n.contains("CRC")) {
        result.failure = Some(format!("its metric files are damaged: {}", points.notes.join("; ")));
    }
    Ok((result, points.notes))
}

/// The files under `root` whose path relative to it matches `pattern`
/// (`*` and `?` within a name, `**` across folders), sorted.
pub fn glob(root: &Path, pattern: &str) -> Vec<PathBuf> {
    let parts: Vec<&str> = pattern.split('/').filter(|p| !p.is_empty() && *p != ".").collect();
    let mut out = Vec::new();
    walk(root, &parts, &mut out);
    out.sort();
    out.dedup();
    out
}

fn walk(dir: &Path, parts: &[&str], out: &mut Vec<PathBuf>) {
    let Some((first, rest)) = parts.split_first() else { return };
    let Ok(entries) = fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().collect();
    entries.sort_by_key(|e| e.file_name());
    if *first == "**" {
        walk(dir, rest, out);
        for e in &entries {
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                walk(&e.path(), parts, out);
            }
        }
        return;
    }
    for e in entries {
        let name = e.file_name().to_string_lossy().into_owned();
        if !matches(first, &name) {
            continue;
        }
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        if rest.is_empty() && !is_dir {
            out.push(e.path());
        } else if is_dir {
            walk(&e.path(), rest, out);
        }
    }
}

/// Whether `name` matches the one-segment pattern `p` (`*`, `?`).
fn matches(p: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (p.chars().collect(), name.chars().collect());
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_match_names_and_folders() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        fs::create_dir_all(d.join("runs/a/b")).unwrap();
        for f in ["runs/a/events.out.tfevents.1.x", "runs/a/b/events.out.tfevents.2.y", "runs/a/other", "top.csv"] {
            fs::write(d.join(f), "").unwrap();
        }
        let rel = |v: Vec<PathBuf>| -> Vec<String> {
            v.into_iter().map(|p| p.strip_prefix(d).unwrap().display().to_string()).collect()
        };
        assert_eq!(
            rel(glob(d, "runs/**/events.out.tfevents.*")),
            ["runs/a/b/events.out.tfevents.2.y", "runs/a/events.out.tfevents.1.x"]
        );
        assert_eq!(rel(glob(d, "*.csv")), ["top.csv"]);
        assert_eq!(rel(glob(d, "runs/?/other")), ["runs/a/other"]);
        assert!(glob(d, "nothing/*").is_empty());
        assert!(matches("a*b*c", "axxbyyc") && !matches("a*b", "ac"));
    }
}

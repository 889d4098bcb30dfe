//! A run's time across every process that trains it. Each episode's
//! times.csv row is appended, as it ends, to `times.csv` in the run's
//! `.partial` folder; a process that resumes the run from the checkpoint of
//! episode E keeps the rows up to E (those after it are trained again) and
//! counts on from the last of them. So a run killed and resumed has a row for
//! every episode, and its duration is the time every process spent on the
//! episodes it kept.

use super::run_folder::{EpisodeEnd, Times, TIMES_HEADER};
use crate::train::Progress;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// One row of times.csv: seconds of training by the end of `episode`, and the
/// updates done and the seconds spent in them by then (absent for a program run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeRow {
    /// The episode.
    pub episode: usize,
    /// Seconds of training by its end, every process's.
    pub elapsed_s: f64,
    /// Updates done by then, and the seconds spent in them.
    pub updates: Option<(u64, f64)>,
}

impl TimeRow {
    /// The row as times.csv writes it.
    pub fn csv(&self) -> String {
        match self.updates {
            Some((n, s)) => format!("{},{:.3},{n},{s:.3}\n", self.episode, self.elapsed_s),
            None => format!("{},{:.3},,\n", self.episode, self.elapsed_s),
        }
    }

    fn parse(line: &str) -> Option<TimeRow> {
        let cells: Vec<&str> = line.split(',').collect();
        let [episode, elapsed, updates, update_s] = cells[..] else { return None };
        let updates = match (updates, update_s) {
            ("", "") => None,
            (n, s) => Some((n.parse().ok()?, s.parse().ok()?)),
        };
        Some(TimeRow { episode: episode.parse().ok()?, elapsed_s: elapsed.parse().ok()?, updates })
    }
}

/// The time rows of one process training a run, on top of those its predecessors kept.
#[derive(Debug)]
pub struct RunClock {
    file: PathBuf,
    started: SystemTime,
    /// The earlier processes' rows this one continues from (decided at its first episode).
    earlier: Option<Vec<TimeRow>>,
    processes: usize,
    ends: Vec<EpisodeEnd>,
    out: Option<File>,
}

impl RunClock {
    /// A process starting to train the run whose `.partial` folder is `dir`, now.
    pub fn start(dir: &Path) -> Self {
        RunClock {
            file: dir.join(super::TIMES_CSV),
            started: SystemTime::now(),
            earlier: None,
            processes: 1,
            ends: Vec::new(),
            out: None,
        }
    }

    /// Records the end of the episode `progress` reports, now. At the first, the
    /// earlier processes' rows before it are kept (none when the run starts afresh).
    pub fn episode(&mut self, progress: &Progress) {
        let end = EpisodeEnd::now(progress);
        if self.earlier.is_none() {
            let kept = self.resume_rows(end.episode);
            self.processes += kept.last().map_or(0, |_| previous_processes(&self.file));
            let mut text = format!("{TIMES_HEADER}# processes {}\n", self.processes);
            kept.iter().for_each(|r| text.push_str(&r.csv()));
            // Best effort: the rows are a record of time, not of what the run computes.
            self.out =
                fs::write(&self.file, text).ok().and_then(|_| OpenOptions::new().append(true).open(&self.file).ok());
            self.earlier = Some(kept);
        }
        let row = self.row(&end);
        if let Some(out) = &mut self.out {
            let _ = out.write_all(row.csv().as_bytes());
        }
        self.ends.push(end);
    }

    /// The earlier rows before `first`, the first episode this process trains.
    fn resume_rows(&self, first: usize) -> Vec<TimeRow> {
        let Ok(text) = fs::read_to_string(&self.file) else { return Vec::new() };
        let rows: Vec<TimeRow> = text.lines().filter_map(TimeRow::parse).filter(|r| r.episode < first).collect();
        // Whole: one row for each episode 1 … first − 1, in order.
        let whole = rows.iter().enumerate().all(|(i, r)| r.episode == i + 1) && rows.len() + 1 == first;
        if whole {
            rows
        } else {
            Vec::new()
        }
    }

    /// `end`'s row, counted on from the earlier processes' last.
    fn row(&self, end: &EpisodeEnd) -> TimeRow {
        let last = self.earlier.as_ref().and_then(|rows| rows.last().copied());
        let (t0, u0) = last.map_or((0.0, (0, 0.0)), |r| (r.elapsed_s, r.updates.unwrap_or((0, 0.0))));
        let elapsed = end.at.duration_since(self.started).unwrap_or_default().as_secs_f64();
        let updates = end.updates.map(|u| (u0.0 + u.updates, u0.1 + u.seconds));
        TimeRow { episode: end.episode, elapsed_s: t0 + elapsed, updates }
    }

    /// The run's times, every process's, ending now.
    pub fn finish(self) -> Times {
        let mut rows = self.earlier.clone().unwrap_or_default();
        rows.extend(self.ends.iter().map(|e| self.row(e)));
        let earlier_s = self.earlier.as_ref().and_then(|r| r.last()).map_or(0.0, |r| r.elapsed_s);
        Times {
            started: self.started,
            finished: SystemTime::now(),
            episode_ends: self.ends,
            rows,
            earlier_s,
            processes: self.processes,
        }
    }
}

/// How many processes the rows in `file` were written by.
fn previous_processes(file: &Path) -> usize {
    let text = fs::read_to_string(file).unwrap_or_default();
    text.lines().find_map(|l| l.strip_prefix("# processes ")).and_then(|n| n.trim().parse().ok()).unwrap_or(1)
}

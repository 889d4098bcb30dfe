//! Program runs: the user's own training command as a run of a sweep.
//!
//! A sweep file with a `program:` section trains nothing itself. Each run
//! fills the command template with its parameters, copies the sweep's input
//! files into a fresh working folder, runs the command there (stdout and
//! stderr into `program.log`), then reads the metrics the program wrote —
//! CSV, JSON lines or TensorBoard event files — and normalises them into the
//! same `episodes.csv` and `tests.csv` a built-in run writes. Report, check,
//! verify, status and the Slurm backend read those and need nothing else.
//!
//! The run id hashes the template, the parameters, the seed, the metric
//! mapping, the timeout and the SHA-256 of every input file: editing the
//! script makes new runs, editing a comment of the sweep file does not.

pub mod csv_reader;
pub mod jsonl_reader;
mod launch;
pub mod normalise;
pub mod template;
pub mod tfevents;

pub use launch::run;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;

/// Where input files are kept inside a sweep folder, named by their SHA-256,
/// so a run started later (or on a Slurm node, or by `verify`) uses exactly
/// the bytes its id was computed from.
pub const INPUTS_DIR: &str = "inputs";
/// The program's stdout and stderr, in the run folder.
pub const LOG_FILE: &str = "program.log";
/// The program's working folder: in the run's in-flight folder while it runs,
/// then in the run folder, as the program left it (its models, its logs).
pub const WORK_DIR: &str = "work";
/// Lines of the log's end quoted in a failed run's reason.
pub const LOG_TAIL_LINES: usize = 20;

/// The `program:` section of a sweep, resolved for one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgramSpec {
    /// The command template as written: `{name}` is replaced by the run's
    /// parameter `name` (or `seed`, or `rlsweep`: this executable's path).
    pub command: Vec<String>,
    /// The run's parameters: grid values, `params` and overrides, by dotted name.
    pub params: BTreeMap<String, Value>,
    /// Input files, relative to the sweep file's folder, with the SHA-256 of their content.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inputs: BTreeMap<String, String>,
    /// Where the metrics are and which column or tag is which.
    pub metrics: MetricsSpec,
    /// Seconds the program may run before it is killed and the run fails.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout_s: Option<f64>,
    /// The sweep file's folder (absolute), where `inputs` are read; not part
    /// of the run id, so a moved project keeps its runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_dir: Option<std::path::PathBuf>,
}

/// The file format of a program's metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object per line.
    Jsonl,
    /// TensorBoard event files (TFRecord framing, `Event` protobufs).
    Tensorboard,
}

impl Format {
    /// Every valid name, as written in sweep files.
    pub const NAMES: [&'static str; 3] = ["csv", "jsonl", "tensorboard"];
}

/// What the x of the metrics counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum XUnit {
    /// Training episodes, numbered from 1.
    Episode,
    /// Environment steps done so far (CleanRL's `global_step`): the report
    /// aligns runs on a common grid of steps.
    GlobalStep,
}

impl XUnit {
    /// Every valid name, as written in sweep files.
    pub const NAMES: [&'static str; 2] = ["episode", "global_step"];
}

impl fmt::Display for XUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            XUnit::Episode => "episode",
            XUnit::GlobalStep => "global_step",
        })
    }
}

/// Where a program's metrics are, and the column (CSV), key (JSON lines) or
/// tag (TensorBoard) of each rlsweep metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// File format.
    pub format: Format,
    /// Glob of the metric files, relative to the working folder (`*`, `?`, `**`).
    pub path: String,
    /// Glob of the test metrics' files when they are not in `path` (CSV, JSON lines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_path: Option<String>,
    /// What x counts.
    pub x: XUnit,
    /// The column or key holding x (CSV, JSON lines); TensorBoard uses the event's step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_column: Option<String>,
    /// Each mapped rlsweep metric ([`METRICS`]) and its column, key or tag.
    pub columns: BTreeMap<String, String>,
}

/// The rlsweep metrics a program's output can be mapped to, and what each is.
pub const METRICS: [(&str, &str); 7] = [
    ("episode_return", "the return of each training episode (required)"),
    ("episode_steps", "the length of each training episode, in steps"),
    ("test_return", "the mean return of each test phase"),
    ("test_std", "the standard deviation of a test phase's returns"),
    ("test_min", "the lowest return of a test phase"),
    ("test_max", "the highest return of a test phase"),
    ("test_steps", "the mean episode length of a test phase"),
];

impl MetricsSpec {
    /// The column, key or tag of metric `name`, if mapped.
    pub fn column(&self, name: &str) -> Option<&str> {
        self.columns.get(name).map(String::as_str)
    }

    /// The column or key of x in CSV and JSON lines.
    pub fn x_column(&self) -> &str {
        self.x_column.as_deref().unwrap_or(match self.x {
            XUnit::Episode => "episode",
            XUnit::GlobalStep => "global_step",
        })
    }
}

impl ProgramSpec {
    /// The value of parameter `env` as text, when the program has one: the
    /// report groups and normalises by it as it does a built-in run's environment.
    pub fn env(&self) -> Option<String> {
        self.params.get("env").map(|v| match v {
            Value::String(s) => s.clone(),
            other => other.to_string(),
        })
    }
}

//! The `program:` section of a sweep file, validated with located errors.
//!
//! ```yaml
//! program:
//!   command: [python, train.py, --seed, "{seed}", --learning-rate, "{lr}"]
//!   inputs: [train.py]
//!   metrics: {format: tensorboard, path: "runs/**/events.out.tfevents.*", x: global_step,
//!             episode_return: charts/episodic_return}
//!   timeout: 2h
//! ```

use super::{display, Validator};
use crate::program::{template, Format, MetricsSpec, ProgramSpec, XUnit, METRICS};
use crate::spec::yaml::{Kind, Mark, Node};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

const KEYS: [&str; 4] = ["command", "inputs", "metrics", "timeout"];
const METRIC_SETTINGS: [&str; 5] = ["format", "path", "test_path", "x", "x_column"];

/// The section as written, before it meets each run's parameters.
#[derive(Debug, Clone)]
pub(super) struct Template {
    /// The command's arguments with where each was written.
    pub command: Vec<(String, Mark)>,
    pub inputs: BTreeMap<String, String>,
    pub metrics: MetricsSpec,
    pub timeout_s: Option<f64>,
    pub source_dir: std::path::PathBuf,
}

impl Template {
    /// The program of one run with parameters `params`; unknown placeholders are reported.
    pub fn resolve(&self, v: &mut Validator, params: &BTreeMap<String, Value>) -> ProgramSpec {
        let mut known: Vec<&str> = params.keys().map(String::as_str).collect();
        known.extend(template::BUILT_IN);
        for (arg, mark) in &self.command {
            for name in template::placeholders(arg).unwrap_or_default() {
                if !known.contains(&name.as_str()) {
                    let choices: Vec<String> = known.iter().map(|k| format!("{{{k}}}")).collect();
                    let choices: Vec<&str> = choices.iter().map(String::as_str).collect();
                    v.unknown(*mark, &format!("{{{name}}}"), "placeholder (a parameter of the run)", &choices);
                }
            }
        }
        ProgramSpec {
            command: self.command.iter().map(|(a, _)| a.clone()).collect(),
            params: params.clone(),
            inputs: self.inputs.clone(),
            metrics: self.metrics.clone(),
            timeout_s: self.timeout_s,
            source_dir: Some(self.source_dir.clone()),
        }
    }
}

impl Validator {
    pub(super) fn program(&mut self, node: &Node) -> Option<Template> {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`program` must be a mapping of command, inputs, metrics, timeout");
            return None;
        };
        let get = |k: &str| entries.iter().find(|(key, ..)| key == k).map(|(_, _, n)| n);
        for (key, mark, _) in entries {
            if !KEYS.contains(&key.as_str()) {
                self.unknown(*mark, key, "program setting", &KEYS);
            }
        }
        let base = self.base.clone();
        let source_dir = std::path::absolute(&base).unwrap_or(base);
        let inputs = get("inputs").map(|n| self.inputs(n, &source_dir)).unwrap_or_default();
        let command = match get("command") {
            Some(n) => self.command(n, &inputs),
            None => {
                self.err(node.mark, "`program` needs `command`, e.g. [python, train.py, --seed, \"{seed}\"]");
                None
            }
        };
        let metrics = match get("metrics") {
            Some(n) => self.metrics(n),
            None => {
                self.err(node.mark, "`program` needs `metrics` (where the program logs its returns)");
                None
            }
        };
        let timeout_s = get("timeout").and_then(|n| self.timeout(n));
        Some(Template { command: command?, inputs, metrics: metrics?, timeout_s, source_dir })
    }

    fn command(&mut self, node: &Node, inputs: &BTreeMap<String, String>) -> Option<Vec<(String, Mark)>> {
        let Kind::Seq(items) = &node.kind else {
            self.err(node.mark, "`command` must be a list of arguments, e.g. [python, train.py, --seed, \"{seed}\"]");
            return None;
        };
        if items.is_empty() {
            self.err(node.mark, "`command` is empty: give at least the program to run");
            return None;
        }
        let mut out = Vec::new();
        for item in items {
            let arg = match item.to_json() {
                Value::String(s) => s,
                v @ (Value::Number(_) | Value::Bool(_)) => v.to_string(),
                _ => {
                    self.err(item.mark, format!("a command argument must be text, not {}", item.type_name()));
                    continue;
                }
            };
            if let Err(why) = template::placeholders(&arg) {
                self.err(item.mark, why);
            }
            out.push((arg, item.mark));
        }
        let (program, mark) = out.first()?.clone();
        if program == "{rlsweep}" || template::placeholders(&program).is_ok_and(|p| !p.is_empty()) {
            return Some(out);
        }
        let found = if program.contains('/') {
            Path::new(&program).is_absolute() && Path::new(&program).is_file()
                || inputs.contains_key(program.trim_start_matches("./"))
        } else {
            on_path(&program)
        };
        if !found {
            let why = if program.contains('/') {
                format!("program `{program}` is neither an existing absolute path nor one of `inputs` (which are copied into the run's working folder)")
            } else {
                format!("program `{program}` is not found on PATH ({})", std::env::var("PATH").unwrap_or_default())
            };
            self.err(mark, why);
        }
        Some(out)
    }

    fn inputs(&mut self, node: &Node, base: &Path) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        let Kind::Seq(items) = &node.kind else {
            self.err(node.mark, "`inputs` must be a list of files, relative to the sweep file's folder");
            return out;
        };
        for item in items {
            let Value::String(name) = item.to_json() else {
                self.err(item.mark, format!("an input is a file name, not {}", item.type_name()));
                continue;
            };
            let name = name.trim_start_matches("./").to_owned();
            if Path::new(&name).is_absolute() || name.split('/').any(|p| p == "..") {
                self.err(item.mark, format!("input `{name}` must be inside the sweep file's folder (it is copied to the same place in the working folder)"));
                continue;
            }
            match std::fs::read(base.join(&name)) {
                Ok(bytes) => {
                    out.insert(name, crate::store::sha256_hex(&bytes));
                }
                Err(e) => self.err(item.mark, format!("cannot read input `{name}`: {e}")),
            }
        }
        out
    }

    fn metrics(&mut self, node: &Node) -> Option<MetricsSpec> {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`metrics` must be a mapping {format, path, x, episode_return, …}");
            return None;
        };
        let mut choices: Vec<&str> = METRIC_SETTINGS.to_vec();
        choices.extend(METRICS.iter().map(|(m, _)| *m));
        let (mut format, mut path, mut test_path, mut x, mut x_column) = (None, None, None, None, None);
        let mut columns = BTreeMap::new();
        for (key, mark, value) in entries {
            if !choices.contains(&key.as_str()) {
                self.unknown(*mark, key, "metrics setting", &choices);
                continue;
            }
            let text = match value.to_json() {
                Value::String(s) if !s.trim().is_empty() => s,
                _ => {
                    let what = METRICS
                        .iter()
                        .find(|(m, _)| m == key)
                        .map_or("a value", |_| "the column, key or tag it is read from");
                    // An empty value has no place of its own: point at its key.
                    let at = if matches!(value.to_json(), Value::Null) { *mark } else { value.mark };
                    self.err(at, format!("`metrics.{key}` must name {what}, not {}", display_node(value)));
                    continue;
                }
            };
            match key.as_str() {
                "format" => match text.as_str() {
                    "csv" => format = Some(Format::Csv),
                    "jsonl" => format = Some(Format::Jsonl),
                    "tensorboard" => format = Some(Format::Tensorboard),
                    other => self.unknown(value.mark, other, "metrics format", &Format::NAMES),
                },
                "x" => match text.as_str() {
                    "episode" => x = Some(XUnit::Episode),
                    "global_step" => x = Some(XUnit::GlobalStep),
                    other => self.unknown(value.mark, other, "x", &XUnit::NAMES),
                },
                "path" | "test_path" if Path::new(&text).is_absolute() || text.split('/').any(|p| p == "..") => {
                    self.err(
                        value.mark,
                        format!("`metrics.{key}` `{text}` must be a glob inside the run's working folder (no absolute path, no `..`)"),
                    );
                }
                "path" => path = Some(text),
                "test_path" => test_path = Some(text),
                "x_column" => x_column = Some(text),
                metric => {
                    columns.insert(metric.to_owned(), text);
                }
            }
        }
        let need = |v: &mut Self, ok: bool, what: &str| {
            if !ok {
                v.err(node.mark, format!("`metrics` needs {what}"));
            }
        };
        need(self, entries.iter().any(|(k, ..)| k == "format"), "`format` (csv, jsonl or tensorboard)");
        need(
            self,
            entries.iter().any(|(k, ..)| k == "path"),
            "`path` (a glob of the metric files in the working folder)",
        );
        need(self, entries.iter().any(|(k, ..)| k == "x"), "`x` (episode or global_step)");
        if x == Some(XUnit::GlobalStep) {
            if let Some((_, mark, _)) = entries.iter().find(|(k, ..)| k == "episode_steps") {
                self.err(*mark, "`episode_steps` is for `x: episode`; with `x: global_step` an episode's length is the difference of consecutive x");
            }
        }
        need(
            self,
            entries.iter().any(|(k, ..)| k == "episode_return"),
            "`episode_return` (the column, key or tag of each training episode's return)",
        );
        Some(MetricsSpec { format: format?, path: path?, test_path, x: x?, x_column, columns: columns.clone() })
            .filter(|_| columns.contains_key("episode_return"))
    }

    fn timeout(&mut self, node: &Node) -> Option<f64> {
        let seconds = match node.to_json() {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => humantime::parse_duration(&s).ok().map(|d| d.as_secs_f64()),
            _ => None,
        };
        match seconds {
            Some(s) if s > 0.0 && s.is_finite() => Some(s),
            _ => {
                self.err(
                    node.mark,
                    format!(
                        "`timeout` must be a duration such as 90s, 30m or 2h (or seconds), not {}",
                        display_node(node)
                    ),
                );
                None
            }
        }
    }
}

fn display_node(node: &Node) -> String {
    match node.to_json() {
        Value::Null => "empty".to_owned(),
        Value::String(s) if s.trim().is_empty() => "an empty string".to_owned(),
        v => format!("`{}`", display(&v)),
    }
}

/// Whether `program` is an executable file in a folder of PATH.
fn on_path(program: &str) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::env::var_os("PATH").is_some_and(|path| {
        std::env::split_paths(&path).any(|dir| {
            std::fs::metadata(dir.join(program)).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
    })
}

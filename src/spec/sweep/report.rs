//! The `report:` section of a sweep file (what the report computes), validated with located errors.

use super::{display, Sweep, Validator};
use crate::envs::EnvId;
use crate::spec::reference::{self, Reference};
use crate::spec::yaml::{Kind, Node};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;

/// What the report computes (the sweep's `report:` section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportSpec {
    /// Final return of a run = mean of its last `last_tests` test phases.
    pub last_tests: usize,
    /// Reference scores per environment name: a score s becomes
    /// (s − min) / (max − min), so 0 = `min`, 1 = `max`, and environments aggregate.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub normalize: BTreeMap<String, ScoreRange>,
    /// Reference curves drawn beside the configurations they belong to.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub references: Vec<Reference>,
    /// Paragraphs of plain text for the report's "Notes" section: how the
    /// settings were chosen, conventions that change the numbers.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Spacing, in environment steps, of the common grid that runs logging
    /// against steps (`x: global_step`) are aligned on; absent: a hundredth
    /// of the longest run, rounded up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_grid: Option<u64>,
}

/// The reference scores of one environment (returns).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoreRange {
    /// The score that normalises to 0 (e.g. a random policy's).
    pub min: f64,
    /// The score that normalises to 1 (e.g. a solved task's).
    pub max: f64,
}

impl Default for ReportSpec {
    fn default() -> Self {
        ReportSpec {
            last_tests: 3,
            normalize: BTreeMap::new(),
            references: Vec::new(),
            notes: Vec::new(),
            step_grid: None,
        }
    }
}

impl Validator {
    pub(super) fn report(&mut self, node: &Node) -> Option<ReportSpec> {
        let mut report = ReportSpec::default();
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`report` must be a mapping, e.g. {final_return: {last_tests: 3}}");
            return None;
        };
        for (key, mark, value) in entries {
            match key.as_str() {
                "final_return" => self.final_return(value, &mut report),
                "normalize" => self.normalize(value, &mut report),
                "references" => self.references(value, &mut report),
                "notes" => self.notes(value, &mut report),
                "step_grid" => match value.to_json().as_u64() {
                    Some(k @ 1..) => report.step_grid = Some(k),
                    _ => self.err(value.mark, "`step_grid` must be a whole number of environment steps ≥ 1"),
                },
                _ => self.unknown(
                    *mark,
                    key,
                    "report setting",
                    &["final_return", "normalize", "references", "notes", "step_grid"],
                ),
            }
        }
        Some(report)
    }

    fn final_return(&mut self, value: &Node, report: &mut ReportSpec) {
        let Kind::Map(inner) = &value.kind else {
            self.err(value.mark, "`final_return` must be a mapping, e.g. {last_tests: 3}");
            return;
        };
        for (key, mark, value) in inner {
            if key != "last_tests" {
                self.unknown(*mark, key, "final_return setting", &["last_tests"]);
                continue;
            }
            match value.to_json().as_u64() {
                Some(k @ 1..) => report.last_tests = k as usize,
                _ => self.err(value.mark, "`last_tests` must be a whole number ≥ 1 (test phases averaged per run)"),
            }
        }
    }

    /// `notes: ["a paragraph", …]`.
    fn notes(&mut self, value: &Node, report: &mut ReportSpec) {
        let Kind::Seq(items) = &value.kind else {
            self.err(value.mark, "`notes` must be a list of paragraphs (strings)");
            return;
        };
        for item in items {
            match item.to_json() {
                Value::String(text) if !text.trim().is_empty() => report.notes.push(text),
                _ => self.err(item.mark, format!("a note must be a paragraph of text, not {}", item.type_name())),
            }
        }
    }

    /// `normalize: {Pendulum-v0: {min: -1600, max: -150}, …}`.
    fn normalize(&mut self, value: &Node, report: &mut ReportSpec) {
        const EXAMPLE: &str = "e.g. {Pendulum-v0: {min: -1600, max: -150}}";
        let Kind::Map(envs) = &value.kind else {
            self.err(value.mark, format!("`normalize` must map environment names to reference scores, {EXAMPLE}"));
            return;
        };
        for (env, mark, range) in envs {
            // A program's environments are its own (its `env` parameter).
            if !self.program_mode && !EnvId::NAMES.contains(&env.as_str()) {
                self.unknown(*mark, env, "environment", &EnvId::NAMES);
                continue;
            }
            let Kind::Map(bounds) = &range.kind else {
                self.err(range.mark, format!("`normalize.{env}` must be a mapping {{min: …, max: …}}, {EXAMPLE}"));
                continue;
            };
            let (mut min, mut max) = (None, None);
            for (key, mark, v) in bounds {
                let slot = match key.as_str() {
                    "min" => &mut min,
                    "max" => &mut max,
                    _ => {
                        self.unknown(*mark, key, "reference score", &["min", "max"]);
                        continue;
                    }
                };
                match v.to_json().as_f64().filter(|x| x.is_finite()) {
                    Some(x) => *slot = Some(x),
                    None => self.err(v.mark, format!("`normalize.{env}.{key}` must be a number (a return)")),
                }
            }
            match (min, max) {
                (Some(min), Some(max)) if max > min => {
                    report.normalize.insert(env.clone(), ScoreRange { min, max });
                }
                (Some(_), Some(_)) => self.err(range.mark, format!("`normalize.{env}`: `max` must be above `min`")),
                _ => self.err(range.mark, format!("`normalize.{env}` needs both `min` and `max`, {EXAMPLE}")),
            }
        }
    }

    /// `references: [{label: study, file: curves.csv, metric: test_return, config: {algorithm: ddpg}, runs: 10}, …]`.
    fn references(&mut self, value: &Node, report: &mut ReportSpec) {
        const KEYS: [&str; 5] = ["label", "file", "metric", "config", "runs"];
        let Kind::Seq(items) = &value.kind else {
            self.err(value.mark, "`references` must be a list of {label, file, metric, config, runs}");
            return;
        };
        for item in items {
            let Kind::Map(entries) = &item.kind else {
                self.err(item.mark, "a reference must be a mapping {label, file, metric, config, runs}");
                continue;
            };
            let get = |k: &str| entries.iter().find(|(key, ..)| key == k).map(|(_, _, n)| n);
            for (key, mark, _) in entries {
                if !KEYS.contains(&key.as_str()) {
                    self.unknown(*mark, key, "reference setting", &KEYS);
                }
            }
            let text = |v: &mut Self, k: &str| match get(k).map(Node::to_json) {
                Some(Value::String(s)) if !s.is_empty() => Some(s),
                Some(_) => {
                    v.err(get(k).expect("present").mark, format!("reference `{k}` must be a non-empty string"));
                    None
                }
                None => {
                    v.err(item.mark, format!("a reference needs `{k}`"));
                    None
                }
            };
            let (label, file, metric) = (text(self, "label"), text(self, "file"), text(self, "metric"));
            if let Some(m) = &metric {
                if !reference::METRICS.contains(&m.as_str()) {
                    self.unknown(get("metric").expect("present").mark, m, "reference metric", &reference::METRICS);
                }
            }
            let runs = match get("runs") {
                None => None,
                Some(n) => match n.to_json().as_u64() {
                    Some(k @ 1..) => Some(k as usize),
                    _ => {
                        self.err(
                            n.mark,
                            "reference `runs` must be a whole number ≥ 1 (the runs its statistics are over)",
                        );
                        None
                    }
                },
            };
            let mut config = BTreeMap::new();
            let mut config_mark = None;
            match get("config") {
                Some(node @ Node { kind: Kind::Map(pairs), .. }) => {
                    for (axis, _, v) in pairs {
                        config.insert(axis.clone(), display(&v.to_json()));
                    }
                    config_mark = Some(node.mark);
                }
                Some(node) => {
                    self.err(node.mark, "reference `config` must map grid axes to values, e.g. {algorithm: ddpg}")
                }
                None => self.err(item.mark, "a reference needs `config` (the grid values of its configuration)"),
            }
            let rows = file.as_ref().and_then(|f| match reference::read_rows(&self.base.join(f)) {
                Ok(rows) => Some(rows),
                Err(message) => {
                    self.err(get("file").expect("present").mark, format!("bad reference file: {message}"));
                    None
                }
            });
            if let (Some(label), Some(file), Some(metric), Some(rows), Some(mark)) =
                (label, file, metric, rows, config_mark)
            {
                report.references.push(Reference { label, file, metric, config, runs, rows });
                self.reference_marks.push(mark);
            }
        }
    }

    /// Every reference must belong to a configuration of the grid.
    pub(super) fn check_references(&mut self, sweep: &Sweep) {
        for (r, mark) in sweep.report.references.iter().zip(self.reference_marks.clone()) {
            for axis in r.config.keys() {
                if !sweep.axes.contains(axis) {
                    let axes: Vec<&str> = sweep.axes.iter().map(String::as_str).collect();
                    self.unknown(mark, axis, "grid axis", &axes);
                }
            }
            if r.config.keys().all(|a| sweep.axes.contains(a)) && !sweep.runs.iter().any(|run| r.matches(&run.config)) {
                let wanted: Vec<String> = r.config.iter().map(|(a, v)| format!("{a}={v}")).collect();
                self.err(
                    mark,
                    format!("reference `{}`: no configuration of the grid is {}", r.label, wanted.join(" ")),
                );
            }
        }
    }
}

//! Sweep files: a grid of RunSpecs in YAML, validated with located errors and
//! expanded into runs in a stable order. The schema is documented in
//! `sweeps/README.md`.
//!
//! ```yaml
//! name: pendulum
//! env: Pendulum-v0
//! seeds: 20                   # seeds 0..19, or an explicit list
//! grid:                       # cartesian product, first axis slowest
//!   algorithm: [ddpg, sac]
//!   replay: [uniform, prioritized]
//! params: {episodes: 300}     # any RunSpec field, nested or dotted (test.n_tests)
//! overrides:                  # applied, in order, to the grid points they match
//!   - match: {algorithm: sac}
//!     set: {alpha: 0.2}
//! report: {final_return: {last_tests: 3}, normalize: {Pendulum-v0: {min: -1600, max: -150}}}
//! ```

mod overrides;
mod program;
mod report;
mod search;
pub use search::parse_with_proposals;

use crate::search::plan::{Role, SearchPlan};
use overrides::{Changes, Override};
pub use report::{ReportSpec, ScoreRange};

use super::yaml::{self, Kind, Mark, Node};
use super::{run_id, RunSpec};
use crate::error::{Error, Located};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Most grid points a sweep may expand to.
pub const MAX_GRID_POINTS: usize = 10_000;
/// Most runs (grid points × seeds) a sweep may expand to.
pub const MAX_RUNS: usize = 100_000;

const TOP_KEYS: [&str; 11] =
    ["name", "description", "env", "seeds", "grid", "exclude", "params", "overrides", "report", "program", "search"];

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// Run id: SHA-256 of the canonical spec.
    pub id: String,
    /// Configuration key: a hash of everything but the seed (groups seeds in the report).
    pub config_key: String,
    /// Human label of the configuration: its grid values, e.g. `algorithm=sac replay=uniform`.
    pub config: String,
    /// The seed.
    pub seed: u64,
    /// The resolved spec.
    pub spec: RunSpec,
    /// A search's run: a rung's or a held-out one (absent in a grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<Role>,
    /// Keep the checkpoint written after the last episode (a rung run that
    /// may be continued), in `runs/<id>.last.partial/`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub keep_checkpoint: bool,
}

/// A validated, expanded sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Name (also the default output folder, `reports/<name>/`).
    pub name: String,
    /// Free text for the report's title.
    pub description: String,
    /// The grid axes (dotted paths), in file order.
    pub axes: Vec<String>,
    /// Report settings.
    pub report: ReportSpec,
    /// Every run: grid points in order (last axis fastest), seeds within each.
    /// A search's are the runs planned so far: its first rung's, then each
    /// rung's as it is decided, then the held-out runs.
    pub runs: Vec<PlannedRun>,
    /// The search, when the file has a `search:` section.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchPlan>,
}

/// Reads, validates and expands a sweep file. Every problem is reported at
/// once, each with its line and column ([`Error::BadSweep`]).
pub fn load_sweep(path: &Path) -> Result<Sweep, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    parse_sweep(&text, path)
}

/// [`load_sweep`] on text already read; `path` is only used in messages.
pub fn parse_sweep(text: &str, path: &Path) -> Result<Sweep, Error> {
    search::parse_with_proposals(text, path, &[])
}

/// The configuration key of a spec: 16 hex digits of the SHA-256 of its
/// canonical JSON without the seed.
pub fn config_key(spec: &RunSpec) -> String {
    let mut v = serde_json::to_value(spec).expect("a RunSpec serialises");
    v.as_object_mut().expect("a RunSpec is an object").remove("seed");
    let without_seed: RunSpec = serde_json::from_value(v).expect("the rest of a RunSpec deserialises");
    run_id(&RunSpec { seed: 0, ..without_seed })[..16].to_owned()
}

/// A value assigned to a field, and where in the file.
#[derive(Debug, Clone)]
struct Setting {
    path: String,
    value: Value,
    mark: Mark,
}

#[derive(Default)]
struct Validator {
    problems: BTreeSet<Located>,
    /// The sweep file's folder: reference files are named relative to it.
    base: std::path::PathBuf,
    /// Where each reference's `config` was written, to locate a match that fails.
    reference_marks: Vec<Mark>,
    /// Whether the sweep has a `program:` section: its parameters are the
    /// program's own, not RunSpec fields.
    program_mode: bool,
    /// A TPE search's proposed points (of the unit cube), after its Sobol ones.
    proposals: Vec<Vec<f64>>,
}

impl Validator {
    fn err(&mut self, mark: Mark, message: impl Into<String>) {
        self.problems.insert(Located { mark, message: message.into() });
    }

    fn sweep(&mut self, text: &str) -> Option<Sweep> {
        let root = match yaml::parse(text) {
            Ok(Some(root)) => root,
            Ok(None) => {
                self.err(Mark::START, "the sweep file is empty; it needs at least `name` and `grid` or `params`");
                return None;
            }
            Err((mark, message)) => {
                self.err(mark, message);
                return None;
            }
        };
        let Kind::Map(entries) = &root.kind else {
            self.err(
                root.mark,
                format!("a sweep file is a mapping of {}, not {}", TOP_KEYS.join(", "), root.type_name()),
            );
            return None;
        };
        let mut name = None;
        let mut name_given = false;
        let mut description = String::new();
        let mut seeds = vec![0u64];
        let mut settings = Vec::new();
        let mut axes: Vec<(Setting, Vec<(Value, Mark)>)> = Vec::new();
        let (mut overrides, mut excludes) = (Vec::new(), Vec::new());
        let mut report = ReportSpec::default();
        let (mut section, mut seeds_mark) = (None, None);
        let program_node = entries.iter().find(|(key, ..)| key == "program").map(|(_, _, n)| n);
        self.program_mode = program_node.is_some();
        let template = program_node.and_then(|n| self.program(n));
        for (key, key_mark, node) in entries {
            match key.as_str() {
                "name" => {
                    name_given = true;
                    name = self.name(node);
                }
                "description" => match node.to_json() {
                    Value::String(s) => description = s,
                    _ => self.err(node.mark, format!("`description` must be a string, not {}", node.type_name())),
                },
                "env" => settings.extend(self.setting("env", node)),
                "seeds" => {
                    seeds_mark = Some(node.mark);
                    seeds = self.seeds(node).unwrap_or_default();
                }
                "search" => section = self.search(node),
                "grid" => axes = self.grid(node),
                "params" => self.fields(node, "", &mut |v, path, n| settings.extend(v.setting(path, n))),
                "overrides" => overrides = self.overrides(node),
                "exclude" => excludes = self.excludes(node),
                "report" => report = self.report(node).unwrap_or_default(),
                "program" => {}
                other => self.unknown(*key_mark, other, "top-level key", &TOP_KEYS),
            }
        }
        let Some(name) = name else {
            if !name_given {
                self.err(root.mark, "the sweep has no `name` (it names the output folder reports/<name>/)");
            }
            return None;
        };
        // The same field set twice outside the grid: the second silently winning would hide a mistake.
        let mut seen: BTreeMap<&str, Mark> = BTreeMap::new();
        for s in &settings {
            if let Some(first) = seen.insert(&s.path, s.mark) {
                self.err(s.mark, format!("`{}` is set twice (first at {}:{})", s.path, first.line, first.column));
            }
            if let Some((axis, _)) = axes.iter().find(|(a, _)| a.path == s.path) {
                self.err(s.mark, format!("`{}` is both a grid axis (line {}) and a parameter", s.path, axis.mark.line));
            }
        }
        // Expand even with problems above: value problems (batch_size 0 …) are reported in the same pass.
        if self.program_mode && template.is_none() {
            return None;
        }
        let changes = Changes { excludes, overrides };
        if let Some(section) = section {
            if let Some(mark) = seeds_mark {
                self.err(
                    mark,
                    "a search's seeds are `search.tuning_seeds` and `search.final.seeds`; leave `seeds` out",
                );
            }
            if let Some(s) = settings.iter().find(|s| s.path == section.unit) {
                self.err(s.mark, format!("`{}` is set by the search's scheduler; leave it out", s.path));
                return None;
            }
            let default_objective = crate::search::objective::Objective::LastTests(report.last_tests);
            let template = template.as_ref();
            let mut expand = |v: &mut Self, with: Vec<Setting>| {
                let (name, description) = (name.clone(), description.clone());
                v.expand(name, description, vec![0], with, axes.clone(), changes.clone(), report.clone(), template)
            };
            let (plan, mut axes) = self.search_plan(&section, &settings, &mut expand, default_objective)?;
            let all: Vec<usize> = (0..plan.configs.len()).collect();
            let runs = plan.rung_runs(0, &all);
            for p in &plan.params {
                axes.extend(p.sets.iter().filter(|s| !axes.contains(s)).cloned().collect::<Vec<_>>());
            }
            let sweep = Sweep { name, description, axes, report, runs, search: Some(plan) };
            self.check_references(&sweep);
            return Some(sweep);
        }
        let sweep = self.expand(name, description, seeds, settings, axes, changes, report, template.as_ref())?;
        self.check_references(&sweep);
        Some(sweep)
    }

    #[allow(clippy::too_many_arguments)]
    fn expand(
        &mut self,
        name: String,
        description: String,
        seeds: Vec<u64>,
        settings: Vec<Setting>,
        axes: Vec<(Setting, Vec<(Value, Mark)>)>,
        changes: Changes,
        report: ReportSpec,
        template: Option<&program::Template>,
    ) -> Option<Sweep> {
        let points: usize = axes.iter().map(|(_, values)| values.len()).product();
        if points > MAX_GRID_POINTS || points.saturating_mul(seeds.len()) > MAX_RUNS {
            let mark = axes.first().map_or(Mark::START, |(a, _)| a.mark);
            self.err(
                mark,
                format!("the grid expands to {points} points × {} seeds; at most {MAX_GRID_POINTS} points and {MAX_RUNS} runs", seeds.len()),
            );
            return None;
        }
        let mut base = match template {
            Some(_) => Value::Object(Default::default()),
            None => serde_json::to_value(RunSpec::default()).expect("a RunSpec serialises"),
        };
        let program_mode = self.program_mode;
        let set_path = |value: &mut Value, path: &str, new: Value| match program_mode {
            true => {
                value.as_object_mut().expect("program parameters are an object").insert(path.to_owned(), new);
            }
            false => set_path(value, path, new),
        };
        let get_path = |value: &'_ Value, path: &str| -> Option<Value> {
            match program_mode {
                true => value.get(path).cloned(),
                false => get_path(value, path).cloned(),
            }
        };
        let mut origin: BTreeMap<String, Mark> = BTreeMap::new();
        for s in &settings {
            set_path(&mut base, &s.path, s.value.clone());
            origin.insert(s.path.clone(), s.mark);
        }
        let Changes { excludes, overrides } = changes;
        let mut used = vec![false; overrides.len()];
        let mut excluded = vec![false; excludes.len()];
        let mut runs = Vec::new();
        let mut ids = BTreeMap::new();
        for point in 0..points {
            let mut value = base.clone();
            let mut origin = origin.clone();
            let mut label = Vec::new();
            let mut rest = point;
            let mut choice = vec![0; axes.len()];
            for (i, (_, values)) in axes.iter().enumerate().rev() {
                choice[i] = rest % values.len();
                rest /= values.len();
            }
            for ((axis, values), &c) in axes.iter().zip(&choice) {
                let (v, mark) = &values[c];
                set_path(&mut value, &axis.path, v.clone());
                origin.insert(axis.path.clone(), *mark);
                label.push(format!("{}={}", axis.path, display(v)));
            }
            let matches = |o: &Override, value: &Value| {
                o.when.iter().all(|(path, any)| get_path(value, path).is_some_and(|v| any.contains(&v)))
            };
            if let Some(e) = excludes.iter().position(|e| matches(e, &value)) {
                excluded[e] = true;
                continue;
            }
            for (o, used) in overrides.iter().zip(&mut used) {
                if matches(o, &value) {
                    *used = true;
                    for s in &o.set {
                        set_path(&mut value, &s.path, s.value.clone());
                        origin.insert(s.path.clone(), s.mark);
                    }
                }
            }
            let value = match template {
                Some(t) => {
                    let params: BTreeMap<String, Value> =
                        value.as_object().expect("an object").iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                    let program = t.resolve(self, &params);
                    serde_json::to_value(RunSpec { program: Some(program), ..RunSpec::default() })
                        .expect("a RunSpec serialises")
                }
                None => value,
            };
            let spec: RunSpec = match serde_json::from_value(value) {
                Ok(spec) => spec,
                Err(e) => {
                    self.err(Mark::START, format!("grid point {} does not form a valid run: {e}", label.join(" ")));
                    continue;
                }
            };
            for problem in spec.problems() {
                let mark = problem.fields.iter().find_map(|f| origin.get(*f)).copied().unwrap_or(Mark::START);
                let at = if label.is_empty() { String::new() } else { format!(" (grid point {})", label.join(" ")) };
                self.err(mark, format!("{}{at}", problem.message));
            }
            let config = if label.is_empty() { name.clone() } else { label.join(" ") };
            let key = config_key(&spec);
            for &seed in &seeds {
                let spec = RunSpec { seed, ..spec.clone() };
                let id = run_id(&spec);
                if let Some(other) = ids.insert(id.clone(), config.clone()) {
                    let mark = axes.first().map_or(Mark::START, |(a, _)| a.mark);
                    self.err(
                        mark,
                        format!("grid points `{other}` and `{config}` resolve to the same run (seed {seed})"),
                    );
                }
                runs.push(PlannedRun {
                    id,
                    config_key: key.clone(),
                    config: config.clone(),
                    seed,
                    spec,
                    role: None,
                    keep_checkpoint: false,
                });
            }
        }
        for (o, used) in overrides.iter().zip(used) {
            if !used {
                self.err(o.mark, "this override matches no grid point (check its `match` values)");
            }
        }
        for (e, used) in excludes.iter().zip(excluded) {
            if !used {
                self.err(e.mark, "this exclude matches no grid point (check its values)");
            }
        }
        let axes = axes.into_iter().map(|(a, _)| a.path).collect();
        Some(Sweep { name, description, axes, report, runs, search: None })
    }

    fn name(&mut self, node: &Node) -> Option<String> {
        match node.to_json() {
            Value::String(s)
                if !s.is_empty()
                    && !s.starts_with('.')
                    && s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')) =>
            {
                Some(s)
            }
            _ => {
                self.err(
                    node.mark,
                    "`name` must be a plain name (letters, digits, `_`, `-`, `.`): it names the folder reports/<name>/",
                );
                None
            }
        }
    }

    fn seeds(&mut self, node: &Node) -> Option<Vec<u64>> {
        match &node.kind {
            Kind::Scalar(Value::Number(n)) => match n.as_u64() {
                Some(k @ 1..=100_000) => Some((0..k).collect()),
                _ => {
                    self.err(
                        node.mark,
                        format!("`seeds` must be a count from 1 to 100000 or a list of seeds, not {n}"),
                    );
                    None
                }
            },
            Kind::Seq(items) if !items.is_empty() => {
                let mut seeds = Vec::new();
                for item in items {
                    match item.to_json().as_u64() {
                        Some(s) if seeds.contains(&s) => self.err(item.mark, format!("duplicate seed {s}")),
                        Some(s) => seeds.push(s),
                        None => self
                            .err(item.mark, format!("a seed is a whole number ≥ 0, not {}", display(&item.to_json()))),
                    }
                }
                Some(seeds)
            }
            _ => {
                self.err(
                    node.mark,
                    format!("`seeds` must be a count (e.g. 20) or a non-empty list of seeds, not {}", node.type_name()),
                );
                None
            }
        }
    }

    fn grid(&mut self, node: &Node) -> Vec<(Setting, Vec<(Value, Mark)>)> {
        let mut axes = Vec::new();
        self.fields(node, "", &mut |v, path, values| {
            let Kind::Seq(items) = &values.kind else {
                v.err(values.mark, format!("grid axis `{path}` must be a list of values, not {}", values.type_name()));
                return;
            };
            if items.is_empty() {
                v.err(values.mark, format!("grid axis `{path}` is empty: give it at least one value"));
                return;
            }
            let mut checked: Vec<(Value, Mark)> = Vec::new();
            for item in items {
                if let Some(s) = v.setting(path, item) {
                    if checked.iter().any(|(c, _)| *c == s.value) {
                        v.err(item.mark, format!("duplicate value {} in grid axis `{path}`", display(&s.value)));
                    } else {
                        checked.push((s.value, s.mark));
                    }
                }
            }
            axes.push((Setting { path: path.to_owned(), value: Value::Null, mark: values.mark }, checked));
        });
        if matches!(&node.kind, Kind::Map(entries) if entries.is_empty()) {
            self.err(node.mark, "`grid` has no axes; leave it out to run the params alone");
        }
        axes
    }

    /// Walks a mapping of fields (nested under struct fields, or dotted),
    /// calling `leaf` with each known leaf path and its node.
    fn fields(&mut self, node: &Node, prefix: &str, leaf: &mut dyn FnMut(&mut Self, &str, &Node)) {
        let Kind::Map(entries) = &node.kind else {
            let what = if prefix.is_empty() {
                "this section".to_owned()
            } else {
                format!("`{}`", prefix.trim_end_matches('.'))
            };
            self.err(node.mark, format!("{what} must be a mapping of RunSpec fields, not {}", node.type_name()));
            return;
        };
        for (key, mark, value) in entries {
            let path = format!("{prefix}{key}");
            if path == "seed" {
                self.err(*mark, "`seed` is set by the top-level `seeds` (a count or a list)");
            } else if self.program_mode {
                match value.kind {
                    Kind::Map(_) => self.fields(value, &format!("{path}."), leaf),
                    _ => leaf(self, &path, value),
                }
            } else if STRUCT_FIELDS.contains(&path.as_str()) && matches!(value.kind, Kind::Map(_)) {
                self.fields(value, &format!("{path}."), leaf);
            } else if leaf_fields().contains(&path) {
                leaf(self, &path, value);
            } else {
                let choices = leaf_fields();
                let choices: Vec<&str> = choices.iter().map(String::as_str).collect();
                self.unknown(*mark, &path, "parameter", &choices);
            }
        }
    }

    /// Type-checks `node` as the value of field `path`; returns it normalised
    /// (as the RunSpec serialises it, so `1e-4` and `0.0001` compare equal).
    fn setting(&mut self, path: &str, node: &Node) -> Option<Setting> {
        if self.program_mode {
            // A program's parameter is any value; the program judges it.
            return Some(Setting { path: path.to_owned(), value: node.to_json(), mark: node.mark });
        }
        match normalised(path, node.to_json()) {
            Ok(value) => Some(Setting { path: path.to_owned(), value, mark: node.mark }),
            Err(e) => {
                self.err(node.mark, format!("`{path}`: {e}"));
                None
            }
        }
    }

    fn unknown(&mut self, mark: Mark, given: &str, what: &str, choices: &[&str]) {
        let suggestion = choices
            .iter()
            .map(|c| (strsim::levenshtein(given, c), *c))
            .filter(|(d, c)| *d <= 2.max(c.len() / 3))
            .min()
            .map(|(_, c)| format!(" (did you mean `{c}`?)"))
            .unwrap_or_default();
        self.err(mark, format!("unknown {what} `{given}`{suggestion}; valid choices: {}", choices.join(", ")));
    }
}

/// RunSpec fields that are themselves structs (may be written nested).
const STRUCT_FIELDS: [&str; 7] = ["test", "epsilon", "ou", "prioritized", "checkpoint", "d4pg", "pixels"];

/// Every settable leaf field of a RunSpec, as a dotted path.
fn leaf_fields() -> Vec<String> {
    let value = serde_json::to_value(RunSpec::default()).expect("a RunSpec serialises");
    let mut out = Vec::new();
    for (key, v) in value.as_object().expect("an object") {
        match v {
            Value::Object(inner) if STRUCT_FIELDS.contains(&key.as_str()) => {
                out.extend(inner.keys().map(|k| format!("{key}.{k}")));
            }
            _ if key == "seed" => {}
            _ => out.push(key.clone()),
        }
    }
    // Fields absent from the default's JSON.
    let absent = ["target_entropy", "critics", "clip_exploration", "pre_activation_weight", "inverted_gradients"];
    out.extend(
        absent
            .into_iter()
            .chain(["d4pg.exploration", "d4pg.v_min", "d4pg.v_max", "observation"])
            .chain(["d4pg.dqda_clipping", "d4pg.target_update_period", "d4pg.priority", "d4pg.initial_value"])
            .map(String::from),
    );
    let d4pg = serde_json::to_value(super::D4pgSpec::default()).expect("D4PG's settings serialise");
    out.extend(d4pg.as_object().expect("an object").keys().map(|k| format!("d4pg.{k}")));
    let pixels = serde_json::to_value(super::PixelSpec::default()).expect("the pixel settings serialise");
    out.extend(pixels.as_object().expect("an object").keys().map(|k| format!("pixels.{k}")));
    out.sort();
    out
}

/// `value` as field `path` of a RunSpec serialises it (so `1e-4` and
/// `0.0001` compare equal), or why the field cannot hold it.
fn normalised(path: &str, value: Value) -> Result<Value, String> {
    let mut spec = serde_json::to_value(RunSpec::default()).expect("a RunSpec serialises");
    set_path(&mut spec, path, value.clone());
    let spec = serde_json::from_value::<RunSpec>(spec).map_err(|e| e.to_string())?;
    // A field left out of the JSON when it holds its default keeps the value as written.
    Ok(get_path(&serde_json::to_value(spec).expect("serialises"), path).cloned().unwrap_or(value))
}

fn set_path(value: &mut Value, path: &str, new: Value) {
    let mut v = value;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        let obj = match v {
            Value::Object(obj) => obj,
            other => {
                *other = Value::Object(Default::default());
                other.as_object_mut().expect("just made an object")
            }
        };
        if parts.peek().is_none() {
            obj.insert(part.to_owned(), new);
            return;
        }
        v = obj.entry(part.to_owned()).or_insert(Value::Object(Default::default()));
    }
}

fn get_path<'a>(value: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(value, |v, part| v.get(part))
}

/// A value as a user would write it (strings unquoted).
fn display(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

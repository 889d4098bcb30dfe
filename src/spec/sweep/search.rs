//! The `search:` section of a sweep file, validated with located errors, and
//! its expansion into configurations (each sampled point crossed with the
//! grid) and the first rung's runs.
//!
//! ```yaml
//! search:
//!   space:
//!     lr: {log_uniform: [1e-4, 1e-3], set: [actor_lr, critic_lr]}
//!     soft_target_tau: {log_uniform: [0.001, 0.02]}
//!     batch_size: {int: [32, 256]}
//!     hidden: {choice: [[64, 64], [256, 256]]}
//!   sampler: sobol            # or random, or tpe ({tpe: {startup: 10, batch: 4, candidates: 24}})
//!   seed: 0                   # the sampler's and the promotions' bootstrap
//!   configurations: 8         # sampled points, each crossed with the grid
//!   tuning_seeds: 3           # seeds 0, 1, 2
//!   objective: area           # or {last_tests: 3}
//!   aggregate: iqm            # or mean
//!   scheduler: {min_episodes: 20, max_episodes: 200, eta: 4}
//!   final: {top: 1, seeds: 20}   # held-out seeds 3 … 22 (the default, as the study's runs)
//! ```
//!
//! or Population-Based Training of the configurations, `interval` episodes a generation:
//!
//! ```yaml
//!   scheduler: {pbt: {episodes: 200, interval: 20, quantile: 0.25, resample: 0.25, perturb: [0.8, 1.2]}}
//! ```

use super::{display, normalised, Setting, Validator};
use crate::search::halving::{Aggregate, Schedule};
use crate::search::objective::{rung_problems, Objective};
use crate::search::pbt::{schedulable, PbtSettings};
use crate::search::plan::{Config, Param, SearchPlan, TpePlan};
use crate::search::tpe::TpeSettings;
use crate::search::{Distribution, Sampler, Space};
use crate::spec::yaml::{Kind, Mark, Node};
use crate::Error;
use serde_json::Value;
use std::path::Path;

const KEYS: [&str; 9] =
    ["space", "sampler", "seed", "configurations", "tuning_seeds", "objective", "aggregate", "scheduler", "final"];
const DISTRIBUTIONS: [&str; 4] = ["uniform", "log_uniform", "int", "choice"];
const TPE_KEYS: [&str; 3] = ["startup", "batch", "candidates"];
const SCHEDULER_KEYS: [&str; 6] = ["min_episodes", "max_episodes", "min_timesteps", "max_timesteps", "eta", "pbt"];
const PBT_KEYS: [&str; 5] = ["episodes", "interval", "quantile", "resample", "perturb"];
/// Most configurations (sampled points × grid points) a search may have.
const MAX_CONFIGS: usize = 10_000;

/// The section as written, before it meets the grid.
#[derive(Debug, Clone)]
pub(super) struct Section {
    pub params: Vec<(Param, Mark)>,
    pub sampler: Sampler,
    /// With `sampler: tpe`, how it proposes.
    pub tpe: Option<TpeSettings>,
    /// With `scheduler: {pbt: …}`, how Population-Based Training exploits and explores.
    pub pbt: Option<PbtSettings>,
    pub seed: u64,
    pub configurations: usize,
    pub tuning_seeds: usize,
    pub objective: Option<Objective>,
    pub aggregate: Aggregate,
    pub schedule: Schedule,
    /// `episodes` or `total_timesteps`: what the scheduler's budget counts.
    pub unit: &'static str,
    pub top: usize,
    pub final_seeds: usize,
    pub mark: Mark,
    pub scheduler_mark: Mark,
}

impl Validator {
    pub(super) fn search(&mut self, node: &Node) -> Option<Section> {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, format!("`search` must be a mapping of {}, not {}", KEYS.join(", "), node.type_name()));
            return None;
        };
        // A section with a problem is not expanded: its configurations would only repeat it.
        let before = self.problems.len();
        let mut s = Section {
            params: Vec::new(),
            sampler: Sampler::Sobol,
            tpe: None,
            pbt: None,
            seed: 0,
            configurations: 0,
            tuning_seeds: 3,
            objective: None,
            aggregate: Aggregate::Iqm,
            schedule: Schedule { min_episodes: 0, max_episodes: 0, eta: 3 },
            unit: "episodes",
            top: 1,
            final_seeds: 20,
            mark: node.mark,
            scheduler_mark: node.mark,
        };
        let (mut has_space, mut has_configs, mut has_scheduler) = (false, false, false);
        for (key, mark, value) in entries {
            match key.as_str() {
                "space" => {
                    has_space = true;
                    s.params = self.space(value);
                }
                "sampler" => match (value.to_json(), &value.kind) {
                    (Value::String(n), _) if n == "sobol" => s.sampler = Sampler::Sobol,
                    (Value::String(n), _) if n == "random" => s.sampler = Sampler::Random,
                    (Value::String(n), _) if n == "tpe" => {
                        (s.sampler, s.tpe) = (Sampler::Tpe, Some(TpeSettings::default()))
                    }
                    (_, Kind::Map(entries)) if entries.len() == 1 && entries[0].0 == "tpe" => {
                        (s.sampler, s.tpe) = (Sampler::Tpe, Some(self.tpe(&entries[0].2)));
                    }
                    (other, _) => self.unknown(value.mark, &display(&other), "sampler", &Sampler::NAMES),
                },
                "seed" => s.seed = self.count(value, "search.seed", 0, u64::MAX).unwrap_or_default(),
                "configurations" => {
                    has_configs = true;
                    s.configurations =
                        self.count(value, "search.configurations", 1, MAX_CONFIGS as u64).unwrap_or(1) as usize;
                }
                "tuning_seeds" => {
                    s.tuning_seeds = self.count(value, "search.tuning_seeds", 1, 1000).unwrap_or(1) as usize;
                }
                "objective" => s.objective = self.objective(value),
                "aggregate" => match value.to_json() {
                    Value::String(n) if n == "iqm" => s.aggregate = Aggregate::Iqm,
                    Value::String(n) if n == "mean" => s.aggregate = Aggregate::Mean,
                    other => self.unknown(value.mark, &display(&other), "aggregate", &Aggregate::NAMES),
                },
                "scheduler" => {
                    has_scheduler = true;
                    s.scheduler_mark = value.mark;
                    self.scheduler(value, &mut s);
                }
                "final" => self.final_runs(value, &mut s),
                other => self.unknown(*mark, other, "key of `search`", &KEYS),
            }
        }
        for (given, what) in [
            (has_space, "`space` (the parameters it samples)"),
            (has_configs, "`configurations` (how many points it samples)"),
            (has_scheduler, "`scheduler` (`max_episodes` at least)"),
        ] {
            if !given {
                self.err(node.mark, format!("the search has no {what}"));
            }
        }
        if let Some(tpe) = &mut s.tpe {
            tpe.startup = tpe.startup.min(s.configurations);
        }
        if s.pbt.is_some() && s.tpe.is_some() {
            self.err(s.scheduler_mark, "PBT explores its own population: use `sampler: sobol` or `random` with it");
        }
        (self.problems.len() == before).then_some(s)
    }

    /// `{startup: 10, batch: 4, candidates: 24}`, each optional.
    fn tpe(&mut self, node: &Node) -> TpeSettings {
        let mut t = TpeSettings::default();
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`tpe` is a mapping {startup: 10, batch: 4, candidates: 24}");
            return t;
        };
        for (key, mark, value) in entries {
            let what = format!("search.sampler.tpe.{key}");
            match key.as_str() {
                "startup" => t.startup = self.count(value, &what, 1, MAX_CONFIGS as u64).unwrap_or(1) as usize,
                "batch" => t.batch = self.count(value, &what, 1, MAX_CONFIGS as u64).unwrap_or(1) as usize,
                "candidates" => t.candidates = self.count(value, &what, 1, 10_000).unwrap_or(1) as usize,
                other => self.unknown(*mark, other, "key of `tpe`", &TPE_KEYS),
            }
        }
        t
    }

    /// A whole number in `lo ..= hi`.
    fn count(&mut self, node: &Node, what: &str, lo: u64, hi: u64) -> Option<u64> {
        match node.to_json().as_u64() {
            Some(n) if (lo..=hi).contains(&n) => Some(n),
            _ => {
                self.err(
                    node.mark,
                    format!("`{what}` must be a whole number from {lo} to {hi}, not {}", display(&node.to_json())),
                );
                None
            }
        }
    }

    fn space(&mut self, node: &Node) -> Vec<(Param, Mark)> {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, format!("`search.space` must be a mapping of parameters, not {}", node.type_name()));
            return Vec::new();
        };
        if entries.is_empty() {
            self.err(node.mark, "`search.space` is empty: give it at least one parameter");
        }
        let mut params: Vec<(Param, Mark)> = Vec::new();
        for (name, mark, value) in entries {
            let Some((distribution, sets)) = self.distribution(name, value) else { continue };
            for path in &sets {
                if let Some((other, _)) = params.iter().find(|(p, _)| p.sets.contains(path)) {
                    self.err(
                        *mark,
                        format!("`{path}` is set by two parameters of the space (`{}` and `{name}`)", other.name),
                    );
                }
                self.check_field(path, &distribution, value.mark);
            }
            params.push((Param { name: name.clone(), distribution, sets }, *mark));
        }
        if params.len() > Space::MAX_SOBOL_PARAMS {
            self.err(
                node.mark,
                format!("the space has {} parameters; at most {}", params.len(), Space::MAX_SOBOL_PARAMS),
            );
        }
        params
    }

    /// `{log_uniform: [lo, hi], set: [field, …]}` and the like.
    fn distribution(&mut self, name: &str, node: &Node) -> Option<(Distribution, Vec<String>)> {
        let Kind::Map(entries) = &node.kind else {
            self.err(
                node.mark,
                format!(
                    "parameter `{name}` must be a mapping like {{log_uniform: [1e-4, 1e-3]}}, not {}",
                    node.type_name()
                ),
            );
            return None;
        };
        let (mut distribution, mut sets, mut unknown) = (None, vec![name.to_owned()], false);
        for (key, mark, value) in entries {
            let pair = || match &value.kind {
                Kind::Seq(items) if items.len() == 2 => Some((items[0].to_json(), items[1].to_json())),
                _ => None,
            };
            let made = match key.as_str() {
                "set" => {
                    match value.to_json() {
                        Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_string) => {
                            sets = items.iter().map(display).collect();
                        }
                        Value::String(one) => sets = vec![one],
                        _ => self.err(value.mark, format!("`set` of `{name}` is a list of the fields it sets")),
                    }
                    continue;
                }
                "uniform" | "log_uniform" => match pair().and_then(|(a, b)| Some((a.as_f64()?, b.as_f64()?))) {
                    Some((low, high)) if low < high && (key == "uniform" || low > 0.0) && high.is_finite() => {
                        Some(match key.as_str() {
                            "uniform" => Distribution::Uniform { low, high },
                            _ => Distribution::LogUniform { low, high },
                        })
                    }
                    _ => {
                        let need = if key == "log_uniform" { "0 < low < high" } else { "low < high" };
                        self.err(value.mark, format!("`{key}` of `{name}` is [low, high] with {need}"));
                        None
                    }
                },
                "int" => match pair().and_then(|(a, b)| Some((a.as_i64()?, b.as_i64()?))) {
                    Some((low, high)) if low <= high => Some(Distribution::Int { low, high }),
                    _ => {
                        self.err(
                            value.mark,
                            format!("`int` of `{name}` is [low, high], whole numbers with low ≤ high"),
                        );
                        None
                    }
                },
                "choice" => match value.to_json() {
                    Value::Array(items) if !items.is_empty() => Some(Distribution::Choice(items)),
                    _ => {
                        self.err(value.mark, format!("`choice` of `{name}` is a non-empty list of values"));
                        None
                    }
                },
                other => {
                    let mut keys = DISTRIBUTIONS.to_vec();
                    keys.push("set");
                    self.unknown(*mark, other, "distribution", &keys);
                    unknown = true;
                    None
                }
            };
            if let Some(d) = made {
                if distribution.replace(d).is_some() {
                    self.err(
                        *mark,
                        format!(
                            "parameter `{name}` has two distributions; give it one of {}",
                            DISTRIBUTIONS.join(", ")
                        ),
                    );
                }
            }
        }
        let given = entries.iter().any(|(k, ..)| DISTRIBUTIONS.contains(&k.as_str()));
        if !given && !unknown {
            self.err(
                node.mark,
                format!("parameter `{name}` has no distribution; give it one of {}", DISTRIBUTIONS.join(", ")),
            );
        }
        Some((distribution?, sets))
    }

    /// That `path` is a field and takes the values `d` draws (their ends).
    fn check_field(&mut self, path: &str, d: &Distribution, mark: Mark) {
        if self.program_mode {
            return;
        }
        if path == "seed" || path == "episodes" {
            self.err(
                mark,
                format!("`{path}` is the search's own (`tuning_seeds`, `scheduler`); it cannot be searched"),
            );
            return;
        }
        let fields = super::leaf_fields();
        if !fields.iter().any(|f| f == path) {
            let choices: Vec<&str> = fields.iter().map(String::as_str).collect();
            self.unknown(mark, path, "parameter", &choices);
            return;
        }
        // The ends of the range, each alone in an otherwise default run.
        for end in d.ends() {
            let mut spec = serde_json::to_value(crate::spec::RunSpec::default()).expect("a RunSpec serialises");
            super::set_path(&mut spec, path, end.clone());
            let why = match serde_json::from_value::<crate::spec::RunSpec>(spec) {
                Err(e) => Some(e.to_string()),
                Ok(spec) => spec.problems().into_iter().find(|p| p.fields.first() == Some(&path)).map(|p| p.message),
            };
            if let Some(why) = why {
                self.err(mark, format!("`{path}` cannot take {}: {why}", display(&end)));
                return;
            }
        }
    }

    fn objective(&mut self, node: &Node) -> Option<Objective> {
        match (&node.kind, node.to_json()) {
            (_, Value::String(s)) if s == "area" => Some(Objective::Area),
            (Kind::Map(entries), _) if entries.len() == 1 && entries[0].0 == "last_tests" => self
                .count(&entries[0].2, "search.objective.last_tests", 1, 10_000)
                .map(|k| Objective::LastTests(k as usize)),
            _ => {
                self.err(node.mark, "`objective` is `area` (the mean over every test phase) or {last_tests: K}");
                None
            }
        }
    }

    fn scheduler(&mut self, node: &Node, s: &mut Section) {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`scheduler` is a mapping {min_episodes, max_episodes, eta}");
            return;
        };
        if let Some((_, mark, pbt)) = entries.iter().find(|(k, _, _)| k == "pbt") {
            if entries.len() > 1 {
                self.err(*mark, "`pbt` is the whole scheduler: {pbt: {episodes, interval, …}}");
            }
            return self.pbt(pbt, s);
        }
        let (mut min, mut max) = (None, None);
        for (key, mark, value) in entries {
            let limit = if key.ends_with("timesteps") { u32::MAX as u64 } else { 1_000_000 };
            match key.as_str() {
                "min_episodes" | "min_timesteps" => min = Some((key.clone(), self.count(value, key, 1, limit), *mark)),
                "max_episodes" | "max_timesteps" => max = Some((key.clone(), self.count(value, key, 1, limit), *mark)),
                "eta" => s.schedule.eta = self.count(value, "scheduler.eta", 2, 1000).unwrap_or(3) as usize,
                other => self.unknown(*mark, other, "key of `scheduler`", &SCHEDULER_KEYS),
            }
        }
        let Some((max_key, max, max_mark)) = max else {
            self.err(node.mark, "`scheduler` has no `max_episodes` (the full budget of a run)");
            return;
        };
        let (min_key, min, min_mark) = min.unwrap_or((max_key.replace("max", "min"), max, max_mark));
        let unit = if max_key.ends_with("timesteps") { "total_timesteps" } else { "episodes" };
        if min_key.ends_with("timesteps") != max_key.ends_with("timesteps") {
            self.err(min_mark, format!("`{min_key}` and `{max_key}` count different things; use the same unit"));
        } else if unit == "total_timesteps" && !self.program_mode {
            self.err(max_mark, "built-in runs count episodes: use `min_episodes` and `max_episodes`");
        }
        s.unit = unit;
        if let (Some(min), Some(max)) = (min, max) {
            if min > max {
                self.err(min_mark, format!("`{min_key}` ({min}) is above `{max_key}` ({max})"));
            }
            s.schedule.min_episodes = min.min(max) as usize;
            s.schedule.max_episodes = max as usize;
        }
    }

    fn pbt(&mut self, node: &Node, s: &mut Section) {
        let Kind::Map(entries) = &node.kind else {
            self.err(
                node.mark,
                "`pbt` is a mapping {episodes: 200, interval: 20, quantile: 0.25, resample: 0.25, perturb: [0.8, 1.2]}",
            );
            return;
        };
        if self.program_mode {
            self.err(node.mark, "PBT continues its members from their checkpoints; a program run restarts");
        }
        let mut settings = PbtSettings::default();
        let mut episodes = None;
        for (key, mark, value) in entries {
            let what = format!("search.scheduler.pbt.{key}");
            let fraction = |v: &mut Self, lo_open: bool| match value.to_json().as_f64() {
                Some(x) if (x > 0.0 || (!lo_open && x == 0.0)) && x <= if lo_open { 0.5 } else { 1.0 } => Some(x),
                _ => {
                    let range = if lo_open { "in (0, 0.5]" } else { "in [0, 1]" };
                    v.err(value.mark, format!("`{what}` must be a number {range}"));
                    None
                }
            };
            match key.as_str() {
                "episodes" => episodes = self.count(value, &what, 1, 1_000_000).map(|e| e as usize),
                "interval" => settings.interval = self.count(value, &what, 1, 1_000_000).unwrap_or(1) as usize,
                "quantile" => settings.quantile = fraction(self, true).unwrap_or(settings.quantile),
                "resample" => settings.resample = fraction(self, false).unwrap_or(settings.resample),
                "perturb" => match value.to_json() {
                    Value::Array(f) if !f.is_empty() && f.iter().all(|x| x.as_f64().is_some_and(|x| x > 0.0)) => {
                        settings.perturb = f.iter().filter_map(Value::as_f64).collect();
                    }
                    _ => self.err(value.mark, format!("`{what}` must be a list of factors > 0, as [0.8, 1.2]")),
                },
                other => self.unknown(*mark, other, "key of `pbt`", &PBT_KEYS),
            }
        }
        let Some(episodes) = episodes else {
            self.err(node.mark, "`pbt` has no `episodes` (a member's whole budget)");
            return;
        };
        let interval = settings.interval;
        if episodes % interval != 0 || episodes < 2 * interval {
            self.err(
                node.mark,
                format!("`pbt.episodes` ({episodes}) must be a multiple of `interval` ({interval}), two generations at least"),
            );
        }
        s.schedule = Schedule { min_episodes: interval, max_episodes: episodes, eta: 2 };
        s.pbt = Some(settings);
    }

    fn final_runs(&mut self, node: &Node, s: &mut Section) {
        let Kind::Map(entries) = &node.kind else {
            self.err(node.mark, "`final` is a mapping {top: 1, seeds: 20}");
            return;
        };
        for (key, mark, value) in entries {
            match key.as_str() {
                "top" => s.top = self.count(value, "final.top", 1, MAX_CONFIGS as u64).unwrap_or(1) as usize,
                "seeds" => s.final_seeds = self.count(value, "final.seeds", 1, 1000).unwrap_or(1) as usize,
                other => self.unknown(*mark, other, "key of `final`", &["top", "seeds"]),
            }
        }
    }

    /// The search's configurations: each sampled point crossed with the grid
    /// (`expand` gives a point's runs at every grid point), checked against
    /// the ladder; the first rung's runs are the sweep's.
    pub(super) fn search_plan(
        &mut self,
        s: &Section,
        settings: &[Setting],
        expand: &mut dyn FnMut(&mut Self, Vec<Setting>) -> Option<super::Sweep>,
        default_objective: Objective,
    ) -> Option<(SearchPlan, Vec<String>)> {
        let space = Space { params: s.params.iter().map(|(p, _)| (p.name.clone(), p.distribution.clone())).collect() };
        // TPE's first points are Sobol's, the rest proposed from the scores (given by the search).
        let mut points = match s.tpe {
            Some(t) => space.sample(Sampler::Sobol, t.startup, &mut crate::rng::seeded(s.seed)),
            None => space.sample(s.sampler, s.configurations, &mut crate::rng::seeded(s.seed)),
        };
        let at = |u: &Vec<f64>| space.params.iter().zip(u).map(|((n, d), &u)| (n.clone(), d.at(u))).collect();
        points.extend(self.proposals.iter().map(at));
        let mut configs: Vec<Config> = Vec::new();
        let mut axes = Vec::new();
        for values in points {
            let mut with = settings.to_vec();
            for ((param, mark), (_, value)) in s.params.iter().zip(&values) {
                for path in &param.sets {
                    let value =
                        if self.program_mode { Some(value.clone()) } else { normalised(path, value.clone()).ok() };
                    with.push(Setting { path: path.clone(), value: value?, mark: *mark });
                }
            }
            let budget = Value::from(s.schedule.max_episodes);
            with.push(Setting { path: s.unit.to_owned(), value: budget, mark: s.scheduler_mark });
            let sweep = expand(self, with)?;
            axes.clone_from(&sweep.axes);
            let shown: Vec<String> =
                values.iter().map(|(name, v)| format!("{name}={}", crate::search::plan::short(v))).collect();
            for run in sweep.runs.iter().filter(|r| r.seed == 0) {
                let grid: Vec<String> =
                    if sweep.axes.is_empty() { Vec::new() } else { run.config.split(' ').map(str::to_owned).collect() };
                let number = configs.len();
                let label =
                    std::iter::once(format!("#{number}")).chain(shown.iter().cloned()).chain(grid.iter().cloned());
                configs.push(Config {
                    number,
                    label: label.collect::<Vec<_>>().join(" "),
                    values: values.clone(),
                    grid,
                    spec: run.spec.clone(),
                });
            }
            if configs.len() > MAX_CONFIGS {
                self.err(
                    s.mark,
                    format!("the search has over {MAX_CONFIGS} configurations (sampled points × grid points)"),
                );
                return None;
            }
        }
        let keys: Vec<String> = configs.iter().map(|c| super::config_key(&c.spec)).collect();
        for (i, key) in keys.iter().enumerate() {
            if let Some(j) = keys[..i].iter().position(|k| k == key) {
                self.err(
                    s.mark,
                    format!(
                        "configurations #{j} and #{i} are the same point (a space of choices alone has few points): \
                         ask for fewer configurations or add a continuous parameter"
                    ),
                );
                return None;
            }
        }
        let objective = s.objective.unwrap_or(default_objective);
        let rungs = match &s.pbt {
            Some(p) => (1..=s.schedule.max_episodes / p.interval).map(|g| g * p.interval).collect(),
            None => s.schedule.rungs(),
        };
        if let (Some(_), Some(c)) = (&s.pbt, configs.first()) {
            let explored = s.params.iter().filter(|(p, _)| p.sets.iter().all(|f| schedulable(f, c.spec.algorithm)));
            if explored.count() == 0 {
                self.err(
                    s.scheduler_mark,
                    format!(
                        "PBT explores what a schedule can set ({}); the space has none of it",
                        crate::spec::SCHEDULABLE.join(", ")
                    ),
                );
            }
        }
        if !self.program_mode {
            let mut problems = std::collections::BTreeSet::new();
            for c in &configs {
                let what = if s.pbt.is_some() { "generation ending after" } else { "rung of" };
                problems.extend(rung_problems(&rungs, what, objective, c.spec.test.every_n_episode, c.spec.actors()));
            }
            for p in problems {
                self.err(s.scheduler_mark, p);
            }
        }
        if s.top > configs.len() {
            self.err(s.mark, format!("`final.top` is {} but the search has {} configurations", s.top, configs.len()));
        }
        let tuning_seeds: Vec<u64> = (0..s.tuning_seeds as u64).collect();
        // Held-out seeds follow the tuning seeds: disjoint by construction.
        let final_seeds = (s.tuning_seeds as u64..(s.tuning_seeds + s.final_seeds) as u64).collect();
        let plan = SearchPlan {
            params: s.params.iter().map(|(p, _)| p.clone()).collect(),
            sampler: s.sampler,
            tpe: s.tpe.map(|settings| TpePlan { settings, points: s.configurations }),
            pbt: s.pbt.clone(),
            seed: s.seed,
            tuning_seeds,
            final_seeds,
            top: s.top,
            objective,
            aggregate: s.aggregate,
            schedule: s.schedule,
            budget_param: self.program_mode.then(|| s.unit.to_owned()),
            configs,
        };
        Some((plan, axes))
    }
}

/// [`super::parse_sweep`] of a TPE search with its proposed points (of the
/// unit cube, in the order proposed) after its Sobol points: the plan of the
/// search so far. Without proposals, the sweep file as written.
pub fn parse_with_proposals(text: &str, path: &Path, proposals: &[Vec<f64>]) -> Result<super::Sweep, Error> {
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut v = Validator { base, proposals: proposals.to_vec(), ..Validator::default() };
    let sweep = v.sweep(text);
    match sweep {
        Some(sweep) if v.problems.is_empty() => Ok(sweep),
        _ => Err(Error::BadSweep { path: path.to_owned(), problems: v.problems.into_iter().collect() }),
    }
}

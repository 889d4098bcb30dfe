//! The data of index.html's interactive charts.
//!
//! The page holds each configuration's across-seed curves (n, mean, σ, min,
//! max per episode: the summary's aggregates), from which the page's script
//! draws every grouping (configurations that agree on the kept axes pool
//! exactly: counts add, means weight by n, variances combine). Where there
//! are many configurations, their training-return curves are thinned so that
//! the page stays a size a browser opens. Every run's own curve (the *runs*
//! box) is in the page when the runs are few, else in a sidecar script beside
//! it ([`super::run_curves`]).

use super::format::round;
use super::labels::{config_label, shown_values};
use super::run_curves::{RunsOut, RUNS_JS};
use crate::stats::{aggregate::Aggregate, Metric, Summary, XMeans, METRICS};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// Most points of the configurations' curves in the page, all metrics together.
const CONFIG_POINTS: usize = 100_000;

/// The JSON of the charts embedded in index.html, of a summary and where its runs' curves are.
pub fn chart_data(s: &Summary, runs: &RunsOut) -> String {
    let points: usize = s.per_episode.values().map(Vec::len).sum();
    // Training curves thinned to every `every`-th episode (the last kept) when the configurations have many points.
    let every = points.div_ceil(CONFIG_POINTS).max(1);
    let mut by_config: BTreeMap<(&str, Metric), Vec<&Aggregate>> = BTreeMap::new();
    for (metric, rows) in &s.per_episode {
        for a in rows {
            by_config.entry((a.config_key.as_str(), *metric)).or_default().push(a);
        }
    }
    let thin = |rows: &[&Aggregate], metric: Metric| -> Vec<Value> {
        let last = rows.len().saturating_sub(1);
        rows.iter()
            .enumerate()
            .filter(|(i, _)| metric == Metric::Test || every == 1 || i % every == every - 1 || *i == last)
            .map(|(_, a)| {
                let sd = if a.std.is_finite() { round(a.std) } else { 0.0 };
                json!([a.episode, a.n, round(a.mean), sd, round(a.min), round(a.max)])
            })
            .collect()
    };
    let mut runs_of: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for r in s.runs.iter().filter(|r| r.is_done()) {
        runs_of.entry(r.planned.config_key.as_str()).or_default().push(r.planned.id.as_str());
    }
    // Each configuration's JSON as text (made in parallel), so that no value tree of them all is held.
    use rayon::prelude::*;
    let configs: Vec<String> = s
        .configs
        .par_iter()
        .map(|c| {
            let values: Map<String, Value> =
                shown_values(&c.config).into_iter().map(|(a, v)| (a, Value::String(v))).collect();
            let runs = runs_of.get(c.config_key.as_str()).map_or(&[][..], Vec::as_slice);
            let curves: Map<String, Value> = METRICS
                .iter()
                .map(|&m| {
                    let rows = by_config.get(&(c.config_key.as_str(), m)).map_or(&[][..], Vec::as_slice);
                    (m.name().to_owned(), Value::Array(thin(rows, m)))
                })
                .collect();
            let (steps, time) = x_means(s.x_means.get(c.config_key.as_str()), every);
            json!({ "label": config_label(&c.config), "values": values, "runs": runs, "curves": curves,
                    "steps": steps, "time": time })
            .to_string()
        })
        .collect();
    // Each reference beside its configuration, at the episodes both have (drawn dashed grey on the episode axis).
    let refs: Vec<Value> = s
        .references
        .iter()
        .map(|c| {
            // The reference's own label and configuration (as the sweep file gives them), never
            // that of the configuration it is drawn beside.
            let r = &s.sweep.report.references[c.reference];
            let own: Vec<String> = r.config.iter().map(|(axis, value)| format!("{axis}={value}")).collect();
            let label = match own.is_empty() {
                true => r.label.clone(),
                false => format!("{}: {}", r.label, config_label(&own.join(" "))),
            };
            let rows: Vec<Value> = c
                .rows
                .iter()
                .map(|q| json!([q.reference.episode, round(q.reference.mean), round(q.reference.std)]))
                .collect();
            json!({ "metric": c.metric.name(), "label": label, "rows": rows })
        })
        .collect();
    let axes: Vec<&String> = s.sweep.axes.iter().collect();
    // An object's members in name order, as serde_json writes them.
    let mut page =
        format!("{{\"axes\":{},\"configs\":[{}],\"refs\":{}", json!(axes), configs.join(","), Value::Array(refs));
    drop(configs);
    match runs {
        RunsOut::Sidecar(..) => page.push_str(&format!(",\"runs_file\":{}", json!(RUNS_JS))),
        RunsOut::Inline(json) => {
            page.push_str(",\"runs\":");
            page.push_str(json);
        }
    }
    page.push('}');
    // `</` cannot end the script element early.
    page.replace("</", "<\\/")
}

/// A configuration's mean environment steps and wall-clock seconds at the end
/// of each kept episode (every `every`-th, the last and every tested one):
/// `[[episode, value], …]`; the time is null unless every run has its times.
fn x_means(x: Option<&XMeans>, every: usize) -> (Value, Value) {
    let Some(x) = x else { return (json!([]), Value::Null) };
    let last = x.steps.last().map(|&(e, _)| e);
    let kept: Vec<(usize, i64)> = x
        .steps
        .iter()
        .enumerate()
        .filter(|&(i, &(e, _))| {
            every == 1 || i % every == every - 1 || Some(e) == last || x.tested.binary_search(&e).is_ok()
        })
        .map(|(i, &(e, _))| (i, e))
        .collect();
    let at = |digits: f64, value: &dyn Fn(usize) -> f64| -> Value {
        kept.iter().map(|&(i, e)| json!([e, (value(i) * digits).round() / digits])).collect()
    };
    let steps = at(1.0, &|i| x.steps[i].1);
    let time = x.time.as_ref().map_or(Value::Null, |t| at(100.0, &|i| t[i]));
    (steps, time)
}

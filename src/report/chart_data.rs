//! The data of index.html's interactive charts.
//!
//! The page holds each configuration's across-seed curves (n, mean, σ, min,
//! max per episode: the summary's aggregates), from which the page's script
//! draws every grouping (configurations that agree on the kept axes pool
//! exactly: counts add, means weight by n, variances combine). Where there
//! are many configurations, their training-return curves are thinned so that
//! the page stays a size a browser opens. Every run's own curve (the *runs*
//! box) is in the page when the runs are few, else in a sidecar script beside
//! it (`runs.js`), which the page loads from disk when the box is ticked.

use super::labels::{config_label, shown_values};
use crate::stats::{aggregate::Aggregate, Metric, Summary, METRICS};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// The sidecar of the runs' own curves, in the report folder.
pub const RUNS_JS: &str = "runs.js";
/// Most points of the runs' own curves kept in the page; more go to [`RUNS_JS`].
const INLINE_RUN_POINTS: usize = 250_000;
/// Most points of the configurations' curves in the page, all metrics together.
const CONFIG_POINTS: usize = 100_000;

/// What the charts read: the page's JSON, and the sidecar's script when the
/// runs' curves do not stay in the page.
pub struct ChartData {
    /// The JSON embedded in index.html.
    pub page: String,
    /// The contents of [`RUNS_JS`], if the runs' curves are there.
    pub sidecar: Option<String>,
}

fn round(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// The charts' data of a summary.
pub fn chart_data(s: &Summary) -> ChartData {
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
    let configs: Vec<Value> = s
        .configs
        .iter()
        .map(|c| {
            let values: Map<String, Value> =
                shown_values(&c.config).into_iter().map(|(a, v)| (a, Value::String(v))).collect();
            let runs: Vec<&str> = s
                .runs
                .iter()
                .filter(|r| r.planned.config_key == c.config_key && s.curves.contains_key(&r.planned.id))
                .map(|r| r.planned.id.as_str())
                .collect();
            let curves: Map<String, Value> = METRICS
                .iter()
                .map(|&m| {
                    let rows = by_config.get(&(c.config_key.as_str(), m)).map_or(&[][..], Vec::as_slice);
                    (m.name().to_owned(), Value::Array(thin(rows, m)))
                })
                .collect();
            let (steps, time) = x_means(s, &runs, every);
            json!({ "label": config_label(&c.config), "values": values, "runs": runs, "curves": curves,
                    "steps": steps, "time": time })
        })
        .collect();
    // Each reference beside its configuration, at the episodes both have (drawn dashed grey on the episode axis).
    let refs: Vec<Value> = s
        .references
        .iter()
        .map(|c| {
            let r = &s.sweep.report.references[c.reference];
            let config = s.configs.iter().find(|x| x.config_key == c.config_key).map_or("", |x| x.config.as_str());
            let rows: Vec<Value> =
                c.rows.iter().map(|q| json!([q.reference.episode, round(q.reference.mean), round(q.reference.std)])).collect();
            json!({ "metric": c.metric.name(), "label": format!("{}: {}", r.label, config_label(config)), "rows": rows })
        })
        .collect();
    let runs = run_curves(s);
    let run_points: usize = s.curves.values().map(|c| 3 * c.episode.len() + c.tests.len()).sum();
    let axes: Vec<&String> = s.sweep.axes.iter().collect();
    let mut page = json!({ "axes": axes, "configs": configs, "refs": refs });
    let sidecar = if run_points <= INLINE_RUN_POINTS {
        None
    } else {
        page["runs_file"] = json!(RUNS_JS);
        Some(format!("window.RLSWEEP_RUNS = {runs};\n"))
    };
    let mut page = page.to_string();
    if sidecar.is_none() {
        // The object's last member, spliced in as text.
        page.pop();
        page.push_str(",\"runs\":");
        page.push_str(&runs);
        page.push('}');
    }
    // `</` cannot end the script element early.
    ChartData { page: page.replace("</", "<\\/"), sidecar }
}

/// A configuration's mean environment steps and wall-clock seconds at the end
/// of each (kept) episode across its runs: `[[episode, value], …]`; the time
/// is null unless every run has its times.
fn x_means(s: &Summary, runs: &[&str], every: usize) -> (Value, Value) {
    let curves: Vec<_> = runs.iter().filter_map(|id| s.curves.get(*id)).collect();
    let mut steps: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    let mut time: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    for c in &curves {
        for (i, (&e, &x)) in c.episode.iter().zip(&c.env_steps).enumerate() {
            let s = steps.entry(e).or_default();
            s.0 += x as f64;
            s.1 += 1;
            if let Some(t) = c.elapsed.as_ref().and_then(|t| t.get(i)) {
                let t0 = time.entry(e).or_default();
                t0.0 += t;
                t0.1 += 1;
            }
        }
    }
    // Every test phase's episode stays, so that the test curve has its x.
    let tested: std::collections::BTreeSet<i64> = curves.iter().flat_map(|c| c.tests.iter().map(|t| t.0)).collect();
    let last = steps.keys().next_back().copied();
    let kept = |(i, (e, _)): &(usize, (&i64, &(f64, usize)))| {
        every == 1 || i % every == every - 1 || Some(**e) == last || tested.contains(e)
    };
    let mean = |m: &BTreeMap<i64, (f64, usize)>, digits: f64| -> Value {
        m.iter()
            .enumerate()
            .filter(kept)
            .map(|(_, (e, (sum, n)))| json!([e, (sum / *n as f64 * digits).round() / digits]))
            .collect()
    };
    let timed = !curves.is_empty() && curves.iter().all(|c| c.elapsed.is_some());
    (mean(&steps, 1.0), if timed { mean(&time, 100.0) } else { Value::Null })
}

/// Every complete run's own curves as a JSON object by run id (returns to
/// 0.1, seconds to 0.01), written run by run (a value tree of every run at
/// once would be many times the text).
fn run_curves(s: &Summary) -> String {
    let mut out = String::from("{");
    for (i, (id, c)) in s.curves.iter().enumerate() {
        let tests: Vec<Value> = c.tests.iter().map(|(e, v)| json!([e, round(*v)])).collect();
        let elapsed = c.elapsed.as_ref().map(|t| t.iter().map(|x| (x * 100.0).round() / 100.0).collect::<Vec<_>>());
        let run = json!({
            "episode": c.episode,
            "time": elapsed,
            "steps": c.env_steps,
            "ret": c.ret.iter().map(|x| round(*x)).collect::<Vec<_>>(),
            "rm": c.running_mean.iter().map(|x| round(*x)).collect::<Vec<_>>(),
            "tests": tests,
        });
        if i > 0 {
            out.push(',');
        }
        out.push_str(&Value::String(id.clone()).to_string());
        out.push(':');
        out.push_str(&run.to_string());
    }
    out.push('}');
    out
}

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

/// What the charts read: the page's JSON, and whether the runs' curves are
/// in the sidecar ([`write_runs_js`]) rather than in the page.
pub struct ChartData {
    /// The JSON embedded in index.html.
    pub page: String,
    /// Whether the runs' curves go to [`RUNS_JS`].
    pub sidecar: bool,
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
    let mut runs_of: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for r in s.runs.iter().filter(|r| s.curves.contains_key(&r.planned.id)) {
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
            let (steps, time) = x_means(s, runs, every);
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
            let r = &s.sweep.report.references[c.reference];
            let config = s.configs.iter().find(|x| x.config_key == c.config_key).map_or("", |x| x.config.as_str());
            let rows: Vec<Value> =
                c.rows.iter().map(|q| json!([q.reference.episode, round(q.reference.mean), round(q.reference.std)])).collect();
            json!({ "metric": c.metric.name(), "label": format!("{}: {}", r.label, config_label(config)), "rows": rows })
        })
        .collect();
    let run_points: usize = s.curves.values().map(|c| 3 * c.episode.len() + c.tests.len()).sum();
    let axes: Vec<&String> = s.sweep.axes.iter().collect();
    let sidecar = run_points > INLINE_RUN_POINTS;
    // An object's members in name order, as serde_json writes them.
    let mut page =
        format!("{{\"axes\":{},\"configs\":[{}],\"refs\":{}", json!(axes), configs.join(","), Value::Array(refs));
    drop(configs);
    if sidecar {
        page.push_str(&format!(",\"runs_file\":{}", json!(RUNS_JS)));
    } else {
        let mut runs = Vec::new();
        run_curves(s, &mut runs).expect("writes to memory");
        page.push_str(",\"runs\":");
        page.push_str(std::str::from_utf8(&runs).expect("JSON is UTF-8"));
    }
    page.push('}');
    // `</` cannot end the script element early.
    ChartData { page: page.replace("</", "<\\/"), sidecar }
}

/// The contents of [`RUNS_JS`]: a script that sets `window.RLSWEEP_RUNS` to
/// every complete run's curves, written run by run.
pub fn write_runs_js(s: &Summary, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    out.write_all(b"window.RLSWEEP_RUNS = ")?;
    run_curves(s, out)?;
    out.write_all(b";\n")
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

/// One run's curves as the page reads them (members in name order, as a
/// JSON object's are written).
#[derive(serde::Serialize)]
struct RunJson<'a> {
    episode: &'a [i64],
    ret: Vec<f64>,
    rm: Vec<f64>,
    steps: &'a [i64],
    tests: Vec<(i64, f64)>,
    time: Option<Vec<f64>>,
}

/// Every complete run's own curves as a JSON object by run id (returns to
/// 0.1, seconds to 0.01), written a batch of runs at a time (each batch's
/// text made in parallel), so the whole text is never held at once.
fn run_curves(s: &Summary, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    use rayon::prelude::*;
    const BATCH: usize = 1024;
    let runs: Vec<(&String, &crate::stats::efficiency::RunCurves)> = s.curves.iter().collect();
    out.write_all(b"{")?;
    for (b, batch) in runs.chunks(BATCH).enumerate() {
        let texts: Vec<String> = batch
            .par_iter()
            .map(|(id, c)| {
                let run = RunJson {
                    episode: &c.episode,
                    ret: c.ret.iter().map(|x| round(*x)).collect(),
                    rm: c.running_mean.iter().map(|x| round(*x)).collect(),
                    steps: &c.env_steps,
                    tests: c.tests.iter().map(|&(e, v)| (e, round(v))).collect(),
                    time: c.elapsed.as_ref().map(|t| t.iter().map(|x| (x * 100.0).round() / 100.0).collect()),
                };
                let mut text = serde_json::to_string(id).expect("serialises");
                text.push(':');
                text.push_str(&serde_json::to_string(&run).expect("serialises"));
                text
            })
            .collect();
        for (i, text) in texts.iter().enumerate() {
            if b > 0 || i > 0 {
                out.write_all(b",")?;
            }
            out.write_all(text.as_bytes())?;
        }
    }
    out.write_all(b"}")
}

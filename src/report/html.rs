//! index.html: one self-contained page, readable from a file:// URL with no
//! network: figures inline as SVG, styles inline, and the interactive overlay
//! charts drawn by an embedded script (assets/report.js) from the runs' curves
//! embedded once as JSON.

use super::figures::{metric_sections, Figure};
use super::format::{esc, n1, p_value};
use super::labels::config_label;
use super::Provenance;
use crate::spec::short_id;
use crate::stats::Summary;
use crate::store::{RunState, Status};
use std::collections::BTreeMap;
use std::fmt::Write as _;

const STYLE: &str = "body{font-family:DejaVu Sans,Verdana,sans-serif;margin:1em auto;max-width:1100px;color:#222;padding:0 1em}\
h1{margin-bottom:.2em}h2{margin-top:2em;border-bottom:1px solid #ccc}table{border-collapse:collapse;margin:1em 0;font-size:.9em}\
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}th{background:#f2f2f2}td.l,th.l{text-align:left}\
td.diff{background:#fff3c4;font-weight:bold}figure{margin:1.5em 0}figcaption{font-size:.9em;color:#444}\
.muted{color:#777}.warn{background:#fff3cd;padding:.4em}code{background:#f4f4f4;padding:0 .2em}svg{max-width:100%;height:auto}\
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:.8em}.grid figure{margin:0}\
nav.toc{columns:2;font-size:.95em}.ichart{position:relative;margin:1em 0}.controls{font-size:.9em;margin:.3em 0}\
.controls label{margin-right:.6em}.legend{font-size:.9em;margin:.3em 0}.legend-item{cursor:pointer;margin-right:1em;white-space:nowrap}\
.legend-item.off{opacity:.35;text-decoration:line-through}.swatch{display:inline-block;width:24px;height:10px;margin-right:.3em;vertical-align:0}\
.scroll{overflow-x:auto}.scroll td:first-child,.scroll th:first-child{position:sticky;left:0;background:#fff}\
h2#overview{margin-top:1em}figure.interactive{margin-top:.5em}caption{text-align:left;font-weight:bold;padding:.2em 0}.tooltip{position:absolute;top:4.5em;right:1em;background:#fffe;border:1px solid #aaa;padding:.3em .5em;font-size:.85em;pointer-events:none}";

const SCRIPT: &str = include_str!("../../assets/report.js");

/// The page.
/// The page; `chart_data` is the interactive charts' JSON ([`super::chart_data`]).
/// `search` is a search's headline and its details ([`super::search_section`]), empty for a grid.
pub fn page(s: &Summary, figures: &[Figure], provenance: &Provenance, chart_data: &str, search: [&str; 2]) -> String {
    let mut h = String::new();
    let title = format!("rlsweep report: {}", s.sweep.name);
    let _ = write!(h, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n", esc(&title));
    let _ = writeln!(h, "<h1>{}</h1>", esc(&title));
    if !s.sweep.description.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", esc(&s.sweep.description));
    }
    let done = s.runs.iter().filter(|r| r.is_done()).count();
    let failed = s.runs.iter().filter(|r| r.is_failed()).count();
    let corrupt = s.runs.iter().filter(|r| r.corrupt().is_some()).count();
    let _ = writeln!(
        h,
        "<p class=\"muted\">{} runs planned: {done} complete, {failed} failed, {}{} not run. Final return of a run = {}.</p>",
        s.runs.len(),
        if corrupt > 0 { format!("<b>{corrupt} corrupt (left out: files do not match their run.json)</b>, ") } else { String::new() },
        s.runs.len() - done - failed - corrupt,
        s.final_return_rule()
    );

    // The first screen answers the question: the final returns, then the
    // overlay of the test return (the study's curves beside it); the rest follows.
    stale_note(&mut h, s);
    h.push_str(search[0]);
    final_table(&mut h, s);
    let overlay =
        |metric: crate::stats::Metric| figures.iter().find(|f| f.section == metric.name() && f.name.ends_with("_all"));
    let first = [crate::stats::Metric::Test, crate::stats::Metric::RunningMean, crate::stats::Metric::Return]
        .into_iter()
        .find(|&m| overlay(m).is_some());
    if let Some(metric) = first {
        let beside = if s.references.iter().any(|c| c.metric == metric) { ", beside the reference curves" } else { "" };
        let _ = writeln!(h, "<h2 id=\"overview\">Every configuration: {}{beside}</h2>", esc(metric.label()));
        interactive(&mut h, overlay(metric).expect("found above"), metric);
    }
    toc(&mut h, s);
    notes(&mut h, s);
    super::reference_tables::reference_tables(&mut h, s);
    h.push_str(search[1]);
    for (metric, heading) in metric_sections() {
        let _ = writeln!(h, "<h2 id=\"{}\">{heading}</h2>", metric.name());
        // The overlay, interactive (the first screen's is not drawn twice); its static PNG/SVG stay for papers.
        if Some(metric) == first {
            let _ = writeln!(
                h,
                "<p class=\"muted\">All configurations overlaid: <a href=\"#overview\">at the top</a>.</p>"
            );
        } else if let Some(f) = overlay(metric) {
            interactive(&mut h, f, metric);
        }
        h.push_str("<div class=\"grid\">\n");
        for f in figures.iter().filter(|f| f.section == metric.name() && !f.name.ends_with("_all")) {
            figure(&mut h, f);
        }
        h.push_str("</div>\n");
    }
    let _ = writeln!(
        h,
        "<h2 id=\"efficiency\">Sample efficiency</h2>\n<p>As rliable draws it: the interquartile mean (IQM) of the test-phase return across runs at every test phase, with a 95% bootstrap interval ({} resamples).</p>",
        crate::stats::BOOTSTRAP_REPS
    );
    for f in figures.iter().filter(|f| f.section == "efficiency") {
        figure(&mut h, f);
    }
    let _ = writeln!(h, "<h2 id=\"final\">Final returns</h2>");
    aggregates_table(&mut h, s);
    for f in figures.iter().filter(|f| f.section == "final") {
        figure(&mut h, f);
    }
    comparisons(&mut h, s);
    durations(&mut h, s);
    hyperparameters(&mut h, s);
    run_list(&mut h, s);
    provenance_section(&mut h, provenance);
    let _ = write!(
        h,
        "<script type=\"application/json\" id=\"rlsweep-data\">{chart_data}</script>\n<script>{SCRIPT}</script>\n"
    );
    h.push_str("</body></html>\n");
    h
}

/// The table of contents.
fn toc(h: &mut String, s: &Summary) {
    let mut entries: Vec<(&str, &str)> = Vec::new();
    if !s.sweep.report.notes.is_empty() || run_warnings(s).next().is_some() {
        entries.push(("notes", "Notes"));
    }
    if s.sweep.search.is_some() {
        entries.push(("search", "Search: the answer and its cost"));
    }
    entries.push(("summary", "Final returns per configuration"));
    entries.push(("overview", "All configurations overlaid"));
    if !s.references.is_empty() {
        entries.push(("references", "Beside the reference curves"));
    }
    match s.sweep.search.as_ref() {
        Some(plan) if plan.pbt.is_some() => entries.push(("search-rungs", "PBT: the lineage")),
        Some(_) => {
            entries.push(("search-rungs", "Search: every rung's decisions"));
            entries.push(("search-parameters", "Search: score against each parameter"));
        }
        None => {}
    }
    entries.extend(metric_sections().iter().map(|(m, heading)| (m.name(), *heading)));
    entries.extend([
        ("efficiency", "Sample efficiency (IQM curves)"),
        ("final", "Final returns: median, IQM, mean, performance profile"),
        ("comparisons", "Pairwise comparisons"),
        ("durations", "Durations"),
        ("hyperparameters", "Hyperparameters"),
        ("runs", "Runs"),
        ("provenance", "Provenance"),
    ]);
    h.push_str("<nav class=\"toc\" id=\"toc\"><ol>");
    for (id, text) in entries {
        let _ = write!(h, "<li><a href=\"#{id}\">{text}</a></li>");
    }
    let _ = writeln!(h, "</ol></nav>\n<p class=\"muted\">Grid axes: {}.</p>", esc(&s.sweep.axes.join(", ")));
}

/// The sweep file's `report.notes`, one paragraph each, then the warnings of
/// its runs' diagnostics (run.json's `warnings`), one per run.
fn notes(h: &mut String, s: &Summary) {
    if s.sweep.report.notes.is_empty() && run_warnings(s).next().is_none() {
        return;
    }
    h.push_str("<h2 id=\"notes\">Notes</h2>\n");
    for note in &s.sweep.report.notes {
        let _ = writeln!(h, "<p class=\"note\">{}</p>", esc(note.trim()));
    }
    for (run, warning) in run_warnings(s) {
        let _ = writeln!(
            h,
            "<p class=\"warn\"><b>Run <code>{}</code> ({}, seed {}):</b> {}</p>",
            short_id(&run.planned.id),
            esc(&config_label(&run.planned.config)),
            run.planned.seed,
            esc(warning)
        );
    }
}

/// Every finished run's warnings, in plan order.
fn run_warnings(s: &Summary) -> impl Iterator<Item = (&crate::stats::StoredRun, &String)> {
    s.runs.iter().flat_map(|r| r.info().into_iter().flat_map(move |i| i.warnings.iter().map(move |w| (r, w))))
}

/// Median, IQM, mean and optimality gap of final returns, as rliable aggregates them.
fn aggregates_table(h: &mut String, s: &Summary) {
    if s.final_aggregates.is_empty() {
        return;
    }
    let normalized = s.final_aggregates.iter().any(|a| a.normalized);
    let _ = writeln!(
        h,
        "<p>rliable's aggregates of final returns{}, each with a 95% stratified-bootstrap interval (runs resampled within each environment): median and mean of per-environment means, IQM of all runs pooled{}.</p>",
        if normalized { ", normalised per environment by <code>report.normalize</code> (0 = min, 1 = max)" } else { " (raw returns; with one environment the median of per-environment means is the mean)" },
        if normalized { ", optimality gap = 1 − mean(min(score, 1))" } else { "; the optimality gap needs <code>report.normalize</code>" }
    );
    h.push_str("<table id=\"aggregates-table\"><tr><th class=\"l\">group</th><th class=\"l\">environments</th><th>runs</th><th>median [95% CI]</th><th>IQM [95% CI]</th><th>mean [95% CI]</th><th>optimality gap [95% CI]</th></tr>\n");
    let est = |e: &crate::stats::robust::Estimate| {
        let d = if normalized { 3 } else { 1 };
        format!("{:.d$} [{:.d$}, {:.d$}]", e.value, e.low, e.high)
    };
    for a in &s.final_aggregates {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&config_label(&a.label)),
            esc(&a.envs.join(", ")),
            a.n,
            est(&a.median),
            est(&a.iqm),
            est(&a.mean),
            a.optimality_gap.as_ref().map_or("—".to_owned(), est)
        );
    }
    h.push_str("</table>\n");
}

/// An interactive overlay of `metric` (drawn by the page's script), with links to its static figure.
fn interactive(h: &mut String, f: &Figure, metric: crate::stats::Metric) {
    let _ = writeln!(
        h,
        "<figure id=\"fig-{}\" class=\"figure interactive\"><div class=\"ichart\" data-metric=\"{}\" data-y-label=\"{}\"></div><figcaption>{} — static <a href=\"figures/{}.png\">PNG</a>, <a href=\"figures/{}.svg\">SVG</a></figcaption></figure>",
        f.name,
        metric.name(),
        esc(metric.label()),
        esc(&f.title),
        f.name,
        f.name
    );
}

fn figure(h: &mut String, f: &Figure) {
    // The SVG document without its XML declaration, inline.
    let svg = f.svg.find("<svg").map_or(f.svg.as_str(), |i| &f.svg[i..]);
    let _ = writeln!(
        h,
        "<figure id=\"fig-{}\" class=\"figure\">{svg}<figcaption>{} — <a href=\"figures/{}.png\">PNG</a>, <a href=\"figures/{}.svg\">SVG</a></figcaption></figure>",
        f.name,
        esc(&f.title),
        f.name,
        f.name
    );
}

fn final_table(h: &mut String, s: &Summary) {
    h.push_str("<h2 id=\"summary\">Final returns per configuration</h2>\n<table id=\"final-returns\"><tr><th class=\"l\">configuration</th><th>n</th><th>failed</th><th>mean ± σ</th><th>IQM [95% CI]</th><th>median</th><th>min</th><th>max</th></tr>\n");
    for c in &s.configs {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\" title=\"{}\">{}</td><td>{}</td><td>{}</td><td>{} ± {}</td><td>{} [{}, {}]</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&c.config),
            esc(&config_label(&c.config)),
            c.n,
            c.failed,
            n1(c.mean),
            n1(c.std),
            n1(c.iqm.value),
            n1(c.iqm.low),
            n1(c.iqm.high),
            n1(c.median),
            n1(c.min),
            n1(c.max)
        );
    }
    h.push_str("</table>\n");
    all_runs_table(h, s);
}

/// Where runs failed: the same statistics over every finished run, failed
/// ones scored, beside the completed-runs-only table above.
fn all_runs_table(h: &mut String, s: &Summary) {
    if s.configs.iter().all(|c| c.all_runs.is_none()) {
        return;
    }
    let _ = writeln!(
        h,
        "<p>Counting failed runs: {}. Over every finished run of the configurations with failures:</p>",
        esc(crate::stats::FAILED_RUN_SCORE)
    );
    h.push_str("<table id=\"final-returns-all\"><tr><th class=\"l\">configuration</th><th>runs</th><th>failed, scored as</th><th>mean ± σ</th><th>IQM [95% CI]</th><th>median</th></tr>\n");
    for c in &s.configs {
        let Some(a) = &c.all_runs else { continue };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{} × {}</td><td>{} ± {}</td><td>{} [{}, {}]</td><td>{}</td></tr>",
            esc(&c.config),
            a.scores.len(),
            c.failed,
            n1(a.failed_score),
            n1(a.mean),
            n1(a.std),
            n1(a.iqm.value),
            n1(a.iqm.low),
            n1(a.iqm.high),
            n1(a.median)
        );
    }
    h.push_str("</table>\n");
}

fn comparisons(h: &mut String, s: &Summary) {
    h.push_str("<h2 id=\"comparisons\">Pairwise comparisons</h2>\n<p>P(X &gt; Y): probability that a run of X ends above a run of Y (Mann–Whitney U / nm, ties ½), with a 95% bootstrap CI; Welch's t-test of the means (two-sided).");
    if s.configs.len() > crate::stats::MAX_PAIRWISE {
        let _ = write!(
            h,
            " With more than {} configurations, the best (highest IQM of final returns) against each other one, not every pair.",
            crate::stats::MAX_PAIRWISE
        );
    }
    h.push_str("</p>\n");
    let with_failures = s.comparisons.iter().any(|c| c.all_runs.is_some());
    let extra = if with_failures { "<th>all runs, failed scored: P(X &gt; Y) [95% CI]</th><th>p</th>" } else { "" };
    let _ = writeln!(h, "<table id=\"comparisons-table\"><tr><th class=\"l\">X</th><th class=\"l\">Y</th><th>P(X &gt; Y) [95% CI]</th><th>Welch t</th><th>dof</th><th>p</th>{extra}</tr>");
    for c in &s.comparisons {
        let (t, dof, p) = c.welch.map_or(("—".into(), "—".into(), "—".into()), |w| {
            (format!("{:.2}", w.t), format!("{:.1}", w.dof), p_value(w.p_two_sided))
        });
        let all = match &c.all_runs {
            Some((e, w)) => format!(
                "<td>{:.2} [{:.2}, {:.2}]</td><td>{}</td>",
                e.value,
                e.low,
                e.high,
                w.map_or("—".into(), |w| p_value(w.p_two_sided))
            ),
            None if with_failures => "<td>—</td><td>—</td>".to_owned(),
            None => String::new(),
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{:.2} [{:.2}, {:.2}]</td><td>{t}</td><td>{dof}</td><td>{p}</td>{all}</tr>",
            esc(&config_label(&s.configs[c.x].config)),
            esc(&config_label(&s.configs[c.y].config)),
            c.p_improvement.value,
            c.p_improvement.low,
            c.p_improvement.high
        );
    }
    h.push_str("</table>\n");
}

fn durations(h: &mut String, s: &Summary) {
    h.push_str("<h2 id=\"durations\">Durations</h2>\n<table id=\"durations-table\"><tr><th class=\"l\">environment</th><th class=\"l\">replay</th><th class=\"l\">algorithm</th><th>runs</th><th>one run: mean (min–max)</th><th>total (sum of runs)</th></tr>\n");
    for d in &s.durations {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{} ({}–{})</td><td>{}</td></tr>",
            esc(&d.env),
            esc(&d.replay),
            esc(&d.algorithm),
            d.runs,
            hms(d.mean_s),
            hms(d.min_s),
            hms(d.max_s),
            hms(d.total_s)
        );
    }
    h.push_str("</table>\n");
    let speedup = if s.wall_s > 0.0 { s.total_s / s.wall_s } else { f64::NAN };
    let _ = writeln!(
        h,
        "<p>Sweep wall time (first run start to last run end, across resumes): {}; sum of run times {}; speed-up from parallelism ×{}.</p>",
        hms(s.wall_s),
        hms(s.total_s),
        if speedup.is_finite() { format!("{speedup:.2}") } else { "—".into() }
    );
}

/// Seconds as `1 h 02 min`, `3 min 05 s` or `12.3 s`.
fn hms(s: f64) -> String {
    if !s.is_finite() {
        return "—".into();
    }
    let whole = s.round() as u64;
    match whole {
        0..60 => format!("{s:.1} s"),
        60..3600 => format!("{} min {:02} s", whole / 60, whole % 60),
        _ => format!("{} h {:02} min", whole / 3600, whole % 3600 / 60),
    }
}

/// Resolved parameters of each configuration; the ones that differ between
/// configurations are highlighted.
fn hyperparameters(h: &mut String, s: &Summary) {
    let mut columns: Vec<(String, BTreeMap<String, String>)> = Vec::new();
    for c in &s.configs {
        let Some(run) = s.runs.iter().find(|r| r.planned.config_key == c.config_key) else {
            continue;
        };
        let mut flat = BTreeMap::new();
        let spec = match &run.planned.spec.program {
            // A program's parameters are its own: show those, and what it runs.
            Some(p) => serde_json::json!({"command": p.command.join(" "), "params": p.params, "inputs": p.inputs}),
            None => serde_json::to_value(&run.planned.spec).expect("a RunSpec serialises"),
        };
        flatten("", &spec, &mut flat);
        flat.remove("seed");
        columns.push((config_label(&c.config), flat));
    }
    h.push_str("<h2 id=\"hyperparameters\">Hyperparameters</h2>\n<p>Resolved parameters of each configuration (seeds aside); highlighted rows differ between configurations.</p>\n<div class=\"scroll\"><table id=\"hyperparameters-table\"><tr><th class=\"l\">parameter</th>");
    for (label, _) in &columns {
        let _ = write!(h, "<th>{}</th>", esc(label));
    }
    h.push_str("</tr>\n");
    let keys: Vec<String> = columns.first().map(|(_, m)| m.keys().cloned().collect()).unwrap_or_default();
    for key in keys {
        let values: Vec<&str> = columns.iter().map(|(_, m)| m.get(&key).map_or("", String::as_str)).collect();
        let differs = values.iter().any(|v| *v != values[0]);
        let class = if differs { " class=\"diff\"" } else { "" };
        let _ = write!(h, "<tr><td class=\"l\">{}</td>", esc(&key));
        for v in values {
            let _ = write!(h, "<td{class}>{}</td>", esc(v));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></div>\n");
}

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, out);
            }
        }
        serde_json::Value::String(s) => {
            out.insert(prefix.to_owned(), s.clone());
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

/// Most rows of the page's runs table (summary/final_returns.csv has every run).
const MAX_RUN_ROWS: usize = 1_000;

fn run_list(h: &mut String, s: &Summary) {
    h.push_str("<h2 id=\"runs\">Runs</h2>\n");
    // A long sweep lists the runs that did not complete, then complete ones up to the bound.
    let unfinished = s.runs.iter().filter(|r| !r.is_done()).count();
    let complete_rows = MAX_RUN_ROWS.saturating_sub(unfinished);
    let left_out = s.runs.len() - unfinished - (s.runs.len() - unfinished).min(complete_rows);
    if left_out > 0 {
        let _ = writeln!(
            h,
            "<p class=\"muted\">Every run that did not complete, and {complete_rows} of the complete ones; all {} runs are in <a href=\"summary/final_returns.csv\">summary/final_returns.csv</a> and their folders under <code>runs/</code>.</p>",
            s.runs.len()
        );
    }
    h.push_str("<table id=\"runs-table\"><tr><th class=\"l\">id</th><th class=\"l\">configuration</th><th>seed</th><th class=\"l\">status</th><th>duration</th><th>final return</th><th class=\"l\">files</th></tr>\n");
    let mut complete = 0;
    for r in &s.runs {
        if r.is_done() {
            complete += 1;
            if complete > complete_rows {
                continue;
            }
        }
        let (status, duration) = match &r.state {
            RunState::Done(i) => ("completed".to_owned(), hms(i.duration_s)),
            RunState::Failed(i) => (format!("failed: {}", i.reason.clone().unwrap_or_default()), hms(i.duration_s)),
            RunState::Corrupt(reason) => (format!("corrupt: {reason}"), "—".to_owned()),
            _ => ("not run".to_owned(), "—".to_owned()),
        };
        let id = &r.planned.id;
        let files = if r.info().is_some() || r.corrupt().is_some() {
            format!("<a href=\"runs/{id}/episodes.csv\">episodes.csv</a> <a href=\"runs/{id}/tests.csv\">tests.csv</a> <a href=\"runs/{id}/run.json\">run.json</a>")
        } else {
            String::new()
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><code title=\"{id}\">{}</code></td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{duration}</td><td>{}</td><td class=\"l\">{files}</td></tr>",
            short_id(id),
            esc(&config_label(&r.planned.config)),
            r.planned.seed,
            esc(&status),
            r.final_return.map_or("—".into(), n1)
        );
    }
    h.push_str("</table>\n");
}

/// A warning when some completed runs were trained by another trajectory
/// version than this rlsweep computes (their bytes may differ from a re-run).
fn stale_note(h: &mut String, s: &Summary) {
    let mut stale: BTreeMap<u32, usize> = BTreeMap::new();
    for info in s.runs.iter().filter_map(|r| r.info()) {
        if info.status == Status::Completed && info.versions.trajectory != crate::spec::TRAJECTORY_VERSION {
            *stale.entry(info.versions.trajectory).or_default() += 1;
        }
    }
    if stale.is_empty() {
        return;
    }
    let list: Vec<String> = stale.iter().map(|(v, n)| format!("{n} by trajectory version {v}")).collect();
    let _ = writeln!(
        h,
        "<p class=\"warn\" id=\"stale-runs\"><b>Mixed binaries:</b> of the complete runs, {} — this rlsweep computes version {}. \
Those runs are reported as stored, but re-running them gives other bytes; <code>rlsweep sweep FILE --rerun-stale</code> redoes them.</p>",
        list.join(", "),
        crate::spec::TRAJECTORY_VERSION
    );
}

fn provenance_section(h: &mut String, p: &Provenance) {
    let _ = writeln!(
        h,
        "<h2 id=\"provenance\">Provenance</h2>\n<table id=\"provenance-table\">\
<tr><td class=\"l\">rlsweep</td><td class=\"l\">{} (git {})</td></tr>\
<tr><td class=\"l\">numerics</td><td class=\"l\">{}</td></tr>\
<tr><td class=\"l\">CPU</td><td class=\"l\">{}</td></tr>\
<tr><td class=\"l\">sweep file SHA-256</td><td class=\"l\"><code>{}</code></td></tr>\
<tr><td class=\"l\">report written</td><td class=\"l\">{}</td></tr></table>\n\
<p>Every run is a pure function of its spec. To check that this report reproduces on your machine, run <code>rlsweep verify DIR --sample 5</code> (or <code>--sample all</code>): it re-runs a seeded sample of the complete runs into a temporary folder and compares their CSVs with the SHA-256 in each run.json, printing <i>reproduced</i> or <i>differs</i> with the first differing line. <code>rlsweep run DIR/plan.json --run ID --out OTHER</code> re-runs one run by hand; <code>manifest.json</code> lists the SHA-256 of every file of this folder.</p>",
        esc(&p.rlsweep),
        esc(&p.git_commit),
        esc(&p.numerics),
        esc(&p.cpu),
        esc(&p.sweep_sha256),
        esc(&p.date)
    );
}

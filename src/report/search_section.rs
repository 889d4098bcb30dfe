//! A search's part of the report: the answer first (the chosen configuration,
//! its tuning score beside its held-out score, and what the search cost
//! against the same space as a grid), then every rung's decisions and, per
//! parameter, every configuration's score against its value.

use super::format::{csv_cell, esc, n1};
use crate::search::driver::{self, Record};
use crate::search::halving::{self, Aggregate};
use crate::search::plan::{short, SearchPlan};
use crate::spec::sweep::PlannedRun;
use crate::stats::robust::{self, Estimate};
use crate::stats::Summary;
use std::fmt::Write;
use std::path::Path;

/// Seed of the held-out score's bootstrap.
const BOOTSTRAP_SEED: u64 = 0x5ea7c4;
/// Colours of the rungs in the scatter plots, smallest budget first.
const COLOURS: [&str; 6] = ["#9ecae1", "#4292c6", "#08519c", "#f16913", "#a63603", "#54278f"];

/// The search's held-out score: each held-out run's objective and their
/// aggregate with a 95% bootstrap interval, per chosen configuration.
pub struct HeldOut {
    pub config: usize,
    pub scores: Vec<f64>,
    pub estimate: Estimate,
}

/// Reads the held-out runs of `plan`'s chosen configurations in `dir`.
pub fn held_out(dir: &Path, plan: &SearchPlan, record: &Record) -> Vec<HeldOut> {
    record.chosen.iter().map(|&c| held_out_of(dir, plan, c, &plan.final_runs(&[c]))).collect()
}

/// The objective of the stored held-out `runs` of configuration `config`, pooled with a 95% bootstrap interval.
pub fn held_out_of(dir: &Path, plan: &SearchPlan, config: usize, runs: &[PlannedRun]) -> HeldOut {
    let mut rng = crate::rng::seeded(BOOTSTRAP_SEED);
    let scores: Vec<f64> = runs.iter().filter_map(|run| crate::search::objective::score(plan, dir, run).ok()).collect();
    let estimate = match plan.aggregate {
        _ if scores.is_empty() => Estimate { value: f64::NAN, low: f64::NAN, high: f64::NAN },
        Aggregate::Iqm => robust::bootstrap(&scores, robust::iqm, 2000, &mut rng),
        Aggregate::Mean => robust::bootstrap(&scores, robust::mean, 2000, &mut rng),
    };
    HeldOut { config, scores, estimate }
}

fn objective_text(plan: &SearchPlan) -> String {
    let untested = plan.configs.iter().any(|c| c.spec.program.as_ref().is_some_and(|p| p.metrics.test_path.is_none()));
    let what = match plan.objective {
        crate::search::objective::Objective::Area if untested => {
            "the mean training return over every episode (the program logs no test phase)".to_owned()
        }
        crate::search::objective::Objective::LastTests(k) if untested => {
            format!("the mean training return of the last {k} episode(s) (the program logs no test phase)")
        }
        crate::search::objective::Objective::Area => {
            "the area under the test curve (mean test return over every test phase)".to_owned()
        }
        crate::search::objective::Objective::LastTests(k) => {
            format!("the mean test return of the last {k} test phase(s)")
        }
    };
    let agg = match plan.aggregate {
        Aggregate::Iqm => "IQM",
        Aggregate::Mean => "mean",
    };
    format!("{what}, pooled over the seeds by the {agg}")
}

fn estimate(e: &Estimate) -> String {
    format!("{} [{}, {}]", n1(e.value), n1(e.low), n1(e.high))
}

/// A score pooled over `scores`: with its 95% interval, or with few seeds their range.
pub(super) fn pooled(e: &Estimate, scores: &[f64]) -> String {
    match halving::shown_bounds(e, scores) {
        (lo, hi, true) => format!("{} (range {} … {})", n1(e.value), n1(lo), n1(hi)),
        _ => estimate(e),
    }
}

/// What a pooled score's bracket is, for a column's heading.
pub(super) fn pooled_heading(seeds: usize) -> String {
    match seeds <= halving::RANGE_SEEDS {
        true => format!("(range over the {seeds} seeds)"),
        false => "[95% CI]".to_owned(),
    }
}

/// The answer: written first on the page.
pub fn headline(h: &mut String, dir: &Path, s: &Summary) {
    let (Some(plan), Some(record)) = (s.sweep.search.as_ref(), driver::read(dir)) else { return };
    if plan.pbt.is_some() {
        return super::pbt_section::headline(h, dir, plan, &record);
    }
    let _ = writeln!(
        h,
        "<h2 id=\"search\">Search</h2>\n<p>{} configurations ({} sampled points{}{}) judged on tuning seeds {:?} by {}; {}{}; the best {} re-run on the held-out seeds {:?}.</p>",
        plan.configs.len(),
        plan.configs.iter().filter(|c| c.grid == plan.configs[0].grid).count(),
        if plan.configs[0].grid.is_empty() { String::new() } else { " × the grid".to_owned() },
        plan.tpe.map_or(String::new(), |t| format!(
            ": {} of the Sobol sequence, then rounds of {} proposed by TPE from every score before them",
            t.settings.startup, t.settings.batch
        )),
        plan.tuning_seeds,
        objective_text(plan),
        plan.schedule_text(),
        if plan.tpe.is_some() { " within each round" } else { "" },
        plan.top,
        plan.final_seeds
    );
    let top = plan.rungs().len() - 1;
    if record.chosen.is_empty() {
        let _ =
            writeln!(h, "<p><b>In progress</b>: {} of {} rungs decided.</p>", record.rungs.len(), plan.rungs().len());
    } else {
        let _ = writeln!(
            h,
            "<table id=\"search-answer\"><tr><th class=\"l\">chosen configuration</th><th>tuning score {}</th><th>held-out score {}</th><th>held-out runs</th></tr>",
            pooled_heading(plan.tuning_seeds.len()),
            pooled_heading(plan.final_seeds.len())
        );
        for held in held_out(dir, plan, &record) {
            let tuning = (record.rungs.iter().filter(|r| r.rung == top))
                .find_map(|r| r.decisions.iter().find(|d| d.decision.config == held.config))
                .map_or("—".to_owned(), |d| pooled(&d.decision.estimate, &d.decision.scores));
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td>{tuning}</td><td>{}</td><td>{}</td></tr>",
                esc(&plan.configs[held.config].label),
                pooled(&held.estimate, &held.scores),
                held.scores.len()
            );
        }
        h.push_str("</table>\n");
    }
    let b = &record.budget;
    let program = plan.configs.iter().any(|c| c.spec.program.is_some());
    let pct = |x: f64, of: f64| if of > 0.0 { format!("{:.1}%", 100.0 * x / of) } else { "—".into() };
    let _ = writeln!(
        h,
        "<table id=\"search-budget\"><tr><th class=\"l\"></th><th>training episodes</th><th>environment steps</th><th>training time</th></tr>\n\
         <tr><td class=\"l\">tuning ({})</td><td>{}</td><td>{}</td><td>{:.0} s</td></tr>\n\
         <tr><td class=\"l\">the same space as a full grid at {} {}</td><td>{}</td><td>{}</td><td>—</td></tr>\n\
         <tr><td class=\"l\">tuning ÷ grid</td><td>{}</td><td>{}</td><td></td></tr>\n\
         <tr><td class=\"l\">held-out runs</td><td>{}</td><td>{}</td><td>{:.0} s</td></tr></table>",
        if program { "each rung restarts the program" } else { "with continuation" },
        b.tuning_episodes,
        b.tuning_env_steps,
        b.tuning_cpu_s,
        plan.schedule.max_episodes,
        plan.unit(),
        b.grid_episodes,
        match plan.unit() {
            "timesteps" => b.grid_env_steps.to_string(),
            _ => format!("{} (at the tuning runs' steps per episode)", b.grid_env_steps),
        },
        pct(b.tuning_episodes as f64, b.grid_episodes as f64),
        pct(b.tuning_env_steps as f64, b.grid_env_steps as f64),
        b.final_episodes,
        b.final_env_steps,
        b.final_cpu_s
    );
    let _ = writeln!(h, "<p class=\"muted\">Every decision: <a href=\"#search-rungs\">the rungs</a>; score against each parameter: <a href=\"#search-parameters\">below them</a>. The rest of the page reports the held-out runs.</p>");
}

/// Every rung's decisions and the per-parameter scatter plots.
pub fn details(h: &mut String, dir: &Path, s: &Summary) {
    let (Some(plan), Some(record)) = (s.sweep.search.as_ref(), driver::read(dir)) else { return };
    if plan.pbt.is_some() {
        return super::pbt_section::details(h, plan, &record);
    }
    h.push_str("<h2 id=\"search-rungs\">Search: every rung's decisions</h2>\n<p>Best first. A configuration goes on when its aggregate is among the best; <i>within noise</i> marks a decision whose 95% bootstrap interval over the tuning seeds reaches across the cut (the seeds do not settle it). With 5 seeds or fewer a score shows the seeds' range: a bootstrap of so few only reshuffles them (with 3, its interval is their range).</p>\n");
    for rung in &record.rungs {
        let _ = writeln!(
            h,
            "<h3>{}Rung {} — {} {}: {} configurations, {} go on</h3>\n<table class=\"search-rung\"><tr><th>rank</th><th class=\"l\">configuration</th><th>score per tuning seed</th><th>aggregate {}</th><th class=\"l\">decision</th></tr>",
            if plan.tpe.is_some() { format!("Round {}, ", rung.round) } else { String::new() },
            rung.rung,
            rung.episodes,
            plan.unit(),
            rung.decisions.len() + rung.unscored.len(),
            rung.keep,
            pooled_heading(plan.tuning_seeds.len())
        );
        for d in &rung.decisions {
            let seeds: Vec<String> = d.decision.scores.iter().map(|&x| n1(x)).collect();
            let what = match (d.decision.promoted, d.decision.within_noise) {
                (true, false) => "promoted",
                (true, true) => "promoted (within noise)",
                (false, false) => "stopped",
                (false, true) => "stopped (within noise)",
            };
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{what}</td></tr>",
                d.decision.rank,
                esc(&d.label),
                seeds.join(", "),
                pooled(&d.decision.estimate, &d.decision.scores)
            );
        }
        for u in &rung.unscored {
            let _ = writeln!(
                h,
                "<tr><td>—</td><td class=\"l\">{}</td><td colspan=\"2\">{}</td><td class=\"l\">stopped</td></tr>",
                esc(&u.label),
                esc(&u.reason)
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2 id=\"search-parameters\">Search: score against each parameter</h2>\n<p>Each configuration's aggregate score at each rung it reached (colour: rung), against the value of each searched parameter; log axes where the parameter is sampled log-uniformly.</p>\n<div class=\"grid\">\n");
    for p in 0..plan.params.len() {
        h.push_str(&scatter(plan, &record, p));
    }
    h.push_str("</div>\n");
}

/// One parameter's scatter plot, as inline SVG.
fn scatter(plan: &SearchPlan, record: &Record, p: usize) -> String {
    let param = &plan.params[p];
    let log = param.distribution.is_log();
    let choices = match &param.distribution {
        crate::search::Distribution::Choice(values) => Some(values.clone()),
        _ => None,
    };
    let x_of = |v: &serde_json::Value| -> f64 {
        match &choices {
            Some(values) => values.iter().position(|c| c == v).unwrap_or(0) as f64,
            None => {
                let x = v.as_f64().unwrap_or(f64::NAN);
                if log {
                    crate::math::ln(x)
                } else {
                    x
                }
            }
        }
    };
    let points: Vec<(usize, f64, f64)> = record
        .rungs
        .iter()
        .flat_map(|r| {
            r.decisions
                .iter()
                .map(move |d| (r.rung, x_of(&plan.configs[d.decision.config].values[p].1), d.decision.estimate.value))
        })
        .filter(|(_, x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (lo, hi) = match (&choices, &param.distribution) {
        (Some(values), _) => (-0.5, values.len() as f64 - 0.5),
        (None, crate::search::Distribution::Uniform { low, high }) => (*low, *high),
        (None, crate::search::Distribution::LogUniform { low, high }) => {
            (crate::math::ln(*low), crate::math::ln(*high))
        }
        (None, crate::search::Distribution::Int { low, high }) => (*low as f64 - 0.5, *high as f64 + 0.5),
        _ => (0.0, 1.0),
    };
    let (ymin, ymax) =
        points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, _, y)| (a.min(y), b.max(y)));
    let (ymin, ymax) = if ymin < ymax { (ymin, ymax) } else { (ymin - 1.0, ymin + 1.0) };
    let (w, hgt, left, bottom, top, right) = (380.0, 250.0, 56.0, 36.0, 22.0, 12.0);
    let sx = |x: f64| left + (x - lo) / (hi - lo) * (w - left - right);
    let sy = |y: f64| top + (ymax - y) / (ymax - ymin) * (hgt - top - bottom);
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {hgt}\" width=\"{w}\" height=\"{hgt}\" role=\"img\" aria-label=\"score against {name}\"><rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#999\"/>",
        name = esc(&param.name),
        pw = w - left - right,
        ph = hgt - top - bottom
    );
    // Axis labels: the ends of each axis (the range as sampled, the scores seen).
    let x_label = |x: f64| -> String {
        match &choices {
            Some(values) => values.get(x.round().max(0.0) as usize).map(short).unwrap_or_default(),
            None if log => short(&serde_json::Value::from(crate::math::exp(x))),
            None => short(&serde_json::Value::from(x)),
        }
    };
    let ticks: Vec<f64> = match &choices {
        Some(values) => (0..values.len()).map(|i| i as f64).collect(),
        None => vec![lo, (lo + hi) / 2.0, hi],
    };
    for t in ticks {
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{}</text>",
            sx(t),
            hgt - bottom + 13.0,
            esc(&x_label(t))
        );
    }
    for y in [ymin, (ymin + ymax) / 2.0, ymax] {
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{}</text>",
            left - 4.0,
            sy(y) + 3.0,
            n1(y)
        );
    }
    let _ = write!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}{}</text>",
        left + (w - left - right) / 2.0,
        hgt - 6.0,
        esc(&param.name),
        if log { " (log axis)" } else { "" }
    );
    for &(rung, x, y) in &points {
        let _ = write!(svg, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{}\" fill-opacity=\"0.85\"><title>rung {rung}: {}</title></circle>", sx(x), sy(y), COLOURS[rung % COLOURS.len()], n1(y));
    }
    for (r, &e) in plan.rungs().iter().enumerate().take(record.rungs.len()) {
        let _ = write!(svg, "<circle cx=\"{:.1}\" cy=\"12\" r=\"4\" fill=\"{}\"/><text x=\"{:.1}\" y=\"15\" font-size=\"10\">{e} ep.</text>", left + 8.0 + 70.0 * r as f64, COLOURS[r % COLOURS.len()], left + 15.0 + 70.0 * r as f64);
    }
    svg.push_str("</svg><figcaption>score against ");
    svg.push_str(&esc(&param.name));
    svg.push_str("</figcaption></figure>\n");
    svg
}

/// summary/search.csv: every decision, a row per (rung, configuration), and the held-out score.
pub fn csv(dir: &Path, s: &Summary) -> Option<String> {
    let (plan, record) = (s.sweep.search.as_ref()?, driver::read(dir)?);
    if plan.pbt.is_some() {
        return Some(super::pbt_section::csv(plan, &record));
    }
    let mut out = String::from("part,rung,episodes,config,label");
    for p in &plan.params {
        let _ = write!(out, ",{}", p.name);
    }
    out.push_str(",scores,value,ci95_low,ci95_high,rank,promoted,within_noise\n");
    let values = |c: usize| -> String { plan.configs[c].values.iter().map(|(_, v)| csv_cell(v)).collect() };
    for r in &record.rungs {
        for d in &r.decisions {
            let scores: Vec<String> = d.decision.scores.iter().map(f64::to_string).collect();
            let e = &d.decision.estimate;
            let _ = writeln!(
                out,
                "tuning,{},{},{},\"{}\"{},{},{},{},{},{},{},{}",
                r.rung,
                r.episodes,
                d.decision.config,
                d.label,
                values(d.decision.config),
                scores.join(" "),
                e.value,
                e.low,
                e.high,
                d.decision.rank,
                d.decision.promoted,
                d.decision.within_noise
            );
        }
    }
    for held in held_out(dir, plan, &record) {
        let scores: Vec<String> = held.scores.iter().map(f64::to_string).collect();
        let e = &held.estimate;
        let label = &plan.configs[held.config].label;
        let episodes = plan.schedule.max_episodes;
        let _ = writeln!(
            out,
            "held_out,,{episodes},{},\"{label}\"{},{},{},{},{},,,",
            held.config,
            values(held.config),
            scores.join(" "),
            e.value,
            e.low,
            e.high
        );
    }
    Some(out)
}

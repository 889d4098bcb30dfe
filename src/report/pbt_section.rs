//! The report of a Population-Based Training search: the best member and its
//! replay on the held-out seeds, the budget, the lineage (members ×
//! generations, each cell coloured by the member's value of the first
//! explored parameter, marked where it copied another) and the best member's
//! schedule; `summary/search.csv` with every member of every generation.

use super::format::{csv_cell, esc, n1};
use super::search_section::{held_out_of, pooled, pooled_heading};
use crate::search::driver::Record;
use crate::search::pbt::{self, Standing};
use crate::search::plan::{short, SearchPlan};
use crate::search::tpe;
use crate::spec::Stage;
use std::fmt::Write;
use std::path::Path;

/// A score with the tuning seeds' range.
fn with_range(s: &Standing) -> String {
    match &s.score {
        Some(e) => format!("{} (range {} … {})", n1(e.value), n1(e.low), n1(e.high)),
        None => "—".to_owned(),
    }
}

/// A stage's settings, `field=value`.
fn stage_text(stage: &Stage) -> String {
    let value = serde_json::to_value(stage).expect("a stage serialises");
    let fields = value.as_object().expect("a stage is an object").iter().filter(|(k, _)| *k != "after");
    fields.map(|(k, v)| format!("{k}={}", short(v))).collect::<Vec<_>>().join(" ")
}

/// The answer and the budget: written first on the page.
pub fn headline(h: &mut String, dir: &Path, plan: &SearchPlan, record: &Record) {
    let pbt = plan.pbt.as_ref().expect("a PBT search");
    let generations = plan.schedule.max_episodes / pbt.interval;
    let _ = writeln!(
        h,
        "<h2 id=\"search\">Search: Population-Based Training</h2>\n<p>{} members ({} per grid point) judged on tuning seeds {:?} by the objective, {generations} generations of {} episodes; after each but the last the bottom {:.0}% of each population copy a member of its top {:.0}% (networks, optimiser state, generators and replay buffer: the whole checkpoint of each tuning-seed run) and explore (each setting resampled with probability {}, else multiplied by one of {:?}). The best member of the last generation is replayed — its first configuration and schedule — on the held-out seeds {:?}.</p>",
        plan.configs.len(),
        plan.configs.iter().filter(|c| c.grid == plan.configs[0].grid).count(),
        plan.tuning_seeds,
        pbt.interval,
        100.0 * pbt.quantile,
        100.0 * pbt.quantile,
        pbt.resample,
        pbt.perturb,
        plan.final_seeds
    );
    let Some(best) = record.generations.last().filter(|_| !record.chosen.is_empty()).and_then(pbt::best) else {
        let _ = writeln!(
            h,
            "<p><b>In progress</b>: {} of {generations} generations decided.</p>",
            record.generations.len()
        );
        return;
    };
    let held = held_out_of(dir, plan, best.state.root, &pbt::replay(plan, &best.state));
    let schedule: Vec<String> =
        best.state.schedule.iter().map(|s| format!("from episode {}: {}", s.after + 1, stage_text(s))).collect();
    let _ = writeln!(
        h,
        "<table id=\"search-answer\"><tr><th class=\"l\">best member</th><th class=\"l\">its schedule</th><th>tuning score (range over the {} seeds)</th><th>held-out score {}</th><th>held-out runs</th></tr>\n<tr><td class=\"l\">m{} from {}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>",
        plan.tuning_seeds.len(),
        pooled_heading(plan.final_seeds.len()),
        best.member,
        esc(&plan.configs[best.state.root].label),
        if schedule.is_empty() { "its own settings throughout".to_owned() } else { esc(&schedule.join("; ")) },
        with_range(best),
        pooled(&held.estimate, &held.scores),
        held.scores.len()
    );
    let b = &record.budget;
    let _ = writeln!(
        h,
        "<table id=\"search-budget\"><tr><th class=\"l\"></th><th>training episodes</th><th>environment steps</th><th>training time</th></tr>\n<tr><td class=\"l\">tuning (each run trains its generation's episodes, continuing its own or its parent's)</td><td>{}</td><td>{}</td><td>{:.0} s</td></tr>\n<tr><td class=\"l\">held-out runs</td><td>{}</td><td>{}</td><td>{:.0} s</td></tr></table>",
        b.tuning_episodes, b.tuning_env_steps, b.tuning_cpu_s, b.final_episodes, b.final_env_steps, b.final_cpu_s
    );
}

/// The lineage and every member's standing.
pub fn details(h: &mut String, plan: &SearchPlan, record: &Record) {
    let Some(first) = record.generations.first() else { return };
    // The parameter that colours the lineage: the first one a member explored, else the first.
    let explored = |i: usize| {
        record
            .generations
            .iter()
            .flat_map(|g| &g.members)
            .any(|m| m.state.values[i] != plan.configs[m.state.root].values[i])
    };
    let shown = (0..plan.params.len()).find(|&i| explored(i)).unwrap_or(0);
    let param = &plan.params[shown];
    let _ = writeln!(
        h,
        "<h2 id=\"search-rungs\">PBT: the lineage</h2>\n<p>A row per member, a column per generation; each cell is the member's {} at the generation's end (colour: its place in the range, blue low, red high) and its score; <b>← m<i>k</i></b> marks the generation it copied member <i>k</i> and explored.</p>\n<table class=\"search-rung\" id=\"pbt-lineage\"><tr><th class=\"l\">member</th>",
        esc(&param.name)
    );
    for g in &record.generations {
        let _ = write!(h, "<th>to episode {}</th>", g.episodes);
    }
    h.push_str("</tr>\n");
    for m in 0..first.members.len() {
        let _ = write!(h, "<tr><td class=\"l\">m{m}</td>");
        for g in &record.generations {
            let s = &g.members[m];
            let v = &s.state.values[shown].1;
            let hue = tpe::quantile(&param.distribution, v).map_or(0.0, |u| 240.0 * (1.0 - u.clamp(0.0, 1.0)));
            let copied = s.parent.map_or(String::new(), |p| format!("<b>← m{p}</b> "));
            let all: Vec<String> = s.state.values.iter().map(|(n, v)| format!("{n}={}", short(v))).collect();
            let _ = write!(
                h,
                "<td style=\"background:hsl({hue:.0},70%,85%)\" title=\"{}\">{copied}{}<br>{}</td>",
                esc(&all.join(" ")),
                short(v),
                s.score.as_ref().map_or("—".to_owned(), |e| n1(e.value))
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// `summary/search.csv`: every member of every generation.
pub fn csv(plan: &SearchPlan, record: &Record) -> String {
    let mut out = String::from("part,generation,episodes,member,parent,root");
    for p in &plan.params {
        let _ = write!(out, ",{}", p.name);
    }
    out.push_str(",scores,value,range_low,range_high\n");
    for (g, generation) in record.generations.iter().enumerate() {
        for s in &generation.members {
            let values: String = s.state.values.iter().map(|(_, v)| csv_cell(v)).collect();
            let scores: Vec<String> = s.seeds.iter().map(f64::to_string).collect();
            let (value, low, high) =
                s.score.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |e| (e.value, e.low, e.high));
            let parent = s.parent.map_or(String::new(), |p| p.to_string());
            let _ = writeln!(
                out,
                "tuning,{g},{},{},{parent},{}{values},{},{value},{low},{high}",
                generation.episodes,
                s.member,
                s.state.root,
                scores.join(" ")
            );
        }
    }
    out
}

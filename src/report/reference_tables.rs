//! index.html's section beside the reference curves: a compact table per
//! metric at the test phases, then every episode both sides have.

use super::format::{esc, n1, p_value};
use super::labels::config_label;
use crate::stats::Summary;
use std::fmt::Write as _;

/// The reference curves beside their configurations: a compact table per
/// metric at the test phases, then every episode behind a `<details>` (and in
/// summary/references.csv).
pub(super) fn reference_tables(h: &mut String, s: &Summary) {
    if s.references.is_empty() {
        return;
    }
    h.push_str("<h2 id=\"references\">Beside the reference curves</h2>\n<p>Each reference (from the sweep file's <code>report.references</code>) is drawn in the overlays and its configuration's figures as a dashed grey mean with a grey ±σ band. At the test phases: our mean minus the reference's, with Welch's two-sided p where the reference's run count is known; every episode below and in <code>summary/references.csv</code>.</p>\n");
    compact_references(h, s);
    let rows: usize = s.references.iter().map(|c| c.rows.len()).sum();
    let _ = writeln!(
        h,
        "<details id=\"reference-details\"><summary>Every episode where both have a value ({rows} rows)</summary>"
    );
    for (k, c) in s.references.iter().enumerate() {
        let r = &s.sweep.report.references[c.reference];
        let config = s.configs.iter().find(|x| x.config_key == c.config_key).map_or("", |x| x.config.as_str());
        let runs = r.runs.map_or("run count not given".to_owned(), |n| format!("{n} runs"));
        let _ = writeln!(
            h,
            "<h3>{} vs rlsweep: {}, {}</h3>\n<p class=\"muted\">{} ({runs}), file <code>{}</code>.</p>",
            esc(&r.label),
            esc(&config_label(config)),
            esc(c.metric.label()),
            esc(&r.label),
            esc(&r.file)
        );
        let _ = writeln!(
            h,
            "<table id=\"reference-{k}\" class=\"reference-table\"><tr><th>episode</th><th>{0}: mean ± σ</th><th>{0}: min–max</th><th>rlsweep: mean ± σ (n)</th><th>rlsweep: min–max</th><th>difference</th><th>Welch p</th></tr>",
            esc(&r.label)
        );
        for row in &c.rows {
            let (q, a) = (&row.reference, &row.ours);
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{} ± {}</td><td>{}–{}</td><td>{} ± {} ({})</td><td>{}–{}</td><td>{}</td><td>{}</td></tr>",
                q.episode,
                n1(q.mean),
                n1(q.std),
                n1(q.min),
                n1(q.max),
                n1(a.mean),
                n1(a.std),
                a.n,
                n1(a.min),
                n1(a.max),
                n1(row.difference),
                row.welch.map_or("—".into(), |w| p_value(w.p_two_sided))
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</details>\n");
}

/// Most rows of a compact reference table: episodes are thinned to this many
/// where a metric has no test phases to sit on.
const COMPACT_ROWS: usize = 20;

/// Per metric with references: one row per test phase, one column per
/// reference × configuration, each cell our mean minus the reference's (Welch p).
fn compact_references(h: &mut String, s: &Summary) {
    let phases: std::collections::BTreeSet<i64> =
        s.per_episode.get(&crate::stats::Metric::Test).into_iter().flatten().map(|a| a.episode).collect();
    for metric in crate::stats::METRICS {
        let of_metric: Vec<_> = s.references.iter().filter(|c| c.metric == metric).collect();
        let mut episodes: Vec<i64> = of_metric
            .iter()
            .flat_map(|c| c.rows.iter().map(|r| r.reference.episode))
            .filter(|e| phases.is_empty() || phases.contains(e))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        if episodes.is_empty() {
            continue;
        }
        if episodes.len() > COMPACT_ROWS {
            // Evenly thinned, keeping the last.
            let every = episodes.len().div_ceil(COMPACT_ROWS);
            let last = *episodes.last().expect("not empty");
            episodes =
                episodes.iter().copied().enumerate().filter(|(i, _)| (i + 1) % every == 0).map(|(_, e)| e).collect();
            if episodes.last() != Some(&last) {
                episodes.push(last);
            }
        }
        let _ = write!(
            h,
            "<table id=\"references-{}\" class=\"reference-summary\"><caption>{}: rlsweep minus the reference (Welch p)</caption><tr><th>episode</th>",
            metric.name(),
            esc(metric.label())
        );
        for c in &of_metric {
            let r = &s.sweep.report.references[c.reference];
            let config = s.configs.iter().find(|x| x.config_key == c.config_key).map_or("", |x| x.config.as_str());
            let _ = write!(h, "<th>{} vs {}</th>", esc(&config_label(config)), esc(&r.label));
        }
        h.push_str("</tr>\n");
        for e in episodes {
            let _ = write!(h, "<tr><td>{e}</td>");
            for c in &of_metric {
                match c.rows.iter().find(|r| r.reference.episode == e) {
                    Some(row) => {
                        let p = row.welch.map_or(String::new(), |w| format!(" (p {})", p_value(w.p_two_sided)));
                        let _ = write!(h, "<td>{}{p}</td>", n1(row.difference));
                    }
                    None => h.push_str("<td>—</td>"),
                }
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
}

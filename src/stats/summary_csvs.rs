//! The `summary/` CSVs of a report, from its [`Summary`].

use super::robust::{self, Estimate};
use super::{Metric, Summary};
use crate::store::RunState;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A text cell for a CSV, quoted when it holds a comma, quote or newline.
fn text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// A float for a CSV: shortest round-trip form, empty for NaN.
fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

/// [`num`] written straight into a CSV's text.
fn push_num(csv: &mut String, x: f64) {
    if !x.is_nan() {
        let _ = write!(csv, "{x}");
    }
}

/// The `summary/` CSVs, each given to `emit` with its file name as soon as it
/// is made (so that one at a time is held). Byte-identical for the same stored
/// runs: nothing here depends on time, except durations.csv, which is the one
/// place wall-clock times are summarised.
pub fn summary_csvs<E>(s: &Summary, emit: &mut dyn FnMut(&'static str, String) -> Result<(), E>) -> Result<(), E> {
    let label: BTreeMap<&str, &str> = s.configs.iter().map(|c| (c.config_key.as_str(), c.config.as_str())).collect();
    for (metric, rows) in &s.per_episode {
        let mut csv = format!("config_key,config,{},n,mean,std,min,max,median,ci95_low,ci95_high\n", s.x_axis.column());
        for a in rows {
            let _ = write!(
                csv,
                "{},{},{},{}",
                a.config_key,
                text(label.get(a.config_key.as_str()).copied().unwrap_or("")),
                a.episode,
                a.n
            );
            for x in [a.mean, a.std, a.min, a.max, a.median, a.ci_low, a.ci_high] {
                csv.push(',');
                push_num(&mut csv, x);
            }
            csv.push('\n');
        }
        let name = match metric {
            Metric::Return => "episodes_return.csv",
            Metric::RunningMean => "episodes_running_mean_100.csv",
            Metric::Test => "tests.csv",
        };
        emit(name, csv)?;
    }
    let mut finals = String::from("run_id,config_key,config,seed,status,final_return,score\n");
    for r in &s.runs {
        let status = match &r.state {
            RunState::Done(_) => "completed",
            RunState::Failed(_) => "failed",
            RunState::Corrupt(_) => "corrupt",
            _ => "missing",
        };
        let _ = writeln!(
            finals,
            "{},{},{},{},{status},{},{}",
            r.planned.id,
            r.planned.config_key,
            text(&r.planned.config),
            r.planned.seed,
            r.final_return.map(num).unwrap_or_default(),
            r.score.map(num).unwrap_or_default()
        );
    }
    emit("final_returns.csv", finals)?;
    // The *_all columns: every finished run, failed ones scored (FAILED_RUN_SCORE); empty when none failed.
    let mut stats = String::from(
        "config_key,config,n,failed,mean,std,iqm,iqm_ci95_low,iqm_ci95_high,median,min,max,\
         failed_score,n_all,mean_all,std_all,iqm_all,iqm_all_ci95_low,iqm_all_ci95_high,median_all\n",
    );
    for c in &s.configs {
        let finite = |x: f64| if x.is_finite() { num(x) } else { String::new() };
        let all = c.all_runs.as_ref().map_or(",,,,,,,".to_owned(), |a| {
            format!(
                "{},{},{},{},{},{},{},{}",
                num(a.failed_score),
                a.scores.len(),
                num(a.mean),
                num(a.std),
                num(a.iqm.value),
                num(a.iqm.low),
                num(a.iqm.high),
                num(a.median)
            )
        });
        let _ = writeln!(
            stats,
            "{},{},{},{},{},{},{},{},{},{},{},{},{all}",
            c.config_key,
            text(&c.config),
            c.n,
            c.failed,
            num(c.mean),
            num(c.std),
            num(c.iqm.value),
            num(c.iqm.low),
            num(c.iqm.high),
            num(c.median),
            finite(c.min),
            finite(c.max)
        );
    }
    emit("final_stats.csv", stats)?;
    let mut iqm = String::from("config_key,config,episode,n,iqm,ci95_low,ci95_high\n");
    for p in &s.iqm_curves {
        let config = text(label.get(p.config_key.as_str()).copied().unwrap_or(""));
        let (v, lo, hi) = (num(p.iqm.value), num(p.iqm.low), num(p.iqm.high));
        let _ = writeln!(iqm, "{},{config},{},{},{v},{lo},{hi}", p.config_key, p.episode, p.n);
    }
    emit("iqm_curves.csv", iqm)?;
    let mut agg = String::from(
        "group,environments,n,normalized,median,median_ci95_low,median_ci95_high,iqm,iqm_ci95_low,iqm_ci95_high,\
         mean,mean_ci95_low,mean_ci95_high,optimality_gap,optimality_gap_ci95_low,optimality_gap_ci95_high\n",
    );
    for a in &s.final_aggregates {
        let e = |e: &Estimate| format!("{},{},{}", num(e.value), num(e.low), num(e.high));
        let gap = a.optimality_gap.as_ref().map_or(",,".to_owned(), e);
        let _ = writeln!(
            agg,
            "{},{},{},{},{},{},{},{gap}",
            text(&a.label),
            text(&a.envs.join(" ")),
            a.n,
            a.normalized,
            e(&a.median),
            e(&a.iqm),
            e(&a.mean)
        );
    }
    emit("final_aggregates.csv", agg)?;
    let mut refs = String::from(
        "reference,config_key,config,metric,episode,ref_runs,ref_mean,ref_std,ref_min,ref_max,\
         n,mean,std,min,max,difference,welch_t,welch_dof,welch_p\n",
    );
    for c in &s.references {
        let r = &s.sweep.report.references[c.reference];
        let config = text(label.get(c.config_key.as_str()).copied().unwrap_or(""));
        for row in &c.rows {
            let (q, a) = (&row.reference, &row.ours);
            let welch =
                row.welch.map_or(",,".to_owned(), |w| format!("{},{},{}", num(w.t), num(w.dof), num(w.p_two_sided)));
            let _ = writeln!(
                refs,
                "{},{},{config},{},{},{},{},{},{},{},{},{},{},{},{},{},{welch}",
                text(&r.label),
                c.config_key,
                c.metric.name(),
                q.episode,
                r.runs.map(|n| n.to_string()).unwrap_or_default(),
                num(q.mean),
                num(q.std),
                num(q.min),
                num(q.max),
                a.n,
                num(a.mean),
                num(a.std),
                num(a.min),
                num(a.max),
                num(row.difference)
            );
        }
    }
    emit("references.csv", refs)?;
    let mut cmp = String::from(
        "x,y,p_improvement,p_ci95_low,p_ci95_high,welch_t,welch_dof,welch_p,\
         p_improvement_all,p_all_ci95_low,p_all_ci95_high,welch_t_all,welch_dof_all,welch_p_all\n",
    );
    let estimate_and_welch = |e: &Estimate, w: &Option<robust::Welch>| {
        let (t, dof, p) = w.map_or((f64::NAN, f64::NAN, f64::NAN), |w| (w.t, w.dof, w.p_two_sided));
        format!("{},{},{},{},{},{}", num(e.value), num(e.low), num(e.high), num(t), num(dof), num(p))
    };
    for c in &s.comparisons {
        let all = c.all_runs.as_ref().map_or(",,,,,".to_owned(), |(e, w)| estimate_and_welch(e, w));
        let _ = writeln!(
            cmp,
            "{},{},{},{all}",
            text(&s.configs[c.x].config),
            text(&s.configs[c.y].config),
            estimate_and_welch(&c.p_improvement, &c.welch)
        );
    }
    emit("comparisons.csv", cmp)?;
    let mut dur = String::from("env,replay,algorithm,runs,mean_s,min_s,max_s,total_s\n");
    for d in &s.durations {
        let _ = writeln!(
            dur,
            "{},{},{},{},{:.3},{:.3},{:.3},{:.3}",
            d.env, d.replay, d.algorithm, d.runs, d.mean_s, d.min_s, d.max_s, d.total_s
        );
    }
    let _ = writeln!(dur, "all,all,all,{},,,,{:.3}", s.durations.iter().map(|d| d.runs).sum::<usize>(), s.total_s);
    emit("durations.csv", dur)?;
    Ok(())
}

//! Diagnostics: what a run records beside its trajectory, outside the CSVs
//! whose bytes identify it — in `diagnostics.csv`, TensorBoard and, as
//! warnings, run.json and the report.
//!
//! D4PG's (its critic a distribution on a fixed support): per training
//! episode, the share of the target distributions' mass the support clipped
//! onto its end atoms, averaged over the episode's updates; per test phase,
//! the critic's mean Q(s₀, π(s₀)) over the test episodes' start states beside
//! the mean of their measured discounted returns. A support too narrow for
//! the returns — the classic D4PG failure: a wrong distribution, a wrong Q
//! and, when every return lies outside it, a vanishing actor gradient — shows
//! as clipped mass that stays up, and [`warnings`] names it.

use crate::checkpoint::{Corrupt, StateReader, StateWriter};
use crate::spec::RunSpec;

/// Per training episode: the mean share of target mass the support clipped.
pub const CLIPPED_MASS: &str = "clipped_mass";
/// Per test phase: the critic's mean Q at the test episodes' start states.
pub const TEST_Q_START: &str = "test_q_start";
/// Per test phase: the mean discounted return (γ per agent step) of its episodes.
pub const TEST_DISCOUNTED_RETURN: &str = "test_discounted_return";

/// Every name a row may have, in the checkpoint's numbering.
const NAMES: [&str; 3] = [CLIPPED_MASS, TEST_Q_START, TEST_DISCOUNTED_RETURN];

/// A clipped share above this in each of [`CLIP_WINDOW`] episodes in a row warns.
pub const CLIP_WARNING_SHARE: f64 = 0.05;
/// The training episodes (with updates) a clipped share must stay up for.
pub const CLIP_WINDOW: usize = 10;

/// The header of diagnostics.csv.
pub const CSV_HEADER: &str = "episode,name,value\n";

/// Whether a run of `spec` records diagnostics (D4PG's, pixels or not).
pub fn recorded(spec: &RunSpec) -> bool {
    spec.algorithm == crate::spec::Algorithm::D4pg && spec.program.is_none()
}

/// One recorded value: after training episode `episode` (1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The training episode it belongs to, or after which its test phase ran.
    pub episode: usize,
    /// One of this module's names.
    pub name: &'static str,
    /// The value (a share in [0, 1], or a return).
    pub value: f64,
}

/// A run's diagnostics, in the order they were recorded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    /// The rows, episode by episode.
    pub rows: Vec<Row>,
}

impl Diagnostics {
    /// Records `value` under `name` for `episode`.
    pub fn push(&mut self, episode: usize, name: &'static str, value: f64) {
        debug_assert!(NAMES.contains(&name), "an unknown diagnostic {name}");
        self.rows.push(Row { episode, name, value });
    }

    /// Whether nothing was recorded (the run's agent records no diagnostics).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// (episode, value) of every row named `name`.
    pub fn series<'a>(&'a self, name: &'a str) -> impl Iterator<Item = (usize, f64)> + 'a {
        self.rows.iter().filter(move |r| r.name == name).map(|r| (r.episode, r.value))
    }

    /// diagnostics.csv: `episode,name,value`, one row per value, f64 in full.
    pub fn csv(&self) -> String {
        let mut out = String::from(CSV_HEADER);
        for r in &self.rows {
            out.push_str(&format!("{},{},{}\n", r.episode, r.name, r.value));
        }
        out
    }

    /// Into a checkpoint (only where the agent records diagnostics, so the
    /// checkpoints of other runs keep their layout).
    pub fn save(&self, w: &mut StateWriter) {
        w.section("diagnostics");
        w.u64(self.rows.len() as u64);
        for r in &self.rows {
            w.u64(r.episode as u64);
            w.u64(NAMES.iter().position(|&n| n == r.name).expect("a known name") as u64);
            w.f64(r.value);
        }
    }

    /// From a checkpoint written by [`save`](Self::save).
    pub fn restore(r: &mut StateReader<'_>) -> Result<Self, Corrupt> {
        r.section("diagnostics")?;
        let mut d = Diagnostics::default();
        for _ in 0..r.usize()? {
            let (episode, name) = (r.usize()?, r.usize()?);
            let name = *NAMES.get(name).ok_or_else(|| Corrupt(format!("diagnostic number {name}")))?;
            d.rows.push(Row { episode, name, value: r.f64()? });
        }
        Ok(d)
    }
}

/// The warnings a run's diagnostics call for: its support clipped more than
/// [`CLIP_WARNING_SHARE`] of the target mass in each of some [`CLIP_WINDOW`]
/// training episodes in a row (the window of the highest mean named).
pub fn warnings(d: &Diagnostics, spec: &RunSpec) -> Vec<String> {
    let clipped: Vec<(usize, f64)> = d.series(CLIPPED_MASS).collect();
    let worst = clipped
        .windows(CLIP_WINDOW)
        .map(|w| (w[0].0, w[CLIP_WINDOW - 1].0, w.iter().map(|(_, v)| v).sum::<f64>() / CLIP_WINDOW as f64))
        .zip(clipped.windows(CLIP_WINDOW).map(|w| w.iter().all(|&(_, v)| v > CLIP_WARNING_SHARE)))
        .filter_map(|(window, up)| up.then_some(window))
        .max_by(|a, b| a.2.total_cmp(&b.2));
    let Some((first, last, mean)) = worst else { return Vec::new() };
    let (v_min, v_max) = spec.d4pg_support();
    vec![format!(
        "D4PG's support [{v_min}, {v_max}] clipped {:.1}% of the target mass over episodes {first}–{last} \
(more than {:.0}% in each of {CLIP_WINDOW} episodes in a row): the returns fall outside it, so the critic's distribution, \
its Q and the priorities are wrong there; give d4pg.v_min and d4pg.v_max that hold the discounted returns, \
or leave them out for the support derived from the environment",
        100.0 * mean,
        100.0 * CLIP_WARNING_SHARE
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clipped(values: &[f64]) -> Diagnostics {
        let mut d = Diagnostics::default();
        for (i, &v) in values.iter().enumerate() {
            d.push(i + 3, CLIPPED_MASS, v);
            d.push(i + 3, TEST_Q_START, -100.0);
        }
        d
    }

    #[test]
    fn a_clipped_share_above_five_percent_over_ten_episodes_warns_with_the_worst_window() {
        let spec = RunSpec { algorithm: crate::spec::Algorithm::D4pg, ..RunSpec::default() };
        // Nine episodes high, then one low, then high again: never ten in a row.
        let mut values = vec![0.4; 9];
        values.push(0.01);
        values.extend([0.4; 9]);
        assert!(warnings(&clipped(&values), &spec).is_empty());
        // Eleven in a row above 5% (episodes 8–18): the window of the highest mean is named.
        let mut values = vec![0.0; 5];
        values.extend([0.06; 10]);
        values.push(0.07);
        let w = warnings(&clipped(&values), &spec);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("clipped 6.1% of the target mass over episodes 9–18"), "{}", w[0]);
        assert!(warnings(&clipped(&[0.05; 30]), &spec).is_empty(), "at the threshold, not above it");
    }

    #[test]
    fn diagnostics_survive_a_checkpoint_and_write_a_long_csv() {
        let d = clipped(&[0.25, 0.125]);
        let mut w = StateWriter::default();
        d.save(&mut w);
        let bytes =
            crate::checkpoint::encode(&crate::checkpoint::Header { run_id: "x".into(), trajectory: 0, episode: 0 }, w);
        let (_, state) = crate::checkpoint::decode(&bytes).unwrap();
        let mut r = crate::checkpoint::reader(state);
        assert_eq!(Diagnostics::restore(&mut r).unwrap(), d);
        r.finish().unwrap();
        assert_eq!(
            d.csv(),
            "episode,name,value\n3,clipped_mass,0.25\n3,test_q_start,-100\n4,clipped_mass,0.125\n4,test_q_start,-100\n"
        );
    }
}

//! A sweep's configurations beside their reference curves: at every episode
//! where both have a value, each side's mean ± σ and min–max, the difference,
//! and Welch's test where the reference's run count is known.

use super::aggregate::Aggregate;
use super::robust::{welch_from_moments, Welch};
use super::{ConfigStats, Metric};
use crate::spec::reference::{Reference, ReferenceRow};
use std::collections::BTreeMap;

/// One reference against one configuration it belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceComparison {
    /// Index into the sweep's `report.references`.
    pub reference: usize,
    /// The configuration's key.
    pub config_key: String,
    /// The metric compared.
    pub metric: Metric,
    /// Episodes where both have a value, in order.
    pub rows: Vec<ComparedRow>,
}

/// Both sides at one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparedRow {
    /// The reference's statistics.
    pub reference: ReferenceRow,
    /// Ours, across the configuration's complete runs.
    pub ours: Aggregate,
    /// Our mean minus the reference's.
    pub difference: f64,
    /// Welch's test of our mean against the reference's (needs its run count and two runs of ours).
    pub welch: Option<Welch>,
}

/// The metric a reference names.
pub fn metric(name: &str) -> Option<Metric> {
    super::METRICS.into_iter().find(|m| m.name() == name)
}

/// Every (reference, matching configuration) pair, in reference then plan order.
pub fn compare(
    references: &[Reference],
    configs: &[ConfigStats],
    per_episode: &BTreeMap<Metric, Vec<Aggregate>>,
) -> Vec<ReferenceComparison> {
    let mut out = Vec::new();
    for (i, r) in references.iter().enumerate() {
        let Some(metric) = metric(&r.metric) else { continue };
        for c in configs.iter().filter(|c| r.matches(&c.config)) {
            let ours: BTreeMap<i64, &Aggregate> = per_episode
                .get(&metric)
                .into_iter()
                .flatten()
                .filter(|a| a.config_key == c.config_key)
                .map(|a| (a.episode, a))
                .collect();
            let rows = r
                .rows
                .iter()
                .filter_map(|row| {
                    let a = ours.get(&row.episode)?;
                    let welch = r.runs.and_then(|n| welch_from_moments((a.mean, a.std, a.n), (row.mean, row.std, n)));
                    Some(ComparedRow { reference: *row, ours: (*a).clone(), difference: a.mean - row.mean, welch })
                })
                .collect();
            out.push(ReferenceComparison { reference: i, config_key: c.config_key.clone(), metric, rows });
        }
    }
    out
}

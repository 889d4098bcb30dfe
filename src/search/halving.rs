//! Successive halving (Jamieson & Talwalkar 2016; Hyperband's inner loop):
//! every configuration trains a small budget, the best 1/η go on to η times
//! the budget, and so on up to the largest.
//!
//! A configuration is judged on its tuning seeds together — the aggregate
//! (IQM or mean) of each seed's objective, with a 95% bootstrap interval over
//! the seeds — never on one run. Ranking is by the aggregate, then by the
//! interval's lower end (of two equal scores the surer goes first), then by
//! configuration number; a decision whose interval reaches across the cut
//! (a stopped configuration that could be as good as the last one promoted,
//! or a promoted one that could be as bad as the first one stopped) is marked
//! as within noise, so the report can say which cuts the seeds do not settle.

use crate::rng::Rng;
use crate::stats::robust::{self, Estimate};
use serde::{Deserialize, Serialize};

/// The budgets of successive halving, in training episodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Schedule {
    /// The first rung's episodes.
    pub min_episodes: usize,
    /// The last rung's episodes.
    pub max_episodes: usize,
    /// Reduction factor η ≥ 2: the budget grows and the field shrinks by it per rung.
    pub eta: usize,
}

impl Schedule {
    /// Episodes of each rung: min, min·η, min·η², … below max, then max.
    /// Panics unless min ≥ 1 and η ≥ 2 (a sweep file's are validated first).
    pub fn rungs(&self) -> Vec<usize> {
        assert!(self.min_episodes >= 1 && self.eta >= 2, "a ladder needs min_episodes ≥ 1 and η ≥ 2: {self:?}");
        let mut rungs = Vec::new();
        let mut e = self.min_episodes;
        while e < self.max_episodes {
            rungs.push(e);
            e = e.saturating_mul(self.eta);
        }
        rungs.push(self.max_episodes);
        rungs
    }

    /// Configurations trained at each rung, from `n` at the first: each rung
    /// keeps ⌈n/η⌉ of the one before (at least one).
    pub fn survivors(&self, n: usize) -> Vec<usize> {
        let mut left = n;
        self.rungs()
            .iter()
            .map(|_| {
                let here = left;
                left = here.div_ceil(self.eta).max(1);
                here
            })
            .collect()
    }

    /// Training episodes of the whole ladder for `n` configurations × `seeds`:
    /// each run continues from its previous rung, so a configuration costs the
    /// episodes of the highest rung it reaches.
    pub fn episodes(&self, n: usize, seeds: usize) -> usize {
        let (rungs, survivors) = (self.rungs(), self.survivors(n));
        let mut total = 0;
        for (i, &e) in rungs.iter().enumerate() {
            let stopped_here = survivors[i] - survivors.get(i + 1).copied().unwrap_or(0);
            total += stopped_here * e * seeds;
        }
        total
    }
}

/// Seeds up to which a score is shown with its seeds' range, not a 95%
/// interval: a bootstrap of so few seeds only reshuffles them (with 3, the
/// interval of their mean is exactly their range).
pub const RANGE_SEEDS: usize = 5;

/// The bounds a score pooled over `scores` is shown with: (low, high, true)
/// for the seeds' range up to [`RANGE_SEEDS`] seeds, else `e`'s 95% interval.
pub fn shown_bounds(e: &Estimate, scores: &[f64]) -> (f64, f64, bool) {
    match scores.len() <= RANGE_SEEDS {
        true => {
            let (lo, hi) = scores.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            (lo, hi, true)
        }
        false => (e.low, e.high, false),
    }
}

/// How a configuration's tuning seeds are pooled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// Interquartile mean (the report's).
    Iqm,
    /// Mean.
    Mean,
}

impl Aggregate {
    /// The names a sweep file uses.
    pub const NAMES: [&'static str; 2] = ["iqm", "mean"];

    fn of(self, x: &[f64]) -> f64 {
        match self {
            Aggregate::Iqm => robust::iqm(x),
            Aggregate::Mean => robust::mean(x),
        }
    }
}

/// What a rung decided about one configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The configuration's number in the search.
    pub config: usize,
    /// Its objective on each tuning seed.
    pub scores: Vec<f64>,
    /// Their aggregate, with its 95% bootstrap interval over the seeds.
    pub estimate: Estimate,
    /// 1 for the best at this rung.
    pub rank: usize,
    /// Goes on to the next rung (or, at the last, is among the chosen).
    pub promoted: bool,
    /// Its interval reaches across the cut.
    pub within_noise: bool,
}

/// Ranks the configurations (number, objective per tuning seed) and promotes
/// the first `keep`. Bootstrap resamples come from `rng` (`reps` of them).
pub fn decide(
    scores: &[(usize, Vec<f64>)],
    keep: usize,
    aggregate: Aggregate,
    reps: usize,
    rng: &mut Rng,
) -> Vec<Decision> {
    let mut decisions: Vec<Decision> = scores
        .iter()
        .map(|(config, x)| {
            let estimate = robust::bootstrap(x, |s| aggregate.of(s), reps, rng);
            Decision { config: *config, scores: x.clone(), estimate, rank: 0, promoted: false, within_noise: false }
        })
        .collect();
    decisions.sort_by(|a, b| {
        b.estimate
            .value
            .total_cmp(&a.estimate.value)
            .then(b.estimate.low.total_cmp(&a.estimate.low))
            .then(a.config.cmp(&b.config))
    });
    let keep = keep.min(decisions.len());
    let last_in = decisions.get(keep.wrapping_sub(1)).map(|d| d.estimate.value);
    let first_out = decisions.get(keep).map(|d| d.estimate.value);
    for (i, d) in decisions.iter_mut().enumerate() {
        d.rank = i + 1;
        d.promoted = i < keep;
        d.within_noise = match (d.promoted, last_in, first_out) {
            (true, _, Some(out)) => d.estimate.low <= out,
            (false, Some(cut), _) => d.estimate.high >= cut,
            _ => false,
        };
    }
    decisions
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_score_of_five_seeds_or_fewer_is_shown_with_their_range_the_bootstrap_interval_of_three() {
        let three = [(0, vec![-300.0, -150.0, -200.0])];
        let d = decide(&three, 1, Aggregate::Mean, 2000, &mut crate::rng::seeded(1));
        assert_eq!(shown_bounds(&d[0].estimate, &d[0].scores), (-300.0, -150.0, true));
        // At 3 seeds a resample of one seed thrice has probability 1/27 > 2.5%: the interval is the range.
        assert_eq!((d[0].estimate.low, d[0].estimate.high), (-300.0, -150.0));
        let six = [(0, vec![-300.0, -150.0, -200.0, -180.0, -170.0, -160.0])];
        let d = decide(&six, 1, Aggregate::Mean, 2000, &mut crate::rng::seeded(1));
        let e = &d[0].estimate;
        assert_eq!(shown_bounds(e, &d[0].scores), (e.low, e.high, false));
        assert!(e.low > -300.0 && e.high < -150.0, "six seeds: a 95% interval inside their range");
    }
    use crate::rng;

    #[test]
    fn rungs_grow_by_eta_up_to_the_largest_budget() {
        let s = Schedule { min_episodes: 20, max_episodes: 200, eta: 3 };
        assert_eq!(s.rungs(), [20, 60, 180, 200]);
        assert_eq!(s.survivors(27), [27, 9, 3, 1]);
        assert_eq!(s.survivors(10), [10, 4, 2, 1]);
        assert_eq!(Schedule { min_episodes: 50, max_episodes: 50, eta: 2 }.rungs(), [50]);
        assert_eq!(Schedule { min_episodes: 25, max_episodes: 100, eta: 2 }.rungs(), [25, 50, 100]);
        // 27 configurations × 3 seeds: 18 stop at 20, 6 at 60, 2 at 180, 1 runs 200.
        assert_eq!(s.episodes(27, 3), 3 * (18 * 20 + 6 * 60 + 2 * 180 + 200));
        // Against the grid of 27 at 200: under a quarter.
        assert!(s.episodes(27, 3) * 4 < 27 * 3 * 200);
    }

    #[test]
    fn the_best_aggregates_go_on_and_close_calls_are_marked() {
        let scores = vec![
            (0, vec![-200.0, -210.0, -190.0]),
            (1, vec![-150.0, -160.0, -140.0]),
            (2, vec![-1000.0, -1100.0, -900.0]),
            (3, vec![-155.0, -150.0, -145.0]),
        ];
        let d = decide(&scores, 2, Aggregate::Mean, 1000, &mut rng::seeded(0));
        let order: Vec<usize> = d.iter().map(|d| d.config).collect();
        // 1 and 3 tie on the mean (−150): 3's seeds agree more, its interval's low end is higher.
        assert_eq!(order, [3, 1, 0, 2], "by the mean over the seeds, then the interval");
        assert!(d[0].estimate.low > d[1].estimate.low);
        assert_eq!(d.iter().map(|d| d.promoted).collect::<Vec<_>>(), [true, true, false, false]);
        assert_eq!(d.iter().map(|d| d.rank).collect::<Vec<_>>(), [1, 2, 3, 4]);
        assert_eq!(d[0].estimate.value, -150.0);
        // Nothing overlaps the cut between −150 and −200: every decision is clear.
        assert!(d.iter().all(|d| !d.within_noise));
        // A stopped configuration whose seeds reach the promoted one's score is marked.
        let close = vec![(0, vec![-150.0, -151.0, -149.0]), (1, vec![-300.0, -100.0, -160.0])];
        let d = decide(&close, 1, Aggregate::Mean, 1000, &mut rng::seeded(0));
        assert_eq!((d[0].config, d[1].config), (0, 1));
        assert!(d[1].within_noise, "{:?}", d[1].estimate);
        // The promoted one's interval stays above the stopped one's score: its place is clear.
        assert!(!d[0].within_noise, "{:?}", d[0].estimate);
    }

    #[test]
    fn equal_scores_rank_by_interval_then_number_and_iqm_ignores_one_outlier() {
        let tied = vec![
            (4, vec![-100.0, -100.0, -100.0, -100.0]),
            (2, vec![-100.0; 4]),
            (7, vec![-50.0, -150.0, -100.0, -100.0]),
        ];
        let d = decide(&tied, 1, Aggregate::Mean, 500, &mut rng::seeded(1));
        assert_eq!(d.iter().map(|d| d.config).collect::<Vec<_>>(), [2, 4, 7]);
        let outlier = vec![(0, vec![-100.0, -101.0, -99.0, -5000.0]), (1, vec![-120.0; 4])];
        assert_eq!(decide(&outlier, 1, Aggregate::Iqm, 500, &mut rng::seeded(2))[0].config, 0);
        assert_eq!(decide(&outlier, 1, Aggregate::Mean, 500, &mut rng::seeded(2))[0].config, 1);
    }
}

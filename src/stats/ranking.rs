//! Which configurations a large sweep's report compares and draws: every
//! pair and every configuration while they are few; beyond, the best ones.

use super::ConfigStats;

/// Most configurations whose every ordered pair is compared; a larger sweep
/// compares its best configuration with each other one ([`compared_pairs`]).
pub const MAX_PAIRWISE: usize = 20;
/// Most configurations drawn in the report's figures ([`drawn_configs`]).
pub const MAX_DRAWN: usize = 24;
/// The pairs of configurations compared: every ordered pair up to
/// [`MAX_PAIRWISE`] configurations; beyond, the best (highest IQM of final
/// returns, the first in plan order on a tie) against each other one.
pub fn compared_pairs(configs: &[ConfigStats]) -> Vec<(usize, usize)> {
    let all = 0..configs.len();
    if configs.len() <= MAX_PAIRWISE {
        return all.clone().flat_map(|x| all.clone().filter(move |&y| y != x).map(move |y| (x, y))).collect();
    }
    let best = best_config(configs);
    best.map_or_else(Vec::new, |b| all.filter(|&y| y != b).map(|y| (b, y)).collect())
}

/// The configurations the report's figures draw, in plan order: every one up
/// to [`MAX_DRAWN`]; beyond, the [`MAX_DRAWN`] with the highest IQM of final
/// returns (the first in plan order on a tie; configurations without complete
/// runs last). The tables and CSVs keep every configuration.
pub fn drawn_configs(configs: &[ConfigStats]) -> Vec<usize> {
    let keys: Vec<f64> = configs.iter().map(|c| if c.n > 0 { c.iqm.value } else { f64::NAN }).collect();
    best_in_order(&keys, MAX_DRAWN)
}

/// The indices of the `limit` highest keys, in index order (all when there
/// are no more; the first on a tie; NaN keys last).
pub fn best_in_order(keys: &[f64], limit: usize) -> Vec<usize> {
    let mut ranked: Vec<usize> = (0..keys.len()).collect();
    if keys.len() > limit {
        let key = |i: usize| if keys[i].is_nan() { f64::NEG_INFINITY } else { keys[i] };
        ranked.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
        ranked.truncate(limit);
        ranked.sort_unstable();
    }
    ranked
}

/// The configuration with the highest IQM of final returns (the first in plan order on a tie).
pub fn best_config(configs: &[ConfigStats]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, c) in configs.iter().enumerate().filter(|(_, c)| c.n > 0 && !c.iqm.value.is_nan()) {
        if best.is_none_or(|b| c.iqm.value > configs[b].iqm.value) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::robust::Estimate;

    fn configs(iqms: &[f64]) -> Vec<ConfigStats> {
        iqms.iter()
            .enumerate()
            .map(|(i, &v)| ConfigStats {
                config_key: format!("k{i}"),
                config: format!("c={i}"),
                n: usize::from(!v.is_nan()),
                failed: 0,
                mean: v,
                std: f64::NAN,
                iqm: Estimate { value: v, low: v, high: v },
                median: v,
                min: v,
                max: v,
                finals: if v.is_nan() { vec![] } else { vec![v] },
                all_runs: None,
            })
            .collect()
    }

    #[test]
    fn few_configurations_compare_every_ordered_pair_many_compare_the_best_with_each() {
        let few = configs(&[1.0, 3.0, 2.0]);
        assert_eq!(compared_pairs(&few), vec![(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]);
        let values: Vec<f64> = (0..=MAX_PAIRWISE).map(|i| if i == 7 { 50.0 } else { i as f64 }).collect();
        let many = configs(&values);
        let pairs = compared_pairs(&many);
        assert_eq!(pairs.len(), MAX_PAIRWISE);
        assert!(pairs.iter().all(|&(x, y)| x == 7 && y != 7));
        // A tie goes to the first in plan order; configurations without runs are never best.
        assert_eq!(best_config(&configs(&[f64::NAN, 2.0, 2.0])), Some(1));
    }

    #[test]
    fn many_configurations_draw_the_best_in_plan_order() {
        assert_eq!(drawn_configs(&configs(&[1.0, 2.0])), vec![0, 1]);
        let values: Vec<f64> = (0..MAX_DRAWN + 6).map(|i| if i % 5 == 0 { f64::NAN } else { -(i as f64) }).collect();
        let drawn = drawn_configs(&configs(&values));
        assert_eq!(drawn.len(), MAX_DRAWN);
        assert!(drawn.windows(2).all(|w| w[0] < w[1]), "plan order: {drawn:?}");
        // The highest IQMs are the earliest with runs; the 6 without runs are left out.
        let expected: Vec<usize> = (0..MAX_DRAWN + 6).filter(|i| i % 5 != 0).take(MAX_DRAWN).collect();
        assert_eq!(drawn, expected);
    }
}

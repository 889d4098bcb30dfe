//! Runs that log against environment steps, aligned on a common grid.
//!
//! Programs that log per `global_step` (CleanRL) end their episodes at
//! different steps in every run, so their curves share no x. Each run's
//! curve is read on the grid g = Δ, 2Δ, … as its *last value at or before g*
//! (a step function, as TensorBoard's "step" smoothing of 0 shows it); a run
//! contributes to a grid point only once it has a value there and has not
//! ended before it. Δ is `report.step_grid`, or a hundredth of the longest
//! run rounded up.

use super::aggregate::Aggregate;
use super::robust::{median, student_t_quantile};

/// Grid points a run is read at when no spacing is given.
pub const DEFAULT_POINTS: u64 = 100;

/// The grid spacing: `given`, or ⌈longest / [`DEFAULT_POINTS`]⌉ (at least 1).
pub fn spacing(given: Option<u64>, longest: i64) -> u64 {
    given.unwrap_or_else(|| (longest.max(1) as u64).div_ceil(DEFAULT_POINTS)).max(1)
}

/// A run's curve `(x, value)` (x increasing) read at every grid point up to
/// its last x: `(grid point, last value at or before it)`.
pub fn align(curve: &[(i64, f64)], spacing: u64) -> Vec<(i64, f64)> {
    let Some(&(end, _)) = curve.last() else { return Vec::new() };
    let mut out = Vec::new();
    let mut i = 0;
    let mut g = spacing as i64;
    while g <= end {
        while i < curve.len() && curve[i].0 <= g {
            i += 1;
        }
        if i > 0 {
            out.push((g, curve[i - 1].1));
        }
        g += spacing as i64;
    }
    out
}

/// Across-run statistics per grid point of one configuration's aligned
/// curves (the same statistics as [`super::aggregate::per_episode`]; the
/// `episode` field holds the grid point).
pub fn aggregate(config_key: &str, runs: &[Vec<(i64, f64)>]) -> Vec<Aggregate> {
    let mut at: std::collections::BTreeMap<i64, Vec<f64>> = Default::default();
    for run in runs {
        for &(g, v) in run {
            at.entry(g).or_default().push(v);
        }
    }
    at.into_iter()
        .map(|(g, values)| {
            let n = values.len();
            let mean = values.iter().sum::<f64>() / n as f64;
            let std = if n >= 2 {
                (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            let half =
                if n >= 2 { student_t_quantile(0.975, (n - 1) as f64) * std / (n as f64).sqrt() } else { f64::NAN };
            Aggregate {
                config_key: config_key.to_owned(),
                episode: g,
                n,
                mean,
                std,
                min: values.iter().copied().fold(f64::INFINITY, f64::min),
                max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                median: median(&values),
                ci_low: mean - half,
                ci_high: mean + half,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_value_at_or_before_each_grid_point() {
        let curve = [(150, -3.0), (199, -2.0), (420, -1.0)];
        assert_eq!(align(&curve, 100), [(200, -2.0), (300, -2.0), (400, -2.0)]);
        assert_eq!(align(&curve, 50), [(150, -3.0), (200, -2.0), (250, -2.0), (300, -2.0), (350, -2.0), (400, -2.0)]);
        assert!(align(&[], 10).is_empty());
        assert_eq!(spacing(None, 9999), 100);
        assert_eq!(spacing(Some(7), 9999), 7);
        let a = aggregate("k", &[vec![(100, 1.0), (200, 3.0)], vec![(100, 3.0)]]);
        assert_eq!((a[0].episode, a[0].n, a[0].mean, a[0].std), (100, 2, 2.0, 2f64.sqrt()));
        assert_eq!((a[1].n, a[1].mean), (1, 3.0));
        assert!(a[1].std.is_nan());
    }
}

/// What the x of a report's curves counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XAxis {
    /// Training episodes (built-in runs, and programs logging per episode).
    Episode,
    /// Environment steps, on a grid of this spacing.
    Steps {
        /// Δ, in environment steps.
        spacing: u64,
    },
}

impl XAxis {
    /// The axis label of the figures.
    pub fn label(self) -> &'static str {
        match self {
            XAxis::Episode => "episode",
            XAxis::Steps { .. } => "environment steps",
        }
    }

    /// The name of the x column of the summary CSVs.
    pub fn column(self) -> &'static str {
        match self {
            XAxis::Episode => "episode",
            XAxis::Steps { .. } => "step",
        }
    }
}

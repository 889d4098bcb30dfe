//! Across-seed aggregates: every complete run's CSV is read, tagged with its
//! configuration, and grouped by configuration and episode. Each statistic is
//! computed one fixed way (means as compensated sums in row order, Welford's
//! update for the variance, medians interpolated between the middle two), so
//! the same runs give the same report bytes.

use super::robust::student_t_quantile;
use crate::error::Error;
use std::collections::BTreeMap;
use std::path::Path;

/// Across-seed statistics of one metric at one episode of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    /// Configuration key.
    pub config_key: String,
    /// Training episode (for test phases: the episode after which the phase ran).
    pub episode: i64,
    /// Runs with a value at this episode.
    pub n: usize,
    /// Mean across runs.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1); NaN for a single run.
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Median.
    pub median: f64,
    /// Lower end of the 95% t-interval of the mean (NaN for a single run).
    pub ci_low: f64,
    /// Upper end of the 95% t-interval of the mean.
    pub ci_high: f64,
}

/// One CSV file of a run, with the configuration it belongs to.
#[derive(Debug, Clone)]
pub struct Source<'a> {
    /// The run's configuration key.
    pub config_key: &'a str,
    /// The run id.
    pub run_id: &'a str,
    /// Path of the CSV.
    pub path: &'a Path,
}

/// One CSV's (episode, value) rows in file order; `None` for an empty cell.
pub type Rows = Vec<(i64, Option<f64>)>;

/// The `episode` column and `column` of one CSV, row by row: an empty cell is
/// a missing value (`None`); any other cell must be an integer episode and a
/// number, or it is an error naming the file, line and column.
fn read(path: &Path, column: &str) -> Result<Rows, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let at = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| Error::BadData {
            path: path.to_owned(),
            message: format!("no column `{name}`; its columns: {}", header.join(", ")),
        })
    };
    let (episode_at, value_at) = (at("episode")?, at(column)?);
    lines
        .enumerate()
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            let cell = |j: usize| cells.get(j).copied().unwrap_or_default();
            let bad = |j: usize, what: &str| Error::Parse {
                path: path.to_owned(),
                line: i + 2,
                column: j + 1,
                message: format!("`{}` must be {what}, not `{}`", header[j], cell(j)),
            };
            let episode = cell(episode_at).parse::<i64>().map_err(|_| bad(episode_at, "an integer"))?;
            let value = match cell(value_at) {
                "" => None,
                c => Some(c.parse::<f64>().map_err(|_| bad(value_at, "a number"))?),
            };
            Ok((episode, value))
        })
        .collect()
}

/// Kahan's compensated sum, in the order given.
fn compensated_sum(values: &[f64]) -> f64 {
    let (mut sum, mut err) = (0.0f64, 0.0f64);
    for &v in values {
        let y = v - err;
        let next = sum + y;
        let next_err = (next - sum) - y;
        sum = next;
        // Keeps the error finite, so an infinite sum does not turn into NaN.
        if next_err.is_finite() {
            err = next_err;
        }
    }
    sum
}

/// Welford's online variance with `ddof`; `None` for `ddof` values or fewer.
fn variance(values: &[f64], ddof: usize) -> Option<f64> {
    let (mut mean, mut m2) = (0.0f64, 0.0f64);
    for (i, &v) in values.iter().enumerate() {
        let delta = v - mean;
        let next_mean = delta / (i + 1) as f64 + mean;
        m2 += delta * (v - next_mean);
        mean = next_mean;
    }
    (values.len() > ddof).then(|| m2 / (values.len() - ddof) as f64)
}

/// The median, interpolated linearly between the two middle values (NaN sorts last).
fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(|a, b| a.partial_cmp(b).unwrap_or_else(|| a.is_nan().cmp(&b.is_nan())));
    let (lower, upper) = (sorted[(sorted.len() - 1) / 2], sorted[sorted.len() / 2]);
    if lower == upper {
        lower
    } else {
        0.5 * (upper - lower) + lower
    }
}

/// The smallest (`pick` = `f64::min`) or largest value, ignoring NaN; NaN if none.
fn extreme(values: &[f64], pick: fn(f64, f64) -> f64) -> f64 {
    values.iter().copied().reduce(pick).unwrap_or(f64::NAN)
}

/// Groups `metric` of the `sources` by configuration and `episode`: n, mean,
/// std, min, max, median and the 95% CI of the mean, sorted by configuration
/// key then episode. A row with an empty cell counts towards its group but
/// not towards n.
pub fn per_episode(sources: &[Source<'_>], metric: &str) -> Result<Vec<Aggregate>, Error> {
    use rayon::prelude::*;
    // Read in parallel, grouped in the sources' order (the order the sums run in).
    let read_all: Vec<Rows> = sources.par_iter().map(|source| read(source.path, metric)).collect::<Result<_, _>>()?;
    Ok(per_episode_of(sources.iter().map(|s| s.config_key).zip(read_all)))
}

/// [`per_episode`] of values already read: each run's configuration key and
/// (episode, value) rows, in the order the sums run in.
pub fn per_episode_of<'a, R: IntoIterator<Item = (i64, Option<f64>)>>(
    runs: impl IntoIterator<Item = (&'a str, R)>,
) -> Vec<Aggregate> {
    let mut groups: BTreeMap<(&str, i64), Vec<f64>> = BTreeMap::new();
    for (config_key, rows) in runs {
        for (episode, value) in rows {
            groups.entry((config_key, episode)).or_default().extend(value);
        }
    }
    // The t quantile depends on n alone: computed once per n (most rows share it).
    let mut critical: BTreeMap<usize, f64> = BTreeMap::new();
    groups
        .into_iter()
        .map(|((config_key, episode), values)| {
            let count = values.len();
            let mean = match count {
                0 => f64::NAN,
                1 => values[0],
                _ => compensated_sum(&values) / count as f64,
            };
            let std = variance(&values, 1).map_or(f64::NAN, f64::sqrt);
            let half = if count >= 2 {
                *critical.entry(count).or_insert_with(|| student_t_quantile(0.975, (count - 1) as f64)) * std
                    / (count as f64).sqrt()
            } else {
                f64::NAN
            };
            Aggregate {
                config_key: config_key.to_owned(),
                episode,
                n: count,
                mean,
                std,
                min: extreme(&values, f64::min),
                max: extreme(&values, f64::max),
                median: median(&values),
                ci_low: mean - half,
                ci_high: mean + half,
            }
        })
        .collect()
}

/// Each run's test-phase means (`tests.csv` column `mean`) in episode order, by run id.
fn test_means<'a>(sources: &[Source<'a>]) -> Result<BTreeMap<&'a str, Rows>, Error> {
    use rayon::prelude::*;
    let read_all: Vec<Rows> = sources.par_iter().map(|source| read(source.path, "mean")).collect::<Result<_, _>>()?;
    let mut by_run: BTreeMap<&str, Rows> = BTreeMap::new();
    for (source, rows) in sources.iter().zip(read_all) {
        by_run.entry(source.run_id).or_default().extend(rows);
    }
    for rows in by_run.values_mut() {
        rows.sort_by_key(|(episode, _)| *episode);
    }
    Ok(by_run)
}

/// The final return of each run: the mean of its last `last_tests` test-phase
/// means (`tests.csv` column `mean`; empty cells left out), by run id.
pub fn final_returns(sources: &[Source<'_>], last_tests: usize) -> Result<Vec<(String, f64)>, Error> {
    Ok(test_means(sources)?
        .into_iter()
        .filter_map(|(id, rows)| final_return(rows, last_tests).map(|mean| (id.to_owned(), mean)))
        .collect())
}

/// One run's final return from its test phases' (episode, mean) rows in any
/// order: the mean of the last `last_tests` by episode; `None` without any.
pub fn final_return(mut rows: Rows, last_tests: usize) -> Option<f64> {
    if rows.is_empty() {
        return None;
    }
    rows.sort_by_key(|(episode, _)| *episode);
    let last: Vec<f64> = rows[rows.len().saturating_sub(last_tests)..].iter().filter_map(|r| r.1).collect();
    Some(if last.is_empty() { f64::NAN } else { last.iter().sum::<f64>() / last.len() as f64 })
}

/// The lowest finite test-phase mean (`tests.csv` column `mean`) of each run
/// that has one, by run id.
pub fn lowest_test_means(sources: &[Source<'_>]) -> Result<Vec<(String, f64)>, Error> {
    Ok(test_means(sources)?
        .into_iter()
        .filter_map(|(id, rows)| {
            let finite = rows.iter().filter_map(|r| r.1).filter(|v| v.is_finite());
            finite.reduce(f64::min).map(|low| (id.to_owned(), low))
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn an_even_count_median_is_the_midpoint_and_nan_sorts_last() {
        assert_eq!(median(&[3.0, 1.0, 4.0, 2.0]), 2.5);
        assert_eq!(median(&[-11.0, -10.0, -12.0]), -11.0);
        assert_eq!(median(&[1.0, f64::NAN, 3.0]), 3.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn the_mean_is_compensated_and_the_variance_is_the_sample_one() {
        // Ten 1e-16s vanish one by one into a plain running sum of 1.0.
        let values: Vec<f64> = std::iter::once(1.0).chain([1e-16; 10]).collect();
        assert_eq!(values.iter().sum::<f64>(), 1.0);
        assert_eq!(compensated_sum(&values), 1.000_000_000_000_001);
        // numpy.var([2, 4, 4, 4, 5, 5, 7, 9], ddof=1) = 32 / 7.
        let v = variance(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0], 1).unwrap();
        assert!((v - 32.0 / 7.0).abs() < 1e-15, "{v}");
        assert_eq!(variance(&[3.0], 1), None);
    }

    #[test]
    fn empty_cells_are_missing_values_and_groups_sort_by_configuration_then_episode() {
        let dir = tempfile::tempdir().unwrap();
        let a = csv(dir.path(), "a.csv", "episode,loss\n1,\n2,4\n10,1\n");
        let b = csv(dir.path(), "b.csv", "episode,loss\n1,\n2,6\n10,NaN\n");
        let c = csv(dir.path(), "c.csv", "episode,loss\n2,-1\n");
        let sources = [
            Source { config_key: "lr=1", run_id: "r1", path: &a },
            Source { config_key: "lr=1", run_id: "r2", path: &b },
            Source { config_key: "lr=0", run_id: "r3", path: &c },
        ];
        let rows = per_episode(&sources, "loss").unwrap();
        let keys: Vec<(&str, i64, usize)> = rows.iter().map(|r| (r.config_key.as_str(), r.episode, r.n)).collect();
        assert_eq!(keys, [("lr=0", 2, 1), ("lr=1", 1, 0), ("lr=1", 2, 2), ("lr=1", 10, 2)]);
        assert!(rows[1].mean.is_nan() && rows[1].min.is_nan());
        assert_eq!((rows[2].mean, rows[2].median, rows[2].min, rows[2].max), (5.0, 5.0, 4.0, 6.0));
        assert!((rows[2].std - 2f64.sqrt()).abs() < 1e-15);
        // NaN spreads through the mean and σ; min and max pass over it.
        assert!(rows[3].mean.is_nan() && rows[3].std.is_nan());
        assert_eq!((rows[3].min, rows[3].max), (1.0, 1.0));
        assert!(rows[0].std.is_nan() && rows[0].ci_low.is_nan());
    }

    #[test]
    fn final_returns_average_the_last_test_phases_in_episode_order() {
        let dir = tempfile::tempdir().unwrap();
        let a = csv(dir.path(), "a.csv", "episode,mean\n30,-3\n10,-9\n20,-5\n");
        let b = csv(dir.path(), "b.csv", "episode,mean\n10,-inf\n20,-7\n");
        let empty = csv(dir.path(), "e.csv", "episode,mean\n");
        let sources = [
            Source { config_key: "k", run_id: "b", path: &b },
            Source { config_key: "k", run_id: "a", path: &a },
            Source { config_key: "k", run_id: "none", path: &empty },
        ];
        let finals = final_returns(&sources, 2).unwrap();
        assert_eq!(finals[0], ("a".to_owned(), -4.0));
        assert_eq!((finals[1].0.as_str(), finals[1].1), ("b", f64::NEG_INFINITY));
        assert_eq!(finals.len(), 2);
        let lowest = lowest_test_means(&sources).unwrap();
        assert_eq!(lowest, [("a".to_owned(), -9.0), ("b".to_owned(), -7.0)]);
    }

    #[test]
    fn a_bad_cell_is_located_by_file_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = csv(dir.path(), "tests.csv", "episode,mean\n10,-150.5\n20,oops\n");
        let source = [Source { config_key: "k", run_id: "r", path: &path }];
        match per_episode(&source, "mean") {
            Err(Error::Parse { line, column, message, .. }) => {
                assert_eq!((line, column), (3, 2));
                assert!(message.contains("`mean` must be a number, not `oops`"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        match final_returns(&source, 1) {
            Err(Error::Parse { line: 3, column: 2, .. }) => {}
            other => panic!("{other:?}"),
        }
        let no_column = per_episode(&source, "std").unwrap_err().to_string();
        assert!(no_column.contains("no column `std`; its columns: episode, mean"), "{no_column}");
    }
}

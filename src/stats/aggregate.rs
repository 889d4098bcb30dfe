//! Across-seed aggregates with polars: every complete run's CSVs are scanned
//! lazily, tagged with their configuration, and grouped by configuration and
//! episode.

use super::robust::student_t_quantile;
use crate::error::Error;
use polars::prelude::*;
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

fn polars_err(path: &Path) -> impl FnOnce(PolarsError) -> Error + '_ {
    move |e| Error::BadData { path: path.to_owned(), message: e.to_string() }
}

/// A lazy scan of one CSV: `episode` and `columns` (as float64), plus
/// `config_key` and `run_id` columns. Cells are read as text and cast
/// strictly, so a column whose first rows look integral is still a float
/// column, and a non-numeric cell is an error, not a null.
fn scan(source: &Source<'_>, columns: &[&str]) -> Result<LazyFrame, Error> {
    let path = PlRefPath::try_from_path(source.path).map_err(polars_err(source.path))?;
    let lf = LazyCsvReader::new(path)
        .with_has_header(true)
        .with_infer_schema_length(Some(0))
        .finish()
        .map_err(polars_err(source.path))?;
    let mut select = vec![col("episode").strict_cast(DataType::Int64)];
    select.extend(columns.iter().map(|c| col(*c).strict_cast(DataType::Float64)));
    select.push(lit(source.config_key).alias("config_key"));
    select.push(lit(source.run_id).alias("run_id"));
    Ok(lf.select(select))
}

fn concat_scans(sources: &[Source<'_>], columns: &[&str], dir: &Path) -> Result<LazyFrame, Error> {
    let frames = sources.iter().map(|s| scan(s, columns)).collect::<Result<Vec<_>, _>>()?;
    concat(frames, UnionArgs::default()).map_err(polars_err(dir))
}

fn f64s(df: &DataFrame, name: &str, path: &Path) -> Result<Vec<f64>, Error> {
    let column = df.column(name).map_err(polars_err(path))?;
    let column = column.cast(&DataType::Float64).map_err(polars_err(path))?;
    Ok(column.f64().map_err(polars_err(path))?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

fn strings(df: &DataFrame, name: &str, path: &Path) -> Result<Vec<String>, Error> {
    let column = df.column(name).map_err(polars_err(path))?;
    Ok(column.str().map_err(polars_err(path))?.iter().map(|s| s.unwrap_or_default().to_owned()).collect())
}

/// Groups `metric` of the `sources` by configuration and `episode`: n, mean,
/// std, min, max, median and the 95% CI of the mean, sorted by configuration
/// key then episode.
pub fn per_episode(sources: &[Source<'_>], metric: &str, dir: &Path) -> Result<Vec<Aggregate>, Error> {
    if sources.is_empty() {
        return Ok(Vec::new());
    }
    let lf = concat_scans(sources, &[metric], dir)?;
    let m = || col(metric);
    let df = lf
        .group_by([col("config_key"), col("episode")])
        .agg([
            m().count().alias("n"),
            m().mean().alias("mean"),
            m().std(1).alias("std"),
            m().min().alias("min"),
            m().max().alias("max"),
            m().median().alias("median"),
        ])
        .sort(["config_key", "episode"], SortMultipleOptions::default())
        .collect()
        .map_err(polars_err(dir))?;
    let keys = strings(&df, "config_key", dir)?;
    let episodes = f64s(&df, "episode", dir)?;
    let n = f64s(&df, "n", dir)?;
    let (mean, std, min, max, median) = (
        f64s(&df, "mean", dir)?,
        f64s(&df, "std", dir)?,
        f64s(&df, "min", dir)?,
        f64s(&df, "max", dir)?,
        f64s(&df, "median", dir)?,
    );
    Ok((0..df.height())
        .map(|i| {
            let count = n[i] as usize;
            let half = if count >= 2 {
                student_t_quantile(0.975, (count - 1) as f64) * std[i] / (count as f64).sqrt()
            } else {
                f64::NAN
            };
            Aggregate {
                config_key: keys[i].clone(),
                episode: episodes[i] as i64,
                n: count,
                mean: mean[i],
                std: std[i],
                min: min[i],
                max: max[i],
                median: median[i],
                ci_low: mean[i] - half,
                ci_high: mean[i] + half,
            }
        })
        .collect())
}

/// The final return of each run: the mean of its last `last_tests` test-phase
/// means (`tests.csv` column `mean`), by run id.
pub fn final_returns(sources: &[Source<'_>], last_tests: usize, dir: &Path) -> Result<Vec<(String, f64)>, Error> {
    if sources.is_empty() {
        return Ok(Vec::new());
    }
    let lf = concat_scans(sources, &["mean"], dir)?;
    let df = lf
        .sort(["run_id", "episode"], SortMultipleOptions::default())
        .group_by([col("run_id")])
        .agg([col("mean").tail(Some(last_tests)).mean().alias("final")])
        .sort(["run_id"], SortMultipleOptions::default())
        .collect()
        .map_err(polars_err(dir))?;
    let ids = strings(&df, "run_id", dir)?;
    Ok(ids.into_iter().zip(f64s(&df, "final", dir)?).collect())
}

/// The lowest finite test-phase mean (`tests.csv` column `mean`) of each run
/// that has one, by run id.
pub fn lowest_test_means(sources: &[Source<'_>], dir: &Path) -> Result<Vec<(String, f64)>, Error> {
    if sources.is_empty() {
        return Ok(Vec::new());
    }
    let lf = concat_scans(sources, &["mean"], dir)?;
    let df = lf
        .filter(col("mean").is_finite())
        .group_by([col("run_id")])
        .agg([col("mean").min().alias("lowest")])
        .sort(["run_id"], SortMultipleOptions::default())
        .collect()
        .map_err(polars_err(dir))?;
    let ids = strings(&df, "run_id", dir)?;
    Ok(ids.into_iter().zip(f64s(&df, "lowest", dir)?).collect())
}

//! Reference curves: another source's per-episode mean / min / max / σ across
//! its runs (a paper's exported curves, another library's results), named in a
//! sweep file under `report.references` and drawn beside one configuration.
//! The rows are read when the sweep file is, and kept in plan.json, so a sweep
//! folder stays self-contained.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The metrics a reference can be compared on (the report's per-episode metrics).
pub const METRICS: [&str; 3] = ["return", "running_mean_100", "test_return"];

/// One reference curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Shown in legends and tables, e.g. `study`.
    pub label: String,
    /// The file as the sweep file names it (relative to the sweep file).
    pub file: String,
    /// Which of [`METRICS`] it is a curve of.
    pub metric: String,
    /// The configuration it belongs to: grid axis → value, as in the configuration's label.
    pub config: BTreeMap<String, String>,
    /// How many runs the reference's statistics are over, when known (Welch's test needs it).
    pub runs: Option<usize>,
    /// Its rows, by episode.
    pub rows: Vec<ReferenceRow>,
}

/// The reference's statistics at one episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRow {
    /// Training episode (for test phases: the episode after which the phase ran).
    pub episode: i64,
    /// Mean across the reference's runs.
    pub mean: f64,
    /// Lowest value across them.
    pub min: f64,
    /// Highest value across them.
    pub max: f64,
    /// Standard deviation across them.
    pub std: f64,
}

impl Reference {
    /// Whether the configuration labelled `config` (`axis=value …`) is the one this reference belongs to.
    pub fn matches(&self, config: &str) -> bool {
        let parts: Vec<&str> = config.split(' ').collect();
        self.config.iter().all(|(axis, value)| parts.contains(&format!("{axis}={value}").as_str()))
    }
}

/// Reads a reference CSV: a header with `episode`, `mean`, `min`, `max`, `std`
/// (any order, other columns ignored), one row per episode, episodes rising.
/// Errors are `file:line:column: what`.
pub fn read_rows(path: &Path) -> Result<Vec<ReferenceRow>, String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').map(str::trim).collect();
    let mut at = [0usize; 5];
    for (slot, column) in at.iter_mut().zip(["episode", "mean", "min", "max", "std"]) {
        *slot = header.iter().position(|h| *h == column).ok_or_else(|| {
            format!("{shown}:1:1: no `{column}` column (a reference has columns episode, mean, min, max, std)")
        })?;
    }
    let mut rows: Vec<ReferenceRow> = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let line_no = i + 2;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != header.len() {
            return Err(format!("{shown}:{line_no}:1: {} cells, the header has {}", cells.len(), header.len()));
        }
        let mut v = [0f64; 5];
        for (k, &col) in at.iter().enumerate() {
            v[k] = cells[col].parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                format!("{shown}:{line_no}:{}: `{}` is not a finite number ({})", col + 1, cells[col], header[col])
            })?;
        }
        if v[0].fract() != 0.0 || v[0] < 0.0 {
            return Err(format!("{shown}:{line_no}:{}: episode `{}` is not a whole number", at[0] + 1, cells[at[0]]));
        }
        let episode = v[0] as i64;
        if rows.last().is_some_and(|r| r.episode >= episode) {
            return Err(format!("{shown}:{line_no}:{}: episode {episode} does not follow the row above", at[0] + 1));
        }
        if !(v[2] <= v[1] && v[1] <= v[3]) || v[4] < 0.0 {
            return Err(format!("{shown}:{line_no}:1: needs min ≤ mean ≤ max and std ≥ 0"));
        }
        rows.push(ReferenceRow { episode, mean: v[1], min: v[2], max: v[3], std: v[4] });
    }
    if rows.is_empty() {
        return Err(format!("{shown}:2:1: no rows"));
    }
    Ok(rows)
}

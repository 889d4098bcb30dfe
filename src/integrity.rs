//! Integrity of stored runs: a finished run folder counts only when its
//! run.json reads, names the folder's id, and every file it hashes is there
//! with that SHA-256. Anything else — an edited, truncated or half-deleted
//! folder — is *corrupt*: never aggregated, listed, and redone by the next
//! `rlsweep sweep`. Also the line-and-column check of a run's CSVs, for files
//! whose hash is right but whose contents were not written by rlsweep.

use crate::store::{self, RunInfo, RUN_JSON};
use crate::Error;
use std::fs;
use std::path::Path;

/// What is stored of one run id.
#[derive(Debug, Clone)]
pub enum Stored {
    /// No run folder (perhaps a `.partial` one: see [`store::run_state`]).
    Absent,
    /// A run folder whose files all match its run.json.
    Intact(RunInfo),
    /// A run folder that cannot be trusted, and why.
    Corrupt(String),
}

/// Inspects `<out>/runs/<id>/`: reads run.json and checks the SHA-256 of every
/// file it lists (episodes.csv and tests.csv).
pub fn inspect(out: &Path, id: &str) -> Stored {
    let dir = store::run_dir(out, id);
    if !dir.is_dir() {
        return Stored::Absent;
    }
    let text = match fs::read_to_string(dir.join(RUN_JSON)) {
        Ok(text) => text,
        Err(e) => return Stored::Corrupt(format!("{RUN_JSON} cannot be read ({e})")),
    };
    let info: RunInfo = match serde_json::from_str(&text) {
        Ok(info) => info,
        Err(e) => return Stored::Corrupt(format!("{RUN_JSON} is malformed ({e})")),
    };
    if info.id != id {
        return Stored::Corrupt(format!("{RUN_JSON} names run {}, not the folder's", info.id));
    }
    for file in [store::EPISODES_CSV, store::TESTS_CSV] {
        let Some(expected) = info.sha256.get(file) else {
            return Stored::Corrupt(format!("{RUN_JSON} has no SHA-256 for {file}"));
        };
        match fs::read(dir.join(file)) {
            Ok(bytes) if store::sha256_hex(&bytes) == *expected => {}
            Ok(_) => return Stored::Corrupt(format!("{file} does not match its SHA-256 in {RUN_JSON}")),
            Err(e) => return Stored::Corrupt(format!("{file} cannot be read ({e})")),
        }
    }
    Stored::Intact(info)
}

/// Checks that the CSV at `path` has a header holding every one of `columns`,
/// the header's number of cells on every row, and a number in each of
/// `columns` on every row (`integer_column` a whole number). Errors carry the
/// 1-based line and column (of the cell, counted in cells).
pub fn check_csv(path: &Path, columns: &[&str], integer_column: &str) -> Result<(), Error> {
    let text = fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    let at =
        |line: usize, column: usize, message: String| Error::Parse { path: path.to_owned(), line, column, message };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut wanted = Vec::new();
    for c in columns {
        match header.iter().position(|h| h == c) {
            Some(i) => wanted.push((i, *c)),
            None => {
                return Err(at(1, 1, format!("missing column `{c}`; the header must hold {}", columns.join(", "))));
            }
        }
    }
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            let message = format!("{} cells, but the header has {}", cells.len(), header.len());
            return Err(at(n + 2, 1, message));
        }
        for &(i, name) in &wanted {
            let cell = cells[i];
            let ok = if name == integer_column { cell.parse::<i64>().is_ok() } else { cell.parse::<f64>().is_ok() };
            if !ok {
                let kind = if name == integer_column { "a whole number" } else { "a number" };
                return Err(at(n + 2, i + 1, format!("`{name}` must be {kind}, not `{cell}`")));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tests.csv");
        fs::write(&path, text).unwrap();
        (dir, path)
    }

    fn located(result: Result<(), Error>) -> (usize, usize, String) {
        match result {
            Err(Error::Parse { line, column, message, .. }) => (line, column, message),
            other => panic!("expected a located error, got {other:?}"),
        }
    }

    #[test]
    fn a_well_formed_csv_passes() {
        let (_d, path) = csv("episode,mean,std\n10,-150.5,3\n20,-140,1e-3\n");
        check_csv(&path, &["episode", "mean"], "episode").unwrap();
    }

    #[test]
    fn a_non_numeric_cell_is_located() {
        let (_d, path) = csv("episode,mean,std\n10,-150.5,3\n20,oops,1\n");
        let (line, column, message) = located(check_csv(&path, &["episode", "mean"], "episode"));
        assert_eq!((line, column), (3, 2));
        assert!(message.contains("`mean` must be a number, not `oops`"), "{message}");
    }

    #[test]
    fn a_missing_column_and_a_short_row_are_located() {
        let (_d, path) = csv("episode,std\n10,3\n");
        let (line, _, message) = located(check_csv(&path, &["episode", "mean"], "episode"));
        assert_eq!(line, 1);
        assert!(message.contains("missing column `mean`"), "{message}");
        let (_d, path) = csv("episode,mean\n10,3\n20\n");
        assert_eq!(located(check_csv(&path, &["episode", "mean"], "episode")).0, 3);
        let (_d, path) = csv("episode,mean\n1.5,3\n");
        assert_eq!(located(check_csv(&path, &["episode", "mean"], "episode")).1, 1);
    }
}

//! The line-and-column check of a run's CSVs, for files whose hash is right
//! (see [`crate::store::state`]) but whose contents were not written by
//! rlsweep: an error names the file, the line and the cell.

use crate::Error;
use std::fs;
use std::path::Path;

/// Checks that the CSV at `path` has a header holding every one of `columns`,
/// the header's number of cells on every row, and a number in each of
/// `columns` on every row (`integer_column` a whole number). Errors carry the
/// 1-based line and column (of the cell, counted in cells).
pub fn check_csv(path: &Path, columns: &[&str], integer_column: &str) -> Result<(), Error> {
    let text = fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    check_csv_text(path, &text, columns, integer_column)
}

/// [`check_csv`] of the contents `text` of the file at `path` (already read).
pub fn check_csv_text(path: &Path, text: &str, columns: &[&str], integer_column: &str) -> Result<(), Error> {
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

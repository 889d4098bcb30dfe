//! Metrics from CSV files: a header row, then one row per record; a metric
//! is the column it is mapped to, x the `x_column`. Empty cells are records
//! without that metric (a program writing training and test rows in one table).

use super::normalise::Points;
use std::path::Path;

/// The `(x, value)` points of each `(metric, column)` in `wanted`, in row order.
/// A missing column is an error naming the columns the file has; a row cut
/// short at the end (a program killed while writing) is left out with a note.
pub fn read(path: &Path, x: &str, wanted: &[(&str, &str)], points: &mut Points) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines().enumerate();
    let header = match lines.next() {
        Some((_, h)) => split(h),
        None => return Err(format!("{} is empty (no header row)", path.display())),
    };
    let index = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{} has no column `{name}`; its columns: {}", path.display(), header.join(", ")))
    };
    let x_at = index(x)?;
    let at: Vec<(&str, usize)> = wanted.iter().map(|(m, c)| Ok((*m, index(c)?))).collect::<Result<_, String>>()?;
    let complete = text.ends_with('\n');
    let count = text.lines().count();
    for (i, line) in lines {
        let cells = split(line);
        if cells.len() < header.len() && i + 1 == count && !complete {
            points.notes.push(format!("{}: its last row is cut short (left out)", path.display()));
            break;
        }
        let number = |j: usize| -> Result<Option<f64>, String> {
            match cells.get(j).map(|c| c.trim()) {
                None | Some("") => Ok(None),
                Some(c) => c.parse::<f64>().map(Some).map_err(|_| {
                    format!("{}:{}: `{c}` in column `{}` is not a number", path.display(), i + 1, header[j])
                }),
            }
        };
        let Some(xv) = number(x_at)? else { continue };
        for &(metric, j) in &at {
            if let Some(v) = number(j)? {
                points.push(metric, xv, v);
            }
        }
    }
    Ok(())
}

/// The cells of one CSV line: commas separate, double quotes enclose, `""` is a quote.
fn split(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                cells.last_mut().expect("one cell").push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(String::new()),
            c => cells.last_mut().expect("one cell").push(c),
        }
    }
    cells.iter_mut().for_each(|c| *c = c.trim_end_matches('\r').to_owned());
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_empty_cells_skipped_cut_rows_noted() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("m.csv");
        std::fs::write(&f, "step,\"return, train\",eval\n10,-5.5,\n20,-4,-3\n30,-3").unwrap();
        let mut p = Points::default();
        read(&f, "step", &[("episode_return", "return, train"), ("test_return", "eval")], &mut p).unwrap();
        assert_eq!(p.get("episode_return"), [(10.0, -5.5), (20.0, -4.0)]);
        assert_eq!(p.get("test_return"), [(20.0, -3.0)]);
        assert!(p.notes[0].contains("cut short"), "{:?}", p.notes);
        let err = read(&f, "episode", &[], &mut p).unwrap_err();
        assert!(err.contains("no column `episode`; its columns: step, return, train, eval"), "{err}");
    }
}

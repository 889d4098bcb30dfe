//! Metrics from JSON lines: one object per line; a metric is the key it is
//! mapped to (a number, or a string holding one), x the `x_column` key.
//! Objects without a metric's key are records without that metric.

use super::normalise::Points;
use serde_json::Value;
use std::path::Path;

/// The `(x, value)` points of each `(metric, key)` in `wanted`, in line order.
/// A last line that does not parse (a program killed while writing it) is
/// left out with a note; a bad line before it is an error. With `strict`, a
/// key that no line has is an error (a program that ended early may simply
/// not have reached it).
pub fn read(path: &Path, x: &str, wanted: &[(&str, &str)], strict: bool, points: &mut Points) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let lines: Vec<&str> = text.lines().collect();
    let mut seen_keys = std::collections::BTreeSet::new();
    let mut found = vec![false; wanted.len()];
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let object = match serde_json::from_str::<Value>(line) {
            Ok(Value::Object(o)) => o,
            Ok(_) => return Err(format!("{}:{}: not a JSON object", path.display(), i + 1)),
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {
                points.notes.push(format!("{}: its last line is cut short (left out)", path.display()));
                break;
            }
            Err(e) => return Err(format!("{}:{}: {e}", path.display(), i + 1)),
        };
        seen_keys.extend(object.keys().cloned());
        let number = |key: &str| -> Result<Option<f64>, String> {
            match object.get(key) {
                None | Some(Value::Null) => Ok(None),
                Some(Value::Number(n)) => Ok(n.as_f64()),
                Some(Value::String(s)) if s.parse::<f64>().is_ok() => Ok(s.parse().ok()),
                Some(other) => Err(format!("{}:{}: `{key}` is {other}, not a number", path.display(), i + 1)),
            }
        };
        let Some(xv) = number(x)? else { continue };
        for (k, &(metric, key)) in wanted.iter().enumerate() {
            if let Some(v) = number(key)? {
                found[k] = true;
                points.push(metric, xv, v);
            }
        }
    }
    let keys: Vec<&str> = seen_keys.iter().map(String::as_str).collect();
    for ((metric, key), found) in wanted.iter().zip(found) {
        if strict && !found && !seen_keys.contains(*key) {
            return Err(format!(
                "{}: no line has the key `{key}` ({metric}); its keys: {}",
                path.display(),
                keys.join(", ")
            ));
        }
    }
    if strict && !seen_keys.contains(x) {
        return Err(format!("{}: no line has the x key `{x}`; its keys: {}", path.display(), keys.join(", ")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_by_name_and_a_cut_last_line() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("m.jsonl");
        std::fs::write(&f, "{\"step\": 1, \"r\": -2.5}\n{\"step\": 2, \"eval\": \"-1\"}\n{\"step\": 3, \"r\": -1")
            .unwrap();
        let mut p = Points::default();
        read(&f, "step", &[("episode_return", "r"), ("test_return", "eval")], true, &mut p).unwrap();
        assert_eq!(p.get("episode_return"), [(1.0, -2.5)]);
        assert_eq!(p.get("test_return"), [(2.0, -1.0)]);
        assert!(p.notes[0].contains("cut short"));
        let err = read(&f, "step", &[("episode_return", "ret")], true, &mut Points::default()).unwrap_err();
        assert!(err.contains("no line has the key `ret` (episode_return); its keys: eval, r, step"), "{err}");
    }
}

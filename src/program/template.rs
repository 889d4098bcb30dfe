//! The command template: `{name}` placeholders, `{{` and `}}` for literal braces.

use serde_json::Value;
use std::collections::BTreeMap;

/// Placeholders every template may use besides the run's parameters.
pub const BUILT_IN: [&str; 2] = ["seed", "rlsweep"];

/// The names of the placeholders of `arg`, in order, or what is wrong with it.
pub fn placeholders(arg: &str) -> Result<Vec<String>, String> {
    let mut names = Vec::new();
    let mut chars = arg.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '{' if chars.peek() == Some(&'{') => {
                chars.next();
            }
            '{' => {
                let mut name = String::new();
                loop {
                    match chars.next() {
                        Some('}') => break,
                        Some(c) => name.push(c),
                        None => return Err(format!("unclosed `{{` in `{arg}` (write `{{{{` for a literal brace)")),
                    }
                }
                if name.trim().is_empty() {
                    return Err(format!("empty placeholder `{{}}` in `{arg}`"));
                }
                names.push(name);
            }
            '}' if chars.peek() == Some(&'}') => {
                chars.next();
            }
            '}' => return Err(format!("stray `}}` in `{arg}` (write `}}}}` for a literal brace)")),
            _ => {}
        }
    }
    Ok(names)
}

/// A parameter value as it appears on a command line: strings as they are,
/// numbers and booleans as JSON writes them, lists comma-separated.
pub fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Array(items) => items.iter().map(text).collect::<Vec<_>>().join(","),
        other => other.to_string(),
    }
}

/// Fills `arg`'s placeholders from `values`. Every placeholder must be known
/// (the sweep validator checked); an unknown one is left as written.
pub fn fill(arg: &str, values: &BTreeMap<String, String>) -> String {
    let mut out = String::with_capacity(arg.len());
    let mut chars = arg.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '{' if chars.peek() == Some(&'{') => {
                chars.next();
                out.push('{');
            }
            '}' if chars.peek() == Some(&'}') => {
                chars.next();
                out.push('}');
            }
            '{' => {
                let name: String = chars.by_ref().take_while(|&c| c != '}').collect();
                match values.get(&name) {
                    Some(v) => out.push_str(v),
                    None => {
                        out.push('{');
                        out.push_str(&name);
                        out.push('}');
                    }
                }
            }
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_are_found_and_braces_escape() {
        assert_eq!(placeholders("--lr={lr}").unwrap(), ["lr"]);
        assert_eq!(placeholders("{a}{b} {{c}}").unwrap(), ["a", "b"]);
        assert!(placeholders("{lr").unwrap_err().contains("unclosed"));
        assert!(placeholders("lr}").unwrap_err().contains("stray"));
        assert!(placeholders("{}").unwrap_err().contains("empty"));
        let values = BTreeMap::from([("lr".to_owned(), "0.001".to_owned())]);
        assert_eq!(fill("--lr={lr} {{x}}", &values), "--lr=0.001 {x}");
        assert_eq!(text(&serde_json::json!([64, 64])), "64,64");
        assert_eq!(text(&serde_json::json!(3e-4)), "0.0003");
    }
}

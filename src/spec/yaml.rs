//! A YAML document as a tree that remembers where every node starts, so that
//! validation can name the line and column of each problem.
//!
//! Built from yaml-rust2's event parser. Plain scalars are typed with the YAML
//! 1.2 core schema (null, bool, int, float, else string); quoted scalars are
//! strings. Anchors and aliases are rejected (a sweep file has no use for them
//! and they would make locations ambiguous); so are duplicate keys, keys that
//! are not names (null or empty, numbers, booleans), tabs in indentation and
//! a second document. yaml-rust2 alone lets some of these through: it reads a
//! tab before a top-level key as indentation, and its single-document load
//! stops at the first document's end without looking at what follows.

use serde_json::Value;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

/// A position in the file: line and column, both from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Mark {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

impl Mark {
    /// The start of the file.
    pub const START: Mark = Mark { line: 1, column: 1 };

    fn of(m: Marker) -> Mark {
        // yaml-rust2 counts lines from 1 and columns from 0.
        Mark { line: m.line().max(1), column: m.col() + 1 }
    }
}

/// A node and where it starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The node.
    pub kind: Kind,
    /// Where it starts.
    pub mark: Mark,
}

/// What a node is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A scalar, typed (null, bool, number, string).
    Scalar(Value),
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping with string keys, in file order (key, key's mark, value).
    Map(Vec<(String, Mark, Node)>),
}

impl Node {
    /// The node as JSON (for deserialising RunSpec fields from it).
    pub fn to_json(&self) -> Value {
        match &self.kind {
            Kind::Scalar(v) => v.clone(),
            Kind::Seq(items) => Value::Array(items.iter().map(Node::to_json).collect()),
            Kind::Map(entries) => Value::Object(entries.iter().map(|(k, _, v)| (k.clone(), v.to_json())).collect()),
        }
    }

    /// Where the value at a dotted path of mapping keys (`d4pg.actors`) starts,
    /// if the document has it.
    pub fn mark_of(&self, dotted: &str) -> Option<Mark> {
        dotted
            .split('.')
            .try_fold(self, |node, key| match &node.kind {
                Kind::Map(entries) => entries.iter().find(|(k, _, _)| k == key).map(|(_, _, v)| v),
                Kind::Seq(items) => key.parse::<usize>().ok().and_then(|i| items.get(i)),
                _ => None,
            })
            .map(|node| node.mark)
    }

    /// A short name of the node's type, for messages.
    pub fn type_name(&self) -> &'static str {
        match &self.kind {
            Kind::Scalar(Value::Null) => "null",
            Kind::Scalar(Value::Bool(_)) => "a boolean",
            Kind::Scalar(Value::Number(_)) => "a number",
            Kind::Scalar(_) => "a string",
            Kind::Seq(_) => "a list",
            Kind::Map(_) => "a mapping",
        }
    }
}

/// Parses one YAML document; `Ok(None)` for an empty file.
pub fn parse(text: &str) -> Result<Option<Node>, (Mark, String)> {
    tab_indentation(text)?;
    document_markers(text)?;
    let mut builder = Builder::default();
    let mut parser = Parser::new_from_str(text);
    // Every document, so that anything after the first is seen (and refused).
    parser.load(&mut builder, true).map_err(|e| (Mark::of(*e.marker()), format!("YAML syntax error: {}", e.info())))?;
    if let Some(err) = builder.error {
        return Err(err);
    }
    Ok(builder.root)
}

/// Refuses a tab in the leading whitespace of any line: YAML indents with
/// spaces only, and a tab there makes the structure ambiguous (parsers differ
/// on which such lines they accept; a sweep file needs none).
fn tab_indentation(text: &str) -> Result<(), (Mark, String)> {
    for (i, line) in text.lines().enumerate() {
        let content = line.trim_start_matches([' ', '\t']);
        if let Some(col) = line[..line.len() - content.len()].find('\t') {
            let mark = Mark { line: i + 1, column: col + 1 };
            return Err((mark, "a tab in the indentation: YAML indents with spaces only".into()));
        }
    }
    Ok(())
}

/// Refuses a document marker inside the document: `---` after content, or
/// `...` before content. Parsers disagree on such streams (yaml-rust2 reads a
/// leading `...` as nothing, libyaml refuses it), and a sweep file is one
/// document: `---` may open it and `...` close it.
fn document_markers(text: &str) -> Result<(), (Mark, String)> {
    let marker =
        |line: &str, m: &str| line.strip_prefix(m).is_some_and(|rest| rest.is_empty() || rest.starts_with([' ', '\t']));
    let content = |line: &str| {
        let t = line.trim();
        !(t.is_empty() || t.starts_with('#') || line.starts_with('%') || marker(line, "---") || marker(line, "..."))
    };
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let misplaced = (marker(line, "---") && lines[..i].iter().any(|l| content(l)))
            || (marker(line, "...") && lines[i + 1..].iter().any(|l| content(l)));
        if misplaced {
            let m = if marker(line, "---") { "---" } else { "..." };
            let message = format!(
                "a document marker `{m}` inside the file: a sweep file is one YAML document (`---` may open it, `...` end it)"
            );
            return Err((Mark { line: i + 1, column: 1 }, message));
        }
    }
    Ok(())
}

/// Containers being built: a sequence, or a mapping with a pending key.
enum Open {
    Seq(Mark, Vec<Node>),
    Map(Mark, Vec<(String, Mark, Node)>, Option<(String, Mark)>),
}

#[derive(Default)]
struct Builder {
    stack: Vec<Open>,
    root: Option<Node>,
    error: Option<(Mark, String)>,
}

impl Builder {
    fn fail(&mut self, mark: Mark, message: String) {
        if self.error.is_none() {
            self.error = Some((mark, message));
        }
    }

    /// Attaches a finished node to its parent (or makes it the root).
    fn push(&mut self, node: Node) {
        match self.stack.last_mut() {
            None => self.root = Some(node),
            Some(Open::Seq(_, items)) => items.push(node),
            Some(Open::Map(_, entries, pending)) => match pending.take() {
                None => match node.kind {
                    Kind::Scalar(key) => {
                        let key = match key {
                            Value::String(s) if !s.trim().is_empty() => s,
                            Value::String(_) | Value::Null => {
                                let msg = "a key is missing (an empty or null key, e.g. a line starting with `:`)";
                                return self.fail(node.mark, msg.into());
                            }
                            other => {
                                let kind = if other.is_boolean() { "a boolean" } else { "a number" };
                                let msg = format!("mapping keys must be names, not {kind} (`{other}`)");
                                return self.fail(node.mark, msg);
                            }
                        };
                        if entries.iter().any(|(k, _, _)| *k == key) {
                            let msg = format!("duplicate key `{key}`");
                            self.fail(node.mark, msg);
                        } else if let Some(Open::Map(_, _, pending)) = self.stack.last_mut() {
                            *pending = Some((key, node.mark));
                        }
                    }
                    _ => self.fail(node.mark, "mapping keys must be plain names, not lists or mappings".into()),
                },
                Some((key, mark)) => entries.push((key, mark, node)),
            },
        }
    }
}

impl MarkedEventReceiver for Builder {
    fn on_event(&mut self, ev: Event, marker: Marker) {
        if self.error.is_some() {
            return;
        }
        let mark = Mark::of(marker);
        match ev {
            Event::Scalar(text, style, anchor, _) => {
                if anchor != 0 {
                    return self.fail(mark, "anchors and aliases are not supported in sweep files".into());
                }
                let value = if style == TScalarStyle::Plain { resolve_plain(&text) } else { Value::String(text) };
                self.push(Node { kind: Kind::Scalar(value), mark });
            }
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) if anchor != 0 => {
                self.fail(mark, "anchors and aliases are not supported in sweep files".into());
            }
            Event::Alias(_) => self.fail(mark, "anchors and aliases are not supported in sweep files".into()),
            Event::SequenceStart(..) => self.stack.push(Open::Seq(mark, Vec::new())),
            Event::MappingStart(..) => self.stack.push(Open::Map(mark, Vec::new(), None)),
            Event::SequenceEnd | Event::MappingEnd => match self.stack.pop() {
                // A block collection's start event comes after its first key or
                // item has been read; its first child's mark is the true start.
                Some(Open::Seq(start, items)) => {
                    let mark = items.first().map_or(start, |n| n.mark.min(start));
                    self.push(Node { kind: Kind::Seq(items), mark })
                }
                Some(Open::Map(start, entries, _)) => {
                    let mark = entries.first().map_or(start, |(_, m, _)| (*m).min(start));
                    self.push(Node { kind: Kind::Map(entries), mark })
                }
                None => self.fail(mark, "unbalanced document".into()),
            },
            Event::DocumentStart if self.root.is_some() => {
                self.fail(mark, "a sweep file holds one YAML document".into());
            }
            _ => {}
        }
    }
}

/// Types a plain scalar by the YAML 1.2 core schema.
fn resolve_plain(text: &str) -> Value {
    match text {
        "" | "~" | "null" | "Null" | "NULL" => return Value::Null,
        "true" | "True" | "TRUE" => return Value::Bool(true),
        "false" | "False" | "FALSE" => return Value::Bool(false),
        _ => {}
    }
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let unsigned = text.strip_prefix(['+', '-']).unwrap_or(text);
    if digits(unsigned) {
        if let Ok(i) = text.parse::<i64>() {
            return Value::from(i);
        }
        if let Ok(u) = text.parse::<u64>() {
            return Value::from(u);
        }
    }
    // Floats: digits with a '.' and/or an exponent (1e6, 1.0e-4, .5); not inf/nan.
    let looks_float = unsigned.bytes().any(|b| b.is_ascii_digit())
        && unsigned.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'));
    if looks_float {
        if let Ok(f) = text.parse::<f64>() {
            if let Some(n) = serde_json::Number::from_f64(f) {
                return Value::Number(n);
            }
        }
    }
    Value::String(text.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_know_their_line_and_column() {
        let doc = parse("name: x\ngrid:\n  lr: [1e-4, 3]\n  replay: uniform\n").unwrap().unwrap();
        let Kind::Map(top) = &doc.kind else { panic!() };
        assert_eq!((top[0].0.as_str(), top[0].1), ("name", Mark { line: 1, column: 1 }));
        let Kind::Map(grid) = &top[1].2.kind else { panic!() };
        assert_eq!(grid[0].1, Mark { line: 3, column: 3 });
        let Kind::Seq(lr) = &grid[0].2.kind else { panic!() };
        assert_eq!(lr[0].mark, Mark { line: 3, column: 8 });
        assert_eq!(lr[0].to_json(), serde_json::json!(1e-4));
        assert_eq!(lr[1].to_json(), serde_json::json!(3));
        assert_eq!(grid[1].2.to_json(), serde_json::json!("uniform"));
    }

    #[test]
    fn scalars_follow_the_core_schema() {
        let cases = [
            ("1", serde_json::json!(1)),
            ("-2", serde_json::json!(-2)),
            ("1e6", serde_json::json!(1e6)),
            ("0.99", serde_json::json!(0.99)),
            ("true", serde_json::json!(true)),
            ("~", Value::Null),
            ("ddpg", serde_json::json!("ddpg")),
            ("1.2.3", serde_json::json!("1.2.3")),
            ("inf", serde_json::json!("inf")),
            ("'3'", serde_json::json!("3")),
        ];
        for (text, expected) in cases {
            assert_eq!(parse(&format!("k: {text}")).unwrap().unwrap().to_json()["k"], expected, "{text}");
        }
    }

    #[test]
    fn duplicate_keys_aliases_and_syntax_errors_are_located() {
        assert_eq!(parse("a: 1\nb: 2\na: 3\n").unwrap_err(), (Mark { line: 3, column: 1 }, "duplicate key `a`".into()));
        assert!(parse("a: &x 1\nb: *x\n").unwrap_err().1.contains("anchors"));
        let (mark, _) = parse("a: [1, 2\nb: 3\n").unwrap_err();
        assert!(mark.line >= 1);
        assert_eq!(parse("").unwrap(), None);
    }

    #[test]
    fn tabs_null_keys_odd_keys_and_second_documents_are_located() {
        let cases: [(&str, (usize, usize), &str); 11] = [
            ("\tname: t\n: : :\n", (1, 1), "a tab in the indentation"),
            ("name: t\n  \tseeds: 2\n", (2, 3), "a tab in the indentation"),
            (": : :\n", (1, 1), "a key is missing"),
            ("name: t\n: x\n", (2, 1), "a key is missing"),
            ("'': 1\n", (1, 1), "a key is missing"),
            ("~: 3\n", (1, 1), "a key is missing"),
            ("1: 2\n", (1, 1), "not a number"),
            ("true: 2\n", (1, 1), "not a boolean"),
            ("a: 1\n---\nb: 2\n", (2, 1), "one YAML document"),
            ("... # end\nname: t\n", (1, 1), "a document marker `...`"),
            ("name: t\n...\nseeds: 2\n", (2, 1), "a document marker `...`"),
        ];
        for (text, (line, column), message) in cases {
            let (mark, got) = parse(text).unwrap_err();
            assert_eq!((mark.line, mark.column), (line, column), "{text:?}: {got}");
            assert!(got.contains(message), "{text:?}: {got}");
        }
        // A tab after content is fine.
        let ok = parse("name: t\t# a comment\nseeds: 2\n").unwrap().unwrap();
        assert_eq!(ok.to_json(), serde_json::json!({"name": "t", "seeds": 2}));
        // A quoted name is a name.
        assert_eq!(parse("'1': 2\n").unwrap().unwrap().to_json(), serde_json::json!({"1": 2}));
        assert_eq!(parse("a: 1\n...\n").unwrap().unwrap().to_json(), serde_json::json!({"a": 1}));
        assert_eq!(parse("# c\n--- # c\na: 1\n... # end\n").unwrap().unwrap().to_json(), serde_json::json!({"a": 1}));
    }
}

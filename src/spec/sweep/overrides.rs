//! The `overrides:` and `exclude:` sections of a sweep file: changes to the
//! grid points they match, and grid points left out (as a GitHub Actions
//! matrix's `exclude`), validated with located errors.

use super::{Setting, Validator};
use crate::spec::yaml::{Kind, Mark, Node};
use serde_json::Value;

/// An override (`when` → `set`), or an exclude (`when` alone).
#[derive(Debug, Clone)]
pub(super) struct Override {
    pub mark: Mark,
    /// (field path, the values any of which matches) — all must match.
    pub when: Vec<(String, Vec<Value>)>,
    pub set: Vec<Setting>,
}

/// What changes the grid's points: excludes first, then overrides in order.
#[derive(Clone)]
pub(super) struct Changes {
    pub excludes: Vec<Override>,
    pub overrides: Vec<Override>,
}

impl Validator {
    pub(super) fn overrides(&mut self, node: &Node) -> Vec<Override> {
        let Kind::Seq(items) = &node.kind else {
            self.err(node.mark, "`overrides` must be a list of {match: {...}, set: {...}}");
            return Vec::new();
        };
        let mut out = Vec::new();
        for item in items {
            let Kind::Map(entries) = &item.kind else {
                self.err(
                    item.mark,
                    format!("an override is a mapping {{match: ..., set: ...}}, not {}", item.type_name()),
                );
                continue;
            };
            let (mut when, mut set, mut has_match, mut has_set) = (Vec::new(), Vec::new(), false, false);
            let mut unknown_keys = false;
            for (key, mark, value) in entries {
                match key.as_str() {
                    "match" => {
                        has_match = true;
                        when = self.conditions(value);
                    }
                    "set" => {
                        has_set = true;
                        self.fields(value, "", &mut |v, path, n| set.extend(v.setting(path, n)));
                    }
                    other => {
                        unknown_keys = true;
                        self.unknown(*mark, other, "override key", &["match", "set"]);
                    }
                }
            }
            if (!has_match || !has_set) && !unknown_keys {
                self.err(item.mark, "an override needs both `match` and `set`");
            }
            out.push(Override { mark: item.mark, when, set });
        }
        out
    }

    /// `exclude:`, a list of mappings of fields to a value or a list of
    /// values: a grid point matching every field of one is left out.
    pub(super) fn excludes(&mut self, node: &Node) -> Vec<Override> {
        let Kind::Seq(items) = &node.kind else {
            self.err(node.mark, "`exclude` must be a list of {field: value or [values], ...}");
            return Vec::new();
        };
        let mut out = Vec::new();
        for item in items {
            if !matches!(item.kind, Kind::Map(_)) {
                self.err(item.mark, format!("an exclude is a mapping of fields to values, not {}", item.type_name()));
                continue;
            }
            let when = self.conditions(item);
            out.push(Override { mark: item.mark, when, set: Vec::new() });
        }
        out
    }

    /// A mapping of fields to a value or a list of values, any of which matches.
    fn conditions(&mut self, node: &Node) -> Vec<(String, Vec<Value>)> {
        let mut when = Vec::new();
        self.fields(node, "", &mut |v, path, n| {
            let items: Vec<&Node> = match &n.kind {
                Kind::Seq(items) => items.iter().collect(),
                _ => vec![n],
            };
            let any: Vec<Value> = items.iter().filter_map(|i| v.setting(path, i)).map(|s| s.value).collect();
            when.push((path.to_owned(), any));
        });
        when
    }
}

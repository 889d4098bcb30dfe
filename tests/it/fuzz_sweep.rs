//! The sweep parser and planner never panic, whatever the input: proptest over
//! random YAML documents built from the schema's vocabulary, over mutations of
//! the shipped sweep files, and over arbitrary text. Structure-aware mutations
//! (tabs, null and empty keys, keys of other types, duplicate keys across flow
//! and block style, stray document markers) check more: a file either plans
//! exactly what it says — libyaml (serde_norway) reads it as valid YAML with
//! the same keys, nesting and list lengths, and the plan has seeds × grid
//! runs — or is refused with problems located inside the file.
//!
//! The default suite runs a few hundred cases of each. For a long run, set a
//! time budget: `cargo xtask fuzz 600` (= `RLSWEEP_FUZZ_SECONDS=600 cargo test
//! --release --test it fuzz_sweep:: -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rlsweep::spec::sweep::parse_sweep;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A YAML value tree to render.
#[derive(Debug, Clone)]
enum Doc {
    Scalar(String),
    List(Vec<Doc>),
    Map(Vec<(String, Doc)>),
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(vec![
            "name", "description", "env", "seeds", "grid", "params", "overrides", "report", "match", "set",
            "algorithm", "replay", "episodes", "batch_size", "replay_min_size", "test", "n_tests", "every_n_episode",
            "ou", "ou.sigma", "prioritized.alpha", "alpha", "final_return", "last_tests", "hidden", "seed",
            "discount", "soft_target_tau", "target_entropy", "epsilon",
        ])
        .prop_map(str::to_owned),
        1 => "[a-z_.]{1,10}",
    ]
}

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(vec![
            "ddpg", "td3", "sac", "sac_autotune", "uniform", "prioritized", "Pendulum-v0", "MountainCarContinuous-v0",
            "0", "1", "-1", "3", "20", "2.5", "1e6", "1e-4", "1e300", "-0.0", "0.99", "1.5", "''", "~", "null", "true",
            "\"x\"", "[]", "{}", "&a 1", "*a", "100000", "18446744073709551616", ".inf", "nan",
        ])
        .prop_map(str::to_owned),
        1 => "\\PC{0,8}",
    ]
}

fn doc() -> impl Strategy<Value = Doc> {
    scalar().prop_map(Doc::Scalar).prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(Doc::List),
            prop::collection::vec((key(), inner), 0..6).prop_map(Doc::Map),
        ]
    })
}

/// Renders block style at the top and flow style below, so both parsers paths run.
fn render(doc: &Doc, depth: usize, out: &mut String) {
    match doc {
        Doc::Scalar(s) => out.push_str(s),
        Doc::List(items) if depth > 1 => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                render(item, depth + 1, out);
            }
            out.push(']');
        }
        Doc::Map(entries) if depth > 1 => {
            out.push('{');
            for (i, (k, v)) in entries.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(k);
                out.push_str(": ");
                render(v, depth + 1, out);
            }
            out.push('}');
        }
        Doc::List(items) => {
            for item in items {
                out.push('\n');
                out.push_str(&"  ".repeat(depth));
                out.push_str("- ");
                render(item, depth + 1, out);
            }
        }
        Doc::Map(entries) => {
            for (k, v) in entries {
                out.push('\n');
                out.push_str(&"  ".repeat(depth));
                out.push_str(k);
                out.push(':');
                out.push(' ');
                render(v, depth + 1, out);
            }
        }
    }
}

fn shipped() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let mut texts: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "yaml"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap())
        .collect();
    texts.sort();
    texts
}

/// Bytes that matter to YAML, for in-place replacement.
const SPECIAL: &[u8] = b"[]{}:,-#&*!|>'\"\n 0.9";

/// Parses and plans `text`; the only thing that may not happen is a panic.
fn plan(text: &str) {
    let _ = parse_sweep(text, Path::new("fuzz.yaml"));
}

/// The tests of this file that share a time budget.
const TESTS: u64 = 4;

/// Runs `strategy` for `cases` cases, or repeatedly until the time budget is spent.
fn run<S: Strategy>(name: &str, strategy: S, check: impl Fn(S::Value) + Copy)
where
    S::Value: std::fmt::Debug,
{
    let budget: u64 = std::env::var("RLSWEEP_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let deadline = Instant::now() + Duration::from_secs(budget / TESTS);
    let mut total = 0u64;
    // Small batches when timed, so the deadline is kept even when a mutation plans a huge grid.
    let batch = if budget > 0 { 20 } else { 300 };
    loop {
        let mut runner = TestRunner::new(Config { cases: batch, failure_persistence: None, ..Config::default() });
        runner
            .run(&strategy, |v| {
                check(v);
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        total += u64::from(batch);
        if Instant::now() >= deadline {
            break;
        }
    }
    if budget > 0 {
        println!("{name}: {total} cases without a panic");
    }
}

#[test]
fn random_sweep_documents_never_panic() {
    run("random documents", doc(), |d| {
        let mut text = String::new();
        render(&d, 0, &mut text);
        plan(&text);
    });
}

#[test]
fn mutated_shipped_sweeps_never_panic() {
    let texts = shipped();
    let n = texts.len();
    let strategy = (0..n, prop::collection::vec((any::<prop::sample::Index>(), 0u8..4, "\\PC{0,3}"), 1..6));
    run("mutated sweeps", strategy, |(which, edits)| {
        let mut text = shipped()[which].clone().into_bytes();
        for (at, op, insert) in edits {
            let i = at.index(text.len() + 1);
            match op {
                0 if i < text.len() => {
                    text.remove(i);
                }
                1 => text.splice(i..i, insert.bytes()).for_each(drop),
                2 if i < text.len() => text[i] = SPECIAL[i % SPECIAL.len()],
                _ => {
                    // Duplicate a line: repeated keys, misplaced indentation.
                    let start = text[..i].iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
                    let end = text[i..].iter().position(|&b| b == b'\n').map_or(text.len(), |p| i + p + 1);
                    let line = text[start..end].to_vec();
                    text.splice(start..start, line).for_each(drop);
                }
            }
        }
        plan(&String::from_utf8_lossy(&text));
    });
}

#[test]
fn arbitrary_text_never_panics() {
    run("arbitrary text", "\\PC{0,200}", |s: String| plan(&s));
}

/// The shape of a YAML tree: keys (as text), nesting, list lengths; scalars
/// only as "a scalar" (the two parsers may type `0x10` differently, and the
/// validator decides what a scalar must be).
fn shape(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(m.iter().map(|(k, v)| (k.clone(), shape(v))).collect()),
        Value::Array(items) => Value::Array(items.iter().map(shape).collect()),
        _ => Value::Null,
    }
}

/// libyaml's reading of `text` as JSON, or why it refuses it (None when a
/// key is not a scalar that converts).
fn libyaml(text: &str) -> Result<Option<serde_json::Value>, String> {
    let value: serde_norway::Value = serde_norway::from_str(text).map_err(|e| e.to_string())?;
    fn convert(v: &serde_norway::Value) -> Option<serde_json::Value> {
        use serde_norway::Value as Y;
        Some(match v {
            Y::Mapping(m) => {
                let mut out = serde_json::Map::new();
                for (k, v) in m {
                    let key = match k {
                        Y::String(s) => s.clone(),
                        _ => return None,
                    };
                    out.insert(key, convert(v)?);
                }
                serde_json::Value::Object(out)
            }
            Y::Sequence(items) => serde_json::Value::Array(items.iter().map(convert).collect::<Option<_>>()?),
            Y::Tagged(t) => convert(&t.value)?,
            _ => serde_json::Value::Null,
        })
    }
    Ok(convert(&value))
}

/// Runs in the plan of a tree libyaml read: seeds (a count or a list) × the
/// grid's points, less those an `exclude:` entry matches (each of its fields
/// a grid axis equal to its value, or to one of its list); None where the
/// count needs more than that (an exclude of a field that is not an axis).
/// A search plans its first rung: every configuration on its tuning seeds
/// (3 unless given) at every grid point.
fn runs_said(tree: &serde_json::Value, text: &str) -> Option<usize> {
    use serde_norway::Value as Y;
    let doc = serde_norway::from_str::<Y>(text).ok()?;
    let search = doc.get("search");
    let seeds = match (search, doc.get("seeds")) {
        (Some(s), _) => {
            let tuning = s.get("tuning_seeds").map_or(Some(3), Y::as_u64)? as usize;
            let points = s.get("configurations")?.as_u64()? as usize;
            // TPE's first round: its `startup` Sobol points (10 by default).
            let first = match s.get("sampler") {
                Some(Y::String(t)) if t == "tpe" => points.min(10),
                Some(Y::Mapping(m)) => match m.get("tpe") {
                    Some(t) => points.min(t.get("startup").map_or(Some(10), Y::as_u64)? as usize),
                    None => points,
                },
                _ => points,
            };
            first * tuning
        }
        (None, None) => 1,
        (None, Some(Y::Number(n))) => n.as_u64()? as usize,
        (None, Some(Y::Sequence(s))) => s.len(),
        (None, Some(_)) => return None,
    };
    let seeds = match doc.get("seeds") {
        _ if search.is_some() => seeds,
        None => 1,
        Some(Y::Number(n)) => n.as_u64()? as usize,
        Some(Y::Sequence(s)) => s.len(),
        Some(_) => return None,
    };
    let Some(excludes) = doc.get("exclude") else {
        let grid = tree
            .get("grid")
            .and_then(|g| g.as_object())
            .map_or(1, |g| g.values().map(|axis| axis.as_array().map_or(1, Vec::len)).product::<usize>());
        return Some(seeds * grid);
    };
    let axes: Vec<(String, Vec<Y>)> = match doc.get("grid")? {
        Y::Mapping(m) => {
            m.iter().map(|(k, v)| Some((k.as_str()?.to_owned(), v.as_sequence()?.clone()))).collect::<Option<_>>()?
        }
        _ => return None,
    };
    let excludes: Vec<Vec<(usize, Vec<Y>)>> = excludes
        .as_sequence()?
        .iter()
        .map(|e| {
            e.as_mapping()?
                .iter()
                .map(|(k, v)| {
                    let axis = axes.iter().position(|(a, _)| Some(a.as_str()) == k.as_str())?;
                    Some((axis, v.as_sequence().cloned().unwrap_or_else(|| vec![v.clone()])))
                })
                .collect::<Option<Vec<_>>>()
        })
        .collect::<Option<_>>()?;
    let points: usize = axes.iter().map(|(_, v)| v.len()).product();
    let kept = (0..points)
        .filter(|&point| {
            let mut rest = point;
            let mut choice = vec![0; axes.len()];
            for (i, (_, values)) in axes.iter().enumerate().rev() {
                choice[i] = rest % values.len();
                rest /= values.len();
            }
            !excludes.iter().any(|e| e.iter().all(|(axis, any)| any.contains(&axes[*axis].1[choice[*axis]])))
        })
        .count();
    Some(seeds * kept)
}

/// Files planned and refused by [`plans_what_it_says_or_is_located`].
static PLANNED: AtomicUsize = AtomicUsize::new(0);
static REFUSED: AtomicUsize = AtomicUsize::new(0);

/// The property: planned exactly as libyaml reads it, or refused with located problems.
fn plans_what_it_says_or_is_located(text: &str) {
    match parse_sweep(text, Path::new("fuzz.yaml")) {
        Ok(sweep) => {
            PLANNED.fetch_add(1, Ordering::Relaxed);
            let ours = rlsweep::spec::yaml::parse(text).unwrap().expect("a planned file is not empty").to_json();
            let theirs = match libyaml(text) {
                Ok(Some(v)) => v,
                Ok(None) => panic!("planned a file with a non-name key:\n{text}"),
                Err(e) => panic!("planned a file libyaml refuses ({e}):\n{text}"),
            };
            assert_eq!(shape(&ours), shape(&theirs), "read differently from libyaml:\n{text}");
            if let Some(n) = runs_said(&theirs, text) {
                assert_eq!(sweep.runs.len(), n, "planned {} runs, the file says {n}:\n{text}", sweep.runs.len());
            }
        }
        Err(rlsweep::Error::BadSweep { problems, .. }) => {
            REFUSED.fetch_add(1, Ordering::Relaxed);
            assert!(!problems.is_empty(), "refused without a problem:\n{text}");
            let lines = text.lines().count() + 1;
            for p in &problems {
                assert!(
                    (1..=lines).contains(&p.mark.line) && p.mark.column >= 1 && !p.message.is_empty(),
                    "a problem outside the file ({}:{}: {}):\n{text}",
                    p.mark.line,
                    p.mark.column,
                    p.message
                );
            }
        }
        Err(other) => panic!("refused without a location: {other}\n{text}"),
    }
}

/// One structure-aware edit of a sweep file's lines.
fn mutate(lines: &mut Vec<String>, at: usize, op: u8, pick: usize) {
    const NULL_KEYS: [&str; 6] = [": : :", ": x", "~: 1", "'': 2", "null: 3", "\"\": [1]"];
    const OTHER_KEYS: [&str; 5] = ["1: 2", "true: x", "3.5: a", "-1: [1, 2]", "[a, b]: 1"];
    const MARKERS: [&str; 6] = ["---", "...", "--- !tag", "%YAML 1.2", "--- # comment", "... # end"];
    let at = at % (lines.len() + 1);
    let indent_of = |l: &str| l.len() - l.trim_start_matches(' ').len();
    let near = lines.get(at.min(lines.len().saturating_sub(1))).map_or(0, |l| indent_of(l));
    match op {
        // A tab in the indentation: leading spaces replaced, or a tab put before the text.
        0 if at < lines.len() => {
            let line = &lines[at];
            let n = indent_of(line);
            lines[at] = if n > 0 && pick % 2 == 0 {
                format!("{}\t{}", " ".repeat(n.saturating_sub(2)), &line[n..])
            } else {
                format!("\t{line}")
            };
        }
        1 => lines.insert(at, format!("{}{}", " ".repeat(near), NULL_KEYS[pick % NULL_KEYS.len()])),
        2 => lines.insert(at, format!("{}{}", " ".repeat(near), OTHER_KEYS[pick % OTHER_KEYS.len()])),
        3 => lines.insert(at, MARKERS[pick % MARKERS.len()].to_owned()),
        // A block key repeated inside a flow mapping on the same line, or a
        // flow mapping's first key repeated as a block key below it.
        _ => {
            let Some(i) = (0..lines.len()).map(|k| (at + k) % lines.len()).find(|&k| lines[k].contains(": {")) else {
                return;
            };
            let line = lines[i].clone();
            let (head, flow) = line.split_once(": {").expect("found above");
            let inner = flow.split([',', ':']).next().unwrap_or("").trim().to_owned();
            if inner.is_empty() {
                return;
            }
            if pick % 2 == 0 {
                lines[i] = format!("{head}: {{{inner}: 0, {flow}");
            } else {
                let n = indent_of(head);
                lines.insert(i + 1, format!("{}{}:", " ".repeat(n), head.trim()));
                lines.insert(i + 2, format!("{}{inner}: 1", " ".repeat(n + 2)));
            }
        }
    }
}

#[test]
fn structure_mutated_sweeps_plan_what_they_say_or_are_refused_with_a_location() {
    // The shipped files themselves hold the property.
    for text in shipped() {
        plans_what_it_says_or_is_located(&text);
    }
    let n = shipped().len();
    let strategy = (0..n, prop::collection::vec((any::<usize>(), 0u8..5, any::<usize>()), 1..4));
    run("structure mutations", strategy, |(which, edits)| {
        let mut lines: Vec<String> = shipped()[which].lines().map(str::to_owned).collect();
        for (at, op, pick) in edits {
            mutate(&mut lines, at, op, pick);
        }
        plans_what_it_says_or_is_located(&(lines.join("\n") + "\n"));
    });
    let (planned, refused) = (PLANNED.load(Ordering::Relaxed), REFUSED.load(Ordering::Relaxed));
    println!("structure mutations: {planned} planned as libyaml reads them, {refused} refused with a location");
    assert!(planned > 0 && refused > 0, "both outcomes occur: {planned} planned, {refused} refused");
}

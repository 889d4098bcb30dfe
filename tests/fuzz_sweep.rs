//! The sweep parser and planner never panic, whatever the input: proptest over
//! random YAML documents built from the schema's vocabulary, over mutations of
//! the shipped sweep files, and over arbitrary text.
//!
//! The default suite runs a few hundred cases of each. For a long run, set a
//! time budget: `cargo xtask fuzz 600` (= `RLSWEEP_FUZZ_SECONDS=600 cargo test
//! --release --test fuzz_sweep -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rlsweep::spec::sweep::parse_sweep;
use std::path::Path;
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

/// Runs `strategy` for `cases` cases, or repeatedly until the time budget is spent.
fn run<S: Strategy>(name: &str, strategy: S, check: impl Fn(S::Value) + Copy)
where
    S::Value: std::fmt::Debug,
{
    let budget: u64 = std::env::var("RLSWEEP_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let deadline = Instant::now() + Duration::from_secs(budget / 3);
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

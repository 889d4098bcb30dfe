//! Run specifications: the `RunSpec` schema, its canonical JSON, run ids, and
//! loading from files.

mod d4pg;
mod pixels;
pub mod reference;
mod run_spec;
mod schedule;
pub mod sweep;
pub mod yaml;

pub use d4pg::{D4pgSpec, Noise as D4pgNoise, Priority as D4pgPriority};
pub use pixels::{Observation, PixelSpec};
pub use run_spec::{
    Algorithm, CheckpointSpec, EpsilonSpec, OuSpec, PrioritizedSpec, Problem, ReplayKind, RunSpec, TestSpec,
};
pub use schedule::{Stage, SCHEDULABLE};

use crate::Error;
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::path::Path;

/// Version of the stored format, hashed into every run id: bump it when the
/// meaning of a RunSpec or the content of a run folder changes, so old results
/// are not mistaken for new ones.
pub const FORMAT_VERSION: u32 = 1;

/// Version of what a run computes: bump it whenever the same RunSpec would
/// give different bytes in episodes.csv or tests.csv (a changed update rule,
/// summation order, generator use or initialisation) — and only then. It is
/// recorded in every run.json and checkpoint but not hashed into run ids: a
/// sweep keeps runs of another trajectory version, says so, and redoes them
/// with `--rerun-stale`; a checkpoint of another version is never resumed.
///
/// 1: products by the CPU's BLAS (MKL), elementary functions by the
/// platform's libm. 2: rlsweep's own products and elementary functions
/// (numerics version 1, [`crate::provenance::NUMERICS_VERSION`]), the same
/// bytes on every CPU; standard normal draws by Box–Muller.
pub const TRAJECTORY_VERSION: u32 = 2;

/// A count (usize) that may be written as an integral float, as in the
/// study's tables (`replay_max_size: 1e6`).
fn count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    struct Count;
    impl serde::de::Visitor<'_> for Count {
        type Value = usize;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a non-negative whole number")
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<usize, E> {
            usize::try_from(v).map_err(|_| E::custom(format!("{v} is too large")))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<usize, E> {
            usize::try_from(v).map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<usize, E> {
            if v >= 0.0 && v.fract() == 0.0 && v < 2f64.powi(53) {
                Ok(v as usize)
            } else {
                Err(E::invalid_value(serde::de::Unexpected::Float(v), &self))
            }
        }
    }
    d.deserialize_any(Count)
}

/// The canonical JSON of a spec: keys sorted at every level, no whitespace,
/// numbers as serde_json prints them (shortest round-trip form), so two files
/// that resolve to the same run give the same bytes.
///
/// A D4PG run's support is written in where the spec derives it
/// ([`RunSpec::d4pg_support`]). `checkpoint` is left out: it says when state is saved, not what the run
/// computes (a resumed run writes the same bytes), so it is not part of the id.
/// A program run is its `program` (less `source_dir`, where the inputs are
/// read from) and its `seed` alone: the built-in agents' fields do not apply.
pub fn canonical_json(spec: &RunSpec) -> String {
    let mut value = serde_json::to_value(resolved(spec)).expect("a RunSpec always serialises");
    let object = value.as_object_mut().expect("a RunSpec is an object");
    object.remove("checkpoint");
    if let Some(mut program) = object.remove("program") {
        program.as_object_mut().expect("a program is an object").remove("source_dir");
        value = serde_json::json!({"program": program, "seed": spec.seed});
    }
    let mut out = String::new();
    write_canonical(&value, &mut out);
    out
}

/// `spec` with what it leaves to be derived written in: a D4PG run's support
/// ([`RunSpec::d4pg_support`]), so its id and spec.json say what ran.
fn resolved(spec: &RunSpec) -> std::borrow::Cow<'_, RunSpec> {
    if spec.algorithm != Algorithm::D4pg || spec.program.is_some() {
        return std::borrow::Cow::Borrowed(spec);
    }
    let (v_min, v_max) = spec.d4pg_support();
    let mut spec = spec.clone();
    (spec.d4pg.v_min, spec.d4pg.v_max) = (Some(v_min), Some(v_max));
    std::borrow::Cow::Owned(spec)
}

fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            // Sort explicitly: serde_json's map order depends on its features.
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (i, key) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(key.clone()).to_string());
                out.push(':');
                write_canonical(&map[key], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(item, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// The run id: hex SHA-256 of `rlsweep-run-v<FORMAT_VERSION>\n` + canonical JSON.
pub fn run_id(spec: &RunSpec) -> String {
    let mut hasher = Sha256::new();
    hasher.update(format!("rlsweep-run-v{FORMAT_VERSION}\n"));
    hasher.update(canonical_json(spec));
    format!("{:x}", hasher.finalize())
}

/// The first 12 hex digits of a run id, as shown in listings.
pub fn short_id(id: &str) -> &str {
    &id[..id.len().min(12)]
}

/// Reads a RunSpec from a `.json` file, or from YAML (any other extension).
/// Errors name the file, line and column.
pub fn load_run_spec(path: &Path) -> Result<RunSpec, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let spec: RunSpec = if is_json {
        serde_json::from_str(&text).map_err(|e| Error::Parse {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: strip_location(&e.to_string()),
        })?
    } else {
        serde_norway::from_str(&text).map_err(|e| {
            let (line, column) = e.location().map(|l| (l.line(), l.column())).unwrap_or((0, 0));
            Error::Parse { path: path.to_owned(), line, column, message: strip_location(&e.to_string()) }
        })?
    };
    let problems = spec.problems();
    if !problems.is_empty() {
        return Err(Error::InvalidSpec { path: path.to_owned(), problems: locate(path, &text, problems) });
    }
    Ok(spec)
}

/// Each problem as `file:line:column: message`, at the value of the first of
/// its fields the file sets (JSON is read as the YAML it also is for this), in
/// file order; `file: message` where the file sets none of them, and
/// `file: at `field`: message` for a JSON file that is not also YAML (tabs in
/// its indentation).
fn locate(path: &Path, text: &str, problems: Vec<Problem>) -> Vec<String> {
    let root = yaml::parse(text).ok().flatten();
    let file = path.display();
    let mut located: Vec<(Option<yaml::Mark>, String)> = problems
        .into_iter()
        .map(|p| match &root {
            Some(root) => match p.fields.iter().find_map(|f| root.mark_of(f)) {
                Some(m) => (Some(m), format!("{file}:{}:{}: {}", m.line, m.column, p.message)),
                None => (None, format!("{file}: {}", p.message)),
            },
            None => (None, format!("{file}: at `{}`: {}", p.fields.first().copied().unwrap_or("?"), p.message)),
        })
        .collect();
    located.sort_by_key(|(mark, _)| *mark);
    located.into_iter().map(|(_, line)| line).collect()
}

/// A parser message without its trailing " at line L column C".
fn strip_location(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => message[..i].to_owned(),
        _ => message.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_json_sorts_keys_and_ids_ignore_formatting() {
        let json = canonical_json(&RunSpec::default());
        assert!(json.starts_with(r#"{"actor_lr":0.0001,"algorithm":"ddpg","alpha":0.2,"alpha_lr":0.0001,"#), "{json}");
        assert!(json.contains(r#""ou":{"mu":0.0,"sigma":0.3,"theta":0.15}"#), "{json}");
        // The same run written two ways (key order, number formatting) has one id.
        let a: RunSpec = serde_norway::from_str("seed: 3\nactor_lr: 1.0e-4\ncritic_lr: 0.0001\n").unwrap();
        let b: RunSpec = serde_json::from_str(r#"{"critic_lr": 1e-4, "seed": 3, "actor_lr": 0.00010}"#).unwrap();
        assert_eq!(run_id(&a), run_id(&b));
        assert_ne!(run_id(&a), run_id(&RunSpec::default()), "seed is part of the id");
        assert_eq!(run_id(&a).len(), 64);
    }

    #[test]
    fn counts_may_be_written_as_whole_floats() {
        let a: RunSpec = serde_norway::from_str("replay_max_size: 1e6\nbatch_size: 30.0\n").unwrap();
        assert_eq!((a.replay_max_size, a.batch_size), (1_000_000, 30));
        assert_eq!(run_id(&a), run_id(&RunSpec::default()));
        for bad in ["batch_size: 2.5", "batch_size: -3", "batch_size: many", "episodes: 1e300"] {
            let err = serde_norway::from_str::<RunSpec>(bad).unwrap_err().to_string();
            assert!(err.contains("whole number") || err.contains("too large"), "{bad}: {err}");
        }
    }

    #[test]
    fn ids_are_stable_across_program_versions() {
        // Pinned: if this changes, every stored result is orphaned. Change the
        // RunSpec schema only together with FORMAT_VERSION, and re-pin.
        assert_eq!(run_id(&RunSpec::default()), "c3afbbb64b3e21c69ce2246852e89d1e624b3c137add9c6903b9e4fbf95a4be3");
    }
}

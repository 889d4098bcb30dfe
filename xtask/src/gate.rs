//! The regression gate of `cargo xtask test`: the gate sweep from scratch, its
//! report, the check against the committed baseline, `verify` of two runs, and
//! a planted partial regression that the check must catch in exactly one
//! configuration.

use crate::exit_code;
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::{Command, ExitCode};

/// The gate sweep and its committed baseline.
pub const SWEEP: &str = "sweeps/gate.yaml";
/// The committed baseline of [`SWEEP`].
pub const BASELINE: &str = "sweeps/baselines/gate.json";

/// The configuration of the planted regression (its learning rates 3× too small).
const SABOTAGED: &str = "algorithm=ddpg replay=uniform";

/// The gate sweep with an override that divides [`SABOTAGED`]'s learning
/// rates (the gate's `params.actor_lr` and `params.critic_lr`) by 3: first in
/// the file's own `overrides:` list (which must be a block list at the top
/// level), or a new list at the end.
fn sabotage(sweep: &str) -> Result<String> {
    let lr = |key: &str| -> Result<f64> {
        let line = sweep.lines().find(|l| l.trim_start().starts_with(&format!("{key}:")));
        let value = line.and_then(|l| l.split(':').nth(1)).map(|v| v.split('#').next().unwrap_or("").trim());
        value.and_then(|v| v.parse().ok()).with_context(|| format!("{SWEEP} sets no numeric `{key}` under params"))
    };
    let item = format!(
        "  - match: {{algorithm: [ddpg], replay: [uniform]}}\n    set: {{actor_lr: {:e}, critic_lr: {:e}}}\n",
        lr("actor_lr")? / 3.0,
        lr("critic_lr")? / 3.0
    );
    let mut out = String::new();
    let mut placed = false;
    for line in sweep.split_inclusive('\n') {
        out.push_str(line);
        if line.trim_end() == "overrides:" {
            out.push_str(&item);
            placed = true;
        } else if line.starts_with("overrides:") {
            bail!("{SWEEP}'s `overrides:` must be a block list (one `- match:` item per entry) for the planted regression");
        }
    }
    if !placed {
        out.push_str(if out.ends_with('\n') || out.is_empty() { "" } else { "\n" });
        out.push_str("overrides:\n");
        out.push_str(&item);
    }
    Ok(out)
}

/// Runs `rlsweep ARGS` in `root`; its exit status.
fn rlsweep(root: &Path, args: &[&str]) -> Result<std::process::ExitStatus> {
    eprintln!("xtask: rlsweep {}", args.join(" "));
    Command::new(root.join("target/release/rlsweep"))
        .args(args)
        .current_dir(root)
        .status()
        .context("cannot run rlsweep")
}

/// Removes `dir` if it is there; its path as text, for a command line.
fn fresh(dir: &Path) -> Result<String> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("cannot remove {}", dir.display()))?;
    }
    Ok(dir.to_string_lossy().into_owned())
}

/// The gate; the binary is the one `cargo test --release` just built.
pub fn run(root: &Path) -> Result<ExitCode> {
    let out = fresh(&root.join("target/ci-gate"))?;
    let steps: [&[&str]; 4] = [
        &["sweep", SWEEP, "--out", &out],
        &["report", &out],
        &["check", &out, "--baseline", BASELINE],
        &["verify", &out, "--sample", "2"],
    ];
    for args in steps {
        let status = rlsweep(root, args)?;
        if !status.success() {
            eprintln!("xtask: the gate failed at `rlsweep {}`", args.join(" "));
            return Ok(exit_code(status));
        }
        if args[0] == "check" {
            all_identical(Path::new(&out))?;
        }
    }
    partial_regression(root, Path::new(&out))?;
    eprintln!(
        "xtask: gate passed (sweep, report, check against {BASELINE}, verify, the planted partial regression caught)"
    );
    Ok(ExitCode::SUCCESS)
}

/// The clean gate must be *identical* in every configuration: its runs'
/// bytes do not depend on the CPU, so any other verdict means the code
/// computes something else than the baseline's.
fn all_identical(gate: &Path) -> Result<()> {
    let other: Vec<String> = verdicts(&gate.join("check.json"))?
        .into_iter()
        .filter(|(_, verdict, _)| verdict != "identical")
        .map(|(config, verdict, _)| format!("{config}: {verdict}"))
        .collect();
    if !other.is_empty() {
        bail!(
            "the gate's runs no longer give {BASELINE}'s bytes ({}): this code computes something else than the one \
             that wrote the baseline. If that is intended, refresh the baseline as README.md's *Refreshing a baseline* says",
            other.join("; ")
        );
    }
    eprintln!("xtask: every configuration of the gate is identical to {BASELINE} (same run ids, same bytes)");
    Ok(())
}

/// Copies the folder `from` into `to`, sub-folders (a run's `tb/`) included.
pub(crate) fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let dest = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_tree(&entry.path(), &dest)?;
        } else {
            std::fs::copy(entry.path(), &dest).with_context(|| format!("cannot copy {}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// The gate sweep again with [`SABOTAGED`]'s learning rates divided by 3: only
/// its runs train (the others are copied from `gate`, same ids), and the check
/// must exit 1 with that configuration *regressed* and every other as the
/// clean check of `gate` found it.
fn partial_regression(root: &Path, gate: &Path) -> Result<()> {
    let dir = root.join("target/ci-gate-partial");
    let out = fresh(&dir)?;
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs)?;
    copy_tree(&gate.join("runs"), &runs)?;
    let text = std::fs::read_to_string(root.join(SWEEP)).with_context(|| format!("cannot read {SWEEP}"))?;
    let sweep = root.join("target/ci-gate-partial.yaml");
    std::fs::write(&sweep, sabotage(&text)?)?;
    let sweep = sweep.to_string_lossy().into_owned();
    if !rlsweep(root, &["sweep", &sweep, "--out", &out])?.success() {
        bail!("the planted partial regression's sweep failed");
    }
    let status = rlsweep(root, &["check", &out, "--baseline", BASELINE])?;
    let verdicts = verdicts(&dir.join("check.json"))?;
    // The others are the gate's own runs: their verdicts must be the clean check's (*identical*).
    let clean = verdicts_of(&gate.join("check.json"))?;
    let wrong: Vec<String> = verdicts
        .iter()
        .filter(|(config, verdict, _)| {
            (config == SABOTAGED) != (verdict == "regressed")
                || (config != SABOTAGED && clean.get(config) != Some(verdict))
        })
        .map(|(c, v, _)| format!("{c}: {v}"))
        .collect();
    if status.code() != Some(1) || !wrong.is_empty() || !verdicts.iter().any(|(c, _, _)| c == SABOTAGED) {
        bail!(
            "the check missed the planted partial regression (learning rates ÷ 3 for `{SABOTAGED}`): exit {:?}, \
             expected 1 with only that configuration changed (to regressed); wrong verdicts: {}",
            status.code(),
            wrong.join("; ")
        );
    }
    eprintln!(
        "xtask: the planted partial regression (`{SABOTAGED}`, learning rates ÷ 3) is regressed, every other \
         configuration as the clean check found it"
    );
    Ok(())
}

/// One row of a check.json: configuration, verdict, Δ of the mean (when tested).
pub type Verdict = (String, String, Option<f64>);

/// The rows of a check.json.
pub fn verdicts(check_json: &Path) -> Result<Vec<Verdict>> {
    let text = std::fs::read_to_string(check_json).with_context(|| format!("cannot read {}", check_json.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", check_json.display()))?;
    let rows = json["rows"].as_array().with_context(|| format!("{} has no rows", check_json.display()))?;
    Ok(rows
        .iter()
        .map(|r| {
            let word = |key: &str| r[key].as_str().unwrap_or("?").to_owned();
            (word("config"), word("verdict"), r["delta"].as_f64())
        })
        .collect())
}

/// Verdict per configuration of a check.json.
fn verdicts_of(check_json: &Path) -> Result<std::collections::BTreeMap<String, String>> {
    Ok(verdicts(check_json)?.into_iter().map(|(config, verdict, _)| (config, verdict)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMS: &str = "name: gate\nparams:\n  actor_lr: 3e-3\n  critic_lr: 6e-3\n";

    #[test]
    fn the_sabotage_is_the_first_override_or_a_new_list() {
        let item = "  - match: {algorithm: [ddpg], replay: [uniform]}\n    set: {actor_lr: 1e-3, critic_lr: 2e-3}\n";
        assert_eq!(sabotage(PARAMS).unwrap(), format!("{PARAMS}overrides:\n{item}"));
        let own = "overrides:\n  - match: {algorithm: [d4pg]}\n    set: {d4pg: {atoms: 21}}\nreport: {}\n";
        let got = sabotage(&format!("{PARAMS}{own}")).unwrap();
        assert_eq!(
            got,
            format!("{PARAMS}overrides:\n{item}  - match: {{algorithm: [d4pg]}}\n    set: {{d4pg: {{atoms: 21}}}}\nreport: {{}}\n")
        );
        assert!(sabotage(&format!("{PARAMS}overrides: []\n")).is_err(), "an inline list is refused");
    }
}

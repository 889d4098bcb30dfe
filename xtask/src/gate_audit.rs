//! `cargo xtask gate-audit`: does the regression gate catch real bugs?
//!
//! Each patch in `xtask/gate-audit/` plants one realistic bug. For the
//! unpatched tree first (the control: it must pass), then each patch in turn,
//! the audit applies it to a copy of the working tree, builds rlsweep there
//! into the workspace's own `target/` (so only rlsweep recompiles; the binary
//! is copied aside, and the workspace's own is rebuilt at the end), runs every
//! audited gate sweep from scratch and checks it against that gate's
//! committed baseline. A bug is *caught* when the check exits 1. The tables go
//! to stdout and to `target/gate-audit/audit.md`; `--tables` makes them again
//! from the check.json files of the last audit, without building or training.

use crate::{exit_code, gate};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The folder of the bug patches.
const PATCHES: &str = "xtask/gate-audit";

/// A gate: its sweep file and committed baseline.
struct Gate {
    name: &'static str,
    sweep: &'static str,
    baseline: &'static str,
}

/// The gate of `cargo xtask test`, and the small 4-seed smoke sweep with its
/// older baseline, for comparison.
const GATES: [Gate; 2] = [
    Gate { name: "gate", sweep: gate::SWEEP, baseline: gate::BASELINE },
    Gate { name: "smoke", sweep: "sweeps/smoke.yaml", baseline: "sweeps/baselines/smoke.json" },
];

/// One audited tree: the control or one bug.
struct Outcome {
    bug: String,
    /// Per gate: whether the check caught the bug, and its rows.
    gates: Vec<(bool, Vec<gate::Verdict>)>,
}

/// Runs the audit over the patches named in `args` (all when none), or with
/// `--tables` only makes its tables again.
pub fn run(root: &Path, args: &[String]) -> Result<ExitCode> {
    let tables_only = args.iter().any(|a| a == "--tables");
    let only: Vec<String> = args.iter().filter(|a| *a != "--tables").cloned().collect();
    let mut patches = bug_patches(root)?;
    let name = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if let Some(unknown) = only.iter().find(|o| !patches.iter().any(|p| &name(p) == *o)) {
        let names: Vec<String> = patches.iter().map(|p| name(p)).collect();
        bail!("no bug patch `{unknown}` in {PATCHES}; valid choices: {}", names.join(", "));
    }
    patches.retain(|p| only.is_empty() || only.contains(&name(p)));

    let work = root.join("target/gate-audit");
    if tables_only {
        return write_tables(&work, &stored_outcomes(&work, &patches)?);
    }
    let tree = work.join("tree");
    copy_tree(root, &tree)?;
    let mut outcomes = Vec::new();
    for patch in std::iter::once(None).chain(patches.iter().map(Some)) {
        // `control` names the unpatched tree's binary and run folders.
        let key = patch.map_or("control".to_owned(), |p| name(p));
        let bug = patch.map_or("(none: the control)".to_owned(), |p| name(p));
        eprintln!("xtask: gate-audit: {bug}");
        if let Some(p) = patch {
            git_apply(&tree, p, false)?;
        }
        let built = build(root, &tree, &work.join("bin").join(&key));
        if let Some(p) = patch {
            git_apply(&tree, p, true)?;
        }
        let binary = built?;
        let mut gates = Vec::new();
        for g in &GATES {
            let out = work.join("runs").join(g.name).join(&key);
            if out.exists() {
                std::fs::remove_dir_all(&out)?;
            }
            let out_s = out.to_string_lossy().into_owned();
            let sweep = Command::new(&binary).args(["sweep", g.sweep, "--out", &out_s]).current_dir(root).status()?;
            // A sweep whose runs fail exits 1 and still writes them: the check counts failures.
            if !out.join("plan.json").exists() {
                bail!("`rlsweep sweep {}` wrote no plan (exit {:?})", g.sweep, sweep.code());
            }
            let check =
                Command::new(&binary).args(["check", &out_s, "--baseline", g.baseline]).current_dir(root).status()?;
            if !matches!(check.code(), Some(0 | 1)) {
                bail!("`rlsweep check` of {} failed (exit {:?})", out.display(), check.code());
            }
            gates.push(caught(gate::verdicts(&out.join("check.json"))?));
        }
        outcomes.push(Outcome { bug, gates });
    }
    // The last build left the patched binary in target/release: put the workspace's back.
    let restored = crate::cargo(root, &crate::BUILD_RLSWEEP)?;
    if restored != ExitCode::SUCCESS {
        bail!("cannot rebuild the workspace's own rlsweep after the audit");
    }
    write_tables(&work, &outcomes)
}

/// Whether a check's rows catch the bug (some configuration regressed: the
/// check exits 1), with the rows.
fn caught(verdicts: Vec<gate::Verdict>) -> (bool, Vec<gate::Verdict>) {
    (verdicts.iter().any(|(_, v, _)| v == "regressed"), verdicts)
}

/// The outcomes of the last audit, from its check.json files.
fn stored_outcomes(work: &Path, patches: &[PathBuf]) -> Result<Vec<Outcome>> {
    let mut outcomes = Vec::new();
    let names = std::iter::once("control".to_owned())
        .chain(patches.iter().map(|p| p.file_stem().unwrap_or_default().to_string_lossy().into_owned()));
    for name in names {
        let mut gates = Vec::new();
        for g in &GATES {
            gates.push(caught(gate::verdicts(&work.join("runs").join(g.name).join(&name).join("check.json"))?));
        }
        let bug = if name == "control" { "(none: the control)".to_owned() } else { name };
        outcomes.push(Outcome { bug, gates });
    }
    Ok(outcomes)
}

/// Prints the tables and writes them to `audit.md`; exit 1 when the control
/// does not pass its own gates (then the audit means nothing).
fn write_tables(work: &Path, outcomes: &[Outcome]) -> Result<ExitCode> {
    let text = tables(outcomes);
    print!("{text}");
    std::fs::write(work.join("audit.md"), &text)?;
    eprintln!("xtask: gate-audit: tables written to {}", work.join("audit.md").display());
    if outcomes.first().is_some_and(|o| o.gates.iter().any(|(caught, _)| *caught)) {
        eprintln!("xtask: gate-audit: the unpatched tree does not pass its own gates: the audit means nothing");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// One markdown table per gate: bug, verdict and Δ of the mean per
/// configuration, caught or not.
fn tables(outcomes: &[Outcome]) -> String {
    let mut out = String::new();
    for (g, gate) in GATES.iter().enumerate() {
        let configs: Vec<String> =
            outcomes.first().map(|o| o.gates[g].1.iter().map(|(c, _, _)| c.clone()).collect()).unwrap_or_default();
        let short: Vec<String> = configs.iter().map(|c| short_label(c)).collect();
        let _ = writeln!(
            out,
            "\n{} ({} against {}): verdict, Δ of the mean final return\n",
            gate.name, gate.sweep, gate.baseline
        );
        let _ = writeln!(out, "| bug | {} | caught |", short.join(" | "));
        let _ = writeln!(out, "|---|{}---|", "---|".repeat(configs.len()));
        for o in outcomes {
            let (caught, verdicts) = &o.gates[g];
            let by_config: BTreeMap<&str, (&str, Option<f64>)> =
                verdicts.iter().map(|(c, v, d)| (c.as_str(), (v.as_str(), *d))).collect();
            let cells: Vec<String> = configs
                .iter()
                .map(|c| match by_config.get(c.as_str()) {
                    Some((v, Some(d))) if *v != "identical" => {
                        format!("{} {d:+.0}", if *v == "regressed" { "**regressed**" } else { v })
                    }
                    Some((v, _)) => (*v).to_owned(),
                    None => "—".to_owned(),
                })
                .collect();
            let _ = writeln!(out, "| {} | {} | {} |", o.bug, cells.join(" | "), if *caught { "**yes**" } else { "no" });
        }
    }
    out
}

/// `algorithm=sac_autotune replay=prioritized` → `sac_autotune·prioritized`.
fn short_label(label: &str) -> String {
    label.split(' ').map(|kv| kv.split_once('=').map_or(kv, |(_, v)| v)).collect::<Vec<_>>().join("·")
}

/// Copies the working tree's files (tracked, and untracked ones git does not
/// ignore) into `to`, fresh.
fn copy_tree(root: &Path, to: &Path) -> Result<()> {
    if to.exists() {
        std::fs::remove_dir_all(to)?;
    }
    let listed = Command::new("git")
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard"])
        .current_dir(root)
        .output()
        .context("cannot run git ls-files")?;
    if !listed.status.success() {
        bail!("git ls-files failed: the audit copies the working tree of a git checkout");
    }
    for file in listed.stdout.split(|&b| b == 0).filter(|f| !f.is_empty()) {
        let rel = Path::new(std::str::from_utf8(file).context("a file name that is not UTF-8")?);
        let (from, dest) = (root.join(rel), to.join(rel));
        if !from.is_file() {
            continue; // deleted in the working tree
        }
        std::fs::create_dir_all(dest.parent().expect("a file has a parent"))?;
        std::fs::copy(&from, &dest).with_context(|| format!("cannot copy {}", from.display()))?;
    }
    Ok(())
}

/// The bug patches of PATCHES, sorted by name.
fn bug_patches(root: &Path) -> Result<Vec<PathBuf>> {
    let mut patches: Vec<PathBuf> = std::fs::read_dir(root.join(PATCHES))
        .with_context(|| format!("cannot read {PATCHES}"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "patch"))
        .collect();
    patches.sort();
    Ok(patches)
}

/// `git apply [-R] PATCH` in `tree`.
fn git_apply(tree: &Path, patch: &Path, reverse: bool) -> Result<()> {
    let mut command = Command::new("git");
    command.arg("apply");
    if reverse {
        command.arg("-R");
    }
    // The tree lies inside the workspace's checkout: without a ceiling, git would
    // apply the patch relative to that repository and skip every path outside the tree.
    let ceiling = tree.parent().expect("the tree has a parent");
    let status = command
        .arg(patch)
        .env("GIT_CEILING_DIRECTORIES", ceiling)
        .current_dir(tree)
        .status()
        .context("cannot run git apply")?;
    if !status.success() {
        bail!("{} does not apply{} to the working tree", patch.display(), if reverse { " in reverse" } else { "" });
    }
    Ok(())
}

/// Builds rlsweep from `tree` into the workspace's `target/` and copies the
/// binary to `to`. `LIBTORCH` is the string `.cargo/config.toml` gives the
/// workspace's own builds, so libtorch's bindings are not rebuilt.
fn build(root: &Path, tree: &Path, to: &Path) -> Result<PathBuf> {
    let target = root.join("target");
    let status = crate::cargo_command()
        .args(crate::BUILD_RLSWEEP)
        .env("CARGO_TARGET_DIR", &target)
        .env("LIBTORCH", target.join("libtorch"))
        .current_dir(tree)
        .status()
        .context("cannot run cargo")?;
    if !status.success() {
        bail!("the patched tree does not build (exit {:?})", exit_code(status));
    }
    std::fs::create_dir_all(to.parent().expect("a file has a parent"))?;
    std::fs::copy(target.join("release/rlsweep"), to)?;
    Ok(to.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bug_patch_applies_to_the_code_as_it_is() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace root");
        let patches = bug_patches(root).unwrap();
        assert!(patches.len() >= 10, "the audit's bugs are in {PATCHES}");
        for patch in patches {
            let checked =
                Command::new("git").args(["apply", "--check"]).arg(&patch).current_dir(root).output().unwrap();
            assert!(
                checked.status.success(),
                "{} no longer applies (rewrite it for the code as it is): {}",
                patch.display(),
                String::from_utf8_lossy(&checked.stderr)
            );
        }
    }
}

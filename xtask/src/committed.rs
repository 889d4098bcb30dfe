//! The committed sweep folders of `reports/` (each holding a plan.json): what
//! the repository claims must still follow from what it holds. For each one,
//! in a copy under target/: every file matches its manifest.json, the report
//! re-made from the stored runs gives the committed summary CSVs byte for byte,
//! and `rlsweep verify --sample 1` re-runs one run to the same bytes — when the
//! runs were trained by a binary that computes the same trajectories; when not,
//! it says so and how to refresh them.

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The sweep folders git tracks under `reports/` (a tracked plan.json), sorted;
/// folders a sweep is writing, not committed, are not among them.
fn committed(root: &Path) -> Result<Vec<PathBuf>> {
    let listed = Command::new("git")
        .args(["ls-files", "-z", "--", "reports"])
        .current_dir(root)
        .output()
        .context("cannot run git ls-files")?;
    if !listed.status.success() {
        bail!("git ls-files failed: the committed reports are found through git");
    }
    let mut dirs: Vec<PathBuf> = listed
        .stdout
        .split(|&b| b == 0)
        .filter_map(|f| std::str::from_utf8(f).ok())
        .filter_map(|f| f.strip_suffix("/plan.json"))
        .filter(|d| d.matches('/').count() == 1)
        .map(|d| root.join(d))
        .collect();
    dirs.sort();
    dirs.dedup();
    Ok(dirs)
}

fn sha256(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

/// Every file manifest.json lists, with the SHA-256 it lists; the differences.
fn manifest_problems(dir: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).context("no manifest.json")?;
    let manifest: serde_json::Value = serde_json::from_str(&text).context("manifest.json does not parse")?;
    let files = manifest["sha256"].as_object().context("manifest.json has no `sha256` map")?;
    let mut problems = Vec::new();
    for (file, hash) in files {
        let path = dir.join(file);
        if !path.is_file() {
            problems.push(format!("{file}: missing"));
        } else if Some(sha256(&path)?.as_str()) != hash.as_str() {
            problems.push(format!("{file}: SHA-256 differs from manifest.json"));
        }
    }
    Ok(problems)
}

/// Runs the check on every committed sweep folder; fails on the first that does not hold.
pub fn check(root: &Path) -> Result<()> {
    let rlsweep = root.join("target/release/rlsweep");
    let dirs = committed(root)?;
    if dirs.is_empty() {
        eprintln!("xtask: no sweep folder is committed under reports/");
    }
    for dir in dirs {
        let name = dir.file_name().expect("a folder name").to_string_lossy().into_owned();
        let problems = manifest_problems(&dir)?;
        if !problems.is_empty() {
            bail!("reports/{name}: its files do not match its manifest.json:\n  {}", problems.join("\n  "));
        }
        let copy = root.join("target/committed-check").join(&name);
        if copy.exists() {
            std::fs::remove_dir_all(&copy)?;
        }
        crate::gate::copy_tree(&dir, &copy)?;
        let status = Command::new(&rlsweep).arg("report").arg(&copy).status().context("cannot run rlsweep report")?;
        if !status.success() {
            bail!("reports/{name}: `rlsweep report` of a copy failed");
        }
        let mut differ = Vec::new();
        for entry in std::fs::read_dir(dir.join("summary"))? {
            let file = entry?.file_name();
            if sha256(&dir.join("summary").join(&file))? != sha256(&copy.join("summary").join(&file))? {
                differ.push(file.to_string_lossy().into_owned());
            }
        }
        if !differ.is_empty() {
            bail!(
                "reports/{name}: the report re-made from its runs differs in summary/{} (re-make it: \
                 `target/release/rlsweep report reports/{name}`, and commit)",
                differ.join(", summary/")
            );
        }
        // The re-made page warns when the runs came from another trajectory version.
        let page = std::fs::read_to_string(copy.join("index.html"))?;
        if page.contains("id=\"stale-runs\"") {
            eprintln!(
                "xtask: reports/{name}: its runs were trained by another trajectory version than this rlsweep computes, \
                 so `verify` cannot reproduce them; refresh with `cargo xtask sweep sweeps/{name}.yaml --rerun-stale` \
                 and commit the folder"
            );
            continue;
        }
        let out = Command::new(&rlsweep)
            .args(["verify", &copy.to_string_lossy(), "--sample", "1"])
            .status()
            .context("cannot run rlsweep verify")?;
        if !out.success() {
            bail!("reports/{name}: `rlsweep verify --sample 1` did not reproduce the committed run");
        }
        eprintln!("xtask: reports/{name}: manifest holds, summary CSVs re-made byte for byte, one run reproduced");
    }
    Ok(())
}

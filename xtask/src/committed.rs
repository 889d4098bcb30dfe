//! The committed sweep folders of `reports/` (each holding a plan.json): what
//! the repository claims must still follow from what it holds. For each one,
//! in a copy under target/: every file matches its manifest.json (but those
//! .gitignore leaves out of the commit, the runs' TensorBoard files), the report
//! re-made from the stored runs gives the committed summary CSVs byte for byte,
//! and `rlsweep verify --sample 2 --episodes 30` re-runs the first 30 episodes
//! of two runs to the same bytes as their first rows (a run's first episodes
//! do not depend on its length; a whole MountainCar run takes minutes; a
//! folder of pixel runs, their first 7, see [`rerun_episodes`]) — when the
//! runs were trained by a binary that computes the same trajectories; when not,
//! it says so and how to refresh them. Runs of this binary's numerics version
//! re-run to the same bytes on any CPU.

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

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

/// Of `files` (relative to `dir`), those git ignores: left out of the commit on purpose.
fn ignored(root: &Path, dir: &Path, files: &[&String]) -> Result<BTreeSet<String>> {
    let mut child = Command::new("git")
        .args(["check-ignore", "--no-index", "--stdin", "-z"])
        .current_dir(root)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .context("cannot run git check-ignore")?;
    let rel = dir.strip_prefix(root).unwrap_or(dir);
    let mut input = Vec::new();
    for f in files {
        input.extend_from_slice(rel.join(f.as_str()).to_string_lossy().as_bytes());
        input.push(0);
    }
    let mut stdin = child.stdin.take().expect("stdin is piped");
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child.wait_with_output()?;
    writer.join().expect("the writer thread does not panic")?;
    Ok(out
        .stdout
        .split(|&b| b == 0)
        .filter_map(|p| std::str::from_utf8(p).ok())
        .filter_map(|p| Path::new(p).strip_prefix(rel).ok())
        .map(|p| p.to_string_lossy().into_owned())
        .collect())
}

/// Every file manifest.json lists, with the SHA-256 it lists: the differences,
/// and how many listed files git ignores (left out of the commit: not checked).
fn manifest_problems(root: &Path, dir: &Path) -> Result<(Vec<String>, usize)> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).context("no manifest.json")?;
    let manifest: serde_json::Value = serde_json::from_str(&text).context("manifest.json does not parse")?;
    let files = manifest["sha256"].as_object().context("manifest.json has no `sha256` map")?;
    let left_out = ignored(root, dir, &files.keys().collect::<Vec<_>>())?;
    let mut problems = Vec::new();
    for (file, hash) in files.iter().filter(|(f, _)| !left_out.contains(f.as_str())) {
        let path = dir.join(file);
        if !path.is_file() {
            problems.push(format!("{file}: missing"));
        } else if Some(sha256(&path)?.as_str()) != hash.as_str() {
            problems.push(format!("{file}: SHA-256 differs from manifest.json"));
        }
    }
    Ok((problems, left_out.len()))
}

/// How many first episodes of a folder's two sampled runs `verify` re-runs: 30,
/// but 7 in a folder holding pixel runs (a tenth of a second an update, minutes
/// a run's 30 episodes) — in pixels-pendulum, updates begin after 500
/// transitions of 100 agent steps an episode, so 7 episodes hold a test phase
/// and 200 updates through the encoder.
fn rerun_episodes(dir: &Path) -> Result<usize> {
    let plan = dir.join("plan.json");
    let text = std::fs::read_to_string(&plan).with_context(|| format!("cannot read {}", plan.display()))?;
    let plan: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", plan.display()))?;
    let runs = plan["runs"].as_array().map(Vec::as_slice).unwrap_or_default();
    let pixels = runs.iter().any(|r| r["spec"]["observation"] == "pixels");
    Ok(if pixels { 7 } else { 30 })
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
        let (problems, left_out) = manifest_problems(root, &dir)?;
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
        let episodes = rerun_episodes(&dir)?;
        let out = Command::new(&rlsweep)
            .args(["verify", &copy.to_string_lossy(), "--sample", "2", "--episodes", &episodes.to_string()])
            .stderr(Stdio::inherit())
            .output()
            .context("cannot run rlsweep verify")?;
        let said = String::from_utf8_lossy(&out.stdout);
        print!("{said}");
        if !out.status.success() {
            bail!(
                "reports/{name}: `rlsweep verify --sample 2 --episodes {episodes}` did not reproduce the \
                 committed runs"
            );
        }
        // A run of another numerics version cannot be compared byte for byte (verify says so).
        let rerun = if said.lines().any(|l| l.starts_with("not comparable")) {
            format!(
                "two runs' first {episodes} episodes re-run, not comparable byte for byte: trained with another \
                 numerics version"
            )
        } else {
            format!("two runs' first {episodes} episodes reproduced, same bytes")
        };
        eprintln!(
            "xtask: reports/{name}: manifest holds ({left_out} listed files left out of the commit, as .gitignore \
             says), summary CSVs re-made byte for byte, {rerun}"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_of_pixel_runs_re_runs_fewer_episodes() {
        let reports = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace root").join("reports");
        assert_eq!(rerun_episodes(&reports.join("pixels-pendulum")).unwrap(), 7);
        assert_eq!(rerun_episodes(&reports.join("pendulum")).unwrap(), 30);
    }
}

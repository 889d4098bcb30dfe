//! The report in a real browser: headless Chromium opens index.html from a
//! file:// URL; the DOM must hold every figure (non-empty inline SVG) and every
//! table with its rows. A screenshot is kept in target/test-artifacts/.
//!
//! `cargo xtask test` installs Debian's chromium when absent and sets
//! RLSWEEP_REQUIRE_BROWSER=1, so there the test cannot be skipped; under a
//! plain `cargo test` without chromium it says so and passes.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

const SWEEP: &str = "
name: browser
description: Browser test <of> the report & its tables
seeds: 4
grid:
  algorithm: [ddpg, sac]
  replay: [uniform, prioritized]
params:
  episodes: 60
";

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"].iter().find_map(|name| {
        let out = Command::new("which").arg(name).output().ok()?;
        out.status.success().then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
    })
}

fn headless(browser: &Path, profile: &Path, extra: &[&str], url: &str) -> std::process::Output {
    Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"])
        .args(["--disable-component-update", "--disable-sync", "--disable-quic"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs")
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(std::env::var_os("RLSWEEP_REQUIRE_BROWSER").is_none(), "chromium is required here but not installed");
        eprintln!("skipped: no chromium on PATH (`cargo xtask test` installs it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut runs = common::learning_curves(12, 60, 0.0);
    runs.extend(common::learning_curves(3, 60, 300.0));
    runs[5].failed = true;
    common::synthetic_folder(dir.path(), SWEEP, &runs);
    let written = rlsweep::report::report(dir.path()).unwrap();
    let url = format!("file://{}", written.index.display());

    let profile = tempfile::tempdir().unwrap();
    let out = headless(&browser, profile.path(), &["--dump-dom"], &url);
    let dom = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success() && dom.contains("</html>"),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Every figure is there, with a non-empty SVG.
    let figures: Vec<&str> = dom.split("<figure").skip(1).collect();
    // 4 configurations × 3 metrics, 3 overlays, the IQM plot and the performance profile.
    assert_eq!(figures.len(), 4 * 3 + 3 + 2, "figures in the DOM");
    for f in &figures {
        let svg = &f[f.find("<svg").expect("an inline SVG")..f.find("</svg>").expect("a closed SVG")];
        assert!(svg.matches("<polyline").count() + svg.matches("<rect").count() >= 2, "an empty figure");
        assert!(svg.contains("<text"), "a figure without labels");
    }
    // Every table has its rows.
    let table_rows = |id: &str| -> usize {
        let start = dom.find(&format!("id=\"{id}\"")).unwrap_or_else(|| panic!("no table {id}"));
        let end = start + dom[start..].find("</table>").unwrap();
        dom[start..end].matches("<tr").count() - 1
    };
    assert_eq!(table_rows("final-returns"), 4);
    assert_eq!(table_rows("comparisons-table"), 4 * 3);
    assert_eq!(table_rows("durations-table"), 4);
    assert!(table_rows("hyperparameters-table") > 20);
    assert_eq!(table_rows("runs-table"), 16);
    assert_eq!(table_rows("provenance-table") + 1, 5, "provenance has no header row");
    assert!(dom.contains("Browser test &lt;of&gt; the report &amp; its tables"), "text is escaped");
    assert!(dom.contains("failed: non-finite"), "failed runs are listed");

    // A screenshot, as a test artifact.
    let artifacts = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts");
    std::fs::create_dir_all(&artifacts).unwrap();
    let shot = artifacts.join("report.png");
    let _ = std::fs::remove_file(&shot);
    let out = headless(
        &browser,
        profile.path(),
        &[&format!("--screenshot={}", shot.display()), "--window-size=1200,2400"],
        &url,
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let png = std::fs::read(&shot).expect("a screenshot");
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG"), "screenshot of {} bytes", png.len());
}

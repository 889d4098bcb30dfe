//! The report in a real browser: headless Chromium opens index.html from a
//! file:// URL with every network request sent to a dead proxy; the DOM must
//! hold every figure (non-empty inline SVG, the interactive ones drawn by the
//! page's script) and every table with its rows. A copy of the page with a
//! driver script appended clicks a legend entry, changes the group-by, hovers,
//! drags to zoom and shows the runs, and writes what the page did into the DOM.
//! A screenshot is kept in target/test-artifacts/.
//!
//! `cargo xtask test` installs Debian's chromium when absent and sets
//! RLSWEEP_REQUIRE_BROWSER=1, so there the test cannot be skipped; under a
//! plain `cargo test` without chromium it says so and passes.

use crate::common;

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
        // Network off: every request goes to a proxy nobody listens on.
        .args(["--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs")
}

/// Chromium, or `None` (the test then passes, saying so) unless `cargo xtask test` requires it.
fn browser_or_skip() -> Option<PathBuf> {
    let browser = chromium();
    if browser.is_none() {
        assert!(std::env::var_os("RLSWEEP_REQUIRE_BROWSER").is_none(), "chromium is required here but not installed");
        eprintln!("skipped: no chromium on PATH (`cargo xtask test` installs it)");
    }
    browser
}

/// What every driver may call: `report(r)` writes what it found where
/// [`driven`] reads it; `hoverAndZoom(chart, r)` hovers the middle of a
/// chart's plot, drags from 30% to 60% of its width and double-clicks,
/// recording the tooltip and the first x tick before, zoomed and reset.
const HELPERS: &str = r#"
function report(r) {
  var pre = document.createElement("pre");
  pre.id = "driver";
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
}
function hoverAndZoom(chart, r) {
  var svg = chart.querySelector("svg.plot"), box = svg.getBoundingClientRect();
  var firstTick = function () { return chart.querySelector("svg.plot text.xtick").textContent; };
  var at = function (fx) { return { clientX: box.left + box.width * fx, clientY: box.top + box.height * 0.5, bubbles: true }; };
  svg.dispatchEvent(new MouseEvent("mousemove", at(0.5)));
  var tip = chart.querySelector(".tooltip");
  r.tooltipShown = !tip.hidden;
  r.tooltip = tip.textContent;
  r.ticksBefore = firstTick();
  svg.dispatchEvent(new MouseEvent("mousedown", at(0.3)));
  svg.dispatchEvent(new MouseEvent("mousemove", at(0.6)));
  svg.dispatchEvent(new MouseEvent("mouseup", at(0.6)));
  r.ticksZoomed = firstTick();
  svg.dispatchEvent(new MouseEvent("dblclick", at(0.5)));
  r.ticksReset = firstTick();
}
"#;

/// Opens a copy of the page `index` with `driver` (a script ending the body)
/// in headless Chromium; what the driver wrote into `<pre id="driver">`.
fn driven(browser: &Path, profile: &Path, index: &Path, driver: &str, extra: &[&str]) -> serde_json::Value {
    let page = std::fs::read_to_string(index).unwrap();
    let copy = index.with_file_name("driven.html");
    let prelude = format!("<script>{HELPERS}</script>");
    std::fs::write(&copy, page.replace("</body>", &format!("{prelude}{driver}"))).unwrap();
    let out = headless(browser, profile, &[&["--dump-dom"], extra].concat(), &format!("file://{}", copy.display()));
    let dom = String::from_utf8_lossy(&out.stdout).into_owned();
    let start = dom.find("<pre id=\"driver\">").expect("the driver ran") + "<pre id=\"driver\">".len();
    let json = dom[start..start + dom[start..].find("</pre>").unwrap()]
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let Some(browser) = browser_or_skip() else { return };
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
    // 4 configurations × 3 metrics, 3 interactive overlays, the IQM curves, the
    // final-return aggregates and the performance profile.
    assert_eq!(figures.len(), 4 * 3 + 3 + 3, "figures in the DOM");
    assert_eq!(dom.matches("class=\"figure interactive\"").count(), 3, "interactive overlays");
    for f in &figures {
        // The figure's plot, not a legend swatch.
        let start = f.match_indices("<svg").map(|(i, _)| i).find(|&i| !f[i..].starts_with("<svg class=\"swatch\""));
        let f = &f[start.expect("an inline SVG")..];
        let svg = &f[..f.find("</svg>").expect("a closed SVG")];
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
    assert_eq!(table_rows("aggregates-table"), 4);
    assert!(dom.contains("DDPG · prioritized"), "labels read as grid values");
    assert!(dom.contains("id=\"toc\""), "a table of contents");
    // Self-contained: nothing is loaded from anywhere.
    let html = std::fs::read_to_string(&written.index).unwrap();
    assert!(
        !html.contains(" src=") && !html.contains("href=\"http") && !html.contains("@import"),
        "an external reference"
    );
    assert_eq!(table_rows("provenance-table") + 1, 5, "provenance has no header row");
    assert!(dom.contains("Browser test &lt;of&gt; the report &amp; its tables"), "text is escaped");
    assert!(dom.contains("failed: non-finite"), "failed runs are listed");

    interactions(&browser, profile.path(), &written.index);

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

/// Drives the first interactive chart (train return) through the page's own
/// event handlers and returns what it recorded.
const DRIVER: &str = r#"<script>
(function () {
  var r = {}, chart = document.querySelector('div.ichart[data-metric="return"]');
  var visible = function () { return chart.querySelectorAll("polyline.mean").length; };
  r.initial = visible();
  chart.querySelector(".legend-item").click();
  r.afterToggle = visible();
  r.offClass = chart.querySelector(".legend-item").className;
  chart.querySelector(".legend-item").click();
  r.afterToggleBack = visible();
  hoverAndZoom(chart, r);
  var replay = chart.querySelector('input.groupby[data-axis="replay"]');
  replay.checked = false;
  replay.dispatchEvent(new Event("change"));
  r.afterGroupBy = visible();
  r.groups = Array.prototype.map.call(chart.querySelectorAll(".legend-item"), function (e) { return e.getAttribute("data-label"); });
  var runs = chart.querySelector("input.show-runs");
  runs.checked = true;
  runs.dispatchEvent(new Event("change"));
  r.runCurves = chart.querySelectorAll("polyline.run").length;
  var steps = chart.querySelector("select.xaxis");
  steps.value = "steps";
  steps.dispatchEvent(new Event("change"));
  var labels = function () { return Array.prototype.map.call(chart.querySelectorAll("svg.plot text"), function (t) { return t.textContent; }); };
  r.xLabel = labels().filter(function (t) { return t === "environment steps"; }).length;
  steps.value = "time";
  steps.dispatchEvent(new Event("change"));
  r.timeLabel = labels().filter(function (t) { return t.indexOf("wall-clock") === 0; }).length;
  var xticks = chart.querySelectorAll("svg.plot text.xtick");
  r.lastTimeTick = xticks[xticks.length - 1].textContent;
  report(r);
})();
</script></body>"#;

fn interactions(browser: &Path, profile: &Path, index: &Path) {
    let r = driven(browser, profile, index, DRIVER, &["--window-size=1200,2400"]);
    assert_eq!(r["initial"], 4, "one series per configuration: {r}");
    assert_eq!(r["afterToggle"], 3, "clicking a legend entry hides its series: {r}");
    assert!(r["offClass"].as_str().unwrap().contains("off"), "{r}");
    assert_eq!(r["afterToggleBack"], 4, "a second click shows it again: {r}");
    assert_eq!(r["tooltipShown"], true, "hovering shows the tooltip: {r}");
    let tip = r["tooltip"].as_str().unwrap();
    assert!(
        tip.starts_with("episode ") && tip.matches("n=").count() == 4 && tip.contains("σ") && tip.contains("max"),
        "{tip}"
    );
    assert_ne!(r["ticksZoomed"], r["ticksBefore"], "dragging zooms: {r}");
    assert_eq!(r["ticksReset"], r["ticksBefore"], "a double click zooms out: {r}");
    assert_eq!(r["afterGroupBy"], 2, "without replay in the group-by, one series per algorithm: {r}");
    assert_eq!(r["groups"], serde_json::json!(["DDPG", "SAC"]), "{r}");
    // 15 stored runs, one failed: 14 complete runs' curves.
    assert_eq!(r["runCurves"], 14, "every complete run's own curve: {r}");
    assert_eq!(r["xLabel"], 1, "x by environment steps: {r}");
    assert_eq!(r["timeLabel"], 1, "x by wall-clock time: {r}");
    // 60 episodes, each ending 0.5 s after the last: the time axis ends at 30 s.
    assert_eq!(r["lastTimeTick"], "30", "{r}");
}

/// Measures the first screen of a page: where the final-return table and the
/// first overlay end, what the overlay drew, and the table rows above the first figure.
const FIRST_SCREEN: &str = r##"<script>
(function () {
  var r = {}, fig = document.querySelector("figure.interactive"), plot = fig.querySelector("svg.plot");
  r.tableBottom = document.getElementById("final-returns").getBoundingClientRect().bottom + window.scrollY;
  r.plotBottom = plot.getBoundingClientRect().bottom + window.scrollY;
  r.metric = fig.querySelector("div.ichart").getAttribute("data-metric");
  r.configurations = plot.querySelectorAll("polyline.mean:not(.reference)").length;
  r.references = plot.querySelectorAll("polyline.reference").length;
  var first = document.querySelector("figure");
  r.rowsBefore = Array.prototype.filter.call(document.querySelectorAll("tr"), function (tr) {
    return tr.compareDocumentPosition(first) & Node.DOCUMENT_POSITION_FOLLOWING;
  }).length;
  r.everyEpisodeRows = document.querySelectorAll("#reference-details tr").length;
  report(r);
})();
</script></body>"##;

/// The committed Pendulum report, re-made by this rlsweep from a copy of its
/// runs: its first 1,000 pixels hold the final-return table and the drawn
/// overlay of the test return beside the study's curves.
#[test]
fn the_committed_pendulum_report_answers_on_its_first_screen() {
    let Some(browser) = browser_or_skip() else { return };
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/pendulum");
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("pendulum");
    let cp = Command::new("cp").arg("-r").arg(&committed).arg(&copy).status().unwrap();
    assert!(cp.success());
    let written = rlsweep::report::report(&copy).unwrap();
    for csv in ["final_stats.csv", "references.csv", "tests.csv"] {
        assert_eq!(
            std::fs::read(copy.join("summary").join(csv)).unwrap(),
            std::fs::read(committed.join("summary").join(csv)).unwrap(),
            "{csv} re-made byte for byte"
        );
    }
    let profile = tempfile::tempdir().unwrap();
    let r = driven(&browser, profile.path(), &written.index, FIRST_SCREEN, &["--window-size=1200,1000"]);
    assert!(r["tableBottom"].as_f64().unwrap() <= 1000.0, "the final-return table ends below 1,000 px: {r}");
    assert!(r["plotBottom"].as_f64().unwrap() <= 1000.0, "the overlay ends below 1,000 px: {r}");
    assert_eq!(r["metric"], "test_return", "the first overlay is the test return: {r}");
    assert_eq!(r["configurations"], 6, "every configuration drawn: {r}");
    assert_eq!(r["references"], 4, "the study's four test curves drawn beside them: {r}");
    assert!(r["rowsBefore"].as_u64().unwrap() <= 50, "table rows before the first figure: {r}");
    assert!(r["everyEpisodeRows"].as_u64().unwrap() > 1_000, "every episode is still one click away: {r}");
}

/// Ticks *runs* on a page whose runs' curves are in its sidecar script, and
/// records what was drawn once the script has loaded from disk.
const SIDECAR: &str = r##"<script>
(function () {
  var chart = document.querySelector('div.ichart[data-metric="return"]');
  var runs = chart.querySelector("input.show-runs");
  runs.checked = true;
  runs.dispatchEvent(new Event("change"));
  var r = { before: chart.querySelectorAll("polyline.run").length };
  window.addEventListener("load", function () {
    r.after = chart.querySelectorAll("polyline.run").length;
    r.note = (chart.querySelector(".runs-note") || {}).textContent || "";
    r.means = chart.querySelectorAll("polyline.mean").length;
    report(r);
  });
})();
</script></body>"##;

/// Many long runs: their own curves go to runs.js beside the page, loaded
/// from disk (no server) when *runs* is ticked, at most 300 drawn at once.
#[test]
fn runs_curves_in_a_sidecar_load_from_disk_when_asked_for() {
    let Some(browser) = browser_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sweep = SWEEP.replace("seeds: 4", "seeds: 80").replace("episodes: 60", "episodes: 400");
    let runs: Vec<_> = (0..4).flat_map(|c| common::learning_curves(80, 400, 100.0 * c as f64)).collect();
    common::synthetic_folder(dir.path(), &sweep, &runs);
    let written = rlsweep::report::report(dir.path()).unwrap();
    assert!(dir.path().join("runs.js").is_file(), "320 runs × 400 episodes: the curves go beside the page");
    let page = std::fs::read_to_string(&written.index).unwrap();
    assert!(!page.contains("\"runs\":{"), "the runs' curves are not in the page");
    let profile = tempfile::tempdir().unwrap();
    let r = driven(&browser, profile.path(), &written.index, SIDECAR, &["--virtual-time-budget=10000"]);
    assert_eq!(r["before"], 0, "nothing drawn before the sidecar loads: {r}");
    assert_eq!(r["after"], 300, "at most 300 runs drawn once it has: {r}");
    assert!(r["note"].as_str().unwrap().contains("300 of 320 runs drawn"), "{r}");
    assert_eq!(r["means"], 4, "every configuration's mean: {r}");
}

/// On a page of many configurations: what is drawn at first, after a legend
/// click, a hover, a drag and a double click, without the finest axis in the
/// group-by, and with the runs' curves once their sidecar has loaded.
const AT_SCALE: &str = r##"<script>
(function () {
  var start = performance.now();
  var chart = document.querySelector('div.ichart[data-metric="test_return"]');
  var visible = function () { return chart.querySelectorAll("polyline.mean").length; };
  var r = { initial: visible(), scriptMs: start };
  chart.querySelector(".legend-item").click();
  r.afterToggle = visible();
  chart.querySelector(".legend-item").click();
  hoverAndZoom(chart, r);
  var lr = chart.querySelector('input.groupby[data-axis="actor_lr"]');
  lr.checked = false;
  lr.dispatchEvent(new Event("change"));
  r.afterGroupBy = visible();
  var runs = chart.querySelector("input.show-runs");
  runs.checked = true;
  runs.dispatchEvent(new Event("change"));
  r.interactionsMs = performance.now() - start;
  window.addEventListener("load", function () {
    r.runCurves = chart.querySelectorAll("polyline.run").length;
    r.note = (chart.querySelector(".runs-note") || {}).textContent || "";
    report(r);
  });
})();
</script></body>"##;

/// The scale benchmark's largest sweep (10,000 runs × 300 episodes of
/// testkit's synthetic runs): its page stays under 10 MB and answers a
/// reader's clicks. Minutes to make, so run on demand:
/// `cargo test --release --test it -- --ignored a_page_of_ten_thousand_runs`.
#[test]
#[ignore]
fn a_page_of_ten_thousand_runs_opens_and_answers() {
    let Some(browser) = browser_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (yaml, runs) = common::scale_sweep(500, 20, 300);
    common::synthetic_folder(dir.path(), &yaml, &runs);
    let written = rlsweep::report::report(dir.path()).unwrap();
    let megabytes = std::fs::metadata(&written.index).unwrap().len() as f64 / 1e6;
    assert!(megabytes <= 10.0, "index.html is {megabytes:.1} MB");
    let profile = tempfile::tempdir().unwrap();
    let r = driven(&browser, profile.path(), &written.index, AT_SCALE, &["--virtual-time-budget=60000"]);
    eprintln!("{megabytes:.1} MB page: interactions {} ms", r["interactionsMs"]);
    assert_eq!(r["initial"], 500, "every configuration's curve: {r}");
    assert_eq!(r["afterToggle"], 499, "a legend click hides one: {r}");
    assert_eq!(r["tooltipShown"], true, "{r}");
    let tip = r["tooltip"].as_str().unwrap();
    assert!(
        tip.matches("n=").count() == 12 && tip.contains("… and 488 more"),
        "the 12 series nearest the cursor: {tip}"
    );
    assert_ne!(r["ticksZoomed"], r["ticksBefore"], "dragging zooms: {r}");
    assert_eq!(r["ticksReset"], r["ticksBefore"], "a double click zooms out: {r}");
    assert_eq!(r["afterGroupBy"], 4, "without actor_lr, one curve per algorithm × replay: {r}");
    assert_eq!(r["runCurves"], 300, "at most 300 runs drawn once the sidecar has loaded: {r}");
    assert!(r["note"].as_str().unwrap().contains("300 of 10000 runs drawn"), "{r}");
}

/// What a page with many series shows: each drawn mean's colour and dash, the
/// legend's entries and swatches, and whether the page scrolls sideways.
const MANY_SERIES: &str = r##"<script>
(function () {
  var r = {}, fig = document.querySelector("figure.interactive"), plot = fig.querySelector("svg.plot");
  var style = function (e) { return e.getAttribute("stroke") + " " + e.getAttribute("stroke-dasharray"); };
  r.means = Array.prototype.map.call(plot.querySelectorAll("polyline.mean"), style);
  r.swatches = Array.prototype.map.call(fig.querySelectorAll(".legend-item svg.swatch line"), style);
  r.legend = Array.prototype.map.call(fig.querySelectorAll(".legend-item"), function (e) { return e.textContent; });
  r.scrollWidth = document.documentElement.scrollWidth;
  r.clientWidth = document.documentElement.clientWidth;
  report(r);
})();
</script></body>"##;

/// A committed report re-made by this rlsweep from a copy, opened at 1200 px.
fn committed_at_1200(browser: &Path, name: &str) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join(name);
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports").join(name);
    assert!(Command::new("cp").arg("-r").arg(&committed).arg(&copy).status().unwrap().success());
    let written = rlsweep::report::report(&copy).unwrap();
    let profile = tempfile::tempdir().unwrap();
    driven(browser, profile.path(), &written.index, MANY_SERIES, &["--window-size=1200,1000"])
}

/// The committed reports with the most series and with a reference: every
/// series its own colour and dash (in the plot and its legend swatch), the
/// reference named by its own label, and no sideways scroll at 1200 px.
#[test]
fn committed_reports_tell_their_series_apart_name_references_by_their_own_label_and_fit_1200_px() {
    let Some(browser) = browser_or_skip() else { return };
    let r = committed_at_1200(&browser, "beyond-pendulum");
    let means: Vec<&str> = r["means"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(means.len(), 10 + 2, "every configuration drawn, and the study's two DDPG curves: {r}");
    let distinct: std::collections::BTreeSet<&&str> = means.iter().collect();
    assert_eq!(distinct.len(), means.len(), "no two series share colour and dash: {means:?}");
    assert_eq!(r["swatches"], r["means"], "each legend swatch is its line's colour and dash: {r}");
    assert!(r["scrollWidth"].as_u64() <= r["clientWidth"].as_u64(), "no sideways scroll at 1200 px: {r}");

    let r = committed_at_1200(&browser, "sac-tune");
    let legend: Vec<&str> = r["legend"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(legend.contains(&"grid's best"), "the reference by its own label: {legend:?}");
    assert!(legend.iter().all(|l| !l.starts_with("grid's best:")), "not the chosen configuration's: {legend:?}");
    assert!(r["scrollWidth"].as_u64() <= r["clientWidth"].as_u64(), "no sideways scroll at 1200 px: {r}");
}

//! `rlsweep report DIR`: summary CSVs, figures (PNG + SVG), a self-contained
//! index.html and manifest.json, from the stored runs of a sweep folder.

mod chart_data;
mod figures;
mod html;
mod labels;
mod reference_tables;

pub use figures::Figure;

use crate::error::Error;
use crate::provenance;
use crate::stats;
use crate::store;
use std::path::{Path, PathBuf};

/// Where a report came from (shown in index.html).
#[derive(Debug, Clone)]
pub struct Provenance {
    /// rlsweep's version.
    pub rlsweep: String,
    /// The git commit the binary was built from ("unknown" outside a checkout).
    pub git_commit: String,
    /// The numerics version and the path of the products that wrote the report.
    pub numerics: String,
    /// CPU model and features.
    pub cpu: String,
    /// SHA-256 of the sweep file copy (sweep.yaml).
    pub sweep_sha256: String,
    /// When the report was written (RFC 3339, UTC).
    pub date: String,
}

/// What `report` wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The report page.
    pub index: PathBuf,
    /// Figures drawn.
    pub figures: usize,
    /// Complete runs aggregated.
    pub runs: usize,
    /// Runs left out as corrupt (`id: reason`).
    pub corrupt: Vec<String>,
}

/// Writes summary/, figures/, index.html and manifest.json into `dir`.
pub fn report(dir: &Path) -> Result<Written, Error> {
    let summary = stats::summarize(dir)?;
    let summary_dir = dir.join("summary");
    let figures_dir = dir.join("figures");
    for d in [&summary_dir, &figures_dir] {
        std::fs::create_dir_all(d).map_err(|source| Error::Io { path: d.to_path_buf(), source })?;
    }
    for (name, csv) in stats::summary_csvs(&summary) {
        store::write_atomic(&summary_dir.join(name), csv.as_bytes())?;
    }
    let figures = figures::render(&summary, &figures_dir)?;
    for f in &figures {
        store::write_atomic(&figures_dir.join(format!("{}.svg", f.name)), f.svg.as_bytes())?;
    }
    let sweep_yaml = std::fs::read(dir.join(store::SWEEP_YAML)).unwrap_or_default();
    let cpu = provenance::cpu();
    let provenance = Provenance {
        rlsweep: provenance::RLSWEEP_VERSION.into(),
        git_commit: provenance::GIT_COMMIT.into(),
        numerics: format!(
            "version {} ({} products here; the same bytes on every path and CPU)",
            provenance::NUMERICS_VERSION,
            crate::agents::nn::gemm::kernel().name()
        ),
        cpu: format!("{} ({} logical CPUs; {})", cpu.model, cpu.logical_cpus, cpu.features.join(", ")),
        sweep_sha256: store::sha256_hex(&sweep_yaml),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
    };
    let charts = chart_data::chart_data(&summary);
    let sidecar = dir.join(chart_data::RUNS_JS);
    match &charts.sidecar {
        Some(js) => store::write_atomic(&sidecar, js.as_bytes())?,
        // The runs' curves are in the page now: an older report's sidecar goes.
        None if sidecar.is_file() => {
            std::fs::remove_file(&sidecar).map_err(|source| Error::Io { path: sidecar.clone(), source })?
        }
        None => {}
    }
    let index = dir.join("index.html");
    store::write_atomic(&index, html::page(&summary, &figures, &provenance, &charts.page).as_bytes())?;
    store::write_manifest(dir)?;
    let runs = summary.configs.iter().map(|c| c.n).sum();
    Ok(Written { index, figures: figures.len(), runs, corrupt: stats::corrupt_runs(&summary) })
}

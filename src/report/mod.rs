//! `rlsweep report DIR`: summary CSVs, figures (PNG + SVG), a self-contained
//! index.html and manifest.json, from the stored runs of a sweep folder.

mod chart_data;
mod figures;
pub(crate) mod format;
mod html;
mod labels;
mod pbt_section;
mod reference_tables;
mod run_curves;
mod search_section;

pub use figures::Figure;

use crate::error::Error;
use crate::provenance;
use crate::stats;
use crate::store;
use std::collections::BTreeMap;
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
    // The runs' own curves are written as they are read; the run files the
    // statistics do not read are hashed for the manifest meanwhile.
    let mut runs_writer = run_curves::RunCurvesWriter::new(dir);
    let (summary, run_files) = rayon::join(
        || stats::summarize_with(dir, stats::BATCH_RUNS, &mut |batch| runs_writer.add(batch)),
        || store::hash_run_files(dir, &stats::READ_FILES),
    );
    let mut summary = summary?;
    // What the manifest lists: files hashed as they were read or written here, so none is read again for it.
    let mut hashes = run_files?;
    hashes.append(&mut summary.run_file_hashes);
    let runs_out = runs_writer.finish()?;
    if let run_curves::RunsOut::Sidecar(path, hash) = &runs_out {
        hashes.insert(path.clone(), hash.clone());
    }
    let summary_dir = dir.join("summary");
    let figures_dir = dir.join("figures");
    for d in [&summary_dir, &figures_dir] {
        std::fs::create_dir_all(d).map_err(|source| Error::Io { path: d.to_path_buf(), source })?;
    }
    stats::summary_csvs(&summary, &mut |name, csv| write_hashed(&mut hashes, summary_dir.join(name), csv.as_bytes()))?;
    let figures = figures::render(&summary, &figures_dir)?;
    for f in &figures {
        write_hashed(&mut hashes, figures_dir.join(format!("{}.svg", f.name)), f.svg.as_bytes())?;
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
    let charts = chart_data::chart_data(&summary, &runs_out);
    drop(runs_out);
    let index = dir.join("index.html");
    let (mut headline, mut details) = (String::new(), String::new());
    if let Some(csv) = search_section::csv(dir, &summary) {
        write_hashed(&mut hashes, summary_dir.join("search.csv"), csv.as_bytes())?;
        search_section::headline(&mut headline, dir, &summary);
        search_section::details(&mut details, dir, &summary);
    }
    let page = html::page(&summary, &figures, &provenance, &charts, [&headline, &details]);
    drop(charts);
    write_hashed(&mut hashes, index.clone(), page.as_bytes())?;
    let written = Written {
        index,
        figures: figures.len(),
        runs: summary.configs.iter().map(|c| c.n).sum(),
        corrupt: stats::corrupt_runs(&summary),
    };
    // The curves and the page go before the manifest is made.
    drop((summary, figures, page));
    store::write_manifest_with(dir, &hashes)?;
    Ok(written)
}

/// Writes `bytes` to `path` ([`store::write_atomic`]) and notes their SHA-256 for the manifest.
fn write_hashed(hashes: &mut BTreeMap<PathBuf, String>, path: PathBuf, bytes: &[u8]) -> Result<(), Error> {
    store::write_atomic(&path, bytes)?;
    hashes.insert(path, store::sha256_hex(bytes));
    Ok(())
}

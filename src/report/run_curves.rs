//! Every complete run's own curves (the charts' *runs* box), written as the
//! runs are read: a JSON object by run id, held in memory while it is small
//! enough to go in the page, then spilled to a sidecar script beside it
//! ([`RUNS_JS`]) that the page loads from disk when the box is ticked.

use super::format::round;
use crate::error::Error;
use crate::stats::{efficiency::RunCurves, Batch};
use crate::store::AtomicFile;
use std::path::{Path, PathBuf};

/// The sidecar of the runs' own curves, in the report folder.
pub const RUNS_JS: &str = "runs.js";
/// Most points of the runs' own curves kept in the page; more go to [`RUNS_JS`].
const INLINE_RUN_POINTS: usize = 250_000;
/// What the sidecar sets.
const RUNS_JS_START: &[u8] = b"window.RLSWEEP_RUNS = ";

/// Where the runs' curves end up.
pub enum RunsOut {
    /// Few enough for the page: the JSON object.
    Inline(String),
    /// In [`RUNS_JS`], with its SHA-256 (hex).
    Sidecar(PathBuf, String),
}

/// The runs' curves being written.
pub struct RunCurvesWriter {
    sidecar: PathBuf,
    points: usize,
    members: usize,
    /// The object so far, until it is too large for the page.
    inline: Vec<u8>,
    file: Option<AtomicFile>,
}

/// One run's curves as the page reads them (members in name order, as a
/// JSON object's are written).
#[derive(serde::Serialize)]
struct RunJson<'a> {
    episode: &'a [i64],
    ret: Vec<f64>,
    rm: Vec<f64>,
    steps: &'a [i64],
    tests: Vec<(i64, f64)>,
    time: Option<Vec<f64>>,
}

/// `"id":{…}` of one run (returns to 0.1, seconds to 0.01).
fn member(id: &str, c: &RunCurves) -> String {
    let run = RunJson {
        episode: &c.episode,
        ret: c.ret.iter().map(|x| round(*x)).collect(),
        rm: c.running_mean.iter().map(|x| round(*x)).collect(),
        steps: &c.env_steps,
        tests: c.tests.iter().map(|&(e, v)| (e, round(v))).collect(),
        time: c.elapsed.as_ref().map(|t| t.iter().map(|x| (x * 100.0).round() / 100.0).collect()),
    };
    let mut text = serde_json::to_string(id).expect("serialises");
    text.push(':');
    text.push_str(&serde_json::to_string(&run).expect("serialises"));
    text
}

impl RunCurvesWriter {
    /// A writer whose sidecar, if the curves need one, is `dir`/[`RUNS_JS`].
    pub fn new(dir: &Path) -> Self {
        RunCurvesWriter { sidecar: dir.join(RUNS_JS), points: 0, members: 0, inline: b"{".to_vec(), file: None }
    }

    /// Adds a batch of runs, in the batch's order (their text made in parallel).
    pub fn add(&mut self, batch: &Batch<'_>) -> Result<(), Error> {
        use rayon::prelude::*;
        let texts: Vec<String> = batch.par_iter().map(|(run, c)| member(&run.id, c)).collect();
        for (text, (_, c)) in texts.iter().zip(batch) {
            let comma: &[u8] = if self.members > 0 { b"," } else { b"" };
            self.members += 1;
            self.points += 3 * c.episode.len() + c.tests.len();
            if self.file.is_none() && self.points > INLINE_RUN_POINTS {
                let mut file = AtomicFile::create(&self.sidecar)?;
                file.write(RUNS_JS_START)?;
                file.write(&std::mem::take(&mut self.inline))?;
                self.file = Some(file);
            }
            match &mut self.file {
                Some(file) => {
                    file.write(comma)?;
                    file.write(text.as_bytes())?;
                }
                None => {
                    self.inline.extend_from_slice(comma);
                    self.inline.extend_from_slice(text.as_bytes());
                }
            }
        }
        Ok(())
    }

    /// Ends the object: in the page, or the sidecar committed to disk. An
    /// older report's sidecar goes when the curves are in the page.
    pub fn finish(mut self) -> Result<RunsOut, Error> {
        match self.file.take() {
            Some(mut file) => {
                file.write(b"};\n")?;
                Ok(RunsOut::Sidecar(self.sidecar, file.commit()?))
            }
            None => {
                if self.sidecar.is_file() {
                    std::fs::remove_file(&self.sidecar)
                        .map_err(|source| Error::Io { path: self.sidecar.clone(), source })?;
                }
                self.inline.push(b'}');
                Ok(RunsOut::Inline(String::from_utf8(self.inline).expect("JSON is UTF-8")))
            }
        }
    }
}

//! Files written so that a crash never leaves half of one: synced writes,
//! and atomic replacement through a temporary file and a rename.

use crate::Error;
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::Write as _;
use std::path::Path;

/// Hex SHA-256 of some bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_owned(), source }
}

/// Writes `contents` to `path` and flushes it to disk.
pub(crate) fn write_synced(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let mut file = File::create(path).map_err(io_err(path))?;
    file.write_all(contents).map_err(io_err(path))?;
    file.sync_all().map_err(io_err(path))
}

/// Writes `contents` to `path` through a temporary file and a rename, so a
/// reader never sees half a file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    write_synced(&tmp, contents)?;
    fs::rename(&tmp, path).map_err(io_err(path))
}

/// A file written as [`write_atomic`] writes one, but streamed (its contents
/// are never held whole): written to a temporary file beside `path`, hashed
/// as it goes, renamed into place by [`AtomicFile::commit`]; dropped
/// uncommitted, the temporary file goes.
pub struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    out: Option<std::io::BufWriter<File>>,
    hash: Sha256,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self, Error> {
        let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
        let file = File::create(&tmp).map_err(io_err(&tmp))?;
        let out = Some(std::io::BufWriter::with_capacity(1 << 20, file));
        Ok(AtomicFile { path: path.to_owned(), tmp, out, hash: Sha256::new() })
    }

    /// Appends `bytes`.
    pub fn write(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let out = self.out.as_mut().expect("written until committed");
        out.write_all(bytes).map_err(io_err(&self.tmp))?;
        self.hash.update(bytes);
        Ok(())
    }

    /// Flushes the file to disk and renames it into place; its SHA-256 (hex).
    pub fn commit(mut self) -> Result<String, Error> {
        let out = self.out.take().expect("committed once");
        let file = out.into_inner().map_err(|e| io_err(&self.tmp)(e.into_error()))?;
        file.sync_all().map_err(io_err(&self.tmp))?;
        fs::rename(&self.tmp, &self.path).map_err(io_err(&self.path))?;
        Ok(format!("{:x}", std::mem::take(&mut self.hash).finalize()))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

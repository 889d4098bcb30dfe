//! Advisory locks on files (`flock`): one writer per sweep folder, one
//! trainer per run. The kernel releases a lock when its holder exits, however
//! it exits, so a killed process never leaves a folder locked; the file keeps
//! naming the last holder (pid, host, time) for messages.

use std::fs::{File, OpenOptions};
use std::io::{Read as _, Seek as _, SeekFrom, Write as _};
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};

/// Attempts of [`try_lock`], 5 ms apart, before it reports the lock taken.
const PROBE_TRIES: usize = 20;

/// A held lock; released when dropped.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    _file: File,
}

/// Takes the lock on `path` (creating the file) without waiting for a holder
/// (0.1 s at most). `Ok(Err(owner))` when another process holds it, `owner`
/// being what the holder wrote there.
pub fn try_lock(path: &Path) -> std::io::Result<Result<Lock, String>> {
    let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(path)?;
    // A few tries: `is_held` (a `status`, the Slurm backend following its
    // array) holds the lock for a moment while it looks; a holder does not let go.
    let mut tries = 0;
    // SAFETY: flock on a file descriptor this function owns; no memory is involved.
    while unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        let err = std::io::Error::last_os_error();
        if err.raw_os_error() != Some(libc::EWOULDBLOCK) {
            return Err(err);
        }
        tries += 1;
        if tries < PROBE_TRIES {
            std::thread::sleep(std::time::Duration::from_millis(5));
            continue;
        }
        let mut owner = String::new();
        let _ = file.read_to_string(&mut owner);
        let owner = owner.trim();
        return Ok(Err(if owner.is_empty() { "another process".to_owned() } else { owner.to_owned() }));
    }
    file.set_len(0)?;
    file.seek(SeekFrom::Start(0))?;
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now());
    writeln!(file, "pid {} on {} since {now}", std::process::id(), hostname())?;
    Ok(Ok(Lock { path: path.to_owned(), _file: file }))
}

/// Whether a live process holds the lock on `path` (false when there is no such file).
pub fn is_held(path: &Path) -> bool {
    let Ok(file) = File::open(path) else { return false };
    // SAFETY: as in `try_lock`. A lock taken here is released when `file` closes.
    unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_SH | libc::LOCK_NB) != 0 }
}

impl Lock {
    /// The locked file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// This machine's host name.
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_owned()).unwrap_or_else(|_| "host".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_is_refused_with_the_first_ones_name_until_it_lets_go() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lock");
        assert!(!is_held(&path));
        let first = try_lock(&path).unwrap().unwrap();
        assert!(is_held(&path));
        let owner = try_lock(&path).unwrap().unwrap_err();
        assert!(owner.starts_with(&format!("pid {} on ", std::process::id())), "{owner}");
        drop(first);
        assert!(!is_held(&path));
        assert!(try_lock(&path).unwrap().is_ok());
    }
}

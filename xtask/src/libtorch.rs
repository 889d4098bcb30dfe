//! Provisioning of a CPU-only libtorch 2.13.0, cut from the PyPI `torch` wheel.
//!
//! `tch` 0.26 needs libtorch 2.13.0 exactly. The only reachable source is the
//! PyPI wheel, a CUDA build; its CPU library still links against the CUDA
//! runtime and CUPTI, so those two small NVIDIA wheels come along. We keep only
//! what a CPU build needs (≈0.49 GB) in a user cache folder shared by every
//! clone, and link `target/libtorch` to it (that is where `.cargo/config.toml`
//! points `LIBTORCH`).
//!
//! Safety rules: wheels are verified by SHA-256; unpacking happens in a
//! temporary folder renamed into place when whole, so a killed or failed run
//! never leaves a folder that later passes as complete; a lock file serialises
//! concurrent invocations.

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The libtorch version `tch` 0.26 / `torch-sys` 0.26 is built against.
pub const TORCH_VERSION: &str = "2.13.0";

/// A pinned wheel: pip requirement, file name prefix, expected SHA-256.
struct Wheel {
    requirement: &'static str,
    file_prefix: &'static str,
    sha256: &'static str,
}

const WHEELS: [Wheel; 3] = [
    Wheel {
        requirement: "torch==2.13.0",
        file_prefix: "torch-2.13.0-cp311-cp311-manylinux_2_28_x86_64",
        sha256: "60fcdcb2f3876e21146cb4524ef06397d727ca9ad5f020818547e25075fe3cb7",
    },
    Wheel {
        requirement: "nvidia-cuda-runtime==13.0.96",
        file_prefix: "nvidia_cuda_runtime-13.0.96-",
        sha256: "7f82250d7782aa23b6cfe765ecc7db554bd3c2870c43f3d1821f1d18aebf0548",
    },
    Wheel {
        requirement: "nvidia-cuda-cupti==13.0.85",
        file_prefix: "nvidia_cuda_cupti-13.0.85-",
        sha256: "4eb01c08e859bf924d222250d2e8f8b8ff6d3db4721288cf35d14252a4d933c8",
    },
];

/// Shared libraries kept from the wheels: (path inside the wheel, file name in `lib/`).
const LIBS: [(&str, &str); 5] = [
    ("torch/lib/libc10.so", "libc10.so"),
    ("torch/lib/libtorch_cpu.so", "libtorch_cpu.so"),
    ("torch/lib/libgomp.so.1", "libgomp.so.1"),
    ("nvidia/cu13/lib/libcudart.so.13", "libcudart.so.13"),
    ("nvidia/cu13/lib/libcupti.so.13", "libcupti.so.13"),
];

/// Written last into the temporary folder; its presence marks a whole install.
const MARKER: &str = "rlsweep-provisioned";

/// The user cache folder: `$RLSWEEP_CACHE`, else `$XDG_CACHE_HOME/rlsweep`,
/// else `~/.cache/rlsweep`.
pub fn cache_dir() -> Result<PathBuf> {
    if let Some(dir) = std::env::var_os("RLSWEEP_CACHE") {
        return Ok(PathBuf::from(dir));
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
        return Ok(PathBuf::from(dir).join("rlsweep"));
    }
    let home = std::env::var_os("HOME")
        .context("neither RLSWEEP_CACHE, XDG_CACHE_HOME nor HOME is set: cannot choose a cache folder for libtorch")?;
    Ok(PathBuf::from(home).join(".cache").join("rlsweep"))
}

/// Makes sure libtorch is in the cache and `<root>/target/libtorch` links to it.
/// Returns the cache folder of the install. A second call is a no-op.
pub fn provision(root: &Path) -> Result<PathBuf> {
    provision_in(root, &cache_dir()?, "python3")
}

/// [`provision`] with an explicit cache folder and Python interpreter (for tests).
fn provision_in(root: &Path, cache: &Path, python: &str) -> Result<PathBuf> {
    let cache = cache.to_path_buf();
    let install = cache.join(format!("libtorch-{TORCH_VERSION}-cpu"));
    if !is_complete(&install) {
        fs::create_dir_all(&cache).with_context(|| {
            format!("cannot create the cache folder {} (set RLSWEEP_CACHE to a writable folder)", cache.display())
        })?;
        let lock = File::create(cache.join("libtorch.lock"))
            .with_context(|| format!("cannot create a lock file in {}", cache.display()))?;
        lock.lock().context("cannot lock the libtorch cache")?;
        // Another invocation may have finished while we waited for the lock.
        if !is_complete(&install) {
            install_into(&cache, &install, python)?;
        }
        // The lock is released when `lock` is dropped.
    }
    link(root, &install)?;
    Ok(install)
}

fn is_complete(install: &Path) -> bool {
    install.join(MARKER).is_file()
}

fn install_into(cache: &Path, install: &Path, python: &str) -> Result<()> {
    // Leftovers of killed runs (we hold the lock, so none is in use).
    for entry in fs::read_dir(cache)?.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("tmp-") {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
    if install.exists() {
        // Not complete (no marker): never trust it.
        fs::remove_dir_all(install).with_context(|| format!("cannot remove the incomplete {}", install.display()))?;
    }
    let tmp = cache.join(format!("tmp-{}", std::process::id()));
    let result = download_and_unpack(&tmp, install, python);
    if result.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result
}

fn download_and_unpack(tmp: &Path, install: &Path, python: &str) -> Result<()> {
    let wheels_dir = tmp.join("wheels");
    let staged = tmp.join("libtorch");
    fs::create_dir_all(&wheels_dir).map_err(|e| disk_error(tmp, e))?;

    eprintln!(
        "xtask: provisioning libtorch {TORCH_VERSION} (CPU) into {} — one download of ≈0.54 GB, once per machine",
        install.display()
    );
    let wheel_paths = download(&wheels_dir, python)?;

    eprintln!("xtask: unpacking the CPU parts of libtorch");
    unpack(&wheel_paths, &staged).map_err(|e| match e.downcast::<io::Error>() {
        Ok(io) => disk_error(tmp, io),
        Err(other) => other,
    })?;

    fs::rename(&staged, install).map_err(|e| disk_error(install, e))?;
    let _ = fs::remove_dir_all(tmp);
    eprintln!("xtask: libtorch ready in {}", install.display());
    Ok(())
}

/// Downloads the pinned wheels with pip and checks their SHA-256.
fn download(dir: &Path, python: &str) -> Result<Vec<PathBuf>> {
    let pip_ok =
        Command::new(python).args(["-m", "pip", "--version"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !pip_ok {
        bail!(
            "`python3 -m pip` does not work on this machine, and rlsweep needs it once to download \
             libtorch {TORCH_VERSION} (the PyPI `torch` wheel). Install Python 3 with pip (on Debian: \
             `apt-get install python3-pip`), then run the same `cargo xtask` command again."
        );
    }
    let mut cmd = Command::new(python);
    cmd.args(["-m", "pip", "download", "--no-deps", "--no-input", "--only-binary=:all:"])
        .args(["--python-version", "3.11", "--implementation", "cp"])
        // torch is manylinux_2_28; the NVIDIA wheels are tagged 2_25 and 2_17.
        .args(["--platform", "manylinux_2_28_x86_64"])
        .args(["--platform", "manylinux_2_25_x86_64"])
        .args(["--platform", "manylinux_2_17_x86_64"])
        .arg("-d")
        .arg(dir);
    for wheel in &WHEELS {
        cmd.arg(wheel.requirement);
    }
    let status = cmd.status().context("cannot run `python3 -m pip download`")?;
    if !status.success() {
        bail!(
            "`python3 -m pip download` failed ({status}) while fetching {}. Check that this machine \
             can reach the Python package index through pip (proxy and certificate settings in pip's \
             config) and has ≈1.1 GB free in the cache folder, then run the same command again.",
            WHEELS.map(|w| w.requirement).join(", ")
        );
    }

    let mut paths = Vec::new();
    for wheel in &WHEELS {
        let path = fs::read_dir(dir)?
            .flatten()
            .map(|e| e.path())
            .find(|p| {
                let name = p.file_name().unwrap_or_default().to_string_lossy();
                name.starts_with(wheel.file_prefix) && name.ends_with(".whl")
            })
            .with_context(|| {
                format!("pip reported success but no wheel named {}*.whl is in {}", wheel.file_prefix, dir.display())
            })?;
        let actual = sha256_file(&path)?;
        if actual != wheel.sha256 {
            bail!(
                "the downloaded {} has SHA-256 {actual}, but rlsweep pins {}. The file is corrupt or not \
                 the published wheel; nothing was installed. Remove pip's cache (`python3 -m pip cache \
                 purge`) and run the same command again; if it persists, the index serves a different file.",
                path.display(),
                wheel.sha256
            );
        }
        paths.push(path);
    }
    Ok(paths)
}

fn sha256_file(path: &Path) -> Result<String> {
    let mut file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(format!("{:x}", hasher.finalize()))
}

/// Copies `torch/include/` and the libraries of [`LIBS`] into `staged/`.
fn unpack(wheels: &[PathBuf], staged: &Path) -> Result<()> {
    let lib = staged.join("lib");
    fs::create_dir_all(&lib)?;
    for wheel in wheels {
        let mut archive = zip::ZipArchive::new(File::open(wheel)?)
            .with_context(|| format!("{} is not a readable wheel (zip)", wheel.display()))?;
        for i in 0..archive.len() {
            let mut entry = archive.by_index(i)?;
            if entry.is_dir() {
                continue;
            }
            let name = entry.name()?.into_owned();
            let dest = if let Some(rest) = name.strip_prefix("torch/include/") {
                // Only plain relative paths inside include/.
                if rest.split('/').any(|c| c.is_empty() || c == "." || c == "..") {
                    continue;
                }
                staged.join("include").join(rest)
            } else if let Some((_, file)) = LIBS.iter().find(|(path, _)| *path == name) {
                lib.join(file)
            } else {
                continue;
            };
            if let Some(parent) = dest.parent() {
                fs::create_dir_all(parent)?;
            }
            let mut out = File::create(&dest)?;
            io::copy(&mut entry, &mut out)?;
            out.sync_all()?;
            if dest.starts_with(&lib) {
                use std::os::unix::fs::PermissionsExt;
                fs::set_permissions(&dest, fs::Permissions::from_mode(0o755))?;
            }
        }
    }
    for (_, file) in LIBS {
        if !lib.join(file).is_file() {
            bail!("the wheels did not contain {file}: the pinned wheels changed layout");
        }
    }
    // torch-sys always passes `-ltorch`; without libtorch_cuda.so, libtorch.so is just libtorch_cpu.so.
    fs::write(lib.join("libtorch.so"), "INPUT(libtorch_cpu.so)\n")?;
    std::os::unix::fs::symlink("libgomp.so.1", lib.join("libgomp.so"))?;
    // torch-sys checks this file against the version it expects.
    fs::write(staged.join("build-version"), format!("{TORCH_VERSION}+cpu\n"))?;
    let mut marker = File::create(staged.join(MARKER))?;
    writeln!(marker, "libtorch {TORCH_VERSION}, CPU parts of the PyPI wheels:")?;
    for wheel in &WHEELS {
        writeln!(marker, "{} sha256 {}", wheel.requirement, wheel.sha256)?;
    }
    marker.sync_all()?;
    Ok(())
}

fn disk_error(path: &Path, err: io::Error) -> anyhow::Error {
    anyhow::anyhow!(
        "cannot write {}: {err}. Provisioning libtorch needs ≈1.1 GB free in the cache folder while it \
         runs (≈0.49 GB afterwards) and a writable folder; free some space or set RLSWEEP_CACHE to \
         another folder, then run the same command again. Nothing half-made was kept.",
        path.display()
    )
}

/// Points `<root>/target/libtorch` at the cached install (replacing whatever is there).
fn link(root: &Path, install: &Path) -> Result<()> {
    let target = root.join("target");
    let link = target.join("libtorch");
    if fs::read_link(&link).ok().as_deref() == Some(install) {
        return Ok(());
    }
    fs::create_dir_all(&target)?;
    match fs::symlink_metadata(&link) {
        Ok(meta) if meta.is_dir() => fs::remove_dir_all(&link)?,
        Ok(_) => fs::remove_file(&link)?,
        Err(_) => {}
    }
    // Via a temporary name and a rename, so a concurrent reader never sees no link.
    let tmp = target.join(format!(".libtorch-link-{}", std::process::id()));
    let _ = fs::remove_file(&tmp);
    std::os::unix::fs::symlink(install, &tmp)
        .with_context(|| format!("cannot create a link in {}", target.display()))?;
    fs::rename(&tmp, &link)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    /// Held by each test for its whole run: they write a fake `python3` and then
    /// execute it, and a fork by a test running beside them (inheriting the
    /// script's still-open write descriptor until its exec) makes that exec fail
    /// with ETXTBSY ("text file busy"), which reads as "pip does not work".
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

    /// A fresh scratch folder under the system temp dir.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-test-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A stand-in for `python3` running `script` (a POSIX shell body).
    fn fake_python(dir: &Path, script: &str) -> String {
        let path = dir.join("python3");
        fs::write(&path, format!("#!/bin/sh\n{script}\n")).unwrap();
        fs::set_permissions(&path, fs::Permissions::from_mode(0o755)).unwrap();
        path.to_string_lossy().into_owned()
    }

    fn leftovers(cache: &Path) -> Vec<String> {
        fs::read_dir(cache)
            .map(|d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect::<Vec<_>>())
            .unwrap_or_default()
            .into_iter()
            .filter(|n| n != "libtorch.lock")
            .collect()
    }

    #[test]
    fn missing_pip_is_a_clear_error_and_leaves_nothing() {
        let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let dir = scratch("nopip");
        let python = fake_python(&dir, "exit 1");
        let cache = dir.join("cache");
        let err = provision_in(&dir, &cache, &python).unwrap_err().to_string();
        assert!(err.contains("python3 -m pip") && err.contains("apt-get install python3-pip"), "{err}");
        assert_eq!(leftovers(&cache), Vec::<String>::new());
        assert!(!dir.join("target/libtorch").exists());
    }

    #[test]
    fn wrong_hash_is_refused_and_leaves_nothing() {
        let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let dir = scratch("badhash");
        // `--version` succeeds; `download ... -d DIR` writes wheels with the right names, wrong bytes.
        let python = fake_python(
            &dir,
            r#"case "$3" in --version) exit 0;; esac
while [ "$1" != "-d" ]; do shift; done
for f in torch-2.13.0-cp311-cp311-manylinux_2_28_x86_64.whl nvidia_cuda_runtime-13.0.96-x.whl nvidia_cuda_cupti-13.0.85-x.whl; do
  echo not-a-wheel > "$2/$f"
done"#,
        );
        let cache = dir.join("cache");
        let err = provision_in(&dir, &cache, &python).unwrap_err().to_string();
        assert!(err.contains("SHA-256") && err.contains(WHEELS[0].sha256), "{err}");
        assert_eq!(leftovers(&cache), Vec::<String>::new(), "no half-made folder may remain");
    }

    #[test]
    fn an_install_without_its_marker_is_not_trusted() {
        let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let dir = scratch("nomarker");
        let cache = dir.join("cache");
        let install = cache.join(format!("libtorch-{TORCH_VERSION}-cpu"));
        fs::create_dir_all(install.join("lib")).unwrap();
        assert!(!is_complete(&install));
        fs::write(install.join(MARKER), "").unwrap();
        assert!(is_complete(&install));
        // A complete install is only linked, never downloaded again (the python here would fail).
        let python = fake_python(&dir, "exit 1");
        assert_eq!(provision_in(&dir, &cache, &python).unwrap(), install);
        assert_eq!(fs::read_link(dir.join("target/libtorch")).unwrap(), install);
    }
}

//! Records the git commit, and bakes an rpath to libtorch into rlsweep's
//! tests and benchmarks, which check and measure rlsweep's products against
//! it (the rlsweep binary itself does not link libtorch).
//!
//! torch-sys links libtorch but puts no rpath into the final binary, so without
//! this a test would need LD_LIBRARY_PATH. `LIBTORCH` comes from
//! `.cargo/config.toml` (`target/libtorch`, a link into the user cache made by
//! `cargo xtask test`); we resolve the link so the tests keep working even if
//! `target/` is cleaned.

use std::path::PathBuf;

fn main() {
    git_commit();
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    println!("cargo:rerun-if-changed=build.rs");
    let Some(libtorch) = std::env::var_os("LIBTORCH") else {
        return;
    };
    let libtorch = PathBuf::from(libtorch);
    // Re-run when `target/libtorch` is (re-)pointed at a cache folder.
    println!("cargo:rerun-if-changed={}", libtorch.join("build-version").display());
    let resolved = libtorch.canonicalize().unwrap_or(libtorch);
    // For every target: cargo has no instruction for the library's unit tests
    // alone, and in the rlsweep binary, which links no libtorch, it is unused.
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", resolved.join("lib").display());
}

/// RLSWEEP_GIT_COMMIT: the checkout's commit, for the report's provenance.
fn git_commit() {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=RLSWEEP_GIT_COMMIT={commit}");
    if std::path::Path::new(".git/HEAD").exists() {
        println!("cargo:rerun-if-changed=.git/HEAD");
        println!("cargo:rerun-if-changed=.git/refs/heads");
    }
}

//! Bakes an rpath to libtorch into every binary, test and bench of rlsweep.
//!
//! torch-sys links libtorch but puts no rpath into the final binary, so without
//! this a user would have to export LD_LIBRARY_PATH. `LIBTORCH` comes from
//! `.cargo/config.toml` (`target/libtorch`, a link into the user cache made by
//! `cargo xtask`); we resolve the link so the binary keeps working even if
//! `target/` is cleaned.

use std::path::PathBuf;

fn main() {
    git_commit();
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    println!("cargo:rerun-if-changed=build.rs");
    let Some(libtorch) = std::env::var_os("LIBTORCH") else {
        println!("cargo:warning=LIBTORCH is not set: run `cargo xtask test` (or any `cargo xtask` command) once to provision libtorch");
        println!("cargo:rustc-env=RLSWEEP_LIBTORCH_VERSION=unknown");
        return;
    };
    let libtorch = PathBuf::from(libtorch);
    // Re-run when `target/libtorch` is re-pointed at another cache folder.
    println!("cargo:rerun-if-changed={}", libtorch.join("build-version").display());
    let version = std::fs::read_to_string(libtorch.join("build-version")).unwrap_or_default();
    println!("cargo:rustc-env=RLSWEEP_LIBTORCH_VERSION={}", version.trim());
    let resolved = libtorch.canonicalize().unwrap_or(libtorch);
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

//! `cargo xtask sweep FILE ARGS...`: `rlsweep sweep FILE ARGS...` with the
//! release binary, which trains what is missing and writes the report.
//!
//! rlsweep keeps the terminal (stdin, stdout and stderr are ours), so on a
//! terminal it draws its progress bars and in a pipe its log lines arrive as
//! runs start and finish.

use anyhow::{Context, Result};
use std::path::Path;
use std::process::{Command, ExitCode, Stdio};

/// Runs `rlsweep sweep ARGS...` and passes on its exit code.
pub fn sweep(rlsweep: &Path, args: &[String]) -> Result<ExitCode> {
    let status = Command::new(rlsweep)
        .arg("sweep")
        .args(args)
        .status()
        .with_context(|| format!("cannot run {}", rlsweep.display()))?;
    Ok(crate::exit_code(status))
}

/// `cargo xtask sweep sweeps/smoke.yaml` under a pseudo-terminal (util-linux
/// `script`), as a user at a terminal runs it, with the rlsweep that `cargo
/// test` just built: its progress bars must be drawn while it trains, and the
/// report written at the end.
pub fn check_under_a_terminal(root: &Path) -> Result<()> {
    let out = root.join("target/tty-check");
    let log = root.join("target/tty-check.typescript");
    let _ = std::fs::remove_dir_all(&out);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let command = format!(
        "RLSWEEP_BIN={} {cargo} xtask sweep sweeps/smoke.yaml --out {}",
        root.join("target/release/rlsweep").display(),
        out.display()
    );
    let status = Command::new("script")
        .args(["-qfec", &command])
        .arg(&log)
        .current_dir(root)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .status()
        .context("cannot run util-linux `script`")?;
    let typescript = String::from_utf8_lossy(&std::fs::read(&log)?).into_owned();
    let frames = progress_frames(&typescript);
    if !status.success() || frames < 5 || !typescript.contains("ETA") || !out.join("index.html").is_file() {
        anyhow::bail!(
            "`cargo xtask sweep sweeps/smoke.yaml` under a pseudo-terminal: exit {status}, {frames} progress frames \
             drawn, report {}; its terminal output is in {}",
            if out.join("index.html").is_file() { "written" } else { "missing" },
            log.display()
        );
    }
    eprintln!("xtask: `cargo xtask sweep sweeps/smoke.yaml` under a pseudo-terminal drew {frames} progress frames and wrote its report");
    Ok(())
}

/// How many distinct positions of the main bar (`NN%  k/n runs`) a terminal showed.
fn progress_frames(typescript: &str) -> usize {
    let frames: std::collections::BTreeSet<&str> = typescript
        .split("%  ")
        .filter_map(|before| before.rsplit(' ').next())
        .filter(|p| p.parse::<u8>().is_ok())
        .collect();
    frames.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;
    use std::time::{Duration, Instant};

    /// A stand-in rlsweep: says whether its stderr is a terminal, writes a line
    /// to stderr, waits, another, then prints the folder and fails.
    fn fake_rlsweep(dir: &Path) -> std::path::PathBuf {
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("sweep.yaml"), "name: fake\n").unwrap();
        let script = dir.join("rlsweep");
        std::fs::write(
            &script,
            format!(
                "#!/bin/sh\nif [ -t 2 ]; then echo 'stderr is a terminal' >&2; else echo 'stderr is not a terminal' >&2; fi\n\
                 echo \"first run done $(date +%s.%N)\" >&2\nsleep 1\necho \"second run done $(date +%s.%N)\" >&2\n\
                 echo {out}\nexit 1\n",
                out = out.display()
            ),
        )
        .unwrap();
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
        script
    }

    #[test]
    fn the_sweep_keeps_the_terminal_and_passes_on_its_exit_code() {
        let dir = std::env::temp_dir().join(format!("xtask-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let fake = fake_rlsweep(&dir);
        // Through a pseudo-terminal (util-linux `script`), as a user at a terminal runs it:
        // the test binary re-enters itself in the child below.
        let log = dir.join("typescript");
        let me = std::env::current_exe().unwrap();
        let inner = format!(
            "RLSWEEP_FAKE={} {} --exact sweep::tests::inner --nocapture --include-ignored",
            fake.display(),
            me.display()
        );
        let started = Instant::now();
        let status = Command::new("script")
            .args(["-qfec", &inner])
            .arg(&log)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .status()
            .expect("util-linux `script` runs");
        assert!(started.elapsed() >= Duration::from_secs(1));
        let typescript = std::fs::read_to_string(&log).unwrap();
        assert!(status.success(), "{typescript}");
        assert!(typescript.contains("stderr is a terminal"), "rlsweep did not get the terminal:\n{typescript}");
        assert!(typescript.contains("inner: exit code 1 passed on"), "{typescript}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Run by the test above inside `script`; on its own it does nothing.
    #[test]
    #[ignore = "run by the_sweep_keeps_the_terminal_and_passes_on_its_exit_code"]
    fn inner() {
        let Some(fake) = std::env::var_os("RLSWEEP_FAKE") else { return };
        let code = sweep(Path::new(&fake), &[]).unwrap();
        assert_eq!(code, ExitCode::from(1), "the sweep's exit code is passed on");
        println!("inner: exit code 1 passed on");
    }
}

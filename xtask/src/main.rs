//! Developer commands: `cargo xtask <command>`.
//!
//! Every command first provisions libtorch (a no-op once done), then runs cargo
//! with nothing for the user to export: `.cargo/config.toml` points `LIBTORCH`
//! at `target/libtorch`, and rlsweep's build script bakes an rpath into every
//! binary and test.

mod libtorch;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  sweep FILE [ARGS...]  provision, build, then `rlsweep sweep FILE ARGS...`
  test                  provision, then run every test (what CI runs)
  bench                 provision, then run the throughput benchmarks (see BENCHMARKS.md)
  learn NAME            a long learning check (tests/learn.rs), e.g. `learn ddpg-pendulum`
  fuzz [SECONDS]        fuzz the sweep parser and planner for SECONDS (default 600)
  provision             only provision libtorch and print where it is
";

/// The learning checks of tests/learn.rs (test `ddpg_pendulum` is `ddpg-pendulum`).
const LEARN_CHECKS: [&str; 4] = ["ddpg-pendulum", "sac-pendulum", "sac-autotune-pendulum", "td3-pendulum"];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("xtask: error: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &[String]) -> Result<ExitCode> {
    let root = workspace_root();
    let Some(command) = args.first() else {
        eprint!("{USAGE}");
        return Ok(ExitCode::from(2));
    };
    match command.as_str() {
        "provision" => {
            let install = libtorch::provision(&root)?;
            println!("{}", install.display());
            Ok(ExitCode::SUCCESS)
        }
        "test" => {
            libtorch::provision(&root)?;
            cargo(&root, &["test", "--workspace", "--release"])
        }
        "bench" => {
            libtorch::provision(&root)?;
            cargo(&root, &["bench", "--package", "rlsweep", "--bench", "throughput"])
        }
        "learn" => {
            let Some(name) = args.get(1) else {
                bail!("`cargo xtask learn` needs a check name: {}", LEARN_CHECKS.join(", "));
            };
            if !LEARN_CHECKS.contains(&name.as_str()) {
                bail!(
                    "unknown learning check `{name}`; valid choices: {}",
                    LEARN_CHECKS.join(", ")
                );
            }
            libtorch::provision(&root)?;
            let test = name.replace('-', "_");
            cargo(
                &root,
                &[
                    "test",
                    "--release",
                    "--test",
                    "learn",
                    "--",
                    "--ignored",
                    "--exact",
                    "--nocapture",
                    &test,
                ],
            )
        }
        "fuzz" => {
            let seconds = args.get(1).map(String::as_str).unwrap_or("600");
            if seconds.parse::<u64>().is_err() {
                bail!("`cargo xtask fuzz` takes a number of seconds, not `{seconds}`");
            }
            libtorch::provision(&root)?;
            std::env::set_var("RLSWEEP_FUZZ_SECONDS", seconds);
            cargo(
                &root,
                &[
                    "test",
                    "--release",
                    "--test",
                    "fuzz_sweep",
                    "--",
                    "--nocapture",
                    "--test-threads",
                    "1",
                ],
            )
        }
        "sweep" => {
            if args.len() < 2 {
                bail!("`cargo xtask sweep` needs a sweep file, e.g. `cargo xtask sweep sweeps/pendulum.yaml`");
            }
            libtorch::provision(&root)?;
            let mut cargo_args = vec!["run", "--quiet", "--release", "--bin", "rlsweep", "--", "sweep"];
            cargo_args.extend(args[1..].iter().map(String::as_str));
            cargo(&root, &cargo_args)
        }
        "-h" | "--help" | "help" => {
            print!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        other => {
            eprint!("xtask: unknown command `{other}`\n\n{USAGE}");
            Ok(ExitCode::from(2))
        }
    }
}

/// The workspace root (the parent of `xtask/`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// Runs the same cargo that runs us, in the workspace root; passes its exit code on.
fn cargo(root: &Path, args: &[&str]) -> Result<ExitCode> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(&cargo)
        .args(args)
        .current_dir(root)
        .status()
        .with_context(|| format!("cannot run {}", cargo.to_string_lossy()))?;
    Ok(match status.code() {
        Some(0) => ExitCode::SUCCESS,
        Some(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        None => ExitCode::from(1),
    })
}

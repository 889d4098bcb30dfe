//! Developer commands: `cargo xtask <command>`.
//!
//! The rlsweep binary needs no libtorch: `sweep`, `reports` and `peers` only
//! build it. The tests and benchmarks link libtorch (the oracle the products
//! and gradients are checked against, and the MKL they are measured against),
//! so `test`, `bench`, `learn`, `fuzz` and `gate-audit` first provision it (a
//! no-op once done), then run cargo with nothing for the user to export:
//! `.cargo/config.toml` points `LIBTORCH` at `target/libtorch`, and rlsweep's
//! build script bakes an rpath into every test.

mod committed;
mod gate;
mod gate_audit;
mod libtorch;
mod peers;
mod pixel_peers;
mod slurm;
mod sweep;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  sweep FILE [ARGS...]  build, then `rlsweep sweep FILE ARGS...` (which trains, then writes the report)
                        ($RLSWEEP_BIN: use that rlsweep binary instead of building one)
  test                  provision, run every test, the terminal check and the committed reports' check, then
                        the regression gate (sweeps/gate.yaml, 400 runs; what CI runs)
  gate-audit [BUG...]   plant each bug of xtask/gate-audit/ in turn and see whether the gates catch it
  reports               check the sweep folders committed under reports/ (manifest, re-made summary, the
                        first 30 episodes of two runs re-run)
  bench                 provision, then run the throughput benchmarks against MKL, the pixel ones (rendering,
                        the encoder against libtorch's convolutions) and the scale benchmark
                        (synthetic sweeps of 2,000 and twice 10,000 runs: plan, status, report; see BENCHMARKS.md)
  peers [--steps N] [--reps N] [--core N] [--no-write] [--only state|pixels]
                        rlsweep vs SBX and Stable-Baselines3 (SAC-autotune, TD3, DDPG at batch 256 and 30), then
                        pixel SAC vs a PyTorch DrQ-style SAC (64² and 84², batch 32 and 128), one pinned core
                        (default: the last), N steps a state run (6000), N repetitions (2); installs the Python
                        peers under target/peers/ once and writes the table into BENCHMARKS.md (not with --only)
  learn NAME            a long learning check (tests/it/learn.rs), e.g. `learn ddpg-pendulum`
  fuzz [SECONDS]        fuzz the sweep parser and planner for SECONDS (default 600)
  provision             only provision libtorch (for the tests and benchmarks) and print where it is
  slurm up|down         start (installing it once) or stop a one-node Slurm on 127.0.0.1 for the tests
";

/// The learning checks of tests/it/learn.rs (test `ddpg_pendulum` is `ddpg-pendulum`).
const LEARN_CHECKS: [&str; 6] =
    ["ddpg-pendulum", "sac-pendulum", "sac-autotune-pendulum", "td3-pendulum", "d4pg-pendulum", "pixels-pendulum"];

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
            ensure_installed("chromium", "chromium", "the report's browser test")?;
            ensure_installed("script", "bsdutils", "the terminal tests (util-linux `script`)")?;
            // The browser test of the report may not skip here.
            std::env::set_var("RLSWEEP_REQUIRE_BROWSER", "1");
            // A one-node Slurm for the Slurm backend's tests, stopped however the tests end.
            slurm::up(&root)?;
            let _slurm = slurm::Running(&root);
            std::env::set_var("SLURM_CONF", slurm::conf(&root));
            std::env::set_var("RLSWEEP_REQUIRE_SLURM", "1");
            let tested = cargo(&root, &["test", "--workspace", "--release"])?;
            if tested != ExitCode::SUCCESS {
                return Ok(tested);
            }
            readme_build_needs_no_libtorch(&root)?;
            sweep::check_under_a_terminal(&root)?;
            committed::check(&root)?;
            gate::run(&root)
        }
        "gate-audit" => {
            libtorch::provision(&root)?;
            gate_audit::run(&root, &args[1..])
        }
        "reports" => {
            let built = cargo(&root, &BUILD_RLSWEEP)?;
            if built != ExitCode::SUCCESS {
                return Ok(built);
            }
            committed::check(&root)?;
            Ok(ExitCode::SUCCESS)
        }
        "bench" => {
            libtorch::provision(&root)?;
            for bench in ["throughput", "pixels"] {
                let ran = cargo(&root, &["bench", "--workspace", "--bench", bench])?;
                if ran != ExitCode::SUCCESS {
                    return Ok(ran);
                }
            }
            cargo(&root, &["bench", "--workspace", "--bench", "scale"])
        }
        "peers" => {
            let built = cargo(&root, &BUILD_RLSWEEP)?;
            if built != ExitCode::SUCCESS {
                return Ok(built);
            }
            peers::run(&root, &root.join("target/release/rlsweep"), &args[1..])
        }
        "learn" => {
            let Some(name) = args.get(1) else {
                bail!("`cargo xtask learn` needs a check name: {}", LEARN_CHECKS.join(", "));
            };
            if !LEARN_CHECKS.contains(&name.as_str()) {
                bail!("unknown learning check `{name}`; valid choices: {}", LEARN_CHECKS.join(", "));
            }
            libtorch::provision(&root)?;
            let test = format!("learn::{}", name.replace('-', "_"));
            cargo(&root, &[&TEST_IT[..], &["--", "--ignored", "--exact", "--nocapture", &test]].concat())
        }
        "fuzz" => {
            let seconds = args.get(1).map(String::as_str).unwrap_or("600");
            if seconds.parse::<u64>().is_err() {
                bail!("`cargo xtask fuzz` takes a number of seconds, not `{seconds}`");
            }
            libtorch::provision(&root)?;
            std::env::set_var("RLSWEEP_FUZZ_SECONDS", seconds);
            cargo(&root, &[&TEST_IT[..], &["fuzz_sweep::", "--", "--nocapture", "--test-threads", "1"]].concat())
        }
        "sweep" => {
            if args.len() < 2 {
                bail!("`cargo xtask sweep` needs a sweep file, e.g. `cargo xtask sweep sweeps/pendulum.yaml`");
            }
            let rlsweep = match std::env::var_os("RLSWEEP_BIN") {
                // An rlsweep already built (or installed): no provisioning, no build.
                Some(bin) => PathBuf::from(bin),
                None => {
                    let built = cargo(&root, &BUILD_RLSWEEP)?;
                    if built != ExitCode::SUCCESS {
                        return Ok(built);
                    }
                    root.join("target/release/rlsweep")
                }
            };
            sweep::sweep(&rlsweep, &args[1..])
        }
        "slurm" => match args.get(1).map(String::as_str) {
            Some("up") => {
                slurm::up(&root)?;
                println!("export SLURM_CONF={}", slurm::conf(&root).display());
                Ok(ExitCode::SUCCESS)
            }
            Some("down") => {
                slurm::down(&root);
                Ok(ExitCode::SUCCESS)
            }
            _ => bail!("`cargo xtask slurm` takes `up` or `down`"),
        },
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

/// Installs Debian's `package` (which provides `program`, needed by `what`) when `program` is absent.
fn ensure_installed(program: &str, package: &str, what: &str) -> Result<()> {
    if found(program) {
        return Ok(());
    }
    eprintln!("xtask: installing Debian's {package} for {what} (once)");
    if !(apt(&["update", "-qq"])? && apt(&["install", "-y", "-qq", "--no-install-recommends", package])?)
        || !found(program)
    {
        bail!(
            "{what} needs `{program}` (Debian's `{package}`), and `apt-get install {package}` failed. \
             Install it (as root: `apt-get update && apt-get install {package}`), then run `cargo xtask test` again."
        );
    }
    Ok(())
}

/// Whether `program` is on PATH.
fn found(program: &str) -> bool {
    Command::new("which").arg(program).output().is_ok_and(|o| o.status.success())
}

/// Runs `apt-get ARGS` non-interactively; whether it succeeded.
fn apt(args: &[&str]) -> Result<bool> {
    Ok(Command::new("apt-get")
        .args(args)
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status()
        .context("cannot run apt-get")?
        .success())
}

/// The workspace root (the parent of `xtask/`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// `cargo test` of the integration-test binary (tests/it/), as `cargo xtask test` builds it.
const TEST_IT: [&str; 5] = ["test", "--workspace", "--release", "--test", "it"];

/// How every command builds the release rlsweep. `--workspace` resolves
/// dependency features as `cargo test --workspace` does (xtask's dependencies
/// unify features with rlsweep's) and rlsweep's Cargo.toml names the features
/// its dev-dependencies switch on, so after `cargo xtask test` this build finds
/// every crate fresh; without either, some crates and rlsweep are rebuilt.
pub(crate) const BUILD_RLSWEEP: [&str; 5] = ["build", "--release", "--workspace", "--bin", "rlsweep"];

/// README's build line (`cargo build` + [`BUILD_RLSWEEP`]'s arguments) builds the
/// binary, and what it compiles holds no libtorch: neither `tch` nor `torch-sys`
/// among rlsweep's normal and build dependencies (the tests' oracle is a
/// dev-dependency), so the line works on a machine without libtorch.
fn readme_build_needs_no_libtorch(root: &Path) -> Result<()> {
    let line = format!("cargo {}", BUILD_RLSWEEP.join(" "));
    let readme = std::fs::read_to_string(root.join("README.md")).context("cannot read README.md")?;
    if !readme.lines().any(|l| l.trim_start().starts_with(&line)) {
        bail!("README.md does not show the build line `{line}` that this check holds true");
    }
    let tree = cargo_command()
        .args(["tree", "-p", "rlsweep", "-e", "normal,build", "--prefix", "none", "--format", "{p}"])
        .current_dir(root)
        .output()
        .context("cannot run cargo tree")?;
    if !tree.status.success() {
        bail!("cargo tree failed: {}", String::from_utf8_lossy(&tree.stderr));
    }
    let linked: Vec<String> = String::from_utf8_lossy(&tree.stdout)
        .lines()
        .filter(|l| l.starts_with("tch ") || l.starts_with("torch-sys "))
        .map(str::to_owned)
        .collect();
    if !linked.is_empty() {
        bail!("`{line}` would need libtorch: rlsweep depends on {} outside its dev-dependencies", linked.join(", "));
    }
    if cargo(root, &BUILD_RLSWEEP)? != ExitCode::SUCCESS {
        bail!("README's build line `{line}` failed");
    }
    println!("xtask: README's build line `{line}` builds rlsweep, and nothing it compiles needs libtorch");
    Ok(())
}

/// Runs the same cargo that runs us, in the workspace root; passes its exit code on.
fn cargo(root: &Path, args: &[&str]) -> Result<ExitCode> {
    let status = cargo_command().args(args).current_dir(root).status().context("cannot run cargo")?;
    Ok(exit_code(status))
}

/// A command of the same cargo that runs us, without the variables `cargo run` set for xtask.
fn cargo_command() -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(&cargo);
    // `cargo run` gave us xtask's CARGO_MANIFEST_DIR, CARGO_PKG_* …; some build
    // scripts (ring's) watch those, so passing them on would make every
    // `cargo xtask` build and every plain `cargo` build invalidate each other.
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy();
        if key.starts_with("CARGO_PKG_")
            || key.starts_with("CARGO_MANIFEST_")
            || matches!(key.as_ref(), "CARGO_CRATE_NAME" | "CARGO_BIN_NAME" | "CARGO_PRIMARY_PACKAGE" | "OUT_DIR")
        {
            command.env_remove(key.as_ref());
        }
    }
    command
}

pub(crate) fn exit_code(status: std::process::ExitStatus) -> ExitCode {
    match status.code() {
        Some(0) => ExitCode::SUCCESS,
        Some(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        None => ExitCode::from(1),
    }
}

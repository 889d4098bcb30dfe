//! `cargo xtask peers`: rlsweep against Stable-Baselines3 (PyTorch) and SBX
//! (JAX) on the same training, side by side on one pinned core; then from
//! pictures, against a PyTorch DrQ-style SAC ([`super::pixel_peers`]).
//!
//! Each measurement trains one algorithm on Pendulum-v1 with hidden 256×256,
//! one update per environment step from the 256th transition on, for the same
//! number of steps. The three programs run one after another on the same core,
//! in alternation, every (algorithm, batch) once per repetition, so slow
//! drifts of the machine touch all three alike. The Python side lives in a
//! virtual environment under `target/peers/` installed from the pinned
//! `xtask/peers/requirements.txt`.

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use super::pixel_peers;

/// The (algorithm, batch) pairs compared, the headline first.
const CASES: [(&str, usize); 6] =
    [("sac_autotune", 256), ("sac_autotune", 30), ("td3", 256), ("td3", 30), ("ddpg", 256), ("ddpg", 30)];

/// The programs compared, in the order they run within a case.
const SIDES: [Side; 3] = [Side::Rlsweep, Side::Sbx, Side::Sb3];

/// Where BENCHMARKS.md's table of this command begins and ends.
const BEGIN: &str = "<!-- cargo xtask peers: begin -->";
const END: &str = "<!-- cargo xtask peers: end -->";

/// Steps an episode of Pendulum-v1 lasts (its time limit).
const EPISODE: usize = 200;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Side {
    Rlsweep,
    Sbx,
    Sb3,
}

/// One timed training: environment steps per second over the whole training
/// and over its second half.
#[derive(Debug, Clone, Copy)]
struct Rate {
    whole: f64,
    steady: f64,
}

/// What `cargo xtask peers` was asked for.
struct Options {
    steps: usize,
    reps: usize,
    core: usize,
    write: bool,
    /// Which comparisons run: the state-based ones, the pixel ones, or both.
    state: bool,
    pixels: bool,
}

fn options(args: &[String]) -> Result<Options> {
    let last_core = std::thread::available_parallelism().map_or(1, |n| n.get()) - 1;
    let mut o = Options { steps: 6000, reps: 2, core: last_core, write: true, state: true, pixels: true };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut number = |name: &str| -> Result<usize> {
            let value = it.next().with_context(|| format!("`{name}` needs a number"))?;
            value.parse().with_context(|| format!("`{name}` takes a whole number, not `{value}`"))
        };
        match arg.as_str() {
            "--steps" => o.steps = number("--steps")?,
            "--reps" => o.reps = number("--reps")?,
            "--core" => o.core = number("--core")?,
            "--no-write" => o.write = false,
            // Half the comparison: printed, not written into BENCHMARKS.md (whose table is whole).
            "--only" => {
                match it.next().map(String::as_str) {
                    Some("state") => o.pixels = false,
                    Some("pixels") => o.state = false,
                    other => bail!("`--only` takes `state` or `pixels`, not `{}`", other.unwrap_or("")),
                }
                o.write = false;
            }
            other => {
                bail!(
                    "unknown option `{other}` of `cargo xtask peers`; valid: --steps, --reps, --core, --no-write, --only"
                )
            }
        }
    }
    if o.steps < 2 * EPISODE || !o.steps.is_multiple_of(EPISODE) {
        bail!("--steps must be a multiple of {EPISODE} (Pendulum's episode) of at least {}", 2 * EPISODE);
    }
    if o.reps == 0 {
        bail!("--reps must be at least 1");
    }
    Ok(o)
}

/// Runs the comparison with the release rlsweep at `rlsweep`.
pub fn run(root: &Path, rlsweep: &Path, args: &[String]) -> Result<ExitCode> {
    let o = options(args)?;
    if !super::found("taskset") {
        bail!("`cargo xtask peers` pins each program with `taskset` (util-linux); install it and run again");
    }
    let python = provision(root)?;
    let dir = root.join("target/peers");
    let mut results: Vec<(usize, &str, usize, Side, Rate)> = Vec::new();
    let mut pixels = Vec::new();
    for rep in 1..=o.reps {
        for (algorithm, batch) in CASES.into_iter().filter(|_| o.state) {
            for side in SIDES {
                let rate = match side {
                    Side::Rlsweep => rlsweep_rate(rlsweep, &dir, algorithm, batch, &o)?,
                    Side::Sbx | Side::Sb3 => python_rate(root, &python, side, algorithm, batch, &o)?,
                };
                eprintln!(
                    "xtask peers: repetition {rep}: {algorithm} batch {batch} {side:?}: {:.0} env steps/s (second half {:.0})",
                    rate.whole, rate.steady
                );
                results.push((rep, algorithm, batch, side, rate));
            }
        }
        for case in pixel_peers::CASES.into_iter().filter(|_| o.pixels) {
            let ours = pixel_peers::rlsweep_rate(rlsweep, &dir, o.core, case)?;
            let theirs = pixel_peers::python_rate(root, &python, o.core, case)?;
            eprintln!(
                "xtask peers: repetition {rep}: pixels {case:?}: rlsweep {:.1} env steps/s, {:.3} s/update; \
                 PyTorch {:.1}, {:.3}",
                ours.env_steps_per_s, ours.update_s, theirs.env_steps_per_s, theirs.update_s
            );
            pixels.push((case, ours, theirs));
        }
    }
    let mut table = if o.state { table(&results, &o) } else { String::new() };
    if o.pixels {
        table.push_str(&pixel_peers::table(&pixels, o.core, o.reps));
    }
    print!("{table}");
    fs::write(dir.join("table.md"), &table)?;
    if o.write {
        splice(&root.join("BENCHMARKS.md"), &table)?;
        eprintln!("xtask peers: wrote the table into BENCHMARKS.md");
    }
    Ok(ExitCode::SUCCESS)
}

/// Makes sure `target/peers/venv` holds exactly the pinned requirements; returns its python.
fn provision(root: &Path) -> Result<PathBuf> {
    let requirements = root.join("xtask/peers/requirements.txt");
    let pinned = fs::read(&requirements).with_context(|| format!("cannot read {}", requirements.display()))?;
    let want = format!("{:x}", Sha256::digest(&pinned));
    let venv = root.join("target/peers/venv");
    let python = venv.join("bin/python");
    let marker = venv.join("rlsweep-peers.sha256");
    if fs::read_to_string(&marker).is_ok_and(|have| have.trim() == want) && python.exists() {
        return Ok(python);
    }
    if !python.exists() {
        eprintln!("xtask peers: creating a Python environment in {}", venv.display());
        let made = Command::new("python3").arg("-m").arg("venv").arg(&venv).status();
        if !made.is_ok_and(|s| s.success()) {
            bail!(
                "`python3 -m venv {}` failed: `cargo xtask peers` needs Python 3.11 with venv (on Debian: \
                 `apt-get install python3-venv`)",
                venv.display()
            );
        }
    }
    eprintln!("xtask peers: installing the pinned peers (torch, stable-baselines3, sbx-rl, jax, gymnasium; once)");
    let status = Command::new(&python)
        .args(["-m", "pip", "install", "--no-input", "--quiet", "-r"])
        .arg(&requirements)
        .status()
        .context("cannot run pip in the peers' environment")?;
    if !status.success() {
        bail!(
            "`pip install -r {}` failed ({status}); check that pip reaches the Python package index, then run \
             `cargo xtask peers` again (the environment is reused)",
            requirements.display()
        );
    }
    fs::write(&marker, want)?;
    Ok(python)
}

/// The rlsweep side: one run of a RunSpec matching the Python peers' settings.
fn rlsweep_rate(rlsweep: &Path, dir: &Path, algorithm: &str, batch: usize, o: &Options) -> Result<Rate> {
    let episodes = o.steps / EPISODE;
    let name = format!("{algorithm}-{batch}");
    let spec = dir.join("specs").join(format!("{name}.yaml"));
    fs::create_dir_all(spec.parent().expect("a file in specs/"))?;
    // SAC's and TD3's learning rates and τ as SB3's defaults; one 1-episode test phase at the end
    // (a run has at least one).
    fs::write(
        &spec,
        format!(
            "env: Pendulum-v1\nalgorithm: {algorithm}\nreplay: uniform\nseed: 0\nepisodes: {episodes}\n\
             episode_max_len: {EPISODE}\nrandom_episodes: 0\nbatch_size: {batch}\nreplay_min_size: 256\n\
             replay_max_size: 1000000\nactor_lr: 3e-4\ncritic_lr: 3e-4\nsoft_target_tau: 0.005\n\
             hidden: [256, 256]\nn_updates_per_step: 1\ntest: {{every_n_episode: {episodes}, n_tests: 1}}\n"
        ),
    )?;
    let (times, path) = run_pinned(rlsweep, &spec, &dir.join("runs").join(&name), o.core)?;
    let elapsed: Vec<f64> = times
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).and_then(|t| t.parse().ok()).context("a times.csv row without elapsed_s"))
        .collect::<Result<_>>()?;
    if elapsed.len() != episodes {
        bail!("{} has {} episodes, not {episodes}", path.display(), elapsed.len());
    }
    // The second half: the episodes after the first ⌊episodes / 2⌋.
    let (half, end) = (elapsed[episodes / 2 - 1], elapsed[episodes - 1]);
    let second_half_steps = (episodes - episodes / 2) * EPISODE;
    Ok(Rate { whole: o.steps as f64 / end, steady: second_half_steps as f64 / (end - half) })
}

/// `rlsweep run SPEC` into the folder `out` (emptied first, so it holds only
/// this measurement's run) on `core`; returns the run's times.csv and its path.
pub fn run_pinned(rlsweep: &Path, spec: &Path, out: &Path, core: usize) -> Result<(String, PathBuf)> {
    if out.exists() {
        fs::remove_dir_all(out).with_context(|| format!("cannot clear {}", out.display()))?;
    }
    let ran = pinned(core, rlsweep).arg("run").arg(spec).arg("--out").arg(out).arg("--force").output();
    let ran = ran.context("cannot run rlsweep")?;
    if !ran.status.success() {
        bail!("`rlsweep run {}` failed ({}):\n{}", spec.display(), ran.status, String::from_utf8_lossy(&ran.stderr));
    }
    let run = fs::read_dir(out.join("runs"))?.next().context("rlsweep run wrote no run folder")??.path();
    let path = run.join("times.csv");
    Ok((fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?, path))
}

/// `program` to be run on `core` only (`taskset -c core program …`).
pub fn pinned(core: usize, program: &Path) -> Command {
    let mut command = Command::new("taskset");
    command.arg("-c").arg(core.to_string()).arg(program);
    command
}

/// A Python side: `xtask/peers/peer.py` on the pinned core, its JSON line read back.
fn python_rate(root: &Path, python: &Path, side: Side, algorithm: &str, batch: usize, o: &Options) -> Result<Rate> {
    let library = if side == Side::Sbx { "sbx" } else { "sb3" };
    let mut command = pinned(o.core, python);
    command.arg(root.join("xtask/peers/peer.py")).args(["--library", library, "--algorithm", algorithm]);
    command.args(["--batch", &batch.to_string(), "--steps", &o.steps.to_string()]);
    let field = python_json(command, "peer.py")?;
    Ok(Rate { whole: field("steps_per_s")?, steady: field("steady_steps_per_s")? })
}

/// Runs a Python peer (`script` names it in messages) and reads back the
/// JSON object of its last line: a lookup of its numbers by key.
pub fn python_json(mut command: Command, script: &str) -> Result<impl Fn(&str) -> Result<f64>> {
    let output = command.output().context("cannot run the peers' python")?;
    if !output.status.success() {
        bail!("{script} {:?} failed ({}):\n{}", command, output.status, String::from_utf8_lossy(&output.stderr));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout.lines().last().with_context(|| format!("{script} printed nothing"))?.to_owned();
    let json: serde_json::Value = serde_json::from_str(&line).with_context(|| format!("{script} printed `{line}`"))?;
    let script = script.to_owned();
    Ok(move |k: &str| json[k].as_f64().with_context(|| format!("{script}'s `{line}` has no number `{k}`")))
}

/// This machine's CPU model, as /proc/cpuinfo names it.
pub fn cpu_name() -> String {
    fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// BENCHMARKS.md's table: per (algorithm, batch) the range over repetitions.
fn table(results: &[(usize, &str, usize, Side, Rate)], o: &Options) -> String {
    let cpu = cpu_name();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "`cargo xtask peers` on core {} of a {}-core {cpu}: Pendulum-v1, hidden 256×256, one update per step from \
         the 256th transition, {} steps, {} repetitions (ranges over them; \"2nd half\": the rate over the last {} \
         steps, after JIT compilation). Ratios are of whole-run rates, each repetition's three runs adjacent in time.",
        o.core,
        o.core + 1,
        o.steps,
        o.reps,
        o.steps / 2
    );
    out.push('\n');
    out.push_str(
        "| algorithm | batch | rlsweep env steps/s | SBX (JAX) | SB3 (PyTorch) | rlsweep ÷ SBX | rlsweep ÷ SB3 |\n",
    );
    out.push_str("|---|---|---|---|---|---|---|\n");
    let range = |v: &[f64], digits: usize| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        if format!("{lo:.digits$}") == format!("{hi:.digits$}") {
            format!("{lo:.digits$}")
        } else {
            format!("{lo:.digits$}–{hi:.digits$}")
        }
    };
    for (algorithm, batch) in CASES {
        let of = |side: Side| -> Vec<Rate> {
            results.iter().filter(|r| r.1 == algorithm && r.2 == batch && r.3 == side).map(|r| r.4).collect()
        };
        let (rl, sbx, sb3) = (of(Side::Rlsweep), of(Side::Sbx), of(Side::Sb3));
        let cell = |rates: &[Rate]| {
            let whole: Vec<f64> = rates.iter().map(|r| r.whole).collect();
            let steady: Vec<f64> = rates.iter().map(|r| r.steady).collect();
            format!("{} (2nd half {})", range(&whole, 0), range(&steady, 0))
        };
        let ratio = |peer: &[Rate]| {
            let r: Vec<f64> = rl.iter().zip(peer).map(|(a, b)| a.whole / b.whole).collect();
            format!("{}×", range(&r, 1))
        };
        let _ = writeln!(
            out,
            "| {algorithm} | {batch} | {} | {} | {} | {} | {} |",
            cell(&rl),
            cell(&sbx),
            cell(&sb3),
            ratio(&sbx),
            ratio(&sb3)
        );
    }
    out
}

/// Replaces what lies between the markers in `path` with `table`.
fn splice(path: &Path, table: &str) -> Result<()> {
    let text = fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (Some(begin), Some(end)) = (text.find(BEGIN), text.find(END)) else {
        bail!("{} has no `{BEGIN}` … `{END}` markers to write the table between", path.display());
    };
    let spliced = format!("{}{BEGIN}\n{table}{}", &text[..begin], &text[end..]);
    fs::write(path, spliced).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn options_are_checked() {
        let o = options(&args(&["--steps", "400", "--reps", "3", "--core", "0", "--no-write"])).unwrap();
        assert_eq!((o.steps, o.reps, o.core, o.write), (400, 3, 0, false));
        let pixels = options(&args(&["--only", "pixels"])).unwrap();
        assert_eq!((pixels.state, pixels.pixels, pixels.write), (false, true, false), "half a table is not written");
        let bad_cases: [&[&str]; 7] = [
            &["--steps", "250"],
            &["--steps", "200"],
            &["--reps", "0"],
            &["--steps", "x"],
            &["--fast"],
            &["--only"],
            &["--only", "both"],
        ];
        for bad in bad_cases {
            assert!(options(&args(bad)).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn table_gives_ranges_and_per_repetition_ratios() {
        let o = Options { steps: 6000, reps: 2, core: 1, write: false, state: true, pixels: true };
        let mut results = Vec::new();
        for (rep, rl, sbx) in [(1, 200.0, 100.0), (2, 220.0, 100.0)] {
            for (algorithm, batch) in CASES {
                results.push((rep, algorithm, batch, Side::Rlsweep, Rate { whole: rl, steady: rl }));
                results.push((rep, algorithm, batch, Side::Sbx, Rate { whole: sbx, steady: 110.0 }));
                results.push((rep, algorithm, batch, Side::Sb3, Rate { whole: 50.0, steady: 50.0 }));
            }
        }
        let t = table(&results, &o);
        assert!(t.contains("| sac_autotune | 256 | 200–220 (2nd half 200–220) | 100 (2nd half 110) | 50 (2nd half 50) | 2.0–2.2× | 4.0–4.4× |"), "{t}");
    }

    #[test]
    fn splice_replaces_only_between_the_markers() {
        let dir = std::env::temp_dir().join(format!("xtask-peers-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("B.md");
        fs::write(&path, format!("head\n{BEGIN}\nold\n{END}\ntail\n")).unwrap();
        splice(&path, "new\n").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), format!("head\n{BEGIN}\nnew\n{END}\ntail\n"));
        fs::write(&path, "no markers").unwrap();
        assert!(splice(&path, "x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }
}

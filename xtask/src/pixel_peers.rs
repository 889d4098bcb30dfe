//! `cargo xtask peers`' pixel rows: rlsweep's pixel SAC-autotune against a
//! PyTorch DrQ-style SAC of the same architecture (`xtask/peers/pixel_peer.py`:
//! gymnasium's own frames area-averaged to the picture size, libtorch's CPU
//! convolutions) on the same pinned core, one after the other.
//!
//! Each case trains a whole short run of Pendulum-v1 from pictures (3 stacked
//! RGB frames, action repeat 2, the first episode random, updates from the
//! 200th transition, one test episode at the end) at one picture size and
//! batch, and reads back its environment steps per second (rendering, the
//! frame stack, the replay, the updates and the test, everything a run does)
//! and its seconds per update (the whole SAC update with the encoder's).

use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The (picture size, batch) pairs compared.
pub const CASES: [(usize, usize); 4] = [(64, 32), (64, 128), (84, 32), (84, 128)];

/// Episodes of each run (200 environment steps, 100 agent steps each).
const EPISODES: usize = 4;
/// Transitions stored before the first update.
const REPLAY_MIN: usize = 200;

/// One timed pixel run.
#[derive(Debug, Clone, Copy)]
pub struct PixelRate {
    /// Environment steps per second of the whole run.
    pub env_steps_per_s: f64,
    /// Seconds per update.
    pub update_s: f64,
}

/// rlsweep's side of case (`size`, `batch`), pinned to `core`.
pub fn rlsweep_rate(rlsweep: &Path, dir: &Path, core: usize, (size, batch): (usize, usize)) -> Result<PixelRate> {
    let name = format!("pixels-{size}-{batch}");
    let spec = dir.join("specs").join(format!("{name}.yaml"));
    fs::create_dir_all(spec.parent().expect("a file in specs/"))?;
    fs::write(
        &spec,
        format!(
            "env: Pendulum-v1\nalgorithm: sac_autotune\nobservation: pixels\npixels: {{size: {size}}}\nseed: 0\n\
             episodes: {EPISODES}\nepisode_max_len: 200\nrandom_episodes: 1\nbatch_size: {batch}\n\
             replay_min_size: {REPLAY_MIN}\nreplay_max_size: 100000\nactor_lr: 1e-3\ncritic_lr: 1e-3\n\
             alpha_lr: 1e-3\nalpha: 0.1\nsoft_target_tau: 0.01\nhidden: [256, 256]\n\
             test: {{every_n_episode: {EPISODES}, n_tests: 1}}\n"
        ),
    )?;
    let (times, _) = super::peers::run_pinned(rlsweep, &spec, &dir.join("runs").join(&name), core)?;
    let last = times.lines().last().context("an empty times.csv")?;
    let cells: Vec<f64> = last.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect();
    let [_, elapsed, updates, update_s] = cells[..] else { bail!("times.csv's row `{last}`") };
    Ok(PixelRate { env_steps_per_s: (EPISODES * 200) as f64 / elapsed, update_s: update_s / updates })
}

/// The PyTorch side of case (`size`, `batch`), pinned to `core`.
pub fn python_rate(root: &Path, python: &Path, core: usize, (size, batch): (usize, usize)) -> Result<PixelRate> {
    let mut command = super::peers::pinned(core, python);
    command.arg(root.join("xtask/peers/pixel_peer.py"));
    command.args(["--size", &size.to_string(), "--batch", &batch.to_string()]);
    command.args(["--episodes", &EPISODES.to_string(), "--replay-min", &REPLAY_MIN.to_string()]);
    command.args(["--test-every", &EPISODES.to_string(), "--tests", "1"]);
    let field = super::peers::python_json(command, "pixel_peer.py")?;
    Ok(PixelRate { env_steps_per_s: field("env_steps_per_s")?, update_s: field("update_s")? })
}

/// The pixel table: per case, ranges over repetitions of (rlsweep, PyTorch) rates.
pub fn table(results: &[((usize, usize), PixelRate, PixelRate)], core: usize, reps: usize) -> String {
    let mut out = format!(
        "\nFrom pictures, on core {core} of a {}-core {}, {reps} repetition(s): SAC-autotune, 3 stacked RGB frames, \
         action repeat 2, the default encoder, hidden 256×256, whole runs of {EPISODES} episodes with updates from \
         the {REPLAY_MIN}th transition, against a PyTorch DrQ-style SAC of the same architecture on gymnasium's own \
         frames (`xtask/peers/pixel_peer.py`, libtorch's CPU convolutions). \"Update rate ÷ PyTorch\" is PyTorch's \
         seconds per update over rlsweep's.\n\n\
         | size | batch | rlsweep env steps/s | PyTorch env steps/s | ÷ PyTorch | rlsweep s/update | PyTorch s/update | update rate ÷ PyTorch |\n\
         |---|---|---|---|---|---|---|---|\n",
        core + 1,
        super::peers::cpu_name()
    );
    let range = |v: Vec<f64>, digits: usize| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        if format!("{lo:.digits$}") == format!("{hi:.digits$}") {
            format!("{lo:.digits$}")
        } else {
            format!("{lo:.digits$}–{hi:.digits$}")
        }
    };
    for case in CASES {
        let of: Vec<(PixelRate, PixelRate)> = results.iter().filter(|r| r.0 == case).map(|r| (r.1, r.2)).collect();
        if of.is_empty() {
            continue;
        }
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {}× | {} | {} | {}× |",
            case.0,
            case.1,
            range(of.iter().map(|r| r.0.env_steps_per_s).collect(), 1),
            range(of.iter().map(|r| r.1.env_steps_per_s).collect(), 1),
            range(of.iter().map(|r| r.0.env_steps_per_s / r.1.env_steps_per_s).collect(), 2),
            range(of.iter().map(|r| r.0.update_s).collect(), 3),
            range(of.iter().map(|r| r.1.update_s).collect(), 3),
            range(of.iter().map(|r| r.1.update_s / r.0.update_s).collect(), 2),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pixel_table_gives_ranges_and_ratios_per_case() {
        let r = |steps, update_s| PixelRate { env_steps_per_s: steps, update_s };
        let results = [((64, 32), r(30.0, 0.05), r(20.0, 0.1)), ((64, 32), r(33.0, 0.05), r(20.0, 0.1))];
        let t = table(&results, 1, 2);
        assert!(t.contains("on core 1 of a 2-core") && t.contains("2 repetition(s)"), "{t}");
        assert!(t.contains("| 64 | 32 | 30.0–33.0 | 20.0 | 1.50–1.65× | 0.050 | 0.100 | 2.00× |"), "{t}");
        assert!(!t.contains("| 84 |"), "cases not measured are left out");
    }
}

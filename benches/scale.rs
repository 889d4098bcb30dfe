//! `cargo xtask bench` (scale): rlsweep itself on sweep folders of many
//! synthetic runs (no training, so what is timed is planning, `status` and
//! `report`): wall time and peak memory of the `rlsweep` binary, and the
//! size of the page it writes. Printed as Markdown rows for BENCHMARKS.md.

use rlsweep_testkit as common;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// Sweeps measured: (configurations, seeds, episodes). Many configurations
/// of few seeds, as a search writes them, and the study's seed count; and
/// few configurations of many seeds (every pairwise statistic at its largest).
const SHAPES: [(usize, usize, usize); 3] = [(100, 20, 100), (500, 20, 300), (4, 2500, 300)];

/// Runs `rlsweep ARGS` to the end; its wall time in seconds and peak resident memory in MB.
#[allow(clippy::zombie_processes)] // reaped by wait4
fn timed(args: &[&str]) -> (f64, f64) {
    let start = Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("rlsweep starts");
    let (mut status, mut usage) = (0, unsafe { std::mem::zeroed::<libc::rusage>() });
    // wait4 rather than Child::wait: it reports the child's own peak memory (and reaps it).
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    let seconds = start.elapsed().as_secs_f64();
    assert!(pid > 0 && libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "rlsweep {args:?} failed");
    (seconds, usage.ru_maxrss as f64 / 1024.0)
}

fn megabytes(path: &Path) -> f64 {
    std::fs::metadata(path).map_or(0.0, |m| m.len() as f64 / 1e6)
}

/// Writes the synthetic sweep folder `dir` of `configs` × `seeds` × `episodes`
/// (run as its own process: see `main`).
fn make_folder(dir: &Path, configs: usize, seeds: usize, episodes: usize) {
    let (yaml, runs) = common::scale_sweep(configs, seeds, episodes);
    common::synthetic_folder(dir, &yaml, &runs);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let [_, flag, dir, configs, seeds, episodes] = &args[..] {
        if flag == "--make-folder" {
            let n = |s: &str| s.parse::<usize>().expect("a count");
            return make_folder(Path::new(dir), n(configs), n(seeds), n(episodes));
        }
    }
    // `-- --keep`: leave the folders for profiling (their paths go to stderr).
    let keep = args.iter().any(|a| a == "--keep");
    println!("| scale | runs | configurations × seeds | episodes | plan s | status s | report s | report peak MB | index.html MB | summary/ MB |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (configs, seeds, episodes) in SHAPES {
        let dir = std::env::temp_dir().join(format!("rlsweep-bench-scale-{}-{configs}x{seeds}", std::process::id()));
        // Made by a child process: a child's peak memory as wait4 reports it
        // includes its parent's (the memory it was spawned from), so this
        // process stays small. Then flushed to disk, as a sweep's runs are
        // long before its report, so that the report does not wait on the writeback.
        let made = Command::new(std::env::current_exe().expect("the bench's path"))
            .arg("--make-folder")
            .arg(&dir)
            .args([configs, seeds, episodes].map(|n| n.to_string()))
            .status()
            .expect("the folder's maker starts");
        assert!(made.success(), "the synthetic folder is made");
        unsafe { libc::sync() };
        let sweep_file = dir.join("sweep.yaml");
        let (dir_s, file_s) = (dir.to_str().unwrap(), sweep_file.to_str().unwrap());
        let (plan_s, _) = timed(&["plan", file_s, "--out", dir_s]);
        let (status_s, _) = timed(&["status", dir_s]);
        let (report_s, report_mb) = timed(&["report", dir_s]);
        let summary: f64 = std::fs::read_dir(dir.join("summary"))
            .map(|entries| entries.flatten().map(|e| megabytes(&e.path())).sum())
            .unwrap_or(0.0);
        println!(
            "| scale | {} | {configs} × {seeds} | {episodes} | {plan_s:.2} | {status_s:.2} | {report_s:.2} | {report_mb:.0} | {:.1} | {summary:.1} |",
            configs * seeds,
            megabytes(&dir.join("index.html"))
        );
        if keep {
            eprintln!("kept {}", dir.display());
        } else {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

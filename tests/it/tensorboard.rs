//! Each run's TensorBoard event file, read back by an independent reader: the
//! `crc` crate's CRC-32/ISCSI for the record checksums and `prost`-derived
//! messages written from tensorflow's event.proto / summary.proto.

use crate::common;

use common::tfrecord::records;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_owned).collect();
    (header, lines.map(|l| l.split(',').map(str::to_owned).collect()).collect())
}

#[test]
fn every_run_writes_tensorboard_scalars_that_an_independent_reader_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "algorithm: sac\nseed: 3\nepisodes: 6\nepisode_max_len: 30\nrandom_episodes: 1\nbatch_size: 8\n\
                replay_min_size: 20\nhidden: [8]\ntest: {every_n_episode: 2, n_tests: 2}\n";
    std::fs::write(dir.path().join("spec.yaml"), spec).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["run", "spec.yaml", "--out", "out"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = dir.path().join(String::from_utf8_lossy(&out.stdout).trim());
    let files: Vec<_> = std::fs::read_dir(run.join("tb")).unwrap().flatten().map(|e| e.path()).collect();
    assert_eq!(files.len(), 1);
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.starts_with("events.out.tfevents."), "{name}");
    let events = records(&std::fs::read(&files[0]).unwrap());
    assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));

    // (tag, step) → value, for both step axes.
    let mut scalars: BTreeMap<(String, i64), f32> = BTreeMap::new();
    let mut wall = Vec::new();
    for e in &events[1..] {
        wall.push(e.wall_time);
        for v in &e.summary.as_ref().expect("scalars").value {
            scalars.insert((v.tag.clone(), e.step), v.simple_value.expect("a simple value"));
        }
    }
    assert!(wall.windows(2).all(|w| w[0] <= w[1]) || wall.len() < 2, "wall times go forward");
    let (header, rows) = csv(&run.join("episodes.csv"));
    assert!(header.contains(&"alpha".to_owned()), "SAC logs α: {header:?}");
    let mut env_steps = 0i64;
    let mut checked = 0;
    for row in &rows {
        let episode: i64 = row[0].parse().unwrap();
        env_steps += row[1].parse::<i64>().unwrap();
        for (column, cell) in header.iter().zip(row).skip(2) {
            if cell.is_empty() {
                continue;
            }
            let want = cell.parse::<f64>().unwrap() as f32;
            assert_eq!(scalars[&(format!("train/{column}"), episode)], want, "train/{column} at episode {episode}");
            assert_eq!(scalars[&(format!("by_env_step/train/{column}"), env_steps)], want);
            checked += 1;
        }
    }
    assert!(checked >= 6 * 2, "{checked} scalars checked");
    let (header, rows) = csv(&run.join("tests.csv"));
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let episode: i64 = row[0].parse().unwrap();
        for column in ["mean", "std", "min", "max"] {
            let i = header.iter().position(|h| h == column).unwrap();
            assert_eq!(scalars[&(format!("test/{column}"), episode)], row[i].parse::<f64>().unwrap() as f32);
        }
    }
}

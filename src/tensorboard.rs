//! TensorBoard event files: each run's scalars as `runs/<id>/tb/events.out.tfevents.*`,
//! so `tensorboard --logdir <sweep folder>` shows every run.
//!
//! The record format is TFRecord: a little-endian u64 length, the masked CRC-32C
//! of those 8 bytes, the data, the masked CRC-32C of the data. Each record's data
//! is an `Event` protobuf (tensorflow/core/util/event.proto): `wall_time` (field 1,
//! double), `step` (2, int64), `file_version` (3, string) in the first record,
//! and `summary` (5) holding `Summary.Value`s with a `tag` (1) and a
//! `simple_value` (2, float) each. Written by hand: the encoding is a few lines.

use crate::store::EpisodeEnd;
use crate::train::RunResult;
use std::time::{SystemTime, UNIX_EPOCH};

/// The CRC-32C (Castagnoli, reflected polynomial 0x82F63B78) of `data`.
pub fn crc32c(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 { 0x82F6_3B78 ^ (c >> 1) } else { c >> 1 };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    !data.iter().fold(!0u32, |c, &b| TABLE[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8))
}

/// TFRecord's masked CRC: rotated right by 15 and offset, so a CRC of CRCs stays strong.
pub fn masked_crc(data: &[u8]) -> u32 {
    crc32c(data).rotate_right(15).wrapping_add(0xa282_ead8)
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited protobuf field.
fn bytes_field(out: &mut Vec<u8>, field: u32, bytes: &[u8]) {
    varint(out, u64::from(field << 3 | 2));
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// One `Event` protobuf: a header (`file_version`) or scalars at `step`.
fn event(wall_time: f64, step: i64, file_version: Option<&str>, scalars: &[(&str, f64)]) -> Vec<u8> {
    let mut e = Vec::new();
    e.push(1 << 3 | 1);
    e.extend_from_slice(&wall_time.to_le_bytes());
    e.push(2 << 3);
    varint(&mut e, step as u64);
    if let Some(v) = file_version {
        bytes_field(&mut e, 3, v.as_bytes());
    }
    if !scalars.is_empty() {
        let mut summary = Vec::new();
        for (tag, value) in scalars {
            let mut v = Vec::new();
            bytes_field(&mut v, 1, tag.as_bytes());
            v.push(2 << 3 | 5);
            v.extend_from_slice(&(*value as f32).to_le_bytes());
            bytes_field(&mut summary, 1, &v);
        }
        bytes_field(&mut e, 5, &summary);
    }
    e
}

/// Appends one TFRecord holding `data`.
fn record(out: &mut Vec<u8>, data: &[u8]) {
    let len = (data.len() as u64).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
}

/// Appends one event of `scalars`, each tag prefixed with `prefix`.
fn tagged(out: &mut Vec<u8>, wall_time: f64, step: i64, prefix: &str, scalars: &[(&str, f64)]) {
    let tags: Vec<String> = scalars.iter().map(|(t, _)| format!("{prefix}{t}")).collect();
    let tagged: Vec<(&str, f64)> = tags.iter().map(String::as_str).zip(scalars.iter().map(|s| s.1)).collect();
    record(out, &event(wall_time, step, None, &tagged));
}

fn unix_seconds(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH).unwrap_or_default().as_secs_f64()
}

/// The file name TensorBoard looks for, stamped with the run's start (Unix seconds).
pub fn file_name(started: SystemTime) -> String {
    format!("events.out.tfevents.{}.rlsweep", started.duration_since(UNIX_EPOCH).unwrap_or_default().as_secs())
}

/// The event file of one run. Tags: `train/return`, `train/running_mean_100` and
/// the algorithm's update metrics (`train/critic_loss`, `train/alpha`, …) per
/// training episode; `test/mean`, `test/std`, `test/min`, `test/max` per test
/// phase. Step = episode; the same scalars again under `by_env_step/…` with
/// step = environment steps done by the end of that episode. `wall_time` is
/// when the episode ended (`episode_ends`, Unix time; episodes without one,
/// such as those restored from a checkpoint, get `started`).
pub fn run_events(result: &RunResult, started: SystemTime, episode_ends: &[EpisodeEnd]) -> Vec<u8> {
    let ends: std::collections::BTreeMap<usize, SystemTime> = episode_ends.iter().map(|e| (e.episode, e.at)).collect();
    let ended = |episode: usize| unix_seconds(ends.get(&episode).copied().unwrap_or(started));
    let mut out = Vec::new();
    record(&mut out, &event(unix_seconds(started), 0, Some("brain.Event:2"), &[]));
    // Diagnostics go beside the scalars of their episode or test phase, named without their prefix.
    let diagnostics = |episode: usize, test: bool| {
        let rows = result.diagnostics.rows.iter().filter(move |r| r.episode == episode);
        rows.filter_map(move |r| match r.name.strip_prefix("test_") {
            Some(name) if test => Some((name, r.value)),
            None if !test => Some((r.name, r.value)),
            _ => None,
        })
    };
    let mut tests = result.tests.iter().peekable();
    let mut test_phases = |out: &mut Vec<u8>, episode: usize, at_steps: i64| {
        while let Some(t) = tests.next_if(|t| t.episode <= episode) {
            let mut scalars = vec![("mean", t.mean), ("std", t.std), ("min", t.min), ("max", t.max)];
            scalars.extend(diagnostics(t.episode, true));
            for (prefix, step) in [("test/", t.episode as i64), ("by_env_step/test/", at_steps)] {
                tagged(out, ended(t.episode), step, prefix, &scalars);
            }
        }
    };
    test_phases(&mut out, 0, 0);
    let mut total = 0i64;
    for e in &result.episodes {
        total += e.steps as i64;
        let mut scalars = vec![("return", e.ret), ("running_mean_100", e.running_mean_100)];
        for (name, value) in result.metric_names.iter().zip(&e.metrics) {
            if let Some(v) = value {
                scalars.push((name, *v));
            }
        }
        scalars.extend(diagnostics(e.episode, false));
        for (prefix, step) in [("train/", e.episode as i64), ("by_env_step/train/", total)] {
            tagged(&mut out, ended(e.episode), step, prefix, &scalars);
        }
        // A test phase runs after the training episode it is numbered by.
        test_phases(&mut out, e.episode, total);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_matches_the_published_check_values() {
        // RFC 3720 (iSCSI), appendix B.4, and the standard "123456789" check value.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(&[0u8; 32]), 0x8A91_36AA);
        assert_eq!(crc32c(&[0xffu8; 32]), 0x62A8_AB43);
        let ascending: Vec<u8> = (0..32).collect();
        assert_eq!(crc32c(&ascending), 0x46DD_794E);
    }
}

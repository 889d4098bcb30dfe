//! Checkpoints: the whole state of a run at an episode boundary, so a killed
//! run continues to the same bytes an uninterrupted one writes.
//!
//! A checkpoint holds the networks and their targets, the optimisers' moments
//! and step counts, every generator's position, the replay buffer (transitions,
//! priorities, write position, β schedule), noise state, update counters and
//! the episodes and test phases recorded so far. Environments are not saved:
//! at an episode boundary the next thing each does is a reset from its
//! generator.
//!
//! The file is `checkpoint.bin` in the run's `runs/<id>.partial/` folder:
//! a header (magic, layout version, trajectory version, run id, episode), the
//! state as named sections, and the SHA-256 of everything before it. It is
//! written to a temporary file, synced and renamed; the one it replaces is
//! kept as `checkpoint.prev.bin`, so a checkpoint torn by a crash (or edited)
//! falls back to the one before.

use crate::rng::Rng;
use crate::Error;
use rand::SeedableRng;
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Layout of the file itself (bump when sections change).
const LAYOUT: u32 = 3;
const MAGIC: &[u8; 8] = b"RLSWCKPT";
/// The newest checkpoint of a run.
pub const FILE: &str = "checkpoint.bin";
/// The one before it.
pub const PREVIOUS: &str = "checkpoint.prev.bin";

/// Why a checkpoint cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Corrupt(pub String);

/// Serialises state as named sections of little-endian numbers.
#[derive(Debug, Default)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    /// Starts a section; [`StateReader::section`] checks the name, so a reader
    /// out of step with the writer fails loudly instead of misreading.
    pub fn section(&mut self, name: &str) {
        self.u64(name.len() as u64);
        self.buf.extend_from_slice(name.as_bytes());
    }

    /// One unsigned integer.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// One float, bit for bit.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }

    /// A length, then the values.
    pub fn f32s(&mut self, v: &[f32]) {
        self.u64(v.len() as u64);
        self.buf.reserve(4 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// A length, then the bytes.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
    }

    /// A length, then the values.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        self.buf.reserve(8 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// A generator's seed, stream and position: it resumes at the same word.
    pub fn rng(&mut self, rng: &Rng) {
        self.buf.extend_from_slice(&rng.get_seed());
        self.u64(rng.get_stream());
        self.buf.extend_from_slice(&rng.get_word_pos().to_le_bytes());
    }
}

/// Reads what a [`StateWriter`] wrote, in the same order.
#[derive(Debug)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Corrupt> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let end = end.ok_or_else(|| Corrupt(format!("ends early (wanted {n} more bytes at offset {})", self.pos)))?;
        let bytes = &self.buf[self.pos..end];
        self.pos = end;
        Ok(bytes)
    }

    /// Expects the section `name` next.
    pub fn section(&mut self, name: &str) -> Result<(), Corrupt> {
        let len = self.len()?;
        let got = self.take(len)?;
        if got != name.as_bytes() {
            return Err(Corrupt(format!("expected section `{name}`, found `{}`", String::from_utf8_lossy(got))));
        }
        Ok(())
    }

    /// One unsigned integer.
    pub fn u64(&mut self) -> Result<u64, Corrupt> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }

    /// One integer that must fit in memory.
    pub fn usize(&mut self) -> Result<usize, Corrupt> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| Corrupt(format!("count {v} too large")))
    }

    fn len(&mut self) -> Result<usize, Corrupt> {
        let n = self.usize()?;
        // No length can exceed what is left of the file (a guard against allocating garbage).
        if n > self.buf.len() - self.pos {
            return Err(Corrupt(format!("a length of {n} at offset {} exceeds the file", self.pos - 8)));
        }
        Ok(n)
    }

    /// One float.
    pub fn f64(&mut self) -> Result<f64, Corrupt> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// Values written by [`StateWriter::f32s`].
    pub fn f32s(&mut self) -> Result<Vec<f32>, Corrupt> {
        let n = self.len()?;
        let bytes = self.take(n.checked_mul(4).ok_or_else(|| Corrupt("length overflows".into()))?)?;
        Ok(bytes.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes"))).collect())
    }

    /// Exactly `out.len()` values written by [`StateWriter::f32s`], into `out`.
    pub fn f32s_into(&mut self, what: &str, out: &mut [f32]) -> Result<(), Corrupt> {
        let values = self.f32s()?;
        if values.len() != out.len() {
            return Err(Corrupt(format!("{what}: {} values, expected {}", values.len(), out.len())));
        }
        out.copy_from_slice(&values);
        Ok(())
    }

    /// Bytes written by [`StateWriter::bytes`].
    pub fn bytes(&mut self) -> Result<&'a [u8], Corrupt> {
        let n = self.len()?;
        self.take(n)
    }

    /// Values written by [`StateWriter::f64s`].
    pub fn f64s(&mut self) -> Result<Vec<f64>, Corrupt> {
        let n = self.len()?;
        let bytes = self.take(n.checked_mul(8).ok_or_else(|| Corrupt("length overflows".into()))?)?;
        Ok(bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect())
    }

    /// A generator written by [`StateWriter::rng`].
    pub fn rng(&mut self) -> Result<Rng, Corrupt> {
        let seed: [u8; 32] = self.take(32)?.try_into().expect("32 bytes");
        let stream = self.u64()?;
        let pos = u128::from_le_bytes(self.take(16)?.try_into().expect("16 bytes"));
        let mut rng = Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(pos);
        Ok(rng)
    }

    /// Fails unless everything was read.
    pub fn finish(self) -> Result<(), Corrupt> {
        match self.buf.len() - self.pos {
            0 => Ok(()),
            n => Err(Corrupt(format!("{n} bytes left over after the last section"))),
        }
    }
}

/// State that goes into a checkpoint and comes back out of one.
pub trait Persist {
    /// Appends this state.
    fn save(&self, w: &mut StateWriter);
    /// Restores what [`save`](Self::save) wrote into an object built from the same spec.
    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt>;
}

/// A checkpoint's header: what it belongs to and how far the run got.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// The run id.
    pub run_id: String,
    /// [`crate::spec::TRAJECTORY_VERSION`] of the binary that wrote it.
    pub trajectory: u32,
    /// Training episodes done.
    pub episode: usize,
}

/// The bytes of a checkpoint file: header, state, SHA-256.
pub fn encode(header: &Header, state: StateWriter) -> Vec<u8> {
    let mut w = StateWriter::default();
    w.buf.extend_from_slice(MAGIC);
    w.u64(u64::from(LAYOUT));
    w.u64(u64::from(header.trajectory));
    w.u64(header.run_id.len() as u64);
    w.buf.extend_from_slice(header.run_id.as_bytes());
    w.u64(header.episode as u64);
    w.buf.extend_from_slice(&state.buf);
    let digest = Sha256::digest(&w.buf);
    w.buf.extend_from_slice(&digest);
    w.buf
}

/// Checks a checkpoint's hash and header; returns the header and the state's bytes.
pub fn decode(bytes: &[u8]) -> Result<(Header, &[u8]), Corrupt> {
    if bytes.len() < MAGIC.len() + 32 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(Corrupt("not an rlsweep checkpoint (or truncated)".into()));
    }
    let (body, digest) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(body).as_slice() != digest {
        return Err(Corrupt("its SHA-256 does not match (truncated or modified)".into()));
    }
    let mut r = StateReader { buf: body, pos: MAGIC.len() };
    let layout = r.u64()?;
    if layout != u64::from(LAYOUT) {
        return Err(Corrupt(format!("checkpoint layout {layout}, this rlsweep reads {LAYOUT}")));
    }
    let trajectory = u32::try_from(r.u64()?).map_err(|_| Corrupt("bad trajectory version".into()))?;
    let id_len = r.len()?;
    let run_id = String::from_utf8(r.take(id_len)?.to_vec()).map_err(|_| Corrupt("run id is not UTF-8".into()))?;
    let episode = r.usize()?;
    Ok((Header { run_id, trajectory, episode }, &body[r.pos..]))
}

/// The same checkpoint addressed to run `run_id` (its hash re-computed):
/// how a run continues from the last checkpoint of a shorter run of the same
/// configuration ([`crate::search::continuation`] checks that it is one).
pub fn readdress(bytes: &[u8], run_id: &str) -> Result<Vec<u8>, Corrupt> {
    let (header, state) = decode(bytes)?;
    Ok(encode(&Header { run_id: run_id.to_owned(), ..header }, StateWriter { buf: state.to_vec() }))
}

/// A reader over state bytes from [`decode`].
pub fn reader(state: &[u8]) -> StateReader<'_> {
    StateReader { buf: state, pos: 0 }
}

/// Writes `bytes` as the newest checkpoint in `dir`: temporary file, fsync,
/// the old newest renamed to [`PREVIOUS`], the new one renamed into place.
pub fn write(dir: &Path, bytes: &[u8]) -> Result<PathBuf, Error> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    let tmp = dir.join(format!("{FILE}.tmp-{}", std::process::id()));
    let mut file = File::create(&tmp).map_err(io(&tmp))?;
    file.write_all(bytes).map_err(io(&tmp))?;
    file.sync_all().map_err(io(&tmp))?;
    let newest = dir.join(FILE);
    if newest.exists() {
        fs::rename(&newest, dir.join(PREVIOUS)).map_err(io(&newest))?;
    }
    fs::rename(&tmp, &newest).map_err(io(&newest))?;
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(newest)
}

/// The newest usable checkpoint of run `run_id` in `dir`, with its header:
/// [`FILE`], else [`PREVIOUS`]. Each one skipped is reported through `skipped`
/// (path and reason); `None` when neither can be used.
pub fn newest(
    dir: &Path,
    run_id: &str,
    trajectory: u32,
    mut skipped: impl FnMut(&Path, &Corrupt),
) -> Option<(Header, Vec<u8>)> {
    for name in [FILE, PREVIOUS] {
        let path = dir.join(name);
        let Ok(bytes) = fs::read(&path) else { continue };
        let checked = decode(&bytes).and_then(|(header, _)| {
            if header.run_id != run_id {
                Err(Corrupt(format!("it belongs to run {}", header.run_id)))
            } else if header.trajectory != trajectory {
                Err(Corrupt(format!(
                    "it was written by trajectory version {} (this rlsweep is {trajectory})",
                    header.trajectory
                )))
            } else {
                Ok(header)
            }
        });
        match checked {
            Ok(header) => return Some((header, bytes)),
            Err(why) => skipped(&path, &why),
        }
    }
    None
}

/// The episode of the newest readable checkpoint in `dir` (for listings; the
/// hash is checked, the state is not decoded).
pub fn episode_in(dir: &Path) -> Option<usize> {
    [FILE, PREVIOUS].iter().find_map(|name| {
        let bytes = fs::read(dir.join(name)).ok()?;
        decode(&bytes).ok().map(|(h, _)| h.episode)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, Stream};
    use rand::Rng as _;

    fn sample() -> (Header, Vec<u8>) {
        let header = Header { run_id: "ab".repeat(32), trajectory: 7, episode: 12 };
        let mut w = StateWriter::default();
        w.section("numbers");
        w.u64(42);
        w.f64(-0.1);
        w.f32s(&[1.5, f32::MIN_POSITIVE, -0.0]);
        w.f64s(&[f64::INFINITY]);
        (header.clone(), encode(&header, w))
    }

    #[test]
    fn state_round_trips_bit_for_bit() {
        let (header, bytes) = sample();
        let (got, state) = decode(&bytes).unwrap();
        assert_eq!(got, header);
        let mut r = reader(state);
        r.section("numbers").unwrap();
        assert_eq!(r.u64().unwrap(), 42);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.1f64).to_bits());
        let f = r.f32s().unwrap();
        assert_eq!(
            f.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            [1.5f32, f32::MIN_POSITIVE, -0.0].map(f32::to_bits)
        );
        assert_eq!(r.f64s().unwrap(), [f64::INFINITY]);
        r.finish().unwrap();
    }

    #[test]
    fn a_generator_resumes_at_the_same_word() {
        let mut rng = rng::stream(5, Stream::Replay);
        // An odd number of 32-bit draws leaves half a 64-bit word buffered.
        let _: u32 = rng.random();
        let _: f64 = rng.random();
        let mut w = StateWriter::default();
        w.rng(&rng);
        let bytes = encode(&Header { run_id: "x".into(), trajectory: 1, episode: 0 }, w);
        let (_, state) = decode(&bytes).unwrap();
        let mut restored = reader(state).rng().unwrap();
        for _ in 0..1000 {
            assert_eq!(rng.random::<u32>(), restored.random::<u32>());
            assert_eq!(rng.random::<f64>().to_bits(), restored.random::<f64>().to_bits());
        }
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_refused() {
        let (_, bytes) = sample();
        for len in 0..bytes.len() {
            assert!(decode(&bytes[..len]).is_err(), "truncated to {len} bytes");
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(decode(&b).is_err(), "byte {i} flipped");
        }
    }

    #[test]
    fn a_torn_newest_checkpoint_falls_back_to_the_previous_one() {
        let dir = tempfile::tempdir().unwrap();
        let (header, bytes) = sample();
        write(dir.path(), &bytes).unwrap();
        let newer = encode(&Header { episode: 13, ..header.clone() }, StateWriter::default());
        write(dir.path(), &newer).unwrap();
        let id = header.run_id.clone();
        assert_eq!(newest(dir.path(), &id, 7, |_, _| panic!("nothing skipped")).unwrap().0.episode, 13);
        // Torn: the newest file cut short.
        fs::write(dir.path().join(FILE), &newer[..newer.len() / 2]).unwrap();
        let mut skipped = Vec::new();
        let (got, _) = newest(dir.path(), &id, 7, |p, why| skipped.push((p.to_owned(), why.clone()))).unwrap();
        assert_eq!(got.episode, 12);
        assert_eq!(skipped.len(), 1);
        assert!(skipped[0].1 .0.contains("SHA-256") || skipped[0].1 .0.contains("truncated"), "{:?}", skipped);
        // Another trajectory version, or another run: neither is used.
        assert!(newest(dir.path(), &id, 8, |_, _| {}).is_none());
        assert!(newest(dir.path(), &"cd".repeat(32), 7, |_, _| {}).is_none());
    }
}

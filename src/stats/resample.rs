//! Resampling for the bootstraps: a generator's words read in bulk, and
//! rand's bounded draw (`random_range(0..n)`) written out over them, to the
//! bit and the word, so the bootstraps' inner loops run without a call per draw.

use crate::rng::Rng;

/// A generator's words read in bulk: the words `next_u32` would give, in
/// order; dropped, it leaves the generator just past the last word read.
pub(super) struct Words<'a> {
    rng: &'a mut Rng,
    /// The generator's word position when reading began.
    start: u128,
    /// Words taken from the generator into `buf` so far.
    filled: u128,
    buf: Vec<u32>,
    at: usize,
}

impl<'a> Words<'a> {
    const CHUNK: usize = 4096;

    pub(super) fn new(rng: &'a mut Rng) -> Self {
        let start = rng.get_word_pos();
        Words { rng, start, filled: 0, buf: Vec::new(), at: 0 }
    }

    /// The next `at_least` words or more, unread; [`Words::advance`] says how many were used.
    pub(super) fn unread(&mut self, at_least: usize) -> &[u32] {
        if self.buf.len() - self.at < at_least {
            self.buf.drain(..self.at);
            self.at = 0;
            let kept = self.buf.len();
            let more = (at_least - kept).max(Self::CHUNK);
            self.buf.resize(kept + more, 0);
            rand::Rng::fill(self.rng, &mut self.buf[kept..]);
            self.filled += more as u128;
        }
        &self.buf[self.at..]
    }

    pub(super) fn advance(&mut self, used: usize) {
        self.at += used;
    }
}

impl Drop for Words<'_> {
    fn drop(&mut self) {
        let unread = (self.buf.len() - self.at) as u128;
        self.rng.set_word_pos(self.start + self.filled - unread);
    }
}

/// `rng.random_range(0..n)` for 0 < `n` < 2³², to the bit and the word
/// (rand's widening multiply of one `u32`, a second one only where the
/// first is biased), read from `words` at `at`, which moves past what it used.
#[inline(always)]
pub(super) fn index_below(words: &[u32], at: &mut usize, n: usize) -> usize {
    let range = n as u32;
    let wide = u64::from(words[*at]) * u64::from(range);
    *at += 1;
    let (mut result, low) = ((wide >> 32) as u32, wide as u32);
    if low > range.wrapping_neg() {
        let next_high = ((u64::from(words[*at]) * u64::from(range)) >> 32) as u32;
        *at += 1;
        result += u32::from(low.checked_add(next_high).is_none());
    }
    result as usize
}

/// A resample of x with replacement into `out` (`x.len()` draws).
pub(super) fn resample(x: &[f64], words: &mut Words<'_>, out: &mut Vec<f64>) {
    let n = x.len();
    assert!(n <= u32::MAX as usize, "a resample of {n} runs");
    // A draw reads one word, or two where the first is biased.
    let unread = words.unread(2 * n);
    let mut at = 0;
    out.clear();
    out.extend((0..n).map(|_| x[index_below(unread, &mut at, n)]));
    words.advance(at);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;
    use rand::RngCore as _;

    #[test]
    fn index_below_is_rands_random_range_word_for_word() {
        // Small n as the bootstraps draw them, and n near 2³² where the
        // second, bias-reducing draw is taken most of the time.
        for n in [1, 2, 3, 20, 41, 1000, 3_000_000_001, u32::MAX as usize] {
            let (mut ours, mut rands) = (crate::rng::seeded(n as u64), crate::rng::seeded(n as u64));
            // Reads of every length, so that chunks end mid-draw too.
            for reads in [1, 7, 4095, 4096, 9000] {
                let mut words = Words::new(&mut ours);
                for _ in 0..reads {
                    let (unread, mut at) = (words.unread(2), 0);
                    assert_eq!(index_below(unread, &mut at, n), rands.random_range(0..n), "n = {n}");
                    words.advance(at);
                }
                drop(words);
                assert_eq!(ours.clone().next_u64(), rands.clone().next_u64(), "n = {n}: the streams moved alike");
            }
        }
    }
}

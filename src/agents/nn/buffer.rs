//! Owned parameter storage: a network's parameters (or their gradients, or
//! Adam's moments) in one contiguous `f32` buffer, each tensor at an offset.

/// Floats per 64-byte cache line: every tensor of a buffer starts on one, as
/// libtorch aligns its tensors.
const LINE: usize = 16;

/// A growable `f32` buffer whose first element is always 64-byte aligned, so
/// that the products' vector loads of a row start on a cache line. (The
/// products' bits do not depend on alignment: every path sums each element
/// in the same order.)
#[derive(Debug, Default)]
pub struct Buffer {
    data: Vec<f32>,
    start: usize,
    len: usize,
}

impl Buffer {
    /// `len` zeros.
    pub fn zeros(len: usize) -> Self {
        let mut b = Buffer::default();
        b.reserve(len);
        b.len = len;
        b
    }

    /// A buffer holding a copy of `values`.
    pub fn from_slice(values: &[f32]) -> Self {
        let mut b = Buffer::default();
        b.extend_from_slice(values);
        b
    }

    /// The offset after `offset + len` floats, rounded up to the next cache line
    /// (where the next tensor of a buffer goes).
    pub fn next_offset(offset: usize, len: usize) -> usize {
        (offset + len).div_ceil(LINE) * LINE
    }

    /// Room for `len` floats from the start, the values kept; a new
    /// allocation (twice the size, aligned) only when they do not fit.
    fn reserve(&mut self, len: usize) {
        if self.start + len <= self.data.len() {
            return;
        }
        let data = vec![0.0f32; 2 * len + LINE];
        let misalignment = (data.as_ptr() as usize / std::mem::size_of::<f32>()) % LINE;
        let start = (LINE - misalignment) % LINE;
        let mut grown = Buffer { data, start, len: self.len };
        grown.data[start..start + self.len].copy_from_slice(self);
        *self = grown;
    }

    /// Empties the buffer (keeping its allocation).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends `values`.
    pub fn extend_from_slice(&mut self, values: &[f32]) {
        let end = self.len + values.len();
        self.reserve(end);
        self.data[self.start + self.len..self.start + end].copy_from_slice(values);
        self.len = end;
    }

    /// The buffer at `len` floats, for outputs that are only written: the
    /// values are whatever it held (zeros where it grew).
    pub fn sized(&mut self, len: usize) -> &mut [f32] {
        self.reserve(len);
        self.len = len;
        self
    }
}

impl Clone for Buffer {
    fn clone(&self) -> Self {
        Buffer::from_slice(self)
    }
}

impl std::ops::Deref for Buffer {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.data[self.start..self.start + self.len]
    }
}

impl std::ops::DerefMut for Buffer {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.data[self.start..self.start + self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_growing_buffer_stays_aligned_and_keeps_its_values() {
        let mut b = Buffer::default();
        for k in 0..1000 {
            b.extend_from_slice(&[k as f32]);
            assert_eq!(b.as_ptr() as usize % 64, 0);
        }
        assert!(b.iter().enumerate().all(|(k, &x)| x == k as f32));
        b.clear();
        assert!(b.is_empty());
        assert_eq!(b.sized(3000).len(), 3000);
        assert_eq!(b.as_ptr() as usize % 64, 0);
    }

    #[test]
    fn buffers_are_aligned_zeroed_and_copied() {
        for len in [1, 3, 17, 1000] {
            let mut b = Buffer::zeros(len);
            assert_eq!(b.as_ptr() as usize % 64, 0);
            assert!(b.iter().all(|&x| x == 0.0) && b.len() == len);
            b[len - 1] = 2.5;
            let c = b.clone();
            assert_eq!(c.as_ptr() as usize % 64, 0);
            assert_eq!(&*c, &*b);
        }
        assert_eq!(Buffer::next_offset(0, 1), 16);
        assert_eq!(Buffer::next_offset(16, 16), 32);
        assert_eq!(Buffer::next_offset(0, 0), 0);
    }
}

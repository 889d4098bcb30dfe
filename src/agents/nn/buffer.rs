//! Owned parameter storage: a network's parameters (or their gradients, or
//! Adam's moments) in one contiguous `f32` buffer, each tensor at an offset.

/// Floats per 64-byte cache line: every tensor of a buffer starts on one, as
/// libtorch aligns its tensors.
const LINE: usize = 16;

/// `len` floats, zero-initialised, whose first element is 64-byte aligned.
#[derive(Debug)]
pub struct Buffer {
    data: Vec<f32>,
    start: usize,
    len: usize,
}

impl Buffer {
    /// `len` zeros.
    pub fn zeros(len: usize) -> Self {
        let data = vec![0.0f32; len + LINE];
        let misalignment = (data.as_ptr() as usize / std::mem::size_of::<f32>()) % LINE;
        let start = (LINE - misalignment) % LINE;
        Buffer { data, start, len }
    }

    /// A buffer holding a copy of `values`.
    pub fn from_slice(values: &[f32]) -> Self {
        let mut b = Buffer::zeros(values.len());
        b.copy_from_slice(values);
        b
    }

    /// The offset after `offset + len` floats, rounded up to the next cache line
    /// (where the next tensor of a buffer goes).
    pub fn next_offset(offset: usize, len: usize) -> usize {
        (offset + len).div_ceil(LINE) * LINE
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

/// `buf` resized to `len` floats (growing only the first time a size is
/// seen); the values are whatever it held: for outputs that are only written.
pub fn sized(buf: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if buf.len() != len {
        buf.resize(len, 0.0);
    }
    buf
}

#[cfg(test)]
mod tests {
    use super::*;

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

//! DrQ's image augmentation: a random shift — each image padded by `pad`
//! pixels on every side with copies of its border (replicate padding), then
//! cropped back to its size at an offset drawn uniformly from 0..=2·pad along
//! each axis — applied to every image of a batch on its own, from the run's
//! generator. The whole stack of an observation moves together.
//!
//! The pixels also become the encoder's input here: uint8 / 255 as f32.

use crate::rng::Rng;
use rand::Rng as _;

/// DrQ's padding, in pixels.
pub const DRQ_PAD: usize = 4;

/// `batch` uint8 images (`height` × `width` × `channels`, NHWC) as the
/// encoder's input in `out`: each shifted by its own offset drawn from `rng`
/// (two draws per image, rows then columns), or unshifted when `pad` is 0
/// (no draws).
#[allow(clippy::too_many_arguments)]
pub fn random_shift(
    images: &[u8],
    batch: usize,
    (height, width, channels): (usize, usize, usize),
    pad: usize,
    rng: &mut Rng,
    out: &mut [f32],
) {
    let len = height * width * channels;
    assert!(images.len() >= batch * len && out.len() >= batch * len, "random_shift: {batch} images of {len} values");
    for n in 0..batch {
        let (dy, dx) = if pad == 0 {
            (0, 0)
        } else {
            let dy = rng.random_range(0..=2 * pad) as isize - pad as isize;
            let dx = rng.random_range(0..=2 * pad) as isize - pad as isize;
            (dy, dx)
        };
        let (src, dst) = (&images[n * len..][..len], &mut out[n * len..][..len]);
        for y in 0..height {
            let sy = (y as isize + dy).clamp(0, height as isize - 1) as usize;
            for x in 0..width {
                let sx = (x as isize + dx).clamp(0, width as isize - 1) as usize;
                let from = &src[(sy * width + sx) * channels..][..channels];
                let to = &mut dst[(y * width + x) * channels..][..channels];
                to.iter_mut().zip(from).for_each(|(t, &v)| *t = f32::from(v) / 255.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Replicate padding then a crop at (oy, ox), written out literally.
    fn pad_then_crop(img: &[u8], h: usize, w: usize, c: usize, pad: usize, oy: usize, ox: usize) -> Vec<u8> {
        let (ph, pw) = (h + 2 * pad, w + 2 * pad);
        let mut padded = vec![0u8; ph * pw * c];
        for y in 0..ph {
            for x in 0..pw {
                let sy = y.saturating_sub(pad).min(h - 1);
                let sx = x.saturating_sub(pad).min(w - 1);
                padded[(y * pw + x) * c..][..c].copy_from_slice(&img[(sy * w + sx) * c..][..c]);
            }
        }
        let mut out = Vec::with_capacity(h * w * c);
        for y in 0..h {
            for x in 0..w {
                out.extend_from_slice(&padded[((y + oy) * pw + x + ox) * c..][..c]);
            }
        }
        out
    }

    #[test]
    fn a_shift_is_a_replicate_padded_crop_at_the_drawn_offset() {
        let (h, w, c, pad, batch) = (7, 5, 2, 4, 6);
        let images: Vec<u8> = (0..batch * h * w * c).map(|i| (i * 37 % 251) as u8).collect();
        let mut out = vec![0.0; images.len()];
        random_shift(&images, batch, (h, w, c), pad, &mut crate::rng::seeded(9), &mut out);
        let mut rng = crate::rng::seeded(9);
        let mut offsets = std::collections::BTreeSet::new();
        for n in 0..batch {
            let (oy, ox) = (rng.random_range(0..=2 * pad), rng.random_range(0..=2 * pad));
            offsets.insert((oy, ox));
            let expected = pad_then_crop(&images[n * h * w * c..][..h * w * c], h, w, c, pad, oy, ox);
            let got: Vec<u8> = out[n * h * w * c..][..h * w * c].iter().map(|&v| (v * 255.0).round() as u8).collect();
            assert_eq!(got, expected, "image {n} at offset ({oy}, {ox})");
        }
        assert!(offsets.len() > 1, "each image draws its own offset");
        // No padding: the images themselves, and nothing drawn.
        let mut rng = crate::rng::seeded(9);
        random_shift(&images, batch, (h, w, c), 0, &mut rng, &mut out);
        assert!(out.iter().zip(&images).all(|(&o, &i)| o == f32::from(i) / 255.0));
        assert_eq!(rng.random::<u64>(), crate::rng::seeded(9).random::<u64>());
    }
}

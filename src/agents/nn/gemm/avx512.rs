//! The AVX-512F micro-kernel: tiles of up to 6 rows × 4 vectors of 16 (24 of
//! the 32 registers hold sums, 4 a row of B: 10 loads for 24 multiply-adds),
//! 12 rows × 2 vectors for outputs narrower than 64, 24 rows × 1 vector for
//! thin ones. Column edges are masked.

use super::driver::{self, MicroKernel, Problem, Tile, TileEpilogue};
use super::Epilogue;
use std::arch::x86_64::*;

struct Avx512;

/// The product on this path.
///
/// # Safety
/// The CPU has AVX-512F and VL; the slices hold the matrices (checked by the caller).
#[target_feature(enable = "avx512f,avx512vl")]
pub(super) unsafe fn gemm(p: &Problem, epilogue: Epilogue, c: &mut [f32]) {
    driver::run::<Avx512>(p, epilogue, c)
}

impl MicroKernel for Avx512 {
    const LANES: usize = 16;
    const WIDE: usize = 4;

    fn max_rows(vectors: usize) -> usize {
        match vectors {
            1 => 24,
            2 => 12,
            _ => 6,
        }
    }

    #[inline(always)]
    unsafe fn transpose8(src: *const f32, lds: usize, dst: *mut f32, ldd: usize) {
        super::avx2::transpose8(src, lds, dst, ldd)
    }

    #[inline(always)]
    unsafe fn column16(a: [*const f32; 16], k: usize, b: *const f32, sums: &mut [f32; 16]) {
        super::avx2::column16(a, k, b, sums)
    }

    #[inline(always)]
    unsafe fn tile(t: &Tile) {
        macro_rules! rows {
            ($vectors:literal: $($rows:literal)*) => {
                match (t.rows, t.a_transposed) {
                    $(($rows, false) => tile::<$rows, $vectors, false>(t),
                      ($rows, true) => tile::<$rows, $vectors, true>(t),)*
                    _ => unreachable!("a tile of {} rows, {} vectors", t.rows, t.vectors),
                }
            };
        }
        match t.vectors {
            1 => rows!(1: 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24),
            2 => rows!(2: 1 2 3 4 5 6 7 8 9 10 11 12),
            _ => rows!(4: 1 2 3 4 5 6),
        }
    }
}

/// The lanes of vector `v` that hold one of `cols` columns.
#[inline(always)]
fn lanes(cols: usize, v: usize) -> __mmask16 {
    let n = cols.saturating_sub(16 * v).min(16);
    ((1u32 << n) - 1) as __mmask16
}

/// One tile: ROWS × VECTORS·16 sums in registers over the whole of k.
#[target_feature(enable = "avx512f")]
unsafe fn tile<const ROWS: usize, const VECTORS: usize, const A_TRANSPOSED: bool>(t: &Tile) {
    let zero = _mm512_setzero_ps();
    let mut mask = [0 as __mmask16; VECTORS];
    for (v, mask) in mask.iter_mut().enumerate() {
        *mask = lanes(t.cols, v);
    }
    let mut sum = [[zero; VECTORS]; ROWS];
    let (mut a, mut b) = (t.a, t.b);
    let a_step = if A_TRANSPOSED { t.lda } else { 1 };
    for _ in 0..t.k {
        let mut row = [zero; VECTORS];
        for v in 0..VECTORS {
            row[v] = _mm512_maskz_loadu_ps(mask[v], b.add(16 * v));
        }
        for (i, sum) in sum.iter_mut().enumerate() {
            let x = _mm512_set1_ps(*a.add(if A_TRANSPOSED { i } else { i * t.lda }));
            for v in 0..VECTORS {
                sum[v] = _mm512_fmadd_ps(x, row[v], sum[v]);
            }
        }
        a = a.add(a_step);
        b = b.add(t.ldb);
    }
    let mut bias = [zero; VECTORS];
    if let TileEpilogue::Bias(p) | TileEpilogue::BiasRelu(p) = t.epilogue {
        for v in 0..VECTORS {
            bias[v] = _mm512_maskz_loadu_ps(mask[v], p.add(16 * v));
        }
    }
    for (i, sum) in sum.iter().enumerate() {
        let c = t.c.add(i * t.ldc);
        for v in 0..VECTORS {
            let s = sum[v];
            let out = match t.epilogue {
                TileEpilogue::Store => s,
                TileEpilogue::Accumulate => _mm512_add_ps(s, _mm512_maskz_loadu_ps(mask[v], c.add(16 * v))),
                TileEpilogue::Bias(_) => _mm512_add_ps(s, bias[v]),
                // maxps returns its second operand for NaN and for ±0: relu's +0.
                TileEpilogue::BiasRelu(_) => _mm512_max_ps(_mm512_add_ps(s, bias[v]), zero),
                TileEpilogue::ReluMask(h, ldh) => {
                    let h = _mm512_maskz_loadu_ps(mask[v], h.add(i * ldh + 16 * v));
                    _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(h, zero), s)
                }
            };
            _mm512_mask_storeu_ps(c.add(16 * v), mask[v], out);
        }
    }
}

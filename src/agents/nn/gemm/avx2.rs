//! The AVX2+FMA micro-kernel: tiles of up to 6 rows × 2 vectors of 8
//! (12 of the 16 registers hold sums), 12 rows × 1 vector for thin outputs.
//! Column edges use masked loads and stores.

use super::driver::{self, MicroKernel, Problem, Tile, TileEpilogue};
use super::Epilogue;
use std::arch::x86_64::*;

struct Avx2;

/// The product on this path.
///
/// # Safety
/// The CPU has AVX2 and FMA; the slices hold the matrices (checked by the caller).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn gemm(p: &Problem, epilogue: Epilogue, c: &mut [f32]) {
    driver::run::<Avx2>(p, epilogue, c)
}

impl MicroKernel for Avx2 {
    const LANES: usize = 8;
    const WIDE: usize = 2;

    fn max_rows(vectors: usize) -> usize {
        match vectors {
            1 => 12,
            _ => 6,
        }
    }

    #[inline(always)]
    unsafe fn transpose8(src: *const f32, lds: usize, dst: *mut f32, ldd: usize) {
        transpose8(src, lds, dst, ldd)
    }

    #[inline(always)]
    unsafe fn column16(a: [*const f32; 16], k: usize, b: *const f32, sums: &mut [f32; 16]) {
        column16(a, k, b, sums)
    }

    #[inline(always)]
    unsafe fn tile(t: &Tile) {
        let full = t.cols == 8 * t.vectors;
        macro_rules! rows {
            ($vectors:literal: $($rows:literal)*) => {
                match (t.rows, t.a_transposed, full) {
                    $(($rows, false, false) => tile::<$rows, $vectors, false, false>(t),
                      ($rows, true, false) => tile::<$rows, $vectors, true, false>(t),
                      ($rows, false, true) => tile::<$rows, $vectors, false, true>(t),
                      ($rows, true, true) => tile::<$rows, $vectors, true, true>(t),)*
                    _ => unreachable!("a tile of {} rows, {} vectors", t.rows, t.vectors),
                }
            };
        }
        match t.vectors {
            1 => rows!(1: 1 2 3 4 5 6 7 8 9 10 11 12),
            _ => rows!(2: 1 2 3 4 5 6),
        }
    }
}

/// The lane mask of vector `v` for `cols` columns: all ones where a column is.
#[inline(always)]
unsafe fn lanes(cols: usize, v: usize) -> __m256i {
    let n = cols.saturating_sub(8 * v).min(8) as i32;
    _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))
}

#[inline(always)]
unsafe fn load<const FULL: bool>(p: *const f32, mask: __m256i) -> __m256 {
    if FULL {
        _mm256_loadu_ps(p)
    } else {
        _mm256_maskload_ps(p, mask)
    }
}

#[inline(always)]
unsafe fn store<const FULL: bool>(p: *mut f32, mask: __m256i, x: __m256) {
    if FULL {
        _mm256_storeu_ps(p, x)
    } else {
        _mm256_maskstore_ps(p, mask, x)
    }
}

/// One tile: ROWS × VECTORS·8 sums in registers over the whole of k; FULL
/// when every column of the tile is in C.
#[target_feature(enable = "avx2,fma")]
unsafe fn tile<const ROWS: usize, const VECTORS: usize, const A_TRANSPOSED: bool, const FULL: bool>(t: &Tile) {
    let zero = _mm256_setzero_ps();
    let mut mask = [_mm256_setzero_si256(); VECTORS];
    for (v, mask) in mask.iter_mut().enumerate() {
        *mask = lanes(t.cols, v);
    }
    let mut sum = [[zero; VECTORS]; ROWS];
    let (mut a, mut b) = (t.a, t.b);
    let a_step = if A_TRANSPOSED { t.lda } else { 1 };
    for _ in 0..t.k {
        let mut row = [zero; VECTORS];
        for v in 0..VECTORS {
            row[v] = load::<FULL>(b.add(8 * v), mask[v]);
        }
        for (i, sum) in sum.iter_mut().enumerate() {
            let x = _mm256_broadcast_ss(&*a.add(if A_TRANSPOSED { i } else { i * t.lda }));
            for v in 0..VECTORS {
                sum[v] = _mm256_fmadd_ps(x, row[v], sum[v]);
            }
        }
        a = a.add(a_step);
        b = b.add(t.ldb);
    }
    let mut bias = [zero; VECTORS];
    if let TileEpilogue::Bias(p) | TileEpilogue::BiasRelu(p) = t.epilogue {
        for v in 0..VECTORS {
            bias[v] = load::<FULL>(p.add(8 * v), mask[v]);
        }
    }
    for (i, sum) in sum.iter().enumerate() {
        let c = t.c.add(i * t.ldc);
        for v in 0..VECTORS {
            let s = sum[v];
            let out = match t.epilogue {
                TileEpilogue::Store => s,
                TileEpilogue::Accumulate => _mm256_add_ps(s, load::<FULL>(c.add(8 * v), mask[v])),
                TileEpilogue::Bias(_) => _mm256_add_ps(s, bias[v]),
                // maxps returns its second operand for NaN and for ±0: relu's +0.
                TileEpilogue::BiasRelu(_) => _mm256_max_ps(_mm256_add_ps(s, bias[v]), zero),
                TileEpilogue::ReluMask(h, ldh) => {
                    let h = load::<FULL>(h.add(i * ldh + 8 * v), mask[v]);
                    _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(h, zero), s)
                }
            };
            store::<FULL>(c.add(8 * v), mask[v], out);
        }
    }
}

/// The columns of an 8 × 8 block of rows `r`, in registers (AVX).
#[inline(always)]
unsafe fn transposed(r: [__m256; 8]) -> [__m256; 8] {
    // Pairs of rows interleaved, then quadruples, then the 128-bit halves.
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    let t4 = _mm256_unpacklo_ps(r[4], r[5]);
    let t5 = _mm256_unpackhi_ps(r[4], r[5]);
    let t6 = _mm256_unpacklo_ps(r[6], r[7]);
    let t7 = _mm256_unpackhi_ps(r[6], r[7]);
    let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
    let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
    let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
    let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
    let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
    let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
    let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
    let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
    [
        _mm256_permute2f128_ps::<0x20>(u0, u4),
        _mm256_permute2f128_ps::<0x20>(u1, u5),
        _mm256_permute2f128_ps::<0x20>(u2, u6),
        _mm256_permute2f128_ps::<0x20>(u3, u7),
        _mm256_permute2f128_ps::<0x31>(u0, u4),
        _mm256_permute2f128_ps::<0x31>(u1, u5),
        _mm256_permute2f128_ps::<0x31>(u2, u6),
        _mm256_permute2f128_ps::<0x31>(u3, u7),
    ]
}

/// dst[c·ldd + r] = src[r·lds + c] for an 8 × 8 block, in registers (AVX;
/// inlined into a caller that has it, as are the two below).
#[inline(always)]
pub(super) unsafe fn transpose8(src: *const f32, lds: usize, dst: *mut f32, ldd: usize) {
    let mut r = [_mm256_setzero_ps(); 8];
    for (i, r) in r.iter_mut().enumerate() {
        *r = _mm256_loadu_ps(src.add(i * lds));
    }
    for (c, column) in transposed(r).iter().enumerate() {
        _mm256_storeu_ps(dst.add(c * ldd), *column);
    }
}

/// sums[i] = Σₚ a[i][p]·b[p] for the 16 rows a[i] (k each): the rows' sums
/// carried two vectors of 8 at a time, in increasing p, their operands
/// transposed in registers 8 × 8 blocks at a time (AVX2 and FMA).
#[inline(always)]
pub(super) unsafe fn column16(a: [*const f32; 16], k: usize, b: *const f32, sums: &mut [f32; 16]) {
    let (mut low, mut high) = (_mm256_setzero_ps(), _mm256_setzero_ps());
    let k8 = k / 8 * 8;
    for p in (0..k8).step_by(8) {
        let (mut r, mut s) = ([_mm256_setzero_ps(); 8], [_mm256_setzero_ps(); 8]);
        for i in 0..8 {
            r[i] = _mm256_loadu_ps(a[i].add(p));
            s[i] = _mm256_loadu_ps(a[8 + i].add(p));
        }
        let (r, s) = (transposed(r), transposed(s));
        for q in 0..8 {
            let x = _mm256_broadcast_ss(&*b.add(p + q));
            low = _mm256_fmadd_ps(r[q], x, low);
            high = _mm256_fmadd_ps(s[q], x, high);
        }
    }
    for p in k8..k {
        let x = _mm256_broadcast_ss(&*b.add(p));
        let column = |rows: &[*const f32]| {
            let mut v = [0.0f32; 8];
            for (v, row) in v.iter_mut().zip(rows) {
                *v = *row.add(p);
            }
            v
        };
        low = _mm256_fmadd_ps(_mm256_loadu_ps(column(&a[..8]).as_ptr()), x, low);
        high = _mm256_fmadd_ps(_mm256_loadu_ps(column(&a[8..]).as_ptr()), x, high);
    }
    _mm256_storeu_ps(sums.as_mut_ptr(), low);
    _mm256_storeu_ps(sums.as_mut_ptr().add(8), high);
}

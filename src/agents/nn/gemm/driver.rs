//! Blocking and packing around a micro-kernel, shared by the vector paths.
//!
//! C is cut into tiles of `rows` × (1, 2 or 4 vectors) elements; a
//! micro-kernel keeps a tile's sums in registers for the whole of k, in
//! increasing k, and applies the epilogue as it stores them, so no element's
//! sum is ever split (the definition's order). The micro-kernel reads B a row
//! of a tile at a time and broadcasts A's elements from either layout. Only
//! m and n are blocked and packed:
//!
//! - B is packed into panels one tile wide (k × width, contiguous) when
//!   enough row strips reuse it; a small batch reads it in place.
//! - A transposed B is packed into panels the same way; at a small batch,
//!   where that would cost more than the product saves, Cᵀ = op(B)ᵀ·op(A)ᵀ
//!   is computed instead and written back transposed.
//! - A one-column C (a network's single output) is computed as its row Cᵀ,
//!   so that the vectors run along m.
//!
//! Cᵀ has the same sums as C: each step's product x·y is the same number as
//! y·x, and the steps run in the same order.

use super::Epilogue;
use std::cell::RefCell;

/// The matrices of a product (see [`super::gemm`]).
pub struct Problem<'a> {
    pub transpose_a: bool,
    pub transpose_b: bool,
    pub m: usize,
    pub n: usize,
    pub k: usize,
    pub a: &'a [f32],
    pub b: &'a [f32],
}

/// The epilogue of one tile, its operands at the tile's corner.
#[derive(Clone, Copy)]
pub enum TileEpilogue {
    Store,
    Accumulate,
    Bias(*const f32),
    BiasRelu(*const f32),
    /// The mask's corner and its row stride.
    ReluMask(*const f32, usize),
}

/// One tile of C for a micro-kernel: C[0..rows][0..cols] = Σₚ A(i, p)·B(p, j)
/// with A(i, p) at `a[i·lda + p]` (`a[p·lda + i]` when `a_transposed`), B(p, j)
/// at `b[p·ldb + j]`, C(i, j) at `c[i·ldc + j]`.
pub struct Tile {
    pub k: usize,
    pub a: *const f32,
    pub lda: usize,
    pub a_transposed: bool,
    pub b: *const f32,
    pub ldb: usize,
    pub c: *mut f32,
    pub ldc: usize,
    /// Rows of the tile (≤ the micro-kernel's most for `vectors`).
    pub rows: usize,
    /// Columns of the tile (≤ `vectors` × lanes; the rest are masked).
    pub cols: usize,
    /// Vectors across the tile: 1, 2 or `WIDE`.
    pub vectors: usize,
    pub epilogue: TileEpilogue,
}

/// An instruction set's micro-kernel.
pub trait MicroKernel {
    /// f32 lanes of a vector.
    const LANES: usize;
    /// Vectors across the widest tile: 2 or 4.
    const WIDE: usize;
    /// The most rows of a tile `vectors` wide (what its registers hold).
    fn max_rows(vectors: usize) -> usize;
    /// Computes one tile.
    ///
    /// # Safety
    /// The CPU has the instruction set, and the tile's pointers hold its
    /// matrices (A's `rows` × k, B's k × `cols`, C's and the epilogue's
    /// `rows` × `cols`) at their strides.
    unsafe fn tile(t: &Tile);

    /// dst[c·ldd + r] = src[r·lds + c] for r, c in 0..8: one 8 × 8 block transposed.
    ///
    /// # Safety
    /// The CPU has the instruction set; both blocks are in their buffers.
    unsafe fn transpose8(src: *const f32, lds: usize, dst: *mut f32, ldd: usize);

    /// sums[i] = Σₚ a[i][p]·b[p] for 16 rows of k (a row may repeat), each
    /// summed in increasing p with one rounding per step.
    ///
    /// # Safety
    /// The CPU has the instruction set; the rows and `b` hold k values.
    unsafe fn column16(a: [*const f32; 16], k: usize, b: *const f32, sums: &mut [f32; 16]);
}

/// dst (cols × rows, row stride `ldd`) ← srcᵀ for src rows × cols (row stride
/// `lds`): 8 × 8 blocks by the micro-kernel's shuffles, the edges one by one.
#[inline(always)]
unsafe fn transpose<K: MicroKernel>(src: &[f32], (rows, cols, lds): (usize, usize, usize), dst: *mut f32, ldd: usize) {
    let src = src.as_ptr();
    let (rows8, cols8) = (rows / 8 * 8, cols / 8 * 8);
    for r in (0..rows8).step_by(8) {
        for c in (0..cols8).step_by(8) {
            K::transpose8(src.add(r * lds + c), lds, dst.add(c * ldd + r), ldd);
        }
    }
    for r in 0..rows {
        let from = if r < rows8 { cols8 } else { 0 };
        for c in from..cols {
            *dst.add(c * ldd + r) = *src.add(r * lds + c);
        }
    }
}

/// Rows from which a plain B is packed: fewer strips read it in place.
const PACK_FROM_ROWS: usize = 64;

thread_local! {
    /// Scratch for packed operands and transposed results, reused from call to call.
    static SCRATCH: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// `buffer` at `len` floats (grown once, then reused).
fn sized(buffer: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if buffer.len() < len {
        buffer.resize(len, 0.0);
    }
    &mut buffer[..len]
}

/// How the tiles read B.
#[derive(Clone, Copy)]
enum BView {
    /// B(p, j) at `b[p·ldb + j]`.
    InPlace(*const f32, usize),
    /// Panels of `width` columns, panel q at `b[q·k·width..]`, B(p, j) at
    /// `panel[p·width + j − q·width]`.
    Panels(*const f32, usize),
}

/// Tile shape for an m × n product: (vectors across, rows). Wide tiles
/// (`K::WIDE` vectors) where C has the columns for them; one vector for thin
/// outputs.
fn shape<K: MicroKernel>(m: usize, n: usize) -> (usize, usize) {
    let vectors = if n <= K::LANES {
        1
    } else if n >= K::WIDE * K::LANES {
        K::WIDE
    } else {
        2
    };
    // As many strips as the most rows need, of equal height (30 rows, at most 12: 3 of 10).
    let height = m.div_ceil(m.div_ceil(K::max_rows(vectors)));
    (vectors, height)
}

/// The product on micro-kernel `K`.
///
/// # Safety
/// The CPU has `K`'s instruction set; the slices hold the matrices (checked by the caller).
#[inline(always)]
pub unsafe fn run<K: MicroKernel>(p: &Problem, epilogue: Epilogue, c: &mut [f32]) {
    let Problem { m, n, k, a, b, .. } = *p;
    // A transposed operand with a dimension of 1 is the same memory as the plain one.
    let ta = p.transpose_a && m > 1 && k > 1;
    let tb = p.transpose_b && n > 1 && k > 1;
    let lda = if ta { m } else { k };
    // The buffers are taken out and put back: the work is not in a closure,
    // which would not be compiled for the caller's instruction set.
    let (mut first, mut second) = SCRATCH.with(|s| s.take());
    {
        let (first, second) = (&mut first, &mut second);
        if n == 1 && m > 1 && !ta {
            // C is a column and A's rows hold its sums' operands: 16 rows at a
            // time, transposed in registers (the last strip repeats its last row).
            let mut sums = [0.0f32; 16];
            for i0 in (0..m).step_by(16) {
                let rows: [*const f32; 16] = std::array::from_fn(|r| a.as_ptr().add((i0 + r).min(m - 1) * k));
                K::column16(rows, k, b.as_ptr(), &mut sums);
                for (r, &s) in sums.iter().enumerate().take(m - i0) {
                    let i = i0 + r;
                    c[i] = epilogue.apply(s, i, 0, 1, c[i]);
                }
            }
        } else if n == 1 && m > 1 {
            // C is a column: compute its row Cᵀ (1 × m, the same memory) = bᵀ (1 × k) · op(A)ᵀ.
            let at = transposed_a::<K>((m, k), a, ta, 1, second);
            let direct = !matches!(epilogue, Epilogue::Bias(_) | Epilogue::BiasRelu(_));
            tiles::<K>(
                (1, m, k),
                (b.as_ptr(), k, false),
                at,
                c.as_mut_ptr(),
                if direct { epilogue } else { Epilogue::Store },
            );
            if !direct {
                // The bias is one number here: applied as a pass (the same operation).
                for (i, s) in c[..m].iter_mut().enumerate() {
                    *s = epilogue.apply(*s, i, 0, 1, 0.0);
                }
            }
        } else if !tb {
            let (vectors, _) = shape::<K>(m, n);
            let view = if m >= PACK_FROM_ROWS {
                let width = vectors * K::LANES;
                let panels = sized(first, k * n.next_multiple_of(width));
                pack_rows(b, (k, n), width, panels);
                BView::Panels(panels.as_ptr(), width)
            } else {
                BView::InPlace(b.as_ptr(), n)
            };
            tiles::<K>((m, n, k), (a.as_ptr(), lda, ta), view, c.as_mut_ptr(), epilogue);
        } else if m >= PACK_FROM_ROWS || n * k <= m * n + if ta { 0 } else { m * k } {
            let (vectors, _) = shape::<K>(m, n);
            let width = vectors * K::LANES;
            let panels = sized(first, k * n.next_multiple_of(width));
            pack_columns::<K>(b, (k, n), width, panels);
            tiles::<K>(
                (m, n, k),
                (a.as_ptr(), lda, ta),
                BView::Panels(panels.as_ptr(), width),
                c.as_mut_ptr(),
                epilogue,
            );
        } else {
            // Cᵀ (n × m) = op(B)ᵀ (b as stored, n × k) · op(A)ᵀ (k × m), then written back.
            let at = transposed_a::<K>((m, k), a, ta, n, second);
            let ct = sized(first, n * m);
            tiles::<K>((n, m, k), (b.as_ptr(), k, false), at, ct.as_mut_ptr(), Epilogue::Store);
            write_back_transposed::<K>(ct, (m, n), epilogue, c);
        }
    }
    SCRATCH.with(|s| s.replace((first, second)));
}

/// op(A)ᵀ (k × m) as the B of a product of `rows` rows: in place when A is
/// stored transposed, else packed from A's rows into `scratch`.
#[inline(always)]
unsafe fn transposed_a<K: MicroKernel>(
    (m, k): (usize, usize),
    a: &[f32],
    a_transposed: bool,
    rows: usize,
    scratch: &mut Vec<f32>,
) -> BView {
    if a_transposed {
        return BView::InPlace(a.as_ptr(), m);
    }
    let (vectors, _) = shape::<K>(rows, m);
    let width = vectors * K::LANES;
    let panels = sized(scratch, k * m.next_multiple_of(width));
    pack_columns::<K>(a, (k, m), width, panels);
    BView::Panels(panels.as_ptr(), width)
}

/// Panels of `width` columns of B (k × n, stored row-major) into `panels`.
#[inline(always)]
fn pack_rows(b: &[f32], (k, n): (usize, usize), width: usize, panels: &mut [f32]) {
    for (q, panel) in panels.chunks_exact_mut(k * width).enumerate() {
        let (j0, w) = (q * width, width.min(n - q * width));
        for (p, row) in panel.chunks_exact_mut(width).enumerate() {
            // In 16-float pieces of fixed size: copied in registers, not by a call per row.
            let source = &b[p * n + j0..][..w];
            let mut pieces = row[..w].chunks_exact_mut(16);
            let mut from = source.chunks_exact(16);
            for (to, from) in (&mut pieces).zip(&mut from) {
                let (to, from): (&mut [f32; 16], &[f32; 16]) = (to.try_into().unwrap(), from.try_into().unwrap());
                *to = *from;
            }
            for (to, &x) in pieces.into_remainder().iter_mut().zip(from.remainder()) {
                *to = x;
            }
        }
    }
}

/// Panels of `width` columns of B (k × n) stored transposed (n × k) into `panels`.
#[inline(always)]
unsafe fn pack_columns<K: MicroKernel>(bt: &[f32], (k, n): (usize, usize), width: usize, panels: &mut [f32]) {
    for (q, panel) in panels.chunks_exact_mut(k * width).enumerate() {
        let (j0, w) = (q * width, width.min(n - q * width));
        // The panel is the k × w block's transpose of bt's w × k rows from j0.
        transpose::<K>(&bt[j0 * k..], (w, k, k), panel.as_mut_ptr(), width);
    }
}

/// C (m × n) from its transpose `ct` (n × m), each element through `epilogue`.
#[inline(always)]
unsafe fn write_back_transposed<K: MicroKernel>(ct: &[f32], (m, n): (usize, usize), epilogue: Epilogue, c: &mut [f32]) {
    match epilogue {
        Epilogue::Store => transpose::<K>(ct, (n, m, m), c.as_mut_ptr(), n),
        Epilogue::ReluMask(h) => {
            transpose::<K>(ct, (n, m, m), c.as_mut_ptr(), n);
            for (x, &h) in c[..m * n].iter_mut().zip(h) {
                *x = if h > 0.0 { *x } else { 0.0 };
            }
        }
        _ => {
            for i in 0..m {
                for j in 0..n {
                    c[i * n + j] = epilogue.apply(ct[j * m + i], i, j, n, c[i * n + j]);
                }
            }
        }
    }
}

/// C (m × n, row stride n) by tiles: A at (pointer, stride, transposed), B as
/// `b` says, each element through `epilogue`.
///
/// Packed B is read panel by panel, each by every row strip in turn (the
/// panel's rows come from L2 in order, a strip of A from L1 or L2). B in
/// place is read by rows a row stride apart, which share few of L1's sets:
/// there a strip of A is kept across the panels instead.
#[inline(always)]
unsafe fn tiles<K: MicroKernel>(
    (m, n, k): (usize, usize, usize),
    (a, lda, a_transposed): (*const f32, usize, bool),
    b: BView,
    c: *mut f32,
    epilogue: Epilogue,
) {
    let (vectors, height) = shape::<K>(m, n);
    let width = vectors * K::LANES;
    let (strips, panels) = (m.div_ceil(height), n.div_ceil(width));
    for t in 0..strips * panels {
        let (i0, j0) = match b {
            BView::InPlace(..) => (t / panels * height, t % panels * width),
            BView::Panels(..) => (t % strips * height, t / strips * width),
        };
        let a_tile = if a_transposed { a.add(i0) } else { a.add(i0 * lda) };
        let (b_tile, ldb) = match b {
            BView::InPlace(b, ldb) => (b.add(j0), ldb),
            BView::Panels(b, panel_width) => {
                debug_assert_eq!(panel_width, width);
                (b.add(j0 * k), width)
            }
        };
        let tile_epilogue = match epilogue {
            Epilogue::Store => TileEpilogue::Store,
            Epilogue::Accumulate => TileEpilogue::Accumulate,
            Epilogue::Bias(bias) => TileEpilogue::Bias(bias.as_ptr().add(j0)),
            Epilogue::BiasRelu(bias) => TileEpilogue::BiasRelu(bias.as_ptr().add(j0)),
            Epilogue::ReluMask(h) => TileEpilogue::ReluMask(h.as_ptr().add(i0 * n + j0), n),
        };
        K::tile(&Tile {
            k,
            a: a_tile,
            lda,
            a_transposed,
            b: b_tile,
            ldb,
            c: c.add(i0 * n + j0),
            ldc: n,
            rows: height.min(m - i0),
            cols: width.min(n - j0),
            vectors,
            epilogue: tile_epilogue,
        });
    }
}

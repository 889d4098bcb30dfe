//! The definition of every product: the specification the vector paths are
//! held to bit for bit, and the `scalar` path itself.

use super::Epilogue;

/// Columns of C whose sums are carried at once (a stack row of accumulators).
const CHUNK: usize = 64;

/// c ← epilogue(op(a)·op(b)), by definition: for each element (i, j),
/// s = +0.0, then s ← fma(op(A)ᵢₚ, op(B)ₚⱼ, s) for p = 0, 1, …, k − 1 (one
/// rounding per step), then cᵢⱼ = epilogue(s). The loops run i, p, j so that
/// a row of sums is carried at once; each element's chain is as written.
///
/// # Panics
/// If the slices are shorter than the matrices they hold.
#[allow(clippy::too_many_arguments)]
pub fn reference(
    transpose_a: bool,
    transpose_b: bool,
    dims: (usize, usize, usize),
    a: &[f32],
    b: &[f32],
    epilogue: Epilogue,
    c: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA (checked on the line above).
        return unsafe { reference_fma(transpose_a, transpose_b, dims, a, b, epilogue, c) };
    }
    definition(fma_portable, transpose_a, transpose_b, dims, a, b, epilogue, c)
}

/// The definition with the CPU's fused multiply-add instruction, which obeys
/// the thread's flush-to-zero setting as the vector paths' do.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn reference_fma(
    transpose_a: bool,
    transpose_b: bool,
    dims: (usize, usize, usize),
    a: &[f32],
    b: &[f32],
    epilogue: Epilogue,
    c: &mut [f32],
) {
    definition(f32::mul_add, transpose_a, transpose_b, dims, a, b, epilogue, c)
}

/// x·y + z with one rounding, where the CPU has no FMA instruction
/// (x86-64 before FMA3: in software; elsewhere `mul_add` is an instruction).
fn fma_portable(x: f32, y: f32, z: f32) -> f32 {
    #[cfg(target_arch = "x86_64")]
    return libm::fmaf(x, y, z);
    #[cfg(not(target_arch = "x86_64"))]
    return x.mul_add(y, z);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn definition(
    fma: impl Fn(f32, f32, f32) -> f32,
    transpose_a: bool,
    transpose_b: bool,
    (m, n, k): (usize, usize, usize),
    a: &[f32],
    b: &[f32],
    epilogue: Epilogue,
    c: &mut [f32],
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm: the slices hold the matrices");
    let a_at = |i: usize, p: usize| if transpose_a { a[p * m + i] } else { a[i * k + p] };
    let b_at = |p: usize, j: usize| if transpose_b { b[j * k + p] } else { b[p * n + j] };
    for i in 0..m {
        for j0 in (0..n).step_by(CHUNK) {
            let width = CHUNK.min(n - j0);
            let mut s = [0.0f32; CHUNK];
            for p in 0..k {
                let x = a_at(i, p);
                for (jj, s) in s[..width].iter_mut().enumerate() {
                    *s = fma(x, b_at(p, j0 + jj), *s);
                }
            }
            for (jj, &s) in s[..width].iter().enumerate() {
                let j = j0 + jj;
                c[i * n + j] = epilogue.apply(s, i, j, n, c[i * n + j]);
            }
        }
    }
}

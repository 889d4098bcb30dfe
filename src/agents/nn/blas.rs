//! Single-precision matrix products on row-major slices, through the BLAS
//! that libtorch itself calls for `mm`, `addmm` and `bmm` on CPU floats (the
//! `sgemm_` that libtorch's library exports: MKL's in the official builds).
//!
//! Why not libtorch ops: at the study's batch of 30 rows a libtorch op costs
//! 1.5–3 µs of dispatch, allocation and set-up whatever its size, and an
//! update was ≈100 of them around its ≈20 matrix products. Calling the same
//! kernel on the agent's own buffers keeps the products (the same numbers:
//! a unit test compares them with libtorch's `addmm` bit for bit) and drops
//! the rest.

use std::os::raw::{c_char, c_int};

extern "C" {
    /// Fortran BLAS sgemm (column-major, LP64 integers, arguments by reference).
    fn sgemm_(
        transa: *const c_char,
        transb: *const c_char,
        m: *const c_int,
        n: *const c_int,
        k: *const c_int,
        alpha: *const f32,
        a: *const f32,
        lda: *const c_int,
        b: *const f32,
        ldb: *const c_int,
        beta: *const f32,
        c: *mut f32,
        ldc: *const c_int,
    );
}

/// c ← α·op(a)·op(b) + β·c for row-major matrices: op(a) is m × k (`a` holds
/// m × k, or k × m when `transpose_a`), op(b) is k × n (`b` holds k × n, or
/// n × k when `transpose_b`), `c` holds m × n. With β = 0, `c` is only written.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    transpose_a: bool,
    transpose_b: bool,
    (m, n, k): (usize, usize, usize),
    alpha: f32,
    a: &[f32],
    b: &[f32],
    beta: f32,
    c: &mut [f32],
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm: the slices hold the matrices");
    if m == 0 || n == 0 {
        return;
    }
    let dim = |x: usize| c_int::try_from(x.max(1)).expect("gemm: a dimension fits a BLAS integer");
    // Row-major C = op(A)·op(B) is column-major Cᵀ = op(B)ᵀ·op(A)ᵀ, and a row-major
    // matrix is its transpose in column-major: so B comes first, and each operand's
    // flag stays as given.
    let flag = |t: bool| if t { b"T".as_ptr() } else { b"N".as_ptr() } as *const c_char;
    let (lda, ldb) = (dim(if transpose_a { m } else { k }), dim(if transpose_b { k } else { n }));
    let (m, n, k, ldc) = (dim(m), dim(n), c_int::try_from(k).expect("gemm: k fits a BLAS integer"), dim(n));
    // SAFETY: the slices hold the matrices at these leading dimensions (asserted
    // above), `c` is a distinct mutable buffer, and sgemm reads and writes nothing else.
    unsafe {
        sgemm_(
            flag(transpose_b),
            flag(transpose_a),
            &n,
            &m,
            &k,
            &alpha,
            b.as_ptr(),
            &ldb,
            a.as_ptr(),
            &lda,
            &beta,
            c.as_mut_ptr(),
            &ldc,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::nn::reference::{matrix, standard_normal_values, to_vec};

    #[test]
    fn products_are_libtorchs_bit_for_bit_in_every_layout() {
        let mut rng = crate::rng::seeded(9);
        let (m, n, k) = (7, 5, 33);
        let a = standard_normal_values(m * k, &mut rng);
        let b = standard_normal_values(k * n, &mut rng);
        let c0 = standard_normal_values(m * n, &mut rng);
        let (ta, tb, tc) = (matrix(&a, m), matrix(&b, k), matrix(&c0, m));
        for (transpose_a, transpose_b) in [(false, false), (true, false), (false, true), (true, true)] {
            // The same numbers laid out transposed where asked.
            let a_stored = if transpose_a { to_vec(&ta.tr().contiguous()) } else { a.clone() };
            let b_stored = if transpose_b { to_vec(&tb.tr().contiguous()) } else { b.clone() };
            let mut c = c0.clone();
            gemm(transpose_a, transpose_b, (m, n, k), 1.0, &a_stored, &b_stored, 1.0, &mut c);
            let a_op = if transpose_a { matrix(&a_stored, k).tr() } else { ta.shallow_clone() };
            let b_op = if transpose_b { matrix(&b_stored, n).tr() } else { tb.shallow_clone() };
            let expected = to_vec(&tc.addmm(&a_op, &b_op));
            assert_eq!(c, expected, "transpose a {transpose_a}, b {transpose_b}");
            // β = 0 ignores what c held, NaN included.
            let mut c = vec![f32::NAN; m * n];
            gemm(transpose_a, transpose_b, (m, n, k), 1.0, &a_stored, &b_stored, 0.0, &mut c);
            assert_eq!(c, to_vec(&a_op.mm(&b_op)), "β = 0, transpose a {transpose_a}, b {transpose_b}");
        }
    }
}

//! MKL's `sgemm_` (the one libtorch's library exports and its `mm` calls) as
//! a stand-in for rlsweep's own products ([`rlsweep::agents::nn::gemm::Kernel::External`]):
//! what the benchmarks measure rlsweep's products and updates against.

use std::os::raw::{c_char, c_int};

// Linked through libtorch.
use tch as _;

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

/// c ← op(a)·op(b) (+ c when `accumulate`) for row-major matrices, through MKL.
pub fn sgemm(
    transpose_a: bool,
    transpose_b: bool,
    (m, n, k): (usize, usize, usize),
    a: &[f32],
    b: &[f32],
    accumulate: bool,
    c: &mut [f32],
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "sgemm: the slices hold the matrices");
    if m == 0 || n == 0 {
        return;
    }
    let dim = |x: usize| c_int::try_from(x.max(1)).expect("sgemm: a dimension fits a BLAS integer");
    // Row-major C = op(A)·op(B) is column-major Cᵀ = op(B)ᵀ·op(A)ᵀ: B first, flags as given.
    let flag = |t: bool| if t { b"T".as_ptr() } else { b"N".as_ptr() } as *const c_char;
    let (lda, ldb) = (dim(if transpose_a { m } else { k }), dim(if transpose_b { k } else { n }));
    let (m, n, k, ldc) = (dim(m), dim(n), c_int::try_from(k).expect("sgemm: k fits a BLAS integer"), dim(n));
    let (alpha, beta) = (1.0f32, if accumulate { 1.0f32 } else { 0.0 });
    // SAFETY: the slices hold the matrices at these leading dimensions (asserted
    // above), `c` is a distinct mutable buffer, and sgemm touches nothing else.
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

/// MKL's products as a path of rlsweep's networks.
pub const KERNEL: rlsweep::agents::nn::gemm::Kernel = rlsweep::agents::nn::gemm::Kernel::External(sgemm);

/// Makes this thread's products MKL's (`true`) or rlsweep's own (`false`),
/// and MKL single-threaded, as a run would be.
pub fn use_mkl(on: bool) {
    tch::set_num_threads(1);
    rlsweep::agents::nn::gemm::set_thread_kernel(on.then_some(KERNEL));
}

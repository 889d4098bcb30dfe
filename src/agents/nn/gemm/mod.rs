//! rlsweep's own single-precision matrix products: the same bits on every CPU.
//!
//! Every product the networks make is C = op(A)·op(B) on row-major slices,
//! op(A) m × k (`a` holds m × k, or k × m when `transpose_a`), op(B) k × n
//! (`b` holds k × n, or n × k when `transpose_b`), C m × n, with an
//! [`Epilogue`] applied to each element on its way out. [`reference`] is the
//! definition: each element's sum over k is one chain of fused multiply-adds
//! in increasing k from +0.0, then the epilogue. The vector paths (AVX2+FMA,
//! AVX-512F) vectorise across output elements and block and pack over m and n
//! only, never k, so they give the definition's bits — and so does every CPU
//! with FMA, whatever its vector width: a run's bytes do not depend on the
//! processor.
//!
//! The path is chosen per thread at first use from the CPU's features, or
//! forced by `RLSWEEP_KERNEL=scalar|avx2|avx512` ([`Kernel::from_env`]); an
//! [`External`] BLAS can stand in for the benchmarks' side-by-side figures
//! (its bits are its own).

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod driver;
mod reference;
#[cfg(test)]
mod tests;

pub use reference::reference;

use std::cell::Cell;
use std::sync::OnceLock;

/// What happens to each element s = Σₚ op(A)ᵢₚ op(B)ₚⱼ of a product on its
/// way into C (every path applies exactly these operations, so the same bits).
#[derive(Debug, Clone, Copy)]
pub enum Epilogue<'a> {
    /// cᵢⱼ = s (C is only written).
    Store,
    /// cᵢⱼ = s + cᵢⱼ.
    Accumulate,
    /// cᵢⱼ = s + biasⱼ (a row vector of n).
    Bias(&'a [f32]),
    /// cᵢⱼ = relu(s + biasⱼ), relu(x) = x if x > 0 else +0 (NaN included).
    BiasRelu(&'a [f32]),
    /// cᵢⱼ = s if hᵢⱼ > 0 else +0, for h m × n row-major: ReLU's backward
    /// mask from the layer's outputs.
    ReluMask(&'a [f32]),
}

impl Epilogue<'_> {
    /// The element (i, j) of an m × n product whose sum is `s`; `c` is what C held.
    #[inline(always)]
    pub fn apply(&self, s: f32, i: usize, j: usize, n: usize, c: f32) -> f32 {
        match *self {
            Epilogue::Store => s,
            Epilogue::Accumulate => s + c,
            Epilogue::Bias(b) => s + b[j],
            Epilogue::BiasRelu(b) => relu(s + b[j]),
            Epilogue::ReluMask(h) => {
                if h[i * n + j] > 0.0 {
                    s
                } else {
                    0.0
                }
            }
        }
    }

    /// Checks the epilogue's operands against an m × n product.
    fn check(&self, m: usize, n: usize) {
        match self {
            Epilogue::Bias(b) | Epilogue::BiasRelu(b) => assert!(b.len() >= n, "gemm: a bias of n values"),
            Epilogue::ReluMask(h) => assert!(h.len() >= m * n, "gemm: a mask of m × n values"),
            Epilogue::Store | Epilogue::Accumulate => {}
        }
    }
}

/// max(x, 0) with NaN and −0 mapped to +0: what `maxps(x, 0)` computes.
#[inline(always)]
pub fn relu(x: f32) -> f32 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

/// A BLAS-style product that can stand in for rlsweep's own (benchmarks):
/// `(transpose_a, transpose_b, (m, n, k), a, b, accumulate, c)` computes
/// c ← op(a)·op(b) (+ c when `accumulate`).
pub type External = fn(bool, bool, (usize, usize, usize), &[f32], &[f32], bool, &mut [f32]);

/// Which implementation computes the products.
#[derive(Debug, Clone, Copy)]
pub enum Kernel {
    /// The definition itself ([`reference`]), plain loops.
    Scalar,
    /// 256-bit vectors with FMA (x86-64 AVX2).
    Avx2,
    /// 512-bit vectors (x86-64 AVX-512F, with VL for its 256-bit shuffles).
    Avx512,
    /// Another BLAS (see [`External`]); not the same bits.
    External(External),
}

/// Paths are equal by name (any two [`Kernel::External`]s are).
impl PartialEq for Kernel {
    fn eq(&self, other: &Kernel) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Kernel {}

impl Kernel {
    /// The names `RLSWEEP_KERNEL` takes.
    pub const NAMES: [&'static str; 3] = ["scalar", "avx2", "avx512"];

    /// Its name, as `RLSWEEP_KERNEL` spells it (`external` for a stand-in).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
            Kernel::External(_) => "external",
        }
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Kernel::Scalar | Kernel::External(_) => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 | Kernel::Avx512 => false,
        }
    }

    /// The fastest path this CPU has.
    pub fn best() -> Kernel {
        [Kernel::Avx512, Kernel::Avx2].into_iter().find(|k| k.available()).unwrap_or(Kernel::Scalar)
    }

    /// Every path this CPU has (the scalar one first).
    pub fn all_available() -> Vec<Kernel> {
        [Kernel::Scalar, Kernel::Avx2, Kernel::Avx512].into_iter().filter(|k| k.available()).collect()
    }

    /// The path `RLSWEEP_KERNEL` names (unset or empty: [`Kernel::best`]); an
    /// error naming the choices for another name or a path this CPU lacks.
    pub fn from_env() -> Result<Kernel, String> {
        match std::env::var("RLSWEEP_KERNEL") {
            Err(_) => Ok(Kernel::best()),
            Ok(name) if name.is_empty() => Ok(Kernel::best()),
            Ok(name) => Kernel::named(&name),
        }
    }

    /// The path called `name`, if this CPU has it.
    pub fn named(name: &str) -> Result<Kernel, String> {
        let here: Vec<&str> = Kernel::all_available().iter().map(|k| k.name()).collect();
        let kernel = match name {
            "scalar" => Kernel::Scalar,
            "avx2" => Kernel::Avx2,
            "avx512" => Kernel::Avx512,
            other => {
                return Err(format!(
                    "RLSWEEP_KERNEL=`{other}` is not a kernel; valid choices: {} (this CPU has: {})",
                    Kernel::NAMES.join(", "),
                    here.join(", ")
                ))
            }
        };
        if !kernel.available() {
            return Err(format!(
                "RLSWEEP_KERNEL=`{name}`: this CPU lacks its instructions; valid choices here: {}",
                here.join(", ")
            ));
        }
        Ok(kernel)
    }
}

/// The process's path: `RLSWEEP_KERNEL`'s, else the best; read once.
fn process_kernel() -> Kernel {
    static KERNEL: OnceLock<Kernel> = OnceLock::new();
    // An invalid RLSWEEP_KERNEL is reported by the commands before any product
    // (`runtime::check_kernel`); a library user who set one gets this panic.
    *KERNEL.get_or_init(|| Kernel::from_env().unwrap_or_else(|why| panic!("{why}")))
}

thread_local! {
    static THREAD_KERNEL: Cell<Option<Kernel>> = const { Cell::new(None) };
}

/// The path this thread's products use.
pub fn kernel() -> Kernel {
    THREAD_KERNEL.with(|k| k.get()).unwrap_or_else(process_kernel)
}

/// Makes this thread's products use `kernel` (`None`: back to the process's
/// path). Every path but [`Kernel::External`] gives the same bits.
///
/// # Panics
/// If this CPU cannot run `kernel`.
pub fn set_thread_kernel(kernel: Option<Kernel>) {
    if let Some(k) = kernel {
        assert!(k.available(), "this CPU cannot run the {} kernel", k.name());
    }
    THREAD_KERNEL.with(|cell| cell.set(kernel));
}

/// c ← epilogue(op(a)·op(b)) for row-major matrices (see the module's
/// documentation), on this thread's path.
///
/// # Panics
/// If the slices are shorter than the matrices they hold.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    transpose_a: bool,
    transpose_b: bool,
    (m, n, k): (usize, usize, usize),
    a: &[f32],
    b: &[f32],
    epilogue: Epilogue,
    c: &mut [f32],
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm: the slices hold the matrices");
    epilogue.check(m, n);
    if m == 0 || n == 0 {
        return;
    }
    let problem = driver::Problem { transpose_a, transpose_b, m, n, k, a, b };
    match kernel() {
        Kernel::Scalar => reference(transpose_a, transpose_b, (m, n, k), a, b, epilogue, c),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `set_thread_kernel` and `Kernel::named` admit a path only where the CPU has it.
        Kernel::Avx2 => unsafe { avx2::gemm(&problem, epilogue, c) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Kernel::Avx512 => unsafe { avx512::gemm(&problem, epilogue, c) },
        #[cfg(not(target_arch = "x86_64"))]
        Kernel::Avx2 | Kernel::Avx512 => unreachable!("x86-64 paths are never available here"),
        Kernel::External(blas) => external(blas, &problem, epilogue, c),
    }
}

/// The product through another BLAS, the epilogue as a pass after it.
fn external(blas: External, p: &driver::Problem, epilogue: Epilogue, c: &mut [f32]) {
    let (m, n) = (p.m, p.n);
    let dims = (m, n, p.k);
    match epilogue {
        Epilogue::Store | Epilogue::Accumulate => {
            blas(p.transpose_a, p.transpose_b, dims, p.a, p.b, matches!(epilogue, Epilogue::Accumulate), c);
        }
        Epilogue::Bias(b) | Epilogue::BiasRelu(b) => {
            c[..m * n].chunks_exact_mut(n).for_each(|row| row.copy_from_slice(&b[..n]));
            blas(p.transpose_a, p.transpose_b, dims, p.a, p.b, true, c);
            if matches!(epilogue, Epilogue::BiasRelu(_)) {
                c[..m * n].iter_mut().for_each(|x| *x = relu(*x));
            }
        }
        Epilogue::ReluMask(h) => {
            blas(p.transpose_a, p.transpose_b, dims, p.a, p.b, false, c);
            c[..m * n].iter_mut().zip(h).for_each(|(x, &h)| *x = if h > 0.0 { *x } else { 0.0 });
        }
    }
}

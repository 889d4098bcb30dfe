//! Every vector path against the definition, bit for bit.

use super::*;
use crate::rng::{seeded, Rng};
use rand::Rng as _;

/// Values for a matrix: standard normal-ish, and with `special` a sprinkling
/// of ±0, ±∞, NaN, subnormals and values near f32's range.
fn values(len: usize, special: bool, rng: &mut Rng) -> Vec<f32> {
    (0..len)
        .map(|_| {
            if special && rng.random_bool(0.08) {
                let specials =
                    [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-40, -3e-39, 1e-45, 1e30, -2e-38];
                specials[rng.random_range(0..specials.len())]
            } else {
                rng.random_range(-2.0f32..2.0)
            }
        })
        .collect()
}

/// The five epilogues, with their operands drawn for an m × n product.
fn epilogues(m: usize, n: usize, special: bool, rng: &mut Rng) -> (Vec<f32>, Vec<f32>) {
    (values(n, special, rng), values(m * n, special, rng))
}

/// Equal to the bit, but that any NaN equals any NaN: which operand's payload
/// and sign a NaN result carries is the compiler's choice (LLVM takes + and ×
/// as commutative, and x86 returns the first operand's NaN); the CSVs print
/// every NaN alike. Infinities, the signs of zeros and subnormals are bits.
fn same_bits(x: &[f32], y: &[f32]) -> bool {
    x.iter().zip(y).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// Every layout and epilogue of one shape on every vector path of this CPU.
fn check_shape((m, n, k): (usize, usize, usize), special: bool, rng: &mut Rng) {
    let a = values(m * k, special, rng);
    let b = values(k * n, special, rng);
    let c0 = values(m * n, special, rng);
    let (bias, mask) = epilogues(m, n, special, rng);
    for (transpose_a, transpose_b) in [(false, false), (true, false), (false, true), (true, true)] {
        let all = [
            Epilogue::Store,
            Epilogue::Accumulate,
            Epilogue::Bias(&bias),
            Epilogue::BiasRelu(&bias),
            Epilogue::ReluMask(&mask),
        ];
        for epilogue in all {
            let mut expected = c0.clone();
            reference(transpose_a, transpose_b, (m, n, k), &a, &b, epilogue, &mut expected);
            for kernel in Kernel::all_available().into_iter().filter(|&k| k != Kernel::Scalar) {
                set_thread_kernel(Some(kernel));
                let mut got = c0.clone();
                gemm(transpose_a, transpose_b, (m, n, k), &a, &b, epilogue, &mut got);
                set_thread_kernel(None);
                assert!(
                    same_bits(&got, &expected),
                    "{} differs from the definition: {m} × {n} × {k}, Aᵀ {transpose_a}, Bᵀ {transpose_b}, {epilogue:?}, \
                     first at {:?}",
                    kernel.name(),
                    got.iter().zip(&expected).position(|(x, y)| !same_bits(&[*x], &[*y]))
                );
            }
        }
    }
}

/// Shapes where each of m, n and k takes every value from 1 to 40 (the
/// others random), the networks' products (hidden 256 and 64; 1 to 4 inputs
/// and outputs; 1, 30, 64, 100 and 256 rows), 300-wide ones, and small ones
/// with a long k (up to 600: long chains, and few enough floats for the
/// special values' test).
fn shapes(rng: &mut Rng) -> Vec<(usize, usize, usize)> {
    let mut shapes = Vec::new();
    for d in 1..=40 {
        let mut r = || rng.random_range(1..=40);
        shapes.extend([(d, r(), r()), (r(), d, r()), (r(), r(), d)]);
    }
    for rows in [1, 30, 64, 100, 256] {
        for (inputs, outputs) in
            [(3, 256), (4, 256), (2, 256), (256, 256), (256, 1), (256, 2), (4, 64), (64, 64), (64, 1)]
        {
            // Forward, input gradient, weight gradient.
            shapes.extend([(rows, outputs, inputs), (rows, inputs, outputs), (inputs, outputs, rows)]);
        }
    }
    shapes.extend([(300, 300, 300), (30, 300, 300), (300, 30, 300), (300, 300, 30)]);
    shapes.extend([(13, 70, 200), (7, 65, 301), (20, 40, 300), (10, 20, 600), (9, 5, 600)]);
    shapes
}

#[test]
fn every_path_gives_the_definitions_bits() {
    let mut rng = seeded(31);
    for shape in shapes(&mut rng) {
        check_shape(shape, false, &mut rng);
    }
}

#[test]
fn every_path_gives_the_definitions_bits_with_nan_infinities_and_subnormals() {
    for flush in [false, true] {
        std::thread::spawn(move || {
            if flush {
                crate::runtime::flush_denormals();
            }
            let mut rng = seeded(32);
            for shape in shapes(&mut rng).into_iter().filter(|&(m, n, k)| m * n * k <= 300_000) {
                check_shape(shape, true, &mut rng);
            }
        })
        .join()
        .unwrap();
    }
}

#[test]
fn the_definition_sums_in_increasing_k_with_one_rounding_per_step() {
    // 1 + 2⁻²⁴ + 2⁻²⁴ in that order rounds each addition back to 1; summed the
    // other way (2⁻²⁴ + 2⁻²⁴ first) it gives the next float above 1.
    let tiny = f32::EPSILON / 2.0;
    let a = [1.0, 1.0, 1.0];
    let b = [1.0, tiny, tiny];
    let mut c = [0.0];
    reference(false, false, (1, 1, 3), &a, &b, Epilogue::Store, &mut c);
    assert_eq!(c[0], 1.0);
    let b = [tiny, tiny, 1.0];
    reference(false, false, (1, 1, 3), &a, &b, Epilogue::Store, &mut c);
    assert_eq!(c[0], 1.0 + f32::EPSILON);
    // A fused step: 3·(1/3) − 1 with one rounding is not 0.
    let third = 1.0f32 / 3.0;
    reference(false, false, (1, 1, 2), &[3.0, -1.0], &[third, 1.0], Epilogue::Store, &mut c);
    assert_eq!(c[0], 3.0f32.mul_add(third, 0.0) - 1.0);
}

#[test]
fn kernels_are_named_and_refused_where_the_cpu_lacks_them() {
    assert_eq!(Kernel::named("scalar"), Ok(Kernel::Scalar));
    let err = Kernel::named("mkl").unwrap_err();
    assert!(err.contains("`mkl`") && err.contains("scalar, avx2, avx512"), "{err}");
    for name in ["avx2", "avx512"] {
        match Kernel::named(name) {
            Ok(k) => assert!(k.available() && k.name() == name),
            Err(why) => assert!(why.contains("lacks") && why.contains("scalar"), "{why}"),
        }
    }
    assert!(Kernel::all_available().contains(&Kernel::best()));
}

#[test]
fn products_are_libtorchs_within_float_tolerance_in_every_layout() {
    use crate::agents::nn::reference::{matrix, to_vec};
    let mut rng = seeded(9);
    for (m, n, k) in [(7, 5, 33), (30, 256, 256), (256, 1, 256), (4, 256, 30)] {
        let a = values(m * k, false, &mut rng);
        let b = values(k * n, false, &mut rng);
        let c0 = values(m * n, false, &mut rng);
        let (ta, tb, tc) = (matrix(&a, m), matrix(&b, k), matrix(&c0, m));
        for (transpose_a, transpose_b) in [(false, false), (true, false), (false, true), (true, true)] {
            // The same numbers laid out transposed where asked.
            let a_stored = if transpose_a { to_vec(&ta.tr().contiguous()) } else { a.clone() };
            let b_stored = if transpose_b { to_vec(&tb.tr().contiguous()) } else { b.clone() };
            let mut c = c0.clone();
            gemm(transpose_a, transpose_b, (m, n, k), &a_stored, &b_stored, Epilogue::Accumulate, &mut c);
            let expected = to_vec(&tc.addmm(&ta, &tb));
            // |a|, |b| < 2: each sum of k products is within k·2⁻²³·4·k of libtorch's.
            let tolerance = 4.0 * (k as f32) * f32::EPSILON * 4.0 + 1e-6;
            for (x, y) in c.iter().zip(&expected) {
                assert!(
                    (x - y).abs() <= tolerance * (1.0 + y.abs()),
                    "{m}×{n}×{k} {transpose_a} {transpose_b}: {x} vs {y}"
                );
            }
        }
    }
}

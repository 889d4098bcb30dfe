//! Sobol's low-discrepancy sequence, plain and scrambled.
//!
//! Dimension 0 is van der Corput's sequence in base 2; dimension j ≥ 1 has
//! the primitive polynomial and initial direction numbers m_1 … m_s of Joe &
//! Kuo (2008, "Constructing Sobol sequences with better two-dimensional
//! projections", the new-joe-kuo-6.21201 table, its first 31 rows). Point n
//! is the XOR of the direction numbers V_k at the set bits of n's Gray code
//! (Antonov & Saleev), built one point from the last. The plain sequence is
//! SciPy's `qmc.Sobol(d, scramble=False, bits=30)`, point for point.
//!
//! Scrambled (Matoušek's linear matrix scramble and a digital shift): each
//! dimension's direction numbers are multiplied by a random lower-triangular
//! binary matrix of unit diagonal, and each point XORed with a random shift.
//! Digit i of a point then depends only on its digits 1 … i, so every
//! property the sequence has in its leading digits — its first 2^m points
//! are a (t, m, s)-net, one point in each of the 2^m intervals of length 2^−m
//! per dimension — holds scrambled too, while the points are no longer on
//! the dyadic grid (the plain sequence starts at 0, the lower bound of every
//! range).

use crate::rng::Rng;
use rand::Rng as _;

/// Binary digits of a point coordinate: coordinates are multiples of 2^−30.
pub const BITS: usize = 30;

/// Dimensions with direction numbers.
pub const MAX_DIMS: usize = DIRECTIONS.len() + 1;

/// (primitive polynomial with its leading and trailing terms, as bits;
/// initial direction numbers m_1 … m_s, s = the polynomial's degree) for
/// dimensions 1 … 31.
const DIRECTIONS: [(u32, &[u32]); 31] = [
    (3, &[1]),
    (7, &[1, 3]),
    (11, &[1, 3, 1]),
    (13, &[1, 1, 1]),
    (19, &[1, 1, 3, 3]),
    (25, &[1, 3, 5, 13]),
    (37, &[1, 1, 5, 5, 17]),
    (41, &[1, 1, 5, 5, 5]),
    (47, &[1, 1, 7, 11, 19]),
    (55, &[1, 1, 5, 1, 1]),
    (59, &[1, 1, 1, 3, 11]),
    (61, &[1, 3, 5, 5, 31]),
    (67, &[1, 3, 3, 9, 7, 49]),
    (91, &[1, 1, 1, 15, 21, 21]),
    (97, &[1, 3, 1, 13, 27, 49]),
    (103, &[1, 1, 1, 15, 7, 5]),
    (109, &[1, 3, 1, 15, 13, 25]),
    (115, &[1, 1, 5, 5, 19, 61]),
    (131, &[1, 3, 7, 11, 23, 15, 103]),
    (137, &[1, 3, 7, 13, 13, 15, 69]),
    (143, &[1, 1, 3, 13, 7, 35, 63]),
    (145, &[1, 3, 5, 9, 1, 25, 53]),
    (157, &[1, 3, 1, 13, 9, 35, 107]),
    (167, &[1, 3, 1, 5, 27, 61, 31]),
    (171, &[1, 1, 5, 11, 19, 41, 61]),
    (185, &[1, 3, 5, 3, 3, 13, 69]),
    (191, &[1, 1, 7, 13, 1, 19, 1]),
    (193, &[1, 3, 7, 5, 13, 19, 59]),
    (203, &[1, 1, 3, 9, 25, 29, 41]),
    (211, &[1, 3, 5, 13, 23, 1, 55]),
    (213, &[1, 3, 7, 3, 13, 59, 17]),
];

/// A Sobol sequence in `dims` dimensions.
#[derive(Debug, Clone)]
pub struct Sobol {
    /// Direction numbers V_k of each dimension, as integers of [`BITS`] digits.
    directions: Vec<[u32; BITS]>,
    shift: Vec<u32>,
    /// The last point, as integers.
    point: Vec<u32>,
    /// Points drawn so far.
    drawn: u64,
}

impl Sobol {
    /// The plain sequence in `dims` dimensions (1 ≤ dims ≤ [`MAX_DIMS`]).
    pub fn new(dims: usize) -> Self {
        assert!((1..=MAX_DIMS).contains(&dims), "Sobol points have 1 to {MAX_DIMS} dimensions, not {dims}");
        let directions = (0..dims).map(directions).collect();
        Sobol { directions, shift: vec![0; dims], point: vec![0; dims], drawn: 0 }
    }

    /// The sequence scrambled by matrices and shifts drawn from `rng`.
    pub fn scrambled(dims: usize, rng: &mut Rng) -> Self {
        let mut sobol = Sobol::new(dims);
        for (v, shift) in sobol.directions.iter_mut().zip(&mut sobol.shift) {
            // Row i of the matrix (digit i, most significant first): ones on
            // the diagonal, random bits left of it.
            let rows: [u32; BITS] = std::array::from_fn(|i| {
                let top = 1u32 << (BITS - 1 - i);
                let below: u32 = rng.random::<u32>() & !(top.wrapping_mul(2).wrapping_sub(1)) & mask();
                top | below
            });
            for vk in v.iter_mut() {
                *vk = rows.iter().enumerate().fold(0, |out, (i, row)| {
                    let digit = (row & *vk).count_ones() & 1;
                    out | (digit << (BITS - 1 - i))
                });
            }
            *shift = rng.random::<u32>() & mask();
        }
        sobol.point.clone_from(&sobol.shift);
        sobol
    }

    /// Dimensions of a point.
    pub fn dims(&self) -> usize {
        self.directions.len()
    }

    /// The next point, each coordinate in [0, 1).
    pub fn next_point(&mut self) -> Vec<f64> {
        if self.drawn > 0 {
            // Gray code: point n differs from point n − 1 in the direction of
            // the lowest zero bit of n − 1.
            let k = (self.drawn - 1).trailing_ones() as usize;
            assert!(k < BITS, "a Sobol sequence of {BITS}-digit points has 2^{BITS} of them");
            for (x, v) in self.point.iter_mut().zip(&self.directions) {
                *x ^= v[k];
            }
        }
        self.drawn += 1;
        self.point.iter().map(|&x| f64::from(x) / f64::from(1u32 << BITS)).collect()
    }
}

fn mask() -> u32 {
    (1u32 << BITS) - 1
}

/// The direction numbers of dimension `j`, V_k = m_k · 2^(BITS − k) for
/// k = 1 … BITS, with m_k = m_{k−s} ⊕ 2^s m_{k−s} ⊕ ⊕_{i<s} 2^i a_i m_{k−i}
/// past the initial ones (a_i: the polynomial's inner coefficients).
fn directions(j: usize) -> [u32; BITS] {
    let mut v = [0u32; BITS];
    if j == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (BITS - 1 - k);
        }
        return v;
    }
    let (poly, initial) = DIRECTIONS[j - 1];
    let s = initial.len();
    for (k, &m) in initial.iter().enumerate() {
        v[k] = m << (BITS - 1 - k);
    }
    for k in s..BITS {
        let mut vk = v[k - s] ^ (v[k - s] >> s);
        for i in 1..s {
            if (poly >> (s - i)) & 1 == 1 {
                vk ^= v[k - i];
            }
        }
        v[k] = vk;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;

    /// SciPy's plain points, as integers (tests/data/sobol_32d_256.csv).
    fn scipy_points() -> Vec<Vec<u32>> {
        let text = include_str!("../../tests/data/sobol_32d_256.csv");
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    }

    #[test]
    fn the_plain_sequence_is_scipys_point_for_point() {
        let want = scipy_points();
        let mut sobol = Sobol::new(MAX_DIMS);
        for (n, row) in want.iter().enumerate() {
            let got: Vec<u32> = sobol.next_point().iter().map(|x| (x * f64::from(1u32 << BITS)) as u32).collect();
            assert_eq!(&got, row, "point {n}");
        }
    }

    /// Whether the first 2^m points put one point in each of the 2^m
    /// intervals [i/2^m, (i+1)/2^m) of every dimension.
    fn stratified(points: &[Vec<f64>], m: u32) -> bool {
        let cells = 1usize << m;
        (0..points[0].len()).all(|d| {
            let mut seen = vec![false; cells];
            points[..cells].iter().all(|p| {
                let cell = (p[d] * cells as f64) as usize;
                !std::mem::replace(&mut seen[cell], true)
            })
        })
    }

    #[test]
    fn scrambled_points_keep_the_nets_stratification_and_leave_the_grid() {
        for seed in 0..5 {
            let mut sobol = Sobol::scrambled(MAX_DIMS, &mut rng::seeded(seed));
            let points: Vec<Vec<f64>> = (0..256).map(|_| sobol.next_point()).collect();
            for m in 1..=8 {
                assert!(stratified(&points, m), "seed {seed}: first 2^{m} points");
            }
            // Two dimensions jointly: dimensions 0 and 1 form a (0, m, 2)-net,
            // one point in each 2^a × 2^b box of area 2^−m.
            for a in 0..=6u32 {
                let b = 6 - a;
                let mut seen = std::collections::HashSet::new();
                for p in &points[..64] {
                    assert!(seen.insert(((p[0] * f64::from(1u32 << a)) as u32, (p[1] * f64::from(1u32 << b)) as u32)));
                }
            }
            assert!(points[0].iter().all(|&x| x != 0.0), "seed {seed}: the first point is shifted off 0");
            assert!(points.iter().flatten().all(|&x| (0.0..1.0).contains(&x)));
        }
        // Seeded: the same generator gives the same points, another different ones.
        let draw = |seed| Sobol::scrambled(3, &mut rng::seeded(seed)).next_point();
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn the_plain_sequence_is_stratified_too() {
        let mut sobol = Sobol::new(MAX_DIMS);
        let points: Vec<Vec<f64>> = (0..256).map(|_| sobol.next_point()).collect();
        assert!((1..=8).all(|m| stratified(&points, m)));
    }
}

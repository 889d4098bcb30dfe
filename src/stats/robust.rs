//! Robust statistics of final returns across runs, as rliable and "How many
//! random seeds?" recommend: interquartile mean with bootstrap confidence
//! intervals, probability of improvement, and Welch's t-test.
//!
//! Bootstraps are percentile intervals over resampled runs, drawn from a
//! seeded generator, so a report is reproducible. (With one task, rliable's
//! stratified bootstrap is the plain bootstrap over runs.)

use super::resample::{index_below, resample, Words};
use crate::rng::Rng;

/// Mean of the values.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample standard deviation (ddof = 1); 0 for fewer than two values.
pub fn std_dev(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// Median (mean of the two middle values for an even count).
pub fn median(x: &[f64]) -> f64 {
    let s = sorted(x);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    }
}

fn sorted(x: &[f64]) -> Vec<f64> {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// Interquartile mean: the mean of the middle 50%, scipy's `trim_mean(x, 0.25)`
/// (⌊n/4⌋ values cut from each end).
pub fn iqm(x: &[f64]) -> f64 {
    let s = sorted(x);
    let cut = s.len() / 4;
    mean(&s[cut..s.len() - cut])
}

/// Probability of improvement P(X > Y) = Mann–Whitney U / (n·m), ties counting ½
/// (under `total_cmp`), from the ranks: both samples sorted, then merged, in
/// O((n + m) log(n + m)). The wins are counted in halves as an integer, so the
/// value is the pairwise count's to the bit.
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> f64 {
    improvement_sorting(&mut x.to_vec(), &mut y.to_vec())
}

/// [`probability_of_improvement`] of `x` and `y`, sorting them in place.
fn improvement_sorting(x: &mut [f64], y: &mut [f64]) -> f64 {
    use std::cmp::Ordering::{Greater, Less};
    x.sort_unstable_by(f64::total_cmp);
    y.sort_unstable_by(f64::total_cmp);
    // For each a of x in increasing order: y[..below] < a ≤ y[below..], y[..upto] ≤ a.
    let (mut below, mut upto, mut half_wins) = (0usize, 0usize, 0u64);
    for a in x.iter() {
        while below < y.len() && y[below].total_cmp(a) == Less {
            below += 1;
        }
        upto = upto.max(below);
        while upto < y.len() && y[upto].total_cmp(a) != Greater {
            upto += 1;
        }
        half_wins += 2 * below as u64 + (upto - below) as u64;
    }
    (half_wins as f64 / 2.0) / (x.len() * y.len()) as f64
}

/// A point estimate with its 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// The statistic on the data.
    pub value: f64,
    /// Lower end of the 95% interval.
    pub low: f64,
    /// Upper end of the 95% interval.
    pub high: f64,
}

/// The 2.5% and 97.5% percentiles (linear interpolation, numpy's default).
/// Only the four order statistics they need are selected, not the whole
/// list sorted: under `total_cmp` they are the same values.
fn percentile_interval(mut values: Vec<f64>) -> (f64, f64) {
    let mut at = |q: f64| {
        let pos = q * (values.len() - 1) as f64;
        let (i, frac) = (pos.floor() as usize, pos.fract());
        let (_, &mut low, above) = values.select_nth_unstable_by(i, f64::total_cmp);
        match above.iter().copied().min_by(f64::total_cmp) {
            Some(next) => low + frac * (next - low),
            None => low,
        }
    };
    let low = at(0.025);
    (low, at(0.975))
}

/// `statistic(x)` with a 95% percentile bootstrap interval over `reps` resamples of the runs.
pub fn bootstrap(x: &[f64], statistic: impl Fn(&[f64]) -> f64, reps: usize, rng: &mut Rng) -> Estimate {
    let mut sample = Vec::with_capacity(x.len());
    let mut words = Words::new(rng);
    let values = (0..reps)
        .map(|_| {
            resample(x, &mut words, &mut sample);
            statistic(&sample)
        })
        .collect();
    let (low, high) = percentile_interval(values);
    Estimate { value: statistic(x), low, high }
}

/// [`bootstrap`]`(x, iqm, reps, rng)` to the bit, without sorting a resample:
/// the same draws, counted per run, so the sorted resample (x sorted by
/// `total_cmp`, each run as often as drawn) is read off in O(n), and its
/// middle summed in the same order.
pub fn bootstrap_iqm(x: &[f64], reps: usize, rng: &mut Rng) -> Estimate {
    let n = x.len();
    if n == 0 {
        return bootstrap(x, iqm, reps, rng);
    }
    assert!(n <= u32::MAX as usize, "a resample of {n} runs");
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let sorted_x: Vec<f64> = order.iter().map(|&i| x[i]).collect();
    let cut = n / 4;
    let (mut counts, mut mark) = (vec![0usize; n], vec![0u64; n + 1]);
    let mut words = Words::new(rng);
    let mut values = Vec::with_capacity(reps);
    for rep in 0..reps as u64 {
        let (unread, mut at) = (words.unread(2 * n), 0);
        for _ in 0..n {
            counts[index_below(unread, &mut at, n)] += 1;
        }
        words.advance(at);
        // Position k of the sorted resample holds sorted_x[j], j the number
        // of places p (in sorted order) whose draws all end at or before k:
        // mark[t] is 1 + the last place ending at t, and j the running
        // maximum of the marks (plain stores, no branch on the counts). The
        // repetition in the high bits outranks older marks, so none is cleared.
        let this = (rep + 1) << 32;
        let mut end = 0;
        for (p, &i) in order.iter().enumerate() {
            end += std::mem::take(&mut counts[i]);
            mark[end] = this | (p as u64 + 1);
        }
        let mut j = mark[..cut].iter().fold(this, |j, &m| j.max(m));
        // Positions cut..n − cut, summed in order from the neutral element
        // `mean`'s `Sum` starts from.
        let mut sum = std::iter::empty::<f64>().sum::<f64>();
        for &m in &mark[cut..n - cut] {
            j = j.max(m);
            sum += sorted_x[(j as u32) as usize];
        }
        values.push(sum / (n - 2 * cut) as f64);
    }
    let (low, high) = percentile_interval(values);
    Estimate { value: iqm(x), low, high }
}

/// rliable's aggregate IQM over strata (environments) of scores: the IQM of them all pooled.
pub fn aggregate_iqm(strata: &[Vec<f64>]) -> f64 {
    iqm(&strata.concat())
}

/// rliable's aggregate mean: the mean over strata of each stratum's mean.
pub fn aggregate_mean(strata: &[Vec<f64>]) -> f64 {
    mean(&strata.iter().map(|s| mean(s)).collect::<Vec<_>>())
}

/// rliable's aggregate median: the median over strata of each stratum's mean
/// (with one environment, the mean of its runs).
pub fn aggregate_median(strata: &[Vec<f64>]) -> f64 {
    median(&strata.iter().map(|s| mean(s)).collect::<Vec<_>>())
}

/// rliable's optimality gap: how far the pooled scores fall short of 1 (a
/// normalised "solved"), on average; scores above 1 count as 1. Lower is better.
pub fn aggregate_optimality_gap(strata: &[Vec<f64>]) -> f64 {
    let pooled = strata.concat();
    1.0 - mean(&pooled.iter().map(|x| x.min(1.0)).collect::<Vec<_>>())
}

/// `statistic(strata)` with a 95% percentile interval from the stratified
/// bootstrap (rliable's `StratifiedBootstrap`): each resample draws, within
/// every stratum, as many of its runs with replacement as it has.
pub fn stratified_bootstrap(
    strata: &[Vec<f64>],
    statistic: impl Fn(&[Vec<f64>]) -> f64,
    reps: usize,
    rng: &mut Rng,
) -> Estimate {
    let mut sample: Vec<Vec<f64>> = strata.iter().map(|s| Vec::with_capacity(s.len())).collect();
    let mut words = Words::new(rng);
    let values = (0..reps)
        .map(|_| {
            for (stratum, out) in strata.iter().zip(&mut sample) {
                resample(stratum, &mut words, out);
            }
            statistic(&sample)
        })
        .collect();
    let (low, high) = percentile_interval(values);
    Estimate { value: statistic(strata), low, high }
}

/// P(X > Y) with a 95% bootstrap interval (X and Y resampled independently).
pub fn bootstrap_improvement(x: &[f64], y: &[f64], reps: usize, rng: &mut Rng) -> Estimate {
    let (mut sx, mut sy) = (Vec::with_capacity(x.len()), Vec::with_capacity(y.len()));
    let mut words = Words::new(rng);
    let values = (0..reps)
        .map(|_| {
            resample(x, &mut words, &mut sx);
            resample(y, &mut words, &mut sy);
            improvement_sorting(&mut sx, &mut sy)
        })
        .collect();
    let (low, high) = percentile_interval(values);
    Estimate { value: probability_of_improvement(x, y), low, high }
}

/// Welch's unequal-variance t-test of mean(x) against mean(y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// t statistic, positive when mean(x) > mean(y).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub dof: f64,
    /// Two-sided p-value.
    pub p_two_sided: f64,
    /// One-sided p-value of "mean(x) < mean(y)" (small when x is lower).
    pub p_less: f64,
}

/// Welch's t-test; `None` with fewer than two values on a side. Two samples
/// without any spread compare as t = ±∞ (p = 0) if their means differ, else t = 0.
pub fn welch(x: &[f64], y: &[f64]) -> Option<Welch> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    welch_from_moments((mean(x), std_dev(x), x.len()), (mean(y), std_dev(y), y.len()))
}

/// Welch's t-test from each side's (mean, sample standard deviation, count),
/// as published curves give them; `None` with a count below two.
pub fn welch_from_moments((mx, sx, nx): (f64, f64, usize), (my, sy, ny): (f64, f64, usize)) -> Option<Welch> {
    if nx < 2 || ny < 2 {
        return None;
    }
    let (nx, ny) = (nx as f64, ny as f64);
    let (vx, vy) = (sx.powi(2) / nx, sy.powi(2) / ny);
    let diff = mx - my;
    let se2 = vx + vy;
    if se2 == 0.0 {
        let t = if diff == 0.0 { 0.0 } else { diff.signum() * f64::INFINITY };
        let p = if diff == 0.0 { 1.0 } else { 0.0 };
        let p_less = if diff < 0.0 { 0.0 } else { 1.0 };
        return Some(Welch { t, dof: nx + ny - 2.0, p_two_sided: p, p_less });
    }
    let t = diff / se2.sqrt();
    let dof = se2.powi(2) / (vx.powi(2) / (nx - 1.0) + vy.powi(2) / (ny - 1.0));
    let cdf = student_t_cdf(t, dof);
    Some(Welch { t, dof, p_two_sided: 2.0 * cdf.min(1.0 - cdf), p_less: cdf })
}

/// The smallest drop of a configuration's mean final return that the
/// regression check detects with probability `power`, in return units.
///
/// The check calls a drop *regressed* when the observed drop d̂ exceeds both
/// the `margin` and the one-sided critical value t_{1−α,ν}·se of Welch's test,
/// with se = σ·√(1/n_base + 1/n_new) and both sides' spread taken as the
/// baseline's σ (a change that moves the mean, not the spread). With d̂
/// spread around the true drop D by se, P(d̂ > c) ≥ `power` once
/// D ≥ c + t_{power,ν}·se, c = max(margin, t_{1−α,ν}·se); ν is Welch's
/// degrees of freedom for equal σ. `None` with fewer than two runs on a side
/// or no σ.
pub fn min_detectable_drop(
    sigma: f64,
    n_base: usize,
    n_new: usize,
    alpha: f64,
    power: f64,
    margin: f64,
) -> Option<f64> {
    if n_base < 2 || n_new < 2 || !sigma.is_finite() {
        return None;
    }
    let (nb, nn) = (n_base as f64, n_new as f64);
    let se = sigma * (1.0 / nb + 1.0 / nn).sqrt();
    let dof = (1.0 / nb + 1.0 / nn).powi(2) / (1.0 / (nb * nb * (nb - 1.0)) + 1.0 / (nn * nn * (nn - 1.0)));
    let critical = margin.max(student_t_quantile(1.0 - alpha, dof) * se);
    Some(critical + student_t_quantile(power, dof) * se)
}

/// CDF of Student's t distribution with `dof` degrees of freedom.
pub fn student_t_cdf(t: f64, dof: f64) -> f64 {
    if t.is_infinite() {
        return if t > 0.0 { 1.0 } else { 0.0 };
    }
    // P(T ≤ −|t|) = ½ I_{ν/(ν+t²)}(ν/2, 1/2).
    let tail = 0.5 * regularized_incomplete_beta(dof / (dof + t * t), dof / 2.0, 0.5);
    if t > 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The `p`-quantile of Student's t distribution (bisection on the CDF, to ~1e-12).
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    let (mut lo, mut hi) = (-1e3, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The regularised incomplete beta function I_x(a, b), by its continued
/// fraction (modified Lentz), using the symmetry I_x(a, b) = 1 − I_{1−x}(b, a)
/// where the fraction converges slowly.
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - regularized_incomplete_beta(1.0 - x, b, a);
    }
    let ln_front = a * x.ln() + b * (1.0 - x).ln() - ln_beta(a, b);
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    d = 1.0 / if d.abs() < TINY { TINY } else { d };
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        // Even step, then odd step of the continued fraction.
        for coefficient in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + coefficient * d;
            d = 1.0 / if d.abs() < TINY { TINY } else { d };
            c = 1.0 + coefficient / c;
            c = if c.abs() < TINY { TINY } else { c };
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    (ln_front.exp() * f / a).clamp(0.0, 1.0)
}

fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, 9 terms; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + G + 0.5;
    let series: f64 = C[0] + C[1..].iter().enumerate().map(|(i, c)| c / (x + i as f64 + 1.0)).sum::<f64>();
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    #[test]
    fn the_percentile_interval_selects_what_sorting_would_give() {
        let mut rng = crate::rng::seeded(9);
        for len in [1, 2, 3, 40, 2000, 2001] {
            let mut values: Vec<f64> = (0..len).map(|_| f64::from(rng.random_range(-5i32..5)) * 0.5).collect();
            values.extend([0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY].iter().take(len % 5));
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let at = |q: f64| {
                let pos = q * (sorted.len() - 1) as f64;
                let (i, frac) = (pos.floor() as usize, pos.fract());
                if i + 1 < sorted.len() {
                    sorted[i] + frac * (sorted[i + 1] - sorted[i])
                } else {
                    sorted[i]
                }
            };
            let (low, high) = percentile_interval(values);
            assert_eq!((low.to_bits(), high.to_bits()), (at(0.025).to_bits(), at(0.975).to_bits()), "len {len}");
        }
    }

    #[test]
    fn basic_statistics_by_hand() {
        let x = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(mean(&x), 2.5);
        assert!((std_dev(&x) - (5.0f64 / 3.0).sqrt()).abs() < 1e-12); // Σ(x−m)² = 5, ddof 1
        assert_eq!(median(&x), 2.5);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        // n = 8: cut 2 from each end → mean of 3, 4, 5, 6.
        assert_eq!(iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]), 4.5);
        // n = 10: cut 2 from each end.
        assert_eq!(iqm(&[100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, -100.0]), 4.5);
    }

    #[test]
    fn the_counted_iqm_bootstrap_is_the_sorted_one_to_the_bit() {
        // Its definition: bootstrap(x, iqm), every resample sorted. Ties, signed
        // zeros, infinities and every n from 1 to 41 (⌊n/4⌋ cut each side).
        let mut values = crate::rng::seeded(7);
        for n in 1..=41 {
            let x: Vec<f64> = (0..n)
                .map(|i| match i % 9 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => 3.5,
                    3 if n > 30 => f64::INFINITY,
                    _ => (values.random::<f64>() * 2000.0 - 1500.0).round() / 8.0,
                })
                .collect();
            let (mut a, mut b) = (crate::rng::seeded(n as u64), crate::rng::seeded(n as u64));
            let counted = bootstrap_iqm(&x, 300, &mut a);
            let sorted = bootstrap(&x, iqm, 300, &mut b);
            for (c, s) in [(counted.value, sorted.value), (counted.low, sorted.low), (counted.high, sorted.high)] {
                assert_eq!(c.to_bits(), s.to_bits(), "n = {n}: {counted:?} vs {sorted:?}");
            }
            assert_eq!(a.random::<u64>(), b.random::<u64>(), "n = {n}: the same draws");
        }
    }

    /// P(X > Y) by its definition: every pair compared, ties ½.
    fn improvement_pairwise(x: &[f64], y: &[f64]) -> f64 {
        let wins: f64 = x
            .iter()
            .map(|a| {
                y.iter()
                    .map(|b| match a.total_cmp(b) {
                        std::cmp::Ordering::Greater => 1.0,
                        std::cmp::Ordering::Equal => 0.5,
                        std::cmp::Ordering::Less => 0.0,
                    })
                    .sum::<f64>()
            })
            .sum();
        wins / (x.len() * y.len()) as f64
    }

    proptest::proptest! {
        #[test]
        fn the_ranked_probability_of_improvement_is_the_pairwise_one_to_the_bit(
            // Few distinct values (ties within and across the samples), signed zeros and
            // large magnitudes among them.
            x in proptest::collection::vec(proptest::sample::select(vec![-3.0, -0.0, 0.0, 0.5, 1.0, 1e300, -7.25, 2.0]), 1..60),
            y in proptest::collection::vec(proptest::sample::select(vec![-3.0, 0.0, 0.5, 1.0, 1.5, -1e300, 2.0]), 1..60),
            spread in proptest::collection::vec(-1e3f64..1e3, 0..40),
        ) {
            let mut y = y;
            y.extend(&spread);
            let ranked = probability_of_improvement(&x, &y);
            proptest::prop_assert_eq!(ranked.to_bits(), improvement_pairwise(&x, &y).to_bits());
            proptest::prop_assert_eq!(
                improvement_sorting(&mut y.clone(), &mut x.clone()).to_bits(),
                improvement_pairwise(&y, &x).to_bits()
            );
        }
    }

    #[test]
    fn probability_of_improvement_counts_ties_as_half() {
        // Pairs (x > y): 3>1, 3>2, 2>1; tie 2=2 counts ½ → 3.5 / 6.
        assert!((probability_of_improvement(&[3.0, 2.0], &[1.0, 2.0, 4.0]) - 3.5 / 6.0).abs() < 1e-12);
        assert_eq!(probability_of_improvement(&[1.0], &[1.0]), 0.5);
    }

    #[test]
    fn student_t_matches_tables() {
        // Two-sided critical values: t(0.975, ν).
        for (t, dof) in [(12.706, 1.0), (2.228, 10.0), (2.042, 30.0), (1.960, 1e6)] {
            let p = 2.0 * (1.0 - student_t_cdf(t, dof));
            assert!((p - 0.05).abs() < 2e-4, "t = {t}, ν = {dof}: p = {p}");
        }
        assert!((student_t_cdf(0.0, 5.0) - 0.5).abs() < 1e-15);
        assert!((student_t_quantile(0.975, 10.0) - 2.228).abs() < 1e-3);
        assert!((student_t_quantile(0.975, 4.0) - 2.776).abs() < 1e-3);
        // ν = 1 is Cauchy: F(1) = 3/4.
        assert!((student_t_cdf(1.0, 1.0) - 0.75).abs() < 1e-12);
        // ν = 2 has a closed form: F(t) = ½ + t / (2√(2 + t²)).
        for t in [-3.0, -0.5, 0.7, 4.0] {
            let exact = 0.5 + t / (2.0 * (2.0f64 + t * t).sqrt());
            assert!((student_t_cdf(t, 2.0) - exact).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn the_minimum_detectable_drop_is_detected_nine_times_in_ten() {
        // Simulate the check's decision rule on normal samples: a baseline of 24
        // runs (σ 100) and a new sweep of 24 whose mean is lower by exactly the
        // minimum detectable drop at α = 0.01, power 0.9; the margin, as in the
        // check, from the drawn baseline (max(0.05·|mean|, 0.25·σ̂)).
        use rand_distr::{Distribution, Normal};
        let (sigma, n, alpha) = (100.0, 24, 0.01);
        let margin_for = |m: f64, s: f64| (0.05 * m.abs()).max(0.25 * s);
        let drop = min_detectable_drop(sigma, n, n, alpha, 0.9, margin_for(-200.0, sigma)).unwrap();
        let mut rng = crate::rng::seeded(3);
        let normal = Normal::new(0.0, sigma).unwrap();
        let trials = 4000;
        let mut caught = 0;
        for _ in 0..trials {
            let base: Vec<f64> = (0..n).map(|_| -200.0 + normal.sample(&mut rng)).collect();
            let new: Vec<f64> = (0..n).map(|_| -200.0 - drop + normal.sample(&mut rng)).collect();
            let w = welch(&new, &base).unwrap();
            let d = mean(&base) - mean(&new);
            if w.p_less < alpha && d > margin_for(mean(&base), std_dev(&base)) {
                caught += 1;
            }
        }
        let rate = caught as f64 / trials as f64;
        assert!((0.875..=0.925).contains(&rate), "detected {rate} of drops of {drop}");
        // With 4 runs a side, the same σ needs a drop half as large again, or more.
        assert!(min_detectable_drop(sigma, 4, 4, alpha, 0.9, 0.0).unwrap() > 3.0 * drop / 2.0);
        assert!(min_detectable_drop(sigma, 1, 24, alpha, 0.9, 0.0).is_none());
    }

    #[test]
    fn welch_by_hand() {
        // x: mean 2, var 1 (n 3); y: mean 5, var 4 (n 3).
        let (x, y) = ([1.0, 2.0, 3.0], [3.0, 5.0, 7.0]);
        let w = welch(&x, &y).unwrap();
        let se = (1.0f64 / 3.0 + 4.0 / 3.0).sqrt();
        assert!((w.t - (-3.0 / se)).abs() < 1e-12);
        let dof = (5.0f64 / 3.0).powi(2) / ((1.0f64 / 3.0).powi(2) / 2.0 + (4.0f64 / 3.0).powi(2) / 2.0);
        assert!((w.dof - dof).abs() < 1e-12);
        assert!((w.p_two_sided - 2.0 * student_t_cdf(w.t, dof)).abs() < 1e-12);
        assert!(w.p_less < 0.5 && (w.p_less - w.p_two_sided / 2.0).abs() < 1e-12);
        assert!(welch(&[1.0], &y).is_none());
        assert_eq!(welch(&[2.0, 2.0], &[2.0, 2.0]).unwrap().p_two_sided, 1.0);
    }
}
